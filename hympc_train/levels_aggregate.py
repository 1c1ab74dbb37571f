"""The levels board over training runs (SPEC section 11): several runs of a method, one score.

A trained method with several training runs is listed in ``experiments.levels_artifacts``
once per run, as ``<method>@<run>`` (``ppo@0: runs/bench/<run 0>/model.zip``, ``ppo@1: ...``;
an entry that is not a policy name flies as an outside agent, so each run flies as its own
method on the same evaluation seeds). This module groups the rows of the levels experiment by
method (the part before ``@``; a method without ``@`` is one run: the fixed methods, or a
single trained run) and writes ``levels_aggregate.csv`` and ``levels_aggregate.md``:

* per level and method: the number of runs, the mean success over runs with the percentile
  bootstrap interval over runs and the spread (min to max), and the mean normalised score;
* across levels, on the normalised score of every run and level (random 0, the privileged
  decider 1): the interquartile mean and the mean, and the probability of improvement over
  standard MPC, each with the 95 % stratified-bootstrap interval over runs
  (:mod:`hympc_train.aggregates`; a method of one run has a point value: nothing to resample).

The aggregate is over the levels where every aggregated method flew every run with a defined
score (random and the decider on the board, the decider above random); a method complete on
fewer than half the board's levels is left out of it (it would shrink everyone's levels to
its own). ``levels_aggregate.md`` names the levels used and the methods left out; every
method keeps its per-level rows.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np

from hympc_train.aggregates import iqm, mean_score, probability_of_improvement, stratified_interval
from hympc_train.stats import bootstrap_mean_interval

RUN = "@"
BASELINE = "standard-mpc"


def base_method(method: str) -> str:
    """``ppo@2`` -> ``ppo``; a name without ``@`` is itself."""
    return method.split(RUN, 1)[0]


def _runs(rows: list[dict[str, Any]]) -> dict[str, dict[int, dict[str, dict[str, Any]]]]:
    """method -> level -> run key -> row."""
    out: dict[str, dict[int, dict[str, dict[str, Any]]]] = {}
    for r in rows:
        out.setdefault(base_method(r["method"]), {}).setdefault(r["level"], {})[r["method"]] = r
    return out


def per_level(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per level and method: runs, mean success over runs with its interval, spread,
    mean normalised score."""
    out = []
    for method, levels in _runs(rows).items():
        for level, runs in sorted(levels.items()):
            success = np.array([r["success_rate"] for r in runs.values()], dtype=np.float64)
            scores = np.array([r.get("score", math.nan) for r in runs.values()], dtype=np.float64)
            lo, hi = bootstrap_mean_interval(success, seed=level)
            out.append(
                {
                    "level": level,
                    "method": method,
                    "runs": int(success.size),
                    "success_mean": float(success.mean()),
                    "success_lo": float(lo),
                    "success_hi": float(hi),
                    "success_min": float(success.min()),
                    "success_max": float(success.max()),
                    "score_mean": float(scores.mean()) if np.all(np.isfinite(scores)) else math.nan,
                }
            )
    return out


def score_matrices(rows: list[dict[str, Any]]) -> tuple[dict[str, np.ndarray], list[int], list[str]]:
    """``(method -> (runs, levels) normalised scores, levels used, methods left out)``."""
    runs = _runs(rows)
    all_levels = sorted({r["level"] for r in rows})
    keys = {m: sorted({k for lv in by.values() for k in lv}) for m, by in runs.items()}

    def complete(method: str, level: int) -> bool:
        at = runs[method].get(level, {})
        return set(at) == set(keys[method]) and all(
            math.isfinite(r.get("score", math.nan)) for r in at.values()
        )

    coverage = {m: sum(complete(m, lv) for lv in all_levels) for m in runs}
    left_out = [m for m in runs if 2 * coverage[m] < len(all_levels)]
    kept = [m for m in runs if m not in left_out]
    levels = [lv for lv in all_levels if all(complete(m, lv) for m in kept)]
    matrices = {
        m: np.array([[runs[m][lv][k]["score"] for lv in levels] for k in keys[m]], dtype=np.float64)
        for m in kept
    }
    return matrices, levels, left_out


