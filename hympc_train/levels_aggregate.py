"""The levels board over training runs (SPEC section 11): several runs of a method, one score.

A trained method with several training runs is listed in ``experiments.levels_artifacts``
once per run, as ``<method>@<run>`` (``ppo@0: runs/bench/<run 0>/model.zip``, ``ppo@1: ...``;
an entry that is not a policy name flies as an outside agent, so each run flies as its own
method on the same evaluation seeds). This module groups the rows of the levels experiment by
method (the part before ``@``; a method without ``@`` is one run: the fixed methods, or a
single trained run) and writes ``levels_aggregate.csv`` and ``levels_aggregate.md``:

* per level and method: the number of runs, the mean success over runs with the percentile
  bootstrap interval over runs and the spread (min to max), and the mean normalised score
  with its interval, and the probability that a run of each trained method scores above a run
  of each other method on that level (P(row > column), with its bootstrap interval);
* across levels, on the normalised score of every run and level (random 0, the privileged
  decider 1): the interquartile mean and the mean, and the probability of improvement over
  standard MPC, each with the 95 % stratified-bootstrap interval over runs
  (:mod:`hympc_train.aggregates`); a method of one run (the fixed methods, which have no
  training seed, or a single training run, whose spread over training seeds is then not
  measured) has its interval over its evaluation episodes instead: per level the
  Wilson interval, across levels each level's success drawn from its episodes (the rate's
  Jeffreys posterior, rounded to whole successes)
  (:class:`~hympc_train.aggregates.OneRun`), random's and the decider's held fixed;
* ``levels_verdicts.md`` / ``.csv`` (:mod:`hympc_train.levels_verdicts`): what the
  probabilities of improvement allow, each trained method above, below or not told apart
  from standard MPC, the other trained methods, the planner and the decider, per level and
  across levels;
* ``levels_aggregate.png``: IQM and mean with their intervals, performance profiles with
  their bands, and the matrix of P(row > column) between every pair of methods;
* ``levels_learning_curves.png``: per level, each SB3 method's validation success (the
  ``evaluations.csv`` that ``bench --eval-freq`` writes next to a run's ``model.zip``)
  against training steps and, for hyMPC, the validation success of the networks distilled
  from the first samples of each run's search (the ``validation_curve.csv`` that
  ``hympc-train curve`` writes next to its ``policy.pt``) against Algorithm-1 samples, with
  the success of the last 10 search episodes (its ``episodes.jsonl``; training seeds, the
  exploring Gaussian policy) dashed; the median over runs and the interquartile band.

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

from hympc_train import levels_verdicts
from hympc_train.aggregates import (
    OneRun,
    iqm,
    mean_score,
    probability_of_improvement,
    score_profile,
    stratified_interval,
)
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
    mean normalised score with its interval. The intervals are percentile-bootstrap intervals
    over runs; a method of one run has the Wilson intervals of its episodes (SPEC section 11)."""
    out = []
    for method, levels in _runs(rows).items():
        for level, runs in sorted(levels.items()):
            success = np.array([r["success_rate"] for r in runs.values()], dtype=np.float64)
            scores = np.array([r.get("score", math.nan) for r in runs.values()], dtype=np.float64)
            finite = bool(np.all(np.isfinite(scores)))
            if success.size == 1:  # over its episodes: the row's Wilson intervals
                (row,) = runs.values()
                lo, hi = row.get("success_lo", math.nan), row.get("success_hi", math.nan)
                score_lo, score_hi = row.get("score_lo", math.nan), row.get("score_hi", math.nan)
            else:  # over runs
                lo, hi = bootstrap_mean_interval(success, seed=level)
                score_lo, score_hi = (
                    bootstrap_mean_interval(scores, seed=level) if finite else (math.nan,) * 2
                )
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
                    "score_mean": float(scores.mean()) if finite else math.nan,
                    "score_lo": float(score_lo) if finite else math.nan,
                    "score_hi": float(score_hi) if finite else math.nan,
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
    levels = [lv for lv in all_levels if all(complete(m, lv) for m in kept)] if kept else []
    matrices = {
        m: np.array([[runs[m][lv][k]["score"] for lv in levels] for k in keys[m]], dtype=np.float64)
        for m in kept
    }
    return matrices, levels, left_out


