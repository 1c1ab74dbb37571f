"""``hympc-train eval --experiment NAME``: the experiments of :data:`~hympc_train.registry.EXPERIMENTS`.

| name | cells (one per method and swept value) |
| --- | --- |
| ``policies`` | every policy of SPEC section 7, single gate (Table "policies", standard MPC) |
| ``distance`` | hyMPC and high-MPC from 1..6 m in front of the gate plane |
| ``thrust`` | hyMPC, simulated max thrust scaled by k = 0.6..1.0 (the MPC plans with full thrust) |
| ``multigate`` | hyMPC through three gates 4 m apart, the single-gate networks unchanged |
| ``predictor`` | gate-prediction RMSE at 0.5 s and 1 s: mlp (as it learns), oracle, constant velocity |
| ``levels`` | every level of SPEC section 10 x every method, 95 % intervals (``levels_experiment``) |

The paper's experiments (the first five; their cells, tables and plots) are
:mod:`hympc_train.paper_experiments`; ``levels`` is :mod:`hympc_train.levels_experiment`.

A flight experiment (runner :func:`flight`) is a registry entry with ``cells`` (its cells
from the ``experiments`` config and the methods) and ``report`` (its rows, tables and plots
from the flown episodes, :class:`Flights`). Every cell flies the same ``eval.episodes`` seeded
episodes (seeds from ``eval.seed``) through the one pipeline (:mod:`hympc_train.pipeline`):
all episodes of an experiment go through one pool of ``--workers`` processes and come back in
order, so the files do not depend on the number of workers; each is appended to
``<name>_episodes.jsonl`` as it lands, and ``eval --resume RUN_DIR`` flies only what that log
does not hold. The mlp gate predictor is the one given (``--gate-predictor``) or is
pre-trained once in the run folder by watching the gate(s) for ``search.predictor_pretrain_s``
seconds (cells that fly another number of gates watch their own). Every experiment writes, in
the run folder:

- ``<name>.csv`` and ``<name>.md``: one row per cell (per gate for ``multigate``), with the
  paper's figures next to ours in the Markdown table where the paper reports them;
- ``<name>_episodes.jsonl``: every episode; ``<name>_traces.npz``: episode 0 of every cell
  (also ``traces/<cell>.npz``, saved as it lands, for a resume);
- its plots (PNG); with ``video=True`` ``<name>_flight.gif`` (episode 0 of the first cell);
- ``<name>_summary.json``: wall time, workers, files; ``<name>_sessions.json``: every session.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from hympc_env.registry import learns
from hympc_train import jsonio
from hympc_train.config import TrainConfig
from hympc_train.env_setup import gate_predictor_path, prepare_gate_predictor
from hympc_train.evaluate import episode_job, evaluation_seeds, summarize
from hympc_train.parallel import EpisodeJob, check_backend
from hympc_train.pipeline import EpisodeLog, FlightCell, Pool, fly, record_session, slug
from hympc_train.plots import plot_decisions, plot_paths, write_gif
from hympc_train.policies import make_policy, policy_env_overrides
from hympc_train.progress import progress_bar
from hympc_train.registry import EXPERIMENTS, POLICIES, ExperimentEntry, missing_requirement, resolve
from hympc_train.rollout import EpisodeResult, run_episode


@dataclass(frozen=True)
class Cell:
    """One method flown in one setting of an experiment: env keywords (``env_overrides``) and
    ``reset(options=...)``; a swept setting has its ``value`` under the name ``sweep``."""

    method: str
    value: float | None = None
    env_overrides: dict[str, Any] = field(default_factory=dict)
    reset_options: dict[str, Any] = field(default_factory=dict)
    sweep: str | None = None
    """The swept quantity's column name (e.g. ``"distance_m"``; None: not a sweep)."""

    def label(self) -> str:
        if self.value is None:
            return self.method
        return f"{self.method} {self.sweep}={self.value:g}"


@dataclass
class ExperimentOutput:
    """Rows of the table and the files an experiment wrote."""

    name: str
    run_dir: Path
    rows: list[dict[str, Any]]
    files: list[Path]
    wall_s: float