def aggregate(rows: list[dict[str, Any]], seed: int = 0) -> tuple[list[dict[str, Any]], list[int], list[str]]:
    """Across levels, per method: runs, IQM and mean normalised score, P(method > standard
    MPC), each with its stratified-bootstrap interval."""
    matrices, levels, left_out = score_matrices(rows)
    out = []
    if not levels:
        return out, levels, sorted(set(left_out) | set(matrices))
    baseline = matrices.get(BASELINE)
    for method, scores in matrices.items():
        row: dict[str, Any] = {"method": method, "runs": int(scores.shape[0]), "levels": len(levels)}
        for name, statistic in (("iqm", iqm), ("mean", mean_score)):
            lo, hi = stratified_interval(statistic, scores, seed=seed)
            row.update({name: statistic(scores), f"{name}_lo": lo, f"{name}_hi": hi})
        if baseline is not None and method != BASELINE:
            lo, hi = stratified_interval(probability_of_improvement, scores, baseline, seed=seed)
            row.update(p_over_baseline=probability_of_improvement(scores, baseline), p_lo=lo, p_hi=hi)
        out.append(row)
    out.sort(key=lambda r: -r["iqm"])
    return out, levels, left_out


def _fmt(value: float, lo: float | None = None, hi: float | None = None, pct: bool = False) -> str:
    if value is None or not math.isfinite(value):
        return "-"
    scale, digits = (100.0, 0) if pct else (1.0, 2)
    text = f"{value * scale:.{digits}f}"
    if lo is not None and hi is not None and (lo != value or hi != value):
        text += f" [{lo * scale:.{digits}f}, {hi * scale:.{digits}f}]"
    return text + (" %" if pct else "")


def write(rows: list[dict[str, Any]], run_dir: Path, seed: int = 0) -> list[Path]:
    """``levels_aggregate.csv`` (per level and method, then the aggregates) and
    ``levels_aggregate.md``."""
    levels_rows = per_level(rows)
    agg, levels, left_out = aggregate(rows, seed)
    csv_path = run_dir / "levels_aggregate.csv"
    fields = sorted(
        {k for r in levels_rows + agg for k in r}, key=lambda k: (k not in ("level", "method"), k)
    )
    with csv_path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        for r in levels_rows:
            writer.writerow(r)
        for r in agg:
            writer.writerow({**r, "level": "all"})
    lines = ["# Levels over training runs", ""]
    if levels:
        lines += [
            f"Across levels {levels} (normalised score: random 0, the privileged decider 1; 95 % stratified-"
            "bootstrap intervals over runs):",
            "",
            f"| method | runs | IQM | mean | P(method > {BASELINE}) |",
            "| --- | --- | --- | --- | --- |",
        ]
    else:
        lines += [
            "No aggregate: no level where every method flew every run with a defined normalised score "
            "(random and the decider on the board, the decider above random)."
        ]
    for r in agg:
        p = _fmt(r.get("p_over_baseline", math.nan), r.get("p_lo"), r.get("p_hi"))
        iqm_text, mean_text = (
            _fmt(r["iqm"], r["iqm_lo"], r["iqm_hi"]),
            _fmt(r["mean"], r["mean_lo"], r["mean_hi"]),
        )
        lines.append(f"| {r['method']} | {r['runs']} | {iqm_text} | {mean_text} | {p} |")
    if left_out and levels:
        lines += ["", f"Left out of the aggregate (not flown on the same levels): {', '.join(left_out)}."]
    for level in sorted({r["level"] for r in levels_rows}):
        lines += [
            "",
            f"## Level {level}",
            "",
            "| method | runs | success, mean over runs [95 % interval] | min - max | normalised score |",
            "| --- | --- | --- | --- | --- |",
        ]
        for r in sorted((r for r in levels_rows if r["level"] == level), key=lambda r: -r["success_mean"]):
            spread = f"{100 * r['success_min']:.0f} - {100 * r['success_max']:.0f} %"
            mean = _fmt(r["success_mean"], r["success_lo"], r["success_hi"], pct=True)
            lines.append(f"| {r['method']} | {r['runs']} | {mean} | {spread} | {_fmt(r['score_mean'])} |")
    md_path = run_dir / "levels_aggregate.md"
    md_path.write_text("\n".join(lines) + "\n")
    return [csv_path, md_path]


__all__ = ["aggregate", "base_method", "per_level", "score_matrices", "write"]
