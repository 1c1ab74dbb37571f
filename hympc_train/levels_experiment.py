"""``hympc-train eval --experiment levels``: every level x every method (SPEC section 10).

Protocol (docs/BENCHMARK.md, "Levels"):

- Each level flies with its registered id and preset (:mod:`hympc_env.levels`); the config's
  own ``env`` changes (e.g. a smaller predictor in ``configs/smoke.yaml``) apply on top of
  every preset. A level whose predictor is not cold gets an mlp gate predictor pre-trained by
  watching that level's gates for ``search.predictor_pretrain_s`` (once per level, in the run
  folder), which every method with the mlp predictor loads.
- Evaluation: ``eval.episodes`` episodes per cell on the seeds of ``eval.seed`` (100 at full
  size); ``hympc-gaussian`` (Algorithm 1 online, slow) flies the first
  ``experiments.levels_gaussian_episodes`` of them.
- ``best-constant``: the 25 decisions ``lambda in {0, .25, .5, .75, 1} x t_p in {.2, .4, .6,
  .8, 1} s`` fly ``experiments.levels_train_episodes`` episodes each on training seeds (from
  ``experiments.levels_train_seed``, checked disjoint from the evaluation seeds); the one with
  the highest success (ties: the lower mean error, then grid order) is reported on the
  evaluation seeds. All 25 are written to ``levels_constants.csv``.
- Methods that need a trained artefact per level (``hympc-nn``, any outside agent such as
  ``ppo``) read it from the YAML file ``experiments.levels_artifacts``::

      SwingingGateUnknown-v0:
        hympc-nn: runs/distill/<run>/policy.pt
        ppo: runs/bench/<run>/model.zip

  (an entry that is not a policy name is flown as an outside agent, labelled by its key). A
  trained method flies on the levels that list it; ``hympc-gaussian`` on
  ``experiments.levels_gaussian_levels`` (all levels by default). ``levels.md`` names, per
  level, what did not fly.
- Every episode is appended to ``levels_episodes.jsonl`` as it lands, and episode 0's trace
  of every evaluation cell to ``traces/`` (the one pipeline, :mod:`hympc_train.pipeline`).
  ``resume`` (``eval --resume RUN_DIR``) flies only the episodes that log does not hold (and
  an episode 0 whose trace is missing), so an interrupted run continues and a finished one
  can be given more methods; the same seed gives the same episode, so the split into
  sessions changes no number. ``levels_sessions.json`` lists the wall time of every session.
- ``planner`` and ``decider`` (SPEC section 11) are the planner's candidates scored on the env's
  own gate prediction and on the gate's true future; every row carries its normalised score
  ``(success - random) / (decider - random)`` (:func:`add_normalised_scores`), and ``levels.md``
  checks sections 10 and 11's targets (:data:`TARGETS`).
- Every rate and mean carries a 95 % interval: Wilson for success rates, the percentile
  bootstrap for the mean traversal error (over crossed gates) and the mean time to pass the
  last gate (over successful episodes) (:mod:`hympc_train.stats`).

Several training runs of a method are listed as ``<method>@<run>`` and aggregated over runs
and levels in ``levels_aggregate.md`` / ``.csv`` (:mod:`hympc_train.levels_aggregate`).

Files: ``levels.csv``, ``levels.md`` (one table per level and the calibration targets),
``levels_constants.csv``, ``levels_episodes.jsonl``, ``levels_success.png`` (success with its
interval per method, one panel per level), ``levels_paths_L<n>.png`` (top and side views of
episode 0 of every method on level n), ``levels_summary.json``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hympc_env.levels import LEVELS, Level, get_level
from hympc_train import levels_aggregate
from hympc_train.config import ConfigError, TrainConfig
from hympc_train.env_setup import prepare_gate_predictor
from hympc_train.evaluate import episode_job, evaluation_seeds
from hympc_train.parallel import EpisodeJob
from hympc_train.pipeline import EpisodeLog, FlightCell, Pool, fly, record_session, slug
from hympc_train.plots import plot_level_success, plot_paths
from hympc_train.progress import progress_bar
from hympc_train.registry import POLICIES
from hympc_train.rollout import EpisodeResult, episode_seed
from hympc_train.stats import episode_returns, mean_fields, wilson_interval

CONSTANT_GRID: tuple[tuple[float, float], ...] = tuple(
    (lam, t_p) for lam in (0.0, 0.25, 0.5, 0.75, 1.0) for t_p in (0.2, 0.4, 0.6, 0.8, 1.0)
)
"""The fixed decisions ``(lambda, t_p in s)`` the best constant is chosen from (SPEC section 10)."""
BEST_CONSTANT = "best-constant"
TARGETS = {
    "privileged_min": 0.95,
    "random_max": 0.40,
    "constant_gap_min": 0.20,
    "decider_min": 0.80,
    "window_min": 0.40,
}
"""The design targets of every level above 0: SPEC section 10's (the privileged reference at
least 95 %, random actions at most 40 %, the best constant at least 20 points below the
privileged reference) and section 11's (the decider at least 80 % and at least 40 points
above random actions, the best constant at least 20 points below the decider)."""


@dataclass(frozen=True)
class LevelCell:
    """One method flown on one level."""

    level: Level
    method: str
    label: str
    job: EpisodeJob
    seeds: tuple[tuple[int, int], ...]

    def flight(self, trace: bool) -> FlightCell:
        """The cell for :func:`~hympc_train.pipeline.fly`: logged as ``{"level": n, "cell":
        label}``; with ``trace`` its episode 0's trace is saved as ``traces/L<n>_<label>.npz``."""
        name = f"L{self.level.number}_{slug(self.label)}" if trace else None
        return FlightCell({"level": self.level.number, "cell": self.label}, self.job, self.seeds, name)


