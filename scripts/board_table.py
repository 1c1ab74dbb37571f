"""Print a levels board as one table: a row per method, its success on each level and its
normalised score across levels, from the board's ``levels_aggregate.csv``.

    python scripts/board_table.py results/levels_leaderboard/runs/levels_leaderboard_board

Each level's cell is the method's success, the mean over its training runs with the 95 %
interval over runs (for a method of one run, the fixed methods and hyMPC-Gaussian, its Wilson
interval over the evaluation episodes), as ``levels_aggregate.md`` has it; the last two columns
are the IQM and the mean of the normalised score (random 0, the decider 1) over runs x levels
with their stratified-bootstrap intervals (``hympc_train/levels_aggregate.py``). The README's
levels table is this script's output on the leaderboard's board.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

ORDER = [
    "privileged",
    "decider",
    "planner",
    "hympc-nn",
    "hympc-ts",
    "hympc-ens",
    "hympc-gaussian",
    "ppo",
    "sac",
    "standard-mpc",
    "best-constant",
    "random",
]
"""The methods in the order of the table (references, trained methods, fixed methods); any
other method (an outside agent) comes after them, in the order of the file."""


def _f(text: str) -> float | None:
    return None if text in ("", None) else float(text)


def _pct(row: dict[str, str]) -> str:
    mean, lo, hi = (_f(row[k]) for k in ("success_mean", "success_lo", "success_hi"))
    if mean is None:
        return "-"
    return f"{100 * mean:.0f} [{100 * lo:.0f}, {100 * hi:.0f}] %"


def _score(row: dict[str, str] | None, key: str) -> str:
    if row is None or _f(row[key]) is None:
        return "-"
    return f"{float(row[key]):.2f} [{float(row[key + '_lo']):.2f}, {float(row[key + '_hi']):.2f}]"


def table(path: Path) -> str:
    """The markdown table of ``path`` (a board folder or its ``levels_aggregate.csv``)."""
    path = path / "levels_aggregate.csv" if path.is_dir() else path
    if not path.is_file():
        raise SystemExit(f"{path}: no such file (a levels run writes it with its aggregate)")
    with path.open() as f:
        rows = list(csv.DictReader(f))
    levels = sorted({int(r["level"]) for r in rows if r["level"] != "all"})
    methods = list(dict.fromkeys(r["method"] for r in rows))
    methods = [m for m in ORDER if m in methods] + [m for m in methods if m not in ORDER]
    cell = {(r["level"], r["method"]): r for r in rows}
    head = ["method", "runs", *(f"level {n}" for n in levels), "IQM (across levels)", "mean (across levels)"]
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    for m in methods:
        runs = sorted({cell[(str(n), m)]["runs"] for n in levels if (str(n), m) in cell})
        per_level = [_pct(cell[(str(n), m)]) if (str(n), m) in cell else "-" for n in levels]
        across = cell.get(("all", m))
        lines.append(
            "| "
            + " | ".join([m, "/".join(runs), *per_level, _score(across, "iqm"), _score(across, "mean")])
            + " |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("board", type=Path, help="a levels run folder (or its levels_aggregate.csv)")
    args = parser.parse_args(argv)
    print(table(args.board))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
