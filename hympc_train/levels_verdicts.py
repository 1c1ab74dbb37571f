"""What the levels board says, pair by pair: SPEC section 11's questions (does a trained method
beat standard MPC and the other trained methods, on each level and across levels; where is it
relative to the planner and the decider) answered from the board's probabilities of
improvement.

Each ``P(X > Y)`` (:func:`hympc_train.levels_aggregate.improvements`: the probability that a
random run of X scores above a random run of Y, ties a half, with its 95 % bootstrap interval
over runs, over episodes for a method of one run) gives a verdict:

* **above**: the interval lies above 1/2;
* **below**: it lies below 1/2;
* **not told apart**: it holds 1/2 (the runs and episodes flown cannot order the two).

``levels_verdicts.md`` has a table per trained method, a row per opponent (standard MPC, the
other trained methods, the planner, the decider), a column per level and one across levels;
``levels_verdicts.csv`` has every pair of the board's improvement tables with its verdict.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

OPPONENTS = ("standard-mpc", "planner", "decider")
"""The fixed methods a trained method is set against (the others: every trained method)."""

ABOVE, BELOW, APART = "above", "below", "not told apart"


def verdict(lo: float, hi: float) -> str:
    """``above`` if the interval of ``P(X > Y)`` lies above 1/2, ``below`` if below, else
    ``not told apart``."""
    if lo > 0.5:
        return ABOVE
    if hi < 0.5:
        return BELOW
    return APART


def verdict_rows(
    across: list[dict[str, Any]], per_level: dict[int, list[dict[str, Any]]], fixed: tuple[str, ...]
) -> list[dict[str, Any]]:
    """Every pair of the improvement tables (``across``: over the aggregated levels;
    ``per_level``: level -> that level's pairs) with its verdict, as rows ``{level, row,
    column, p, lo, hi, verdict}`` (``level`` ``"all"`` across levels); ``fixed``: the methods
    without a training seed."""
    out = []
    for level, pairs in [*sorted(per_level.items()), ("all", across)]:
        for q in pairs:
            out.append({"level": level, **q, "verdict": verdict(q["lo"], q["hi"])})
    return [r for r in out if r["column"] in OPPONENTS or r["column"] not in fixed]


def _cell(r: dict[str, Any] | None) -> str:
    if r is None:
        return "-"
    word = {ABOVE: "**above**", BELOW: "**below**", APART: "~"}[r["verdict"]]
    return f"{word} {r['p']:.2f} [{r['lo']:.2f}, {r['hi']:.2f}]"


def _order(column: str) -> int:
    """Standard MPC first, then the trained methods, then the planner and the decider."""
    return {"standard-mpc": 0, "planner": 2, "decider": 3}.get(column, 1)


def markdown(rows: list[dict[str, Any]], aggregated: list[int]) -> list[str]:
    """The tables of ``levels_verdicts.md``, one per trained method."""
    levels = sorted({r["level"] for r in rows if r["level"] != "all"})
    by = {(r["level"], r["row"], r["column"]): r for r in rows}
    lines = [
        "# What the board says",
        "",
        "Each trained method against standard MPC, the other trained methods, the planner and the "
        "decider: P(row > column), the probability that a random run of the row scores above a "
        "random run of the column (ties a half), with its 95 % interval over runs (over episodes "
        "for a method of one run), and what it allows: **above** (the interval above 0.5), "
        "**below** (under 0.5) or ~ (not told apart: the interval holds 0.5).",
    ]
    header = [f"level {n}" for n in levels] + [f"across levels {aggregated}"]
    for method in dict.fromkeys(r["row"] for r in rows):
        opponents = sorted(dict.fromkeys(r["column"] for r in rows if r["row"] == method), key=_order)
        lines += ["", f"## {method}", "", "| against | " + " | ".join(header) + " |"]
        lines.append("| --- |" + " --- |" * len(header))
        for c in opponents:
            cells = [_cell(by.get((n, method, c))) for n in [*levels, "all"]]
            lines.append(f"| {c} | " + " | ".join(cells) + " |")
    return lines


def write(
    across: list[dict[str, Any]],
    per_level: dict[int, list[dict[str, Any]]],
    aggregated: list[int],
    fixed: tuple[str, ...],
    run_dir: Path,
) -> list[Path]:
    """``levels_verdicts.md`` and ``levels_verdicts.csv`` in ``run_dir``; none without a
    trained method."""
    rows = verdict_rows(across, per_level, fixed)
    if not rows:
        return []
    csv_path = run_dir / "levels_verdicts.csv"
    with csv_path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["level", "row", "column", "p", "lo", "hi", "verdict"])
        writer.writeheader()
        writer.writerows(rows)
    md_path = run_dir / "levels_verdicts.md"
    md_path.write_text("\n".join(markdown(rows, aggregated)) + "\n")
    return [md_path, csv_path]


__all__ = ["verdict", "verdict_rows", "markdown", "write"]