def bootstrap_inputs(rows: list[dict[str, Any]]) -> dict[str, np.ndarray | OneRun]:
    """What the intervals resample, per aggregated method: its ``(runs, levels)`` scores (the
    runs are resampled within each level), or for a method of one run a :class:`OneRun` (its
    success on each level drawn from its episodes, random's and the decider's held fixed).
    A one-run method whose rows do not say their episodes stays a ``(1, levels)`` array."""
    matrices, levels, _ = score_matrices(rows)
    runs = _runs(rows)
    out: dict[str, np.ndarray | OneRun] = {}
    for method, scores in matrices.items():
        out[method] = scores
        if scores.shape[0] != 1:
            continue
        picked = [next(iter(runs[method][lv].values())) for lv in levels]
        refs = [
            [next(iter(runs[ref][lv].values()))["success_rate"] for lv in levels]
            for ref in ("random", "decider")
        ]
        episodes = [float(r.get("episodes", math.nan)) for r in picked]
        if all(math.isfinite(e) and e >= 1 for e in episodes):
            out[method] = OneRun(
                np.array([r["success_rate"] for r in picked]), np.array(episodes), *map(np.array, refs)
            )
    return out


def aggregate(rows: list[dict[str, Any]], seed: int = 0) -> tuple[list[dict[str, Any]], list[int], list[str]]:
    """Across levels, per method: runs, IQM and mean normalised score, P(method > standard
    MPC), each with its stratified-bootstrap interval."""
    matrices, levels, left_out = score_matrices(rows)
    out = []
    if not levels:
        return out, levels, sorted(set(left_out) | set(matrices))
    baseline = matrices.get(BASELINE)
    inputs = bootstrap_inputs(rows)
    for method in ranked(matrices):  # best first
        scores = matrices[method]
        row: dict[str, Any] = {"method": method, "runs": int(scores.shape[0]), "levels": len(levels)}
        for name, statistic in (("iqm", iqm), ("mean", mean_score)):
            lo, hi = stratified_interval(statistic, inputs[method], seed=seed)
            row.update({name: statistic(scores), f"{name}_lo": lo, f"{name}_hi": hi})
        if baseline is not None and method != BASELINE:
            lo, hi = stratified_interval(
                probability_of_improvement, inputs[method], inputs[BASELINE], seed=seed
            )
            row.update(p_over_baseline=probability_of_improvement(scores, baseline), p_lo=lo, p_hi=hi)
        out.append(row)
    return out, levels, left_out


FIXED = ("random", "best-constant", "standard-mpc", "planner", "decider", "privileged")
"""Methods without a training seed: the rows of the improvement table are the others."""


def ranked(matrices: dict[str, np.ndarray]) -> list[str]:
    """The methods by IQM, best first (the aggregate table's order)."""
    return sorted(matrices, key=lambda m: -iqm(matrices[m]))


def improvements(rows: list[dict[str, Any]], seed: int = 0) -> list[dict[str, Any]]:
    """``P(row > column)`` over runs x levels with its 95 % stratified-bootstrap interval, for
    every trained method (not in :data:`FIXED`) against every other aggregated method."""
    matrices, levels, _ = score_matrices(rows)
    if not levels:
        return []
    inputs = bootstrap_inputs(rows)
    methods = ranked(matrices)
    out = []
    for a in (m for m in methods if m not in FIXED):
        for b in (m for m in methods if m != a):
            lo, hi = stratified_interval(probability_of_improvement, inputs[a], inputs[b], seed=seed)
            out.append(
                {
                    "row": a,
                    "column": b,
                    "p": probability_of_improvement(matrices[a], matrices[b]),
                    "lo": lo,
                    "hi": hi,
                }
            )
    return out


TAUS = np.linspace(0.0, 1.2, 61)
"""Thresholds of the performance profiles (normalised score)."""


