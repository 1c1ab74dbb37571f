"""Aggregate one or more levels runs (``eval --experiment levels``) into one board over runs and
levels: ``levels_aggregate.md`` / ``.csv`` (:mod:`hympc_train.levels_aggregate`), and the
merged rows themselves, every run's row with its normalised score, as ``levels.csv`` /
``levels.md`` (the tables a levels run writes; ``scripts/ship_pretrained.py --board`` reads
them).

Rows of the same level and method from several runs are several training runs when their
method keys differ (``ppo@0``, ``ppo@1``); a level and method flown by two runs keeps the later
file's row (give the files in order). The normalised scores are computed again on the merged
rows, so a run that flew only your agent is scored against the random actions and the decider
of the board it is merged with. ::

    python scripts/aggregate_levels.py OUT_DIR RUN_DIR [RUN_DIR ...] [--artifacts FILE] [--drop M,...]

``--artifacts FILE``: the levels' artefacts file (``experiments.levels_artifacts``) of the
trained runs, whose ``evaluations.csv`` (``bench --eval-freq``) give the learning curves
(``levels_learning_curves.png``). ``--drop M,...``: leave out the rows of these methods (exact
names: ``--drop hympc-nn,ppo`` drops the single-run rows of an older board, not ``ppo@0``).
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

from hympc_env.levels import get_level
from hympc_train import levels_aggregate
from hympc_train.levels_experiment import add_normalised_scores, load_artifacts, write_board

COUNTS = ("episodes", "mpc_failures", "crashes")
"""Columns that are whole numbers (the CSV's text read back as int)."""


def _value(text: str):
    try:
        return float(text) if text != "" else float("nan")
    except ValueError:
        return text


def read_rows(run_dirs: list[Path]) -> list[dict]:
    by_key: dict[tuple[int, str], dict] = {}
    for run in run_dirs:
        for row in csv.DictReader((run / "levels.csv").open()):
            parsed = {k: _value(v) for k, v in row.items()}
            parsed["level"], parsed["method"] = int(row["level"]), row["method"]
            parsed["label"] = row.get("label") or row["method"]
            parsed.update({k: int(float(row[k])) for k in COUNTS if row.get(k, "") != ""})
            by_key[(parsed["level"], parsed["method"])] = parsed
    return list(by_key.values())


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="the folder of the merged board")
    parser.add_argument("runs", type=Path, nargs="+", help="levels run folders, in order")
    parser.add_argument("--artifacts", help="the trained runs' artefacts file (learning curves)")
    parser.add_argument("--drop", default="", help="methods to leave out, comma-separated (exact names)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = [r for r in read_rows(args.runs) if r["method"] not in args.drop.split(",")]
    add_normalised_scores(rows)
    level_artifacts = None
    if args.artifacts is not None:
        by_id = load_artifacts(args.artifacts)
        numbers = {r["env_id"]: r["level"] for r in rows if "env_id" in r}
        level_artifacts = {numbers[i]: entries for i, entries in by_id.items() if i in numbers}
    levels = [get_level(n) for n in sorted({r["level"] for r in rows})]
    for path in write_board(rows, levels, args.out) + levels_aggregate.write(
        rows, args.out, level_artifacts=level_artifacts
    ):
        print(path)


if __name__ == "__main__":
    main(sys.argv[1:])
