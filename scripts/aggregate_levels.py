"""Aggregate one or more levels runs (``eval --experiment levels``) into one board over runs and
levels: ``levels_aggregate.md`` / ``.csv`` (:mod:`hympc_train.levels_aggregate`).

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

import csv
import sys
from pathlib import Path

from hympc_train import levels_aggregate
from hympc_train.levels_experiment import add_normalised_scores, load_artifacts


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
            by_key[(parsed["level"], parsed["method"])] = parsed
    return list(by_key.values())


def _option(argv: list[str], name: str) -> tuple[str | None, list[str]]:
    """The value of ``name VALUE`` in ``argv`` (None if absent) and ``argv`` without them."""
    if name not in argv:
        return None, argv
    at = argv.index(name)
    if at + 1 >= len(argv):
        raise SystemExit(f"{name} needs a value")
    return argv[at + 1], argv[:at] + argv[at + 2 :]


def main(argv: list[str]) -> None:
    artifacts_file, argv = _option(argv, "--artifacts")
    drop, argv = _option(argv, "--drop")
    if len(argv) < 2:
        raise SystemExit(__doc__)
    out = Path(argv[0])
    out.mkdir(parents=True, exist_ok=True)
    rows = read_rows([Path(a) for a in argv[1:]])
    if drop:
        rows = [r for r in rows if r["method"] not in drop.split(",")]
    add_normalised_scores(rows)
    level_artifacts = None
    if artifacts_file is not None:
        by_id = load_artifacts(artifacts_file)
        numbers = {r["env_id"]: r["level"] for r in rows if "env_id" in r}
        level_artifacts = {numbers[i]: entries for i, entries in by_id.items() if i in numbers}
    for path in levels_aggregate.write(rows, out, level_artifacts=level_artifacts):
        print(path)


if __name__ == "__main__":
    main(sys.argv[1:])
