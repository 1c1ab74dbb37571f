"""Aggregate one or more levels runs (``eval --experiment levels``) into one board over runs and
levels: ``levels_aggregate.md`` / ``.csv`` (:mod:`hympc_train.levels_aggregate`).

Rows of the same level and method from several runs are several training runs when their
method keys differ (``ppo@0``, ``ppo@1``); a level and method flown by two runs keeps the later
file's row (give the files in order). The normalised scores are computed again on the merged
rows, so a run that flew only your agent is scored against the random actions and the decider
of the board it is merged with. ::

    python scripts/aggregate_levels.py OUT_DIR RUN_DIR [RUN_DIR ...]
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

from hympc_train import levels_aggregate
from hympc_train.levels_experiment import add_normalised_scores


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


def main(argv: list[str]) -> None:
    if len(argv) < 2:
        raise SystemExit(__doc__)
    out = Path(argv[0])
    out.mkdir(parents=True, exist_ok=True)
    rows = read_rows([Path(a) for a in argv[1:]])
    add_normalised_scores(rows)
    for path in levels_aggregate.write(rows, out):
        print(path)


if __name__ == "__main__":
    main(sys.argv[1:])
