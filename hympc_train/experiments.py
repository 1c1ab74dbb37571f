"""The paper's experiments (SPEC section 9) as ``hympc-train eval --experiment NAME``.

| name | cells (one per method and swept value) |
| --- | --- |
| ``policies`` | every policy of SPEC section 7, single gate (Table "policies", standard MPC) |
| ``distance`` | hyMPC and high-MPC from 1..6 m in front of the gate plane |
| ``thrust`` | hyMPC, simulated max thrust scaled by k = 0.6..1.0 (the MPC plans with full thrust) |
| ``multigate`` | hyMPC through three gates 4 m apart, the single-gate networks unchanged |
| ``predictor`` | gate-prediction RMSE at 0.5 s and 1 s: mlp (as it learns), oracle, constant velocity |
| ``levels`` | every level of SPEC section 10 x every method, 95 % intervals (``levels_experiment``) |

Every cell flies the same ``eval.episodes`` seeded episodes (seeds from ``eval.seed``); all
episodes of an experiment go through one pool of ``--workers`` processes and come back in
order, so the files do not depend on the number of workers. The mlp gate predictor is the
one given (``--gate-predictor``) or is pre-trained once in the run folder by watching the
gate(s) for ``search.predictor_pretrain_s`` seconds (the multi-gate flight always watches its
own gates). Each experiment writes, in the run folder:

- ``<name>.csv`` and ``<name>.md``: one row per cell (per gate for ``multigate``), with the
  paper's figures next to ours in the Markdown table where the paper reports them;
- ``<name>_episodes.jsonl``: every episode; ``<name>_traces.npz``: episode 0 of every cell;
- plots (PNG): ``<name>_paths.png`` (top and side views of episode 0 per method),
  ``<name>_decisions.png`` (lambda and t_p over time in one flight), ``distance_curve.png``,
  ``thrust_curve.png``, ``predictor_rmse.png``; with ``video=True`` ``<name>_flight.gif``;
- ``<name>_summary.json``: wall time, workers, files.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from hympc_env.registry import learns
from hympc_train import jsonio
from hympc_train.config import ExperimentConfig, TrainConfig
from hympc_train.env_setup import gate_predictor_path, prepare_gate_predictor
from hympc_train.evaluate import episode_job, evaluation_seeds, summarize
from hympc_train.parallel import check_backend, run_tasks
from hympc_train.plots import plot_decisions, plot_paths, plot_prediction, plot_sweep, write_gif
from hympc_train.policies import make_policy, policy_env_overrides
from hympc_train.progress import progress_bar
from hympc_train.registry import EXPERIMENTS, POLICIES, missing_requirement, resolve
from hympc_train.rollout import EpisodeResult, run_episode

# The paper's figures (SPEC section 9), for the tables and the curves.
PAPER: dict[str, Any] = {
    "policies": {
        "hympc-gaussian": {"error_mean_m": 0.124, "time_mean_s": 1.52},
        "hympc-nn": {"success_rate": 1.0, "error_mean_m": 0.101, "time_mean_s": 1.49},
        "high-mpc": {"error_mean_m": 0.160, "time_mean_s": 1.18},
        "manual-mpc": {"error_mean_m": 0.121, "time_mean_s": 2.48},
        "standard-mpc": {"success_rate": 0.5, "error_mean_m": 0.410},
    },
    "distance": {
        "high-mpc": {
            "success_rate": [0.40, 0.60, 0.80, 0.90, 0.90, 0.95],
            "error_mean_m": [0.563, 0.367, 0.274, 0.253, 0.238, 0.176],
        },
        "hympc-nn": {
            "success_rate": [1.00, 0.95, 0.95, 0.95, 1.00, 1.00],
            "error_mean_m": [0.156, 0.146, 0.141, 0.125, 0.101, 0.078],
        },
    },
    "multigate": {
        "success_rate": [1.0, 1.0, 1.0],
        "error_mean_m": [0.097, 0.154, 0.167],
        "time_mean_s": [1.506, 2.527, 3.865],
    },
}
PAPER_DISTANCES_M = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)

SWEEP_KEY = {"distance": "distance_m", "thrust": "thrust_factor"}


@dataclass(frozen=True)
class Cell:
    """One method flown in one setting of an experiment."""

    method: str
    value: float | None = None
    env_overrides: dict[str, Any] = field(default_factory=dict)
    reset_options: dict[str, Any] = field(default_factory=dict)

    def label(self, experiment: str) -> str:
        if self.value is None:
            return self.method
        return f"{self.method} {SWEEP_KEY[experiment]}={self.value:g}"


@dataclass
class ExperimentOutput:
    """Rows of the table and the files an experiment wrote."""

    name: str
    run_dir: Path
    rows: list[dict[str, Any]]
    files: list[Path]
    wall_s: float


def experiment_cells(cfg: TrainConfig, name: str, methods: list[str] | None = None) -> list[Cell]:
    """The cells of a flight experiment, in the order they are flown and reported: its
    registry entry's ``cells(experiments_config, methods)``."""
    entry = EXPERIMENTS.get(name)
    if entry.cells is None:
        raise ValueError(f"{name!r} is not a flight experiment")
    ex = cfg.experiments
    return resolve(entry.cells)(ex, list(methods or getattr(ex, entry.methods_key)))