def level_config(cfg: TrainConfig, level: Level) -> TrainConfig:
    """``cfg`` moved to ``level``: the level's preset with ``cfg``'s own env overrides on top
    (:attr:`~hympc_train.config.TrainConfig.env_overrides`)."""
    return dataclasses.replace(cfg, level=None if level.number == 0 else level.env_id)


def training_seeds(cfg: TrainConfig, episodes: int) -> list[tuple[int, int]]:
    """``(episode, seed)`` of the constant search; disjoint from the evaluation seeds."""
    seeds = [(k, episode_seed(cfg.experiments.levels_train_seed, k)) for k in range(episodes)]
    overlap = {s for _, s in seeds} & {s for _, s in evaluation_seeds(cfg, cfg.eval.episodes)}
    if overlap:
        raise ConfigError(f"experiments.levels_train_seed gives evaluation seeds too: {sorted(overlap)[:3]}")
    return seeds


def load_artifacts(path: str | None) -> dict[str, dict[str, str]]:
    """The per-level artefacts file (level id -> method -> path); without one, the artefacts
    shipped in the package (:mod:`hympc_env.pretrained`: ``hympc-nn`` and ``ppo`` where they
    exist)."""
    if path is None:
        return shipped_artifacts()
    import yaml

    file = Path(path)
    if not file.is_file():
        raise FileNotFoundError(f"experiments.levels_artifacts: file not found: {file}")
    data = yaml.safe_load(file.read_text()) or {}
    if not isinstance(data, dict) or not all(isinstance(v, dict) for v in data.values()):
        raise ConfigError(f"{file}: expected a mapping level id -> {{method: path}}")
    out = {}
    for key, entries in data.items():
        level = get_level(key)
        for method, artefact in entries.items():
            if not Path(artefact).exists() and not _is_entry_point(str(artefact)):
                raise FileNotFoundError(
                    f"{file}: {key}: {method}: not found: {artefact} (a file, module:callable or "
                    "file.py:callable)"
                )
        out[level.env_id] = {str(m): str(a) for m, a in entries.items()}
    return out


def _is_entry_point(spec: str) -> bool:
    """``module:callable`` (an importable module) or ``file.py:callable`` (an existing file)."""
    import importlib.util

    target, colon, attr = spec.rpartition(":")
    if not colon or not attr.isidentifier():
        return False
    if target.endswith(".py"):
        return Path(target).is_file()
    try:
        return importlib.util.find_spec(target) is not None
    except (ImportError, ValueError):
        return False


def shipped_artifacts() -> dict[str, dict[str, str]]:
    """Level id -> method -> the shipped artefact (``hympc-nn``: policy.pt, ``ppo``: ppo.zip,
    ``sac``: sac.zip)."""
    from hympc_env.pretrained import find

    out: dict[str, dict[str, str]] = {}
    for level in (v for lv in LEVELS[1:] for v in (lv, *lv.previous_worlds)):
        for method, kind in (("hympc-nn", "policy"), ("ppo", "ppo"), ("sac", "sac")):
            path = find(level.env_id, kind)
            if path is not None:
                out.setdefault(level.env_id, {})[method] = str(path)
    return out