def plot(rows: list[dict[str, Any]], path: Path, seed: int = 0) -> Path | None:
    """``levels_aggregate.png``: IQM and mean normalised score with their intervals per
    method; performance profiles (the fraction of runs x levels above tau, with the
    stratified-bootstrap band); the matrix of P(row > column). None without an aggregate."""
    from hympc_train.plots import pyplot_agg, save_figure

    table, levels, _ = aggregate(rows, seed)
    if not levels or not table:
        return None
    matrices, _, _ = score_matrices(rows)
    methods = [r["method"] for r in table]
    plt = pyplot_agg()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    y = np.arange(len(methods))[::-1]
    for offset, name, colour in ((0.18, "iqm", "tab:blue"), (-0.18, "mean", "tab:orange")):
        value = np.array([r[name] for r in table])
        err = np.array([[r[name] - r[f"{name}_lo"], r[f"{name}_hi"] - r[name]] for r in table]).T
        # matplotlib refuses a negative bar: a bound a float's rounding past the point is drawn at it
        err = np.maximum(err, 0.0)
        axes[0].barh(
            y + offset, value, height=0.34, xerr=err, color=colour, alpha=0.8, capsize=2, label=name.upper()
        )
    axes[0].set_yticks(y, methods, fontsize=8)
    axes[0].axvline(0, color="grey", lw=0.8)
    axes[0].axvline(1, color="grey", lw=0.8, ls=":")
    axes[0].set_xlabel("normalised score (random 0, decider 1), 95 % CI")
    axes[0].legend(fontsize=8)
    inputs = bootstrap_inputs(rows)
    for method in methods:
        profile = score_profile(matrices[method], TAUS)
        lo, hi = stratified_interval(lambda s: score_profile(s, TAUS), inputs[method], seed=seed)
        (line,) = axes[1].plot(TAUS, profile, label=method, lw=1.2)
        axes[1].fill_between(TAUS, lo, hi, color=line.get_color(), alpha=0.15)
    axes[1].set_xlabel("normalised score tau")
    axes[1].set_ylabel("fraction of runs x levels > tau")
    axes[1].legend(fontsize=7)
    axes[1].grid(alpha=0.3)
    p = np.array([[probability_of_improvement(matrices[a], matrices[b]) for b in methods] for a in methods])
    image = axes[2].imshow(p, vmin=0, vmax=1, cmap="RdBu_r")
    axes[2].set_xticks(range(len(methods)), methods, rotation=60, ha="right", fontsize=7)
    axes[2].set_yticks(range(len(methods)), methods, fontsize=7)
    for i in range(len(methods)):
        for j in range(len(methods)):
            axes[2].text(j, i, f"{p[i, j]:.2f}", ha="center", va="center", fontsize=6)
    axes[2].set_title("P(row > column)", fontsize=9)
    fig.colorbar(image, ax=axes[2], fraction=0.046)
    return save_figure(fig, path, f"levels {levels}: over runs x levels")


def evaluation_tables(
    level_artifacts: dict[int, dict[str, str]], name: str = "evaluations.csv"
) -> dict[tuple[int, str], list[Path]]:
    """``(level, method) -> [evaluations.csv, ...]``: the validation evaluations that ``bench
    --eval-freq`` wrote next to each run's artefact (``runs/bench/<run>/model.zip``), one
    table per run that has one; ``name="validation_curve.csv"``: the curves that ``hympc-train
    curve`` wrote next to distilled runs' ``policy.pt``."""
    out: dict[tuple[int, str], list[Path]] = {}
    for level, entries in level_artifacts.items():
        for key, artefact in sorted(entries.items()):
            table = Path(str(artefact)).parent / name
            if ":" not in Path(str(artefact)).name and table.is_file():
                out.setdefault((level, base_method(key)), []).append(table)
    return out