@dataclass(frozen=True)
class ExperimentRequest:
    """What ``eval --experiment`` asked for; every runner of ``registry.EXPERIMENTS`` takes one."""

    cfg: TrainConfig
    run_dir: Path
    name: str
    checkpoint: str | None = None
    gate_predictor: str | None = None
    episodes: int | None = None
    workers: int | None = None
    methods: list[str] | None = None
    video: bool = False
    backend: str = "local"
    address: str | None = None
    resume: bool = False

    @property
    def pool(self) -> Pool:
        return Pool(
            self.cfg.eval.workers if self.workers is None else self.workers, self.backend, self.address
        )

    @property
    def chosen_methods(self) -> list[str]:
        """``--methods``, or the experiment's ``experiments.*_methods`` config."""
        key = EXPERIMENTS.get(self.name).methods_key
        return list(self.methods or (getattr(self.cfg.experiments, key) if key else []))


@dataclass
class Flights:
    """A flight experiment's flown cells, for its registry entry's ``report``."""

    cfg: TrainConfig
    name: str
    run_dir: Path
    cells: list[Cell]
    results: list[list[EpisodeResult]]
    """Per cell, its episodes in seed order (each with episode 0's trace)."""
    jobs: list[EpisodeJob]
    seeds: list[tuple[int, int]]

    def path(self, suffix: str) -> Path:
        """``<run_dir>/<name><suffix>``."""
        return self.run_dir / f"{self.name}{suffix}"


def experiment_cells(cfg: TrainConfig, name: str, methods: list[str] | None = None) -> list[Cell]:
    """The cells of a flight experiment, in the order they are flown and reported: its
    registry entry's ``cells(experiments_config, methods)``."""
    entry = EXPERIMENTS.get(name)
    if entry.cells is None:
        raise ValueError(f"{name!r} is not a flight experiment")
    ex = cfg.experiments
    return resolve(entry.cells)(ex, list(methods or getattr(ex, entry.methods_key)))


def check_request(cfg: TrainConfig, name: str, methods: list[str] | None, checkpoint: str | None) -> None:
    """Raise ``ValueError`` (or ``ConfigError``, ``FileNotFoundError``) for an unknown
    experiment, or a method it cannot fly (an unknown policy, hympc-nn without a checkpoint),
    before anything is flown; an entry with its own ``check`` checks its own inputs."""
    entry = EXPERIMENTS.get(name)
    if entry.check is not None:
        resolve(entry.check)(cfg, methods)
        return
    if entry.methods_key is None:
        return
    valid = POLICIES.names(nameable=True)
    chosen = list(methods or getattr(cfg.experiments, entry.methods_key))
    bad = [m for m in chosen if m not in valid]
    if bad:
        raise ValueError(f"unknown method(s) {bad}; choose from {', '.join(valid)}")
    provided = {"checkpoint"} if checkpoint is not None else set()
    provided.add("constant")  # eval.constant_decision always has a value
    for method in chosen:
        problem = missing_requirement(method, provided)
        if problem is not None:
            raise ValueError(f"experiment {name!r} flies {method}: {problem}, or choose other --methods")


def run_experiment(
    cfg: TrainConfig,
    run_dir: Path,
    name: str,
    checkpoint: str | None = None,
    gate_predictor: str | None = None,
    episodes: int | None = None,
    workers: int | None = None,
    methods: list[str] | None = None,
    video: bool = False,
    backend: str | None = None,
    address: str | None = None,
    resume: bool = False,
) -> ExperimentOutput:
    """Run experiment ``name`` (``registry.EXPERIMENTS``) and write its tables and plots (and
    GIF); ``resume`` continues the run in ``run_dir`` (its episode log).

    ``workers``, ``backend`` and ``address`` default to ``eval.workers``, ``run.backend`` and
    ``run.ray_address`` (see :func:`hympc_train.parallel.run_tasks`).
    """
    entry = EXPERIMENTS.get(name)
    check_request(cfg, name, methods, checkpoint)
    backend = cfg.run.backend if backend is None else backend
    address = cfg.run.ray_address if address is None else address
    check_backend(backend)
    start = time.perf_counter()
    request = ExperimentRequest(
        cfg,
        run_dir,
        name,
        checkpoint,
        gate_predictor,
        episodes,
        workers,
        methods,
        video,
        backend,
        address,
        resume,
    )
    rows, files = entry.load()(request)
    return _finish(request, entry, rows, files, time.perf_counter() - start)


def _finish(r: ExperimentRequest, entry: ExperimentEntry, rows, files, wall: float) -> ExperimentOutput:
    summary = {
        "experiment": r.name,
        "wall_s": wall,
        "workers": r.pool.workers,
        "backend": r.backend,
        "episodes_per_cell": (r.cfg.eval.episodes if r.episodes is None else r.episodes)
        if entry.flies
        else None,
        "checkpoint": r.checkpoint,
        "gate_predictor": r.gate_predictor,
        "files": [p.name for p in files],
    }
    summary_path = r.run_dir / f"{r.name}_summary.json"
    summary_path.write_text(jsonio.dumps(summary, indent=2))
    files.append(summary_path)
    return ExperimentOutput(r.name, r.run_dir, rows, files, wall)