def _needs_artefact(method: str) -> bool:
    if method == BEST_CONSTANT:
        return False
    return method not in POLICIES.names(nameable=True) or POLICIES.get(method).needs is not None


def flown_on(method: str, level: Level, artifacts: dict, gaussian_levels: list[Level] | None) -> bool:
    """Whether ``method`` flies on ``level``: a trained method where it has an artefact, hyMPC-
    Gaussian on ``experiments.levels_gaussian_levels``, every other method everywhere."""
    if _needs_artefact(method):
        return method in artifacts.get(level.env_id, {})
    if method == "hympc-gaussian" and gaussian_levels is not None:
        return level in gaussian_levels
    return True


def _check_methods(methods: list[str], levels: list[Level], artifacts: dict) -> None:
    if not methods:
        raise ConfigError("experiments.levels_methods: no methods")
    for method in methods:
        if _needs_artefact(method) and not any(method in artifacts.get(lv.env_id, {}) for lv in levels):
            raise ConfigError(
                f"method {method!r} needs a trained artefact per level in experiments.levels_artifacts; "
                f"there is none for any of {[lv.env_id for lv in levels]}"
            )


def check_inputs(cfg: TrainConfig, methods: list[str] | None = None) -> None:
    """Raise a clear error for unknown levels, missing artefacts or overlapping seeds, before
    anything is flown."""
    ex = cfg.experiments
    levels = [get_level(name) for name in ex.levels]
    _check_methods(list(methods or ex.levels_methods), levels, load_artifacts(ex.levels_artifacts))
    training_seeds(cfg, ex.levels_train_episodes)


def _job(cfg, method, predictor_path, artifacts, constant=None) -> EpisodeJob:
    artefact = artifacts.get(method)
    base = levels_aggregate.base_method(method)  # run k of a trained policy: hympc-nn@k
    if base in POLICIES.names(needs="checkpoint"):
        return episode_job(cfg, base, predictor_path, checkpoint=artefact, record_trace=True)
    if method in POLICIES.names(nameable=True):
        return episode_job(cfg, method, predictor_path, record_trace=True, constant=constant)
    return episode_job(cfg, "agent", predictor_path, record_trace=True, agent=artefact)


def _predictor_for(cfg: TrainConfig, run_dir: Path) -> str | None:
    """The level's pre-trained mlp gate predictor (in ``level<n>/``), None for a cold one."""
    if cfg.env.cold_predictor:
        return None
    folder = run_dir / f"level{_number(cfg)}"
    folder.mkdir(parents=True, exist_ok=True)
    return prepare_gate_predictor(cfg, folder, {"predictor": "mlp"})


def _number(cfg: TrainConfig) -> int:
    return 0 if cfg.level is None else get_level(cfg.level).number