def policies_cells(ex: ExperimentConfig, methods: list[str]) -> list[Cell]:
    """One cell per method, the single gate."""
    return [Cell(m) for m in methods]


def distance_cells(ex: ExperimentConfig, methods: list[str]) -> list[Cell]:
    """Each method from every ``distances_m`` in front of the gate plane."""
    return [
        Cell(m, float(d), reset_options={"axial_distance_m": float(d)})
        for m in methods
        for d in ex.distances_m
    ]


def thrust_cells(ex: ExperimentConfig, methods: list[str]) -> list[Cell]:
    """Each method with every simulated thrust factor."""
    return [
        Cell(m, float(k), env_overrides={"thrust_factor": float(k)})
        for m in methods
        for k in ex.thrust_factors
    ]


def multigate_cells(ex: ExperimentConfig, methods: list[str]) -> list[Cell]:
    """Each method through ``multigate_gates`` gates."""
    return [Cell(m, env_overrides={"n_gates": ex.multigate_gates}) for m in methods]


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


def check_request(cfg: TrainConfig, name: str, methods: list[str] | None, checkpoint: str | None) -> None:
    """Raise ``ValueError`` for an unknown experiment, or a method it cannot fly (an unknown
    policy, hympc-nn without a checkpoint), before anything is flown."""
    entry = EXPERIMENTS.get(name)
    if entry.methods_key is None or entry.name == "levels":
        return  # the levels experiment checks its own methods (artefacts per level)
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
    """Run experiment ``name`` (``registry.EXPERIMENTS``) and write its CSV, Markdown table,
    plots (and GIF).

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
    wall = time.perf_counter() - start
    return _finish(
        cfg, run_dir, name, rows, files, wall, workers, backend, episodes, checkpoint, gate_predictor
    )


def flight(request: ExperimentRequest) -> tuple[list[dict[str, Any]], list[Path]]:
    """Runner of the flight experiments (``policies``, ``distance``, ``thrust``, ``multigate``)."""
    r = request
    rows, files = _flight_experiment(r)
    files.append(write_csv(rows, r.run_dir / f"{r.name}.csv"))
    files.append(_write_markdown(r.name, rows, r.run_dir / f"{r.name}.md"))
    return rows, files


def predictor(request: ExperimentRequest) -> tuple[list[dict[str, Any]], list[Path]]:
    """Runner of the ``predictor`` experiment (gate-prediction RMSE)."""
    rows, files = _predictor_experiment(request.cfg, request.run_dir)
    files.append(write_csv(rows, request.run_dir / f"{request.name}.csv"))
    files.append(_write_markdown(request.name, rows, request.run_dir / f"{request.name}.md"))
    return rows, files


def _finish(cfg, run_dir, name, rows, files, wall, workers, backend, episodes, checkpoint, gate_predictor):
    summary = {
        "experiment": name,
        "wall_s": wall,
        "workers": cfg.eval.workers if workers is None else workers,
        "backend": backend,
        "episodes_per_cell": None
        if name == "predictor"
        else (cfg.eval.episodes if episodes is None else episodes),
        "checkpoint": checkpoint,
        "gate_predictor": gate_predictor,
        "files": [p.name for p in files],
    }
    summary_path = run_dir / f"{name}_summary.json"
    summary_path.write_text(jsonio.dumps(summary, indent=2))
    files.append(summary_path)
    return ExperimentOutput(name, run_dir, rows, files, wall)


# --- flights -------------------------------------------------------------------------------------------
def _flight_experiment(request: ExperimentRequest):
    r = request
    cfg, run_dir, name, checkpoint, workers = r.cfg, r.run_dir, r.name, r.checkpoint, r.workers
    methods, video, backend, address = r.methods, r.video, r.backend, r.address
    gate_predictor, episodes = r.gate_predictor, r.episodes
    cells = experiment_cells(cfg, name, methods)
    n_episodes = cfg.eval.episodes if episodes is None else episodes
    workers = cfg.eval.workers if workers is None else workers
    needs_mlp = any(learns(policy_env_overrides(c.method).get("predictor", cfg.env.predictor)) for c in cells)
    predictor_path = None
    if needs_mlp:
        n_gates = {c.env_overrides.get("n_gates", cfg.env.n_gates) for c in cells}
        if n_gates != {cfg.env.n_gates}:  # the cells fly other gates: watch those (multigate)
            (n,) = n_gates
            other = cfg.with_env(n_gates=n)
            predictor_path = prepare_gate_predictor(other, run_dir, {"predictor": "mlp"})
        else:
            predictor_path = gate_predictor_path(cfg, run_dir, gate_predictor)
    jobs = [
        episode_job(
            cfg, c.method, predictor_path, checkpoint, c.env_overrides, c.reset_options, record_trace=True
        )
        for c in cells
    ]
    seeds = evaluation_seeds(cfg, n_episodes)
    tasks = [(job, k, seed) for job in jobs for k, seed in seeds]
    results: list[list[EpisodeResult]] = [[] for _ in cells]
    log = run_dir / f"{name}_episodes.jsonl"
    with progress_bar(cfg.run.progress) as bar, log.open("w") as f:
        task = bar.add_task(f"{name} ({len(cells)} cells x {n_episodes})", total=len(tasks))
        for i, result in enumerate(run_tasks(tasks, workers, backend, address)):
            cell = cells[i // n_episodes]
            results[i // n_episodes].append(result)
            f.write(jsonio.dumps({"cell": cell.label(name), "value": cell.value, **result.summary()}) + "\n")
            f.flush()
            bar.update(task, completed=i + 1)
    rows = _flight_rows(name, cells, results)
    files = [log, _save_traces(name, cells, results, run_dir / f"{name}_traces.npz")]
    files += _flight_plots(cfg, name, cells, results, rows, run_dir)
    if video:
        files.append(_video(cfg, name, jobs[0], seeds[0], run_dir / f"{name}_flight.gif"))
    return rows, files


def _flight_rows(name: str, cells: list[Cell], results: list[list[EpisodeResult]]) -> list[dict[str, Any]]:
    rows = []
    for cell, res in zip(cells, results, strict=True):
        s = summarize(res)
        base = {"experiment": name, "method": cell.method}
        if name in SWEEP_KEY:
            base[SWEEP_KEY[name]] = cell.value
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
        if name == "multigate":
            rows.append({**base, "gate": "all", **metrics})
            for g in s["per_gate"]:
                rows.append(
                    {
                        **base,
                        "gate": g["gate"],
                        **metrics,
                        "success_rate": g["success_rate"],
                        "error_mean_m": g["error_mean_m"],
                        "error_std_m": g["error_std_m"],
                        "time_mean_s": g["time_mean_s"],
                    }
                )
        else:
            rows.append({**base, **metrics})
    return rows


def _save_traces(name: str, cells: list[Cell], results: list[list[EpisodeResult]], path: Path) -> Path:
    arrays = {}
    for i, res in enumerate(results):
        for key, value in res[0].trace.items():
            arrays[f"cell{i}_{key}"] = value
    arrays["labels"] = np.array([c.label(name) for c in cells])
    np.savez_compressed(path, **arrays)
    return path


def _flight_plots(cfg, name, cells, results, rows, run_dir) -> list[Path]:
    files = []
    first = {}
    for cell, res in zip(cells, results, strict=True):
        if name == "policies" or name == "multigate":
            first[cell.method] = res[0].trace
    n = len(results[0])
    if first:
        title = f"{name}: episode 0 (seed {results[0][0].seed}) of {n}"
        files.append(plot_paths(first, run_dir / f"{name}_paths.png", title))
    # lambda and t_p over time: the first hyMPC cell (the largest distance / full thrust for sweeps)
    pick = [i for i, c in enumerate(cells) if c.method.startswith("hympc")] or [0]
    idx = pick[-1] if name in SWEEP_KEY else pick[0]
    trace = results[idx][0].trace
    files.append(
        plot_decisions(trace, run_dir / f"{name}_decisions.png", f"{cells[idx].label(name)}: episode 0")
    )
    if name == "distance":
        paper = {
            m: {
                k: [
                    v
                    for d, v in zip(PAPER_DISTANCES_M, vals, strict=True)
                    if d in cfg.experiments.distances_m
                ]
                for k, vals in figs.items()
            }
            for m, figs in PAPER["distance"].items()
        }
        files.append(
            plot_sweep(
                rows,
                "distance_m",
                "initial axial distance (m)",
                [
                    ("error_mean_m", "traversal error (m)", "error_std_m"),
                    ("success_rate", "success rate", None),
                ],
                run_dir / "distance_curve.png",
                f"initial distance, {n} episodes per point",
                paper
                if tuple(sorted(cfg.experiments.distances_m)) == tuple(cfg.experiments.distances_m)
                else None,
            )
        )
    if name == "thrust":
        files.append(
            plot_sweep(
                rows,
                "thrust_factor",
                "simulated max-thrust factor k",
                [
                    ("error_mean_m", "traversal error (m)", "error_std_m"),
                    ("time_mean_s", "traversal time (s)", None),
                    ("success_rate", "success rate", None),
                ],
                run_dir / "thrust_curve.png",
                f"thrust degradation (MPC plans with full thrust), {n} episodes per point",
            )
        )
    return files


def _video(cfg: TrainConfig, name: str, job, seed_pair: tuple[int, int], path: Path) -> Path:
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


# --- predictor accuracy ----------------------------------------------------------------------------------
def _predictor_experiment(cfg: TrainConfig, run_dir: Path) -> tuple[list[dict[str, Any]], list[Path]]:
    from hympc_env.prediction_accuracy import draw_swings, learning_curve

    ex = cfg.experiments
    from hympc_env.gate_models import make_gate_model

    model = make_gate_model(cfg.env.gate_models[0], cfg.env, cfg.env.gate_pivot_m)
    swings = draw_swings(model, ex.predictor_eval_swings, cfg.eval.seed)
    rows: list[dict[str, Any]] = []
    with progress_bar(cfg.run.progress) as bar:
        for predictor in ex.predictor_names:
            env_kwargs = {
                **dataclasses.asdict(cfg.env),
                "n_gates": 1,
                "predictor": predictor,
                "predictor_path": None,
            }
            env = gym.make("hympc_env:SwingingGate-v0", **env_kwargs)
            learning = learns(predictor)
            stages = ex.predictor_watch_s if learning else ex.predictor_watch_s[:1]
            task = bar.add_task(f"predictor {predictor}", total=len(stages))
            start = time.perf_counter()
            curve = learning_curve(
                env.unwrapped,
                stages,
                swings,
                ex.predictor_horizons_s,
                ex.predictor_swing_s,
                seed=cfg.seed,
                on_stage=lambda _w, task=task: bar.advance(task),
            )
            env.close()
            wall = time.perf_counter() - start
            if not learning:  # the same figure at every stage, for the curve
                curve = [{**r, "watched_s": float(w)} for w in ex.predictor_watch_s for r in curve]
            rows.extend(
                {"experiment": "predictor", "predictor": predictor, **r, "wall_s": wall} for r in curve
            )
    files = [
        plot_prediction(
            rows,
            run_dir / "predictor_rmse.png",
            f"gate prediction, {ex.predictor_eval_swings} held-out swings",
        )
    ]
    return rows, files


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


def _paper_value(name: str, row: dict[str, Any], key: str) -> Any:
    if name == "policies":
        return PAPER["policies"].get(row["method"], {}).get(key)
    if name == "distance":
        figs = PAPER["distance"].get(row["method"], {}).get(key)
        d = row["distance_m"]
        return figs[PAPER_DISTANCES_M.index(d)] if figs is not None and d in PAPER_DISTANCES_M else None
    if name == "multigate":
        figs = PAPER["multigate"].get(key)
        g = row["gate"]
        return figs[g] if isinstance(g, int) and g < len(figs) and row["method"].startswith("hympc") else None
    return None


def _write_markdown(name: str, rows: list[dict[str, Any]], path: Path) -> Path:
    if name == "predictor":
        horizons = sorted({r["horizon_s"] for r in rows})
        head = "| predictor | watched (s) | " + " | ".join(f"RMSE at {h:g} s (m)" for h in horizons) + " |"
        lines = [head, "| --- | --- | " + " | ".join("---" for _ in horizons) + " |"]
        seen = list(dict.fromkeys((r["predictor"], r["watched_s"]) for r in rows))
        first_stage = min(r["watched_s"] for r in rows)
        for predictor, watched in seen:
            if not learns(predictor) and watched != first_stage:
                continue  # does not learn: the same figure at every stage
            cells = {
                r["horizon_s"]: r["rmse_m"]
                for r in rows
                if r["predictor"] == predictor and r["watched_s"] == watched
            }
            when = f"{watched:g}" if learns(predictor) else "any"
            figures = " | ".join(f"{cells[h]:.4f}" for h in horizons)
            lines.append(f"| {predictor} | {when} | {figures} |")
        path.write_text("\n".join(lines) + "\n")
        return path
    first = {"distance": "distance (m)", "thrust": "thrust factor k", "multigate": "gate"}.get(name)
    head = (
        ["method"]
        + ([first] if first else [])
        + [
            "episodes",
            "success",
            "error mean (m)",
            "error std (m)",
            "time (s)",
            "MPC failures",
            "ms per decision",
        ]
    )
    has_paper = name in PAPER
    if has_paper:
        head += ["paper success", "paper error (m)", "paper time (s)"]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for r in rows:
        cols = [r["method"]]
        if name in SWEEP_KEY:
            cols.append(f"{r[SWEEP_KEY[name]]:g}")
        elif name == "multigate":
            cols.append(str(r["gate"]))
        cols += [
            str(r["episodes"]),
            _pct(r["success_rate"]),
            _num(r["error_mean_m"]),
            _num(r["error_std_m"]),
            _num(r["time_mean_s"], 2),
            str(r["mpc_failures"]),
            _num(r["decision_ms"], 1),
        ]
        if has_paper:
            cols += [
                _pct(_paper_value(name, r, "success_rate")),
                _num(_paper_value(name, r, "error_mean_m")),
                _num(_paper_value(name, r, "time_mean_s"), 2),
            ]
        lines.append("| " + " | ".join(cols) + " |")
    path.write_text("\n".join(lines) + "\n")
    return path