def learning_curve(tables: list[Path]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(timesteps, median, 25th, 75th percentile)`` of the validation success over runs, at
    the timesteps (a curve's table: the samples) every run evaluated."""
    runs = []
    for table in tables:
        with table.open() as f:
            reader = csv.DictReader(f)
            x = "samples" if "samples" in (reader.fieldnames or []) else "timesteps"
            runs.append({int(float(r[x])): float(r["success_rate"]) for r in reader})
    steps = sorted(set.intersection(*(set(r) for r in runs))) if runs else []
    values = np.array([[r[t] for t in steps] for r in runs], dtype=np.float64).reshape(len(runs), len(steps))
    if not steps:
        empty = np.empty(0)
        return np.array(steps, dtype=np.int64), empty, empty, empty
    q25, median, q75 = np.percentile(values, [25, 50, 75], axis=0)
    return np.array(steps, dtype=np.int64), median, q25, q75


def search_logs(level_artifacts: dict[int, dict[str, str]]) -> dict[tuple[int, str], list[Path]]:
    """``(level, method) -> [episodes.jsonl, ...]``: the search log of each distilled run
    (``runs/distill/<run>/policy.pt``: the ``--data`` folder of its ``meta.json``)."""
    import json

    out: dict[tuple[int, str], list[Path]] = {}
    for level, entries in level_artifacts.items():
        for key, artefact in sorted(entries.items()):
            meta = Path(str(artefact)).parent / "meta.json"
            if Path(str(artefact)).suffix != ".pt" or not meta.is_file():
                continue
            argv = json.loads(meta.read_text()).get("argv", [])
            if "--data" in argv:
                log = Path(argv[argv.index("--data") + 1])
                log = (log.parent if log.name == "data" else log) / "episodes.jsonl"
                if log.is_file():
                    out.setdefault((level, base_method(key)), []).append(log)
    return out


def search_curve(logs: list[Path], window: int = 10, points: int = 12):
    """``(samples, median, 25th, 75th percentile)`` over runs of the success of the last
    ``window`` search episodes (training seeds), at ``points`` sample counts up to the
    shortest run's samples."""
    import json

    runs = []
    for log in logs:
        episodes = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
        samples = np.cumsum([e.get("samples", 0) for e in episodes])
        runs.append((samples, np.array([bool(e["success"]) for e in episodes], dtype=np.float64)))
    if not runs or min(len(s) for s, _ in runs) == 0:
        empty = np.empty(0)
        return np.empty(0, dtype=np.int64), empty, empty, empty
    grid = np.linspace(0, min(s[-1] for s, _ in runs), points + 1)[1:]
    values = np.empty((len(runs), grid.size))
    for k, (samples, success) in enumerate(runs):
        for g, t in enumerate(grid):
            last = int(np.searchsorted(samples, t, side="right"))  # episodes finished by t samples
            values[k, g] = success[max(0, last - window) : max(1, last)].mean()
    q25, median, q75 = np.percentile(values, [25, 50, 75], axis=0)
    return grid.astype(np.int64), median, q25, q75


def plot_learning_curves(
    curves: dict[tuple[int, str], list[Path]],
    path: Path,
    searches: dict[tuple[int, str], list[Path]] | None = None,
    distilled: dict[tuple[int, str], list[Path]] | None = None,
) -> Path | None:
    """``levels_learning_curves.png``: per level (a column), the SB3 runs' validation success
    against training steps (top row) and, for hyMPC (bottom row, against Algorithm-1 samples),
    the validation success of the networks distilled from the first samples (``distilled``)
    and, dashed, the success of the last 10 search episodes (``searches``: training seeds);
    the median over runs and the interquartile band."""
    from hympc_train.plots import pyplot_agg, save_figure

    searches, distilled = searches or {}, distilled or {}
    levels = sorted({level for table in (curves, searches, distilled) for level, _ in table})
    if not levels:
        return None
    plt = pyplot_agg()
    rows = [([(curves, learning_curve, "-", "")], "training steps", "validation success (%)")]
    if searches or distilled:
        rows.append(
            (
                [
                    (distilled, learning_curve, "-", ", validation"),
                    (searches, search_curve, "--", " search, training seeds, last 10"),
                ],
                "Algorithm-1 samples",
                "success (%)",
            )
        )
    fig, axes = plt.subplots(
        len(rows), len(levels), figsize=(max(6.0, 4.2 * len(levels)), 3.4 * len(rows)), squeeze=False
    )
    for row, (tables, xlabel, ylabel) in enumerate(rows):
        for ax, level in zip(axes[row], levels, strict=True):
            for table, curve, style, what in tables:
                for (lv, method), files in sorted(table.items()):
                    if lv != level:
                        continue
                    steps, median, q25, q75 = curve(files)
                    if not steps.size:
                        continue
                    (line,) = ax.plot(
                        steps,
                        100 * median,
                        style,
                        marker="o",
                        ms=3,
                        label=f"{method}{what} ({len(files)} runs)",
                    )
                    ax.fill_between(steps, 100 * q25, 100 * q75, color=line.get_color(), alpha=0.2)
            ax.set_title(f"level {level}", fontsize=10)
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            ax.set_ylim(-2, 102)
            ax.grid(alpha=0.3)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7)
    return save_figure(fig, path, "learning curves: median and interquartile band over runs")


def _fmt(value: float, lo: float | None = None, hi: float | None = None, pct: bool = False) -> str:
    if value is None or not math.isfinite(value):
        return "-"
    scale, digits = (100.0, 0) if pct else (1.0, 2)
    text = f"{value * scale:.{digits}f}"
    if lo is not None and hi is not None and math.isfinite(lo) and math.isfinite(hi):
        text += f" [{lo * scale:.{digits}f}, {hi * scale:.{digits}f}]"
    return text + (" %" if pct else "")


def _improvement_table(rows: list[dict[str, Any]], pairs: list[dict[str, Any]], caption: str) -> list[str]:
    """The markdown lines of ``pairs`` (:func:`improvements` on ``rows``): a row per trained
    method, a column per aggregated method (none without a trained method)."""
    if not pairs:
        return []
    columns = ranked(score_matrices(rows)[0])
    by = {(q["row"], q["column"]): q for q in pairs}
    lines = ["", caption, "", "| method | " + " | ".join(columns) + " |", "| --- |" + " --- |" * len(columns)]
    for a in dict.fromkeys(q["row"] for q in pairs):
        cells = [
            _fmt(by[(a, b)]["p"], by[(a, b)]["lo"], by[(a, b)]["hi"]) if (a, b) in by else "-"
            for b in columns
        ]
        lines.append(f"| {a} | " + " | ".join(cells) + " |")
    return lines


def write(
    rows: list[dict[str, Any]],
    run_dir: Path,
    seed: int = 0,
    level_artifacts: dict[int, dict[str, str]] | None = None,
) -> list[Path]:
    """``levels_aggregate.csv`` (per level and method, then the aggregates),
    ``levels_aggregate.md``, ``levels_aggregate.png`` and, when trained runs have validation
    evaluations (``level_artifacts``: level -> method key -> artefact), the learning curves."""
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
            "bootstrap intervals over runs, and for a method of one run over its episodes):",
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
    level_numbers = sorted({r["level"] for r in levels_rows})
    pairs = improvements(rows, seed)
    pairs_per_level = {n: improvements([r for r in rows if r["level"] == n], seed) for n in level_numbers}
    lines += _improvement_table(
        rows,
        pairs,
        "Probability of improvement P(row > column) over runs x levels, 95 % stratified-bootstrap "
        "intervals (over episodes for a method of one run; 0.5: no difference):",
    )
    for level in level_numbers:
        lines += [
            "",
            f"## Level {level}",
            "",
            "| method | runs | success, mean over runs [95 % interval] | min - max "
            "| normalised score [95 % interval] |",
            "| --- | --- | --- | --- | --- |",
        ]
        for r in sorted((r for r in levels_rows if r["level"] == level), key=lambda r: -r["success_mean"]):
            spread = f"{100 * r['success_min']:.0f} - {100 * r['success_max']:.0f} %"
            mean = _fmt(r["success_mean"], r["success_lo"], r["success_hi"], pct=True)
            score = _fmt(r["score_mean"], r.get("score_lo"), r.get("score_hi"))
            lines.append(f"| {r['method']} | {r['runs']} | {mean} | {spread} | {score} |")
        lines += _improvement_table(
            [r for r in rows if r["level"] == level],
            pairs_per_level[level],
            f"P(row > column) on level {level}: the probability that a random run of the row scores "
            "above a random run of the column (95 % bootstrap intervals, runs resampled; over episodes "
            "for a method of one run):",
        )
    if levels_rows:
        lines += [
            "",
            "Per level, the intervals are percentile-bootstrap intervals over runs; a method of one run "
            "(the fixed methods) has the Wilson interval of its episodes, the normalised score's mapped "
            "the same way with random's and the decider's success held fixed.",
        ]
    md_path = run_dir / "levels_aggregate.md"
    md_path.write_text("\n".join(lines) + "\n")
    verdicts = levels_verdicts.write(pairs, pairs_per_level, levels, FIXED, run_dir)
    figures = [plot(rows, run_dir / "levels_aggregate.png", seed)]
    if level_artifacts:
        figures.append(
            plot_learning_curves(
                evaluation_tables(level_artifacts),
                run_dir / "levels_learning_curves.png",
                search_logs(level_artifacts),
                evaluation_tables(level_artifacts, "validation_curve.csv"),
            )
        )
    return [csv_path, md_path, *verdicts] + [f for f in figures if f is not None]


__all__ = [
    "aggregate",
    "base_method",
    "improvements",
    "learning_curve",
    "per_level",
    "score_matrices",
    "search_curve",
    "write",
]