def run_levels(
    cfg: TrainConfig,
    run_dir: Path,
    levels: list[str] | None = None,
    methods: list[str] | None = None,
    episodes: int | None = None,
    workers: int | None = None,
    backend: str | None = None,
    address: str | None = None,
    resume: bool = False,
) -> tuple[list[dict[str, Any]], list[Path]]:
    """Fly the levels experiment; returns its table rows and the files written.

    ``resume`` continues a run in ``run_dir``: the episodes already in its
    ``levels_episodes.jsonl`` are not flown again, so an interrupted run, or one given more
    methods later, picks up where it was."""
    start = time.perf_counter()
    ex = cfg.experiments
    chosen = sorted(
        {lv.number: lv for lv in map(get_level, levels or ex.levels)}.values(), key=lambda lv: lv.number
    )
    gaussian_levels = (
        None if ex.levels_gaussian_levels is None else [get_level(n) for n in ex.levels_gaussian_levels]
    )
    methods = list(methods or ex.levels_methods)
    n_eval = cfg.eval.episodes if episodes is None else episodes
    cfg = dataclasses.replace(cfg, eval=dataclasses.replace(cfg.eval, episodes=n_eval))
    workers = cfg.eval.workers if workers is None else workers
    backend = cfg.run.backend if backend is None else backend
    address = cfg.run.ray_address if address is None else address
    artifacts = load_artifacts(ex.levels_artifacts)
    _check_methods(methods, chosen, artifacts)
    eval_seeds = tuple(evaluation_seeds(cfg, n_eval))
    train_seeds = tuple(training_seeds(cfg, ex.levels_train_episodes))
    level_cfgs = {lv.number: level_config(cfg, lv) for lv in chosen}
    predictors = {lv.number: _predictor_for(level_cfgs[lv.number], run_dir) for lv in chosen}
    log = EpisodeLog.of(run_dir, "levels", ("level", "cell"), resume)
    pool = Pool(workers, backend, address)
    files: list[Path] = [log.path]
    with progress_bar(cfg.run.progress) as bar, log.writer(resume) as f:
        # 1. the best constant of each level, chosen on training seeds
        best: dict[int, tuple[float, float]] = {}
        constant_rows: list[dict[str, Any]] = []
        if BEST_CONSTANT in methods:
            cells = [
                LevelCell(
                    lv,
                    "constant",
                    _constant_label(c),
                    _job(level_cfgs[lv.number], "constant", predictors[lv.number], {}, c),
                    train_seeds,
                )
                for lv in chosen
                for c in CONSTANT_GRID
            ]
            # no traces: the constants' paths are not plotted
            flights = [cell.flight(trace=False) for cell in cells]
            results = fly(flights, log, f, pool, bar, "levels: constants on training seeds")
            for lv in chosen:
                scored = []
                for i, c in enumerate(CONSTANT_GRID):
                    res = results[chosen.index(lv) * len(CONSTANT_GRID) + i]
                    row = {"level": lv.number, "env_id": lv.env_id, "lambda": c[0], "t_p_s": c[1]}
                    row.update(_metrics(res, seed=0))
                    constant_rows.append(row)
                    error = row["error_mean_m"] if math.isfinite(row["error_mean_m"]) else math.inf
                    scored.append((-row["success_rate"], error, i))
                best[lv.number] = CONSTANT_GRID[min(scored)[2]]
            files.append(_write_csv(constant_rows, run_dir / "levels_constants.csv"))
        # 2. every method on the evaluation seeds
        cells = []
        for lv in chosen:
            lcfg = level_cfgs[lv.number]
            for method in (m for m in methods if flown_on(m, lv, artifacts, gaussian_levels)):
                seeds = (
                    eval_seeds[: ex.levels_gaussian_episodes] if method == "hympc-gaussian" else eval_seeds
                )
                if method == BEST_CONSTANT:
                    c = best[lv.number]
                    job = _job(lcfg, "constant", predictors[lv.number], {}, c)
                    label = f"best constant {_constant_label(c)}"
                else:
                    job = _job(lcfg, method, predictors[lv.number], artifacts.get(lv.env_id, {}))
                    label = method
                cells.append(LevelCell(lv, method, label, job, seeds))
        flights = [cell.flight(trace=True) for cell in cells]
        results = fly(flights, log, f, pool, bar, "levels: evaluation", run_dir / "traces")
    rows = []
    for cell, res in zip(cells, results, strict=True):
        row = {
            "level": cell.level.number,
            "env_id": cell.level.env_id,
            "method": cell.method,
            "label": cell.label,
        }
        row.update(_metrics(res, seed=cell.level.number))
        rows.append(row)
    add_normalised_scores(rows)
    missing = {
        lv.number: [m for m in methods if not flown_on(m, lv, artifacts, gaussian_levels)] for lv in chosen
    }
    files.extend(write_board(rows, chosen, run_dir, missing))
    files.extend(
        levels_aggregate.write(
            rows, run_dir, level_artifacts={lv.number: artifacts.get(lv.env_id, {}) for lv in chosen}
        )
    )
    files.append(plot_level_success(rows, run_dir / "levels_success.png"))
    for lv in chosen:
        traces = {c.label: r[0].trace for c, r in zip(cells, results, strict=True) if c.level is lv}
        files.append(
            plot_paths(traces, run_dir / f"levels_paths_L{lv.number}.png", f"level {lv.number}: episode 0")
        )
    # the wall time of every completed session of this run (a resumed run adds one)
    files.append(record_session(run_dir, "levels", methods, time.perf_counter() - start, resume))
    return rows, files


def run_levels_experiment(request) -> tuple[list[dict[str, Any]], list[Path]]:
    """Runner of ``eval --experiment levels`` (``registry.EXPERIMENTS``)."""
    r = request
    return run_levels(
        r.cfg, r.run_dir, None, r.methods, r.episodes, r.workers, r.backend, r.address, r.resume
    )