# --- flight experiments ---------------------------------------------------------------------------------
def flight(request: ExperimentRequest) -> tuple[list[dict[str, Any]], list[Path]]:
    """Runner of the flight experiments: the entry's cells flown through the pipeline (resumed
    from the episode log with ``request.resume``), then the entry's ``report``."""
    r = request
    start = time.perf_counter()
    cfg, name = r.cfg, r.name
    entry = EXPERIMENTS.get(name)
    cells = experiment_cells(cfg, name, r.methods)
    n_episodes = cfg.eval.episodes if r.episodes is None else r.episodes
    predictor_path = _gate_predictor_for(r, cells)
    jobs = [
        episode_job(
            cfg, c.method, predictor_path, r.checkpoint, c.env_overrides, c.reset_options, record_trace=True
        )
        for c in cells
    ]
    seeds = evaluation_seeds(cfg, n_episodes)
    flights = [
        FlightCell({"cell": c.label(), "value": c.value}, job, tuple(seeds), slug(c.label()))
        for c, job in zip(cells, jobs, strict=True)
    ]
    log = EpisodeLog.of(r.run_dir, name, ("cell", "value"), r.resume)
    with progress_bar(cfg.run.progress) as bar, log.writer(r.resume) as f:
        title = f"{name} ({len(cells)} cells x {n_episodes})"
        results = fly(flights, log, f, r.pool, bar, title, r.run_dir / "traces")
    out = Flights(cfg, name, r.run_dir, cells, results, jobs, seeds)
    files = [log.path, save_traces(out)]
    rows, report_files = resolve(entry.report or standard_report)(out)
    files += report_files
    if r.video:
        files.append(_video(cfg, jobs[0], seeds[0], out.path("_flight.gif")))
    files.append(record_session(r.run_dir, name, r.chosen_methods, time.perf_counter() - start, r.resume))
    return rows, files


def _gate_predictor_for(r: ExperimentRequest, cells: list[Cell]) -> str | None:
    """The mlp gate predictor's file when a cell flies the mlp predictor, else None."""
    cfg = r.cfg
    if not any(learns(policy_env_overrides(c.method).get("predictor", cfg.env.predictor)) for c in cells):
        return None
    n_gates = {c.env_overrides.get("n_gates", cfg.env.n_gates) for c in cells}
    if n_gates != {cfg.env.n_gates}:  # the cells fly other gates: watch those (multigate)
        (n,) = n_gates
        return prepare_gate_predictor(cfg.with_env(n_gates=n), r.run_dir, {"predictor": "mlp"})
    return gate_predictor_path(cfg, r.run_dir, r.gate_predictor)


def flight_rows(flights: Flights, per_gate: bool = False) -> list[dict[str, Any]]:
    """One row per cell (the swept value under its name); ``per_gate``: then one per gate."""
    rows = []
    for cell, res in zip(flights.cells, flights.results, strict=True):
        s = summarize(res)
        base: dict[str, Any] = {"experiment": flights.name, "method": cell.method}
        if cell.sweep is not None:
            base[cell.sweep] = cell.value
        metrics = {
            "episodes": s["episodes"],
            "success_rate": s["success_rate"],
            "error_mean_m": s["error_mean_m"],
            "error_std_m": s["error_std_m"],
            "time_mean_s": s["time_mean_s"],
            "mpc_failures": s["mpc_failures"],
            "crashes": s["crashes"],
            "decision_ms": 1e3 * s["decision_wall_s"],
        }
        if not per_gate:
            rows.append({**base, **metrics})
            continue
        rows.append({**base, "gate": "all", **metrics})
        for g in s["per_gate"]:
            per = {k: g[k] for k in ("success_rate", "error_mean_m", "error_std_m", "time_mean_s")}
            rows.append({**base, "gate": g["gate"], **metrics, **per})
    return rows


def save_traces(flights: Flights) -> Path:
    """``<name>_traces.npz``: episode 0's trace of every cell (``cell<i>_<key>``) and ``labels``."""
    arrays = {}
    for i, res in enumerate(flights.results):
        for key, value in res[0].trace.items():
            arrays[f"cell{i}_{key}"] = value
    arrays["labels"] = np.array([c.label() for c in flights.cells])
    path = flights.path("_traces.npz")
    np.savez_compressed(path, **arrays)
    return path