def _metrics(results: list[EpisodeResult], seed: int) -> dict[str, Any]:
    """Success, error, time and episode return with 95 % intervals, failures, crashes,
    decision time."""
    success = np.array([r.success for r in results], dtype=bool)
    errors = np.array([e for r in results for e in r.gate_errors_m if math.isfinite(e)])
    finish = np.array([r.gate_times_s[-1] for r in results if r.success])
    lo, hi = wilson_interval(int(success.sum()), len(results))
    return {
        "episodes": len(results),
        "success_rate": float(success.mean()) if results else math.nan,
        "success_lo": lo,
        "success_hi": hi,
        **mean_fields(errors, "error", "_m", seed),
        **mean_fields(finish, "time", "_s", seed),
        **mean_fields(episode_returns(results), "return", seed=seed),
        "mpc_failures": int(sum(r.mpc_failures for r in results)),
        "crashes": int(sum(r.crash for r in results)),
        "decision_ms": 1e3 * float(np.mean([r.decision_wall_s for r in results])) if results else math.nan,
    }


def normalised(success: float, random: float | None, reference: float | None) -> float:
    """SPEC section 11's normalised score ``(success - random) / (reference - random)``: 0 is
    random actions, 1 the reference (the decider; also reported against the privileged
    reference). NaN without both references or when the reference is not above random."""
    if random is None or reference is None or not reference > random:
        return math.nan
    return (success - random) / (reference - random)


def add_normalised_scores(rows: list[dict[str, Any]]) -> None:
    """Add to every row its normalised score against the decider (``score``, with ``score_lo``
    and ``score_hi``: the success's Wilson interval mapped the same way, the two references
    taken as fixed) and against the privileged reference (``score_privileged``, with
    ``score_privileged_lo`` and ``score_privileged_hi`` the same way)."""
    for level in {r["level"] for r in rows}:
        by = {r["method"]: r["success_rate"] for r in rows if r["level"] == level}
        rand, decider, priv = by.get("random"), by.get("decider"), by.get("privileged")
        for r in (r for r in rows if r["level"] == level):
            r["score"] = normalised(r["success_rate"], rand, decider)
            r["score_lo"] = normalised(r["success_lo"], rand, decider)
            r["score_hi"] = normalised(r["success_hi"], rand, decider)
            r["score_privileged"] = normalised(r["success_rate"], rand, priv)
            r["score_privileged_lo"] = normalised(r["success_lo"], rand, priv)
            r["score_privileged_hi"] = normalised(r["success_hi"], rand, priv)


def _constant_label(c: tuple[float, float]) -> str:
    return f"(lambda {c[0]:g}, t_p {c[1]:g} s)"


def _write_csv(rows: list[dict[str, Any]], path: Path) -> Path:
    from hympc_train.experiments import write_csv

    return write_csv(rows, path)


def _ci(value: float, lo: float, hi: float, digits: int, pct: bool = False) -> str:
    if value is None or not math.isfinite(value):
        return "-"
    scale, unit = (100.0, " %") if pct else (1.0, "")
    return f"{scale * value:.{digits}f}{unit} [{scale * lo:.{digits}f}, {scale * hi:.{digits}f}]"


def _number_or_dash(value: float | None, digits: int) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def target_checks(rows: list[dict[str, Any]], level: int) -> dict[str, Any]:
    """SPEC sections 10 and 11's targets (:data:`TARGETS`) for one level, from its rows (None
    where a method is missing)."""
    by = {r["method"]: r for r in rows if r["level"] == level}
    priv = by.get("privileged", {}).get("success_rate")
    rand = by.get("random", {}).get("success_rate")
    const = by.get(BEST_CONSTANT, {}).get("success_rate")
    decider = by.get("decider", {}).get("success_rate")
    tol = 1e-9  # rates are ratios of counts: 0.2 must pass a 0.2 gap

    def check(*values, ok):
        return None if any(v is None for v in values) else bool(ok())

    return {
        "privileged": priv,
        "random": rand,
        "best_constant": const,
        "decider": decider,
        "privileged_ok": check(priv, ok=lambda: priv >= TARGETS["privileged_min"] - tol),
        "random_ok": check(rand, ok=lambda: rand <= TARGETS["random_max"] + tol),
        "gap_ok": check(priv, const, ok=lambda: priv - const >= TARGETS["constant_gap_min"] - tol),
        "decider_ok": check(decider, ok=lambda: decider >= TARGETS["decider_min"] - tol),
        "window_ok": check(decider, rand, ok=lambda: decider - rand >= TARGETS["window_min"] - tol),
        "decider_gap_ok": check(
            decider, const, ok=lambda: decider - const >= TARGETS["constant_gap_min"] - tol
        ),
    }


def write_board(
    rows: list[dict[str, Any]],
    levels: list[Level],
    run_dir: Path,
    missing: dict[int, list[str]] | None = None,
) -> list[Path]:
    """``levels.csv`` and ``levels.md`` (one table per level, the calibration targets) of
    rows with their normalised scores; ``missing``: level -> methods not flown on it."""
    return [
        _write_csv(rows, run_dir / "levels.csv"),
        _write_markdown(rows, levels, run_dir / "levels.md", missing),
    ]


def _write_markdown(
    rows: list[dict[str, Any]], levels: list[Level], path: Path, missing: dict[int, list[str]] | None = None
) -> Path:
    lines = []
    for lv in levels:
        lines += [
            f"### Level {lv.number}: `{lv.env_id}`",
            "",
            lv.summary + ".",
            "",
            "| method | episodes | success [95 % CI] | normalised score [95 % CI] | vs privileged [95 % CI] "
            "| traversal error (m) [95 % CI] | time to pass (s) [95 % CI] | MPC failures | crashes "
            "| ms per decision |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        for r in (r for r in rows if r["level"] == lv.number):
            success = _ci(r["success_rate"], r["success_lo"], r["success_hi"], 0, True)
            score = _ci(r.get("score"), r.get("score_lo"), r.get("score_hi"), 2)
            error = _ci(r.get("error_mean_m"), r.get("error_lo_m"), r.get("error_hi_m"), 3)
            duration = _ci(r.get("time_mean_s"), r.get("time_lo_s"), r.get("time_hi_s"), 2)
            privileged = _ci(
                r.get("score_privileged"), r.get("score_privileged_lo"), r.get("score_privileged_hi"), 2
            )
            lines.append(
                f"| {r.get('label', r['method'])} | {r.get('episodes', '-')} | {success} | {score} "
                f"| {privileged} | {error} | {duration} "
                f"| {r.get('mpc_failures', '-')} | {r.get('crashes', '-')} "
                f"| {_number_or_dash(r.get('decision_ms'), 1)} |"
            )
        if (missing or {}).get(lv.number):
            lines += [
                "",
                f"Not flown on this level: {', '.join(missing[lv.number])} (no trained artefact in "
                "`experiments.levels_artifacts`, or not in `experiments.levels_gaussian_levels`).",
            ]
        lines.append("")
    lines += [
        "Normalised score: `(success - random) / (decider - random)` (0: random actions, 1: the "
        "privileged decider; its interval is the success's, mapped the same way); \"vs "
        'privileged": the same with the fully privileged reference in place of the decider.',
        "",
        "### Calibration targets (SPEC sections 10 and 11)",
        "",
        "| level | privileged >= 95 % | random <= 40 % | decider >= 80 % | decider >= random + 40 "
        "| best constant >= 20 points below privileged | best constant >= 20 points below decider "
        "| best constant below the previous level's |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    previous = None
    for lv in levels:
        t = target_checks(rows, lv.number)

        def mark(ok, value, unit=" %"):
            return "-" if ok is None else f"{'yes' if ok else 'NO'} ({100 * value:.0f}{unit})"

        falling = "-"
        if previous is not None and t["best_constant"] is not None and lv.number > 1:
            falling = f"{'yes' if t['best_constant'] < previous else 'NO'}"
        if lv.number > 0:
            window = None if t["decider"] is None or t["random"] is None else t["decider"] - t["random"]
            lines.append(
                f"| {lv.number} | {mark(t['privileged_ok'], t['privileged'] or 0)} "
                f"| {mark(t['random_ok'], t['random'] or 0)} "
                f"| {mark(t['decider_ok'], t['decider'] or 0)} "
                f"| {mark(t['window_ok'], window or 0, ' points')} "
                f"| {mark(t['gap_ok'], t['best_constant'] or 0)} "
                f"| {mark(t['decider_gap_ok'], t['best_constant'] or 0)} | {falling} |"
            )
        previous = t["best_constant"]
    path.write_text("\n".join(lines) + "\n")
    return path