def paths_plot(flights: Flights) -> Path:
    """``<name>_paths.png``: top and side views of episode 0 of every method."""
    first = {cell.method: res[0].trace for cell, res in zip(flights.cells, flights.results, strict=True)}
    n = len(flights.results[0])
    title = f"{flights.name}: episode 0 (seed {flights.results[0][0].seed}) of {n}"
    return plot_paths(first, flights.path("_paths.png"), title)


def decisions_plot(flights: Flights, last: bool = False) -> Path:
    """``<name>_decisions.png``: lambda and t_p over time in episode 0 of the first hyMPC cell
    (``last``: the last one, e.g. the largest distance of a sweep; no hyMPC cell: the first)."""
    pick = [i for i, c in enumerate(flights.cells) if c.method.startswith("hympc")] or [0]
    idx = pick[-1] if last else pick[0]
    trace = flights.results[idx][0].trace
    return plot_decisions(trace, flights.path("_decisions.png"), f"{flights.cells[idx].label()}: episode 0")


def standard_report(flights: Flights) -> tuple[list[dict[str, Any]], list[Path]]:
    """The report of a flight experiment that names none: one row per cell in ``<name>.csv``
    and ``<name>.md``, and the decisions plot."""
    rows = flight_rows(flights)
    column = next((c.sweep for c in flights.cells if c.sweep is not None), None)
    files = [write_csv(rows, flights.path(".csv"))]
    files.append(write_table(rows, flights.path(".md"), column, column))
    files.append(decisions_plot(flights))
    return rows, files


def _video(cfg: TrainConfig, job: EpisodeJob, seed_pair: tuple[int, int], path: Path) -> Path:
    """Fly ``job``'s episode again in this process with rgb_array frames and write a GIF."""
    env = gym.make(job.env_id, render_mode="rgb_array", **job.env_kwargs)
    try:
        frames: list[np.ndarray] = []
        run_episode(
            env,
            make_policy(job.policy),
            seed_pair[0],
            seed_pair[1],
            reset_options=job.reset_options or None,
            frames=frames,
        )
    finally:
        env.close()
    every = max(1, int(round(1.0 / (cfg.env.dt_s * cfg.experiments.video_fps))))
    kept = frames[::every]
    if len(frames) and (len(frames) - 1) % every:
        kept.append(frames[-1])
    return write_gif(kept, path, cfg.experiments.video_fps)


# --- tables ----------------------------------------------------------------------------------------------
def write_csv(rows: list[dict[str, Any]], path: Path) -> Path:
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        for r in rows:
            writer.writerow({k: _fmt_csv(r.get(k)) for k in keys})
    return path


def _fmt_csv(value: Any) -> Any:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.6g}"
    return value


def _num(value: Any, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}f}"


def _pct(value: Any) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{100 * value:.0f} %"


def write_table(
    rows: list[dict[str, Any]],
    path: Path,
    column: str | None = None,
    heading: str | None = None,
    paper: Any = None,
) -> Path:
    """The Markdown table of flight rows: method, ``column`` (the swept value or the gate,
    headed ``heading``), episodes, success, error, time, MPC failures, ms per decision; with
    ``paper`` (``f(row, key) -> value or None``) the paper's success, error and time."""
    figures = ["episodes", "success", "error mean (m)", "error std (m)", "time (s)", "MPC failures"]
    head = ["method"] + ([heading] if column else []) + figures + ["ms per decision"]
    if paper is not None:
        head += ["paper success", "paper error (m)", "paper time (s)"]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for r in rows:
        cols = [r["method"]]
        if column:
            value = r[column]
            cols.append(f"{value:g}" if isinstance(value, float) else str(value))
        cols += [
            str(r["episodes"]),
            _pct(r["success_rate"]),
            _num(r["error_mean_m"]),
            _num(r["error_std_m"]),
            _num(r["time_mean_s"], 2),
            str(r["mpc_failures"]),
            _num(r["decision_ms"], 1),
        ]
        if paper is not None:
            cols += [
                _pct(paper(r, "success_rate")),
                _num(paper(r, "error_mean_m")),
                _num(paper(r, "time_mean_s"), 2),
            ]
        lines.append("| " + " | ".join(cols) + " |")
    path.write_text("\n".join(lines) + "\n")
    return path
