"""The paper's experiments (SPEC section 9): their cells, tables and plots.

Each is one entry of :data:`hympc_train.registry.EXPERIMENTS` naming the functions here:

| name | cells | table (``<name>.md``) and plots |
| --- | --- | --- |
| ``policies`` | every method, one gate | the paper's figures per method; paths, decisions |
| ``distance`` | methods x ``distances_m`` | a distance column, the paper's figures; ``distance_curve.png`` |
| ``thrust`` | methods x ``thrust_factors`` | a thrust column; ``thrust_curve.png`` |
| ``multigate`` | methods, ``multigate_gates`` gates | one row per gate, the paper's figures; paths |
| ``predictor`` | (no flights) | RMSE per predictor and seconds watched; ``predictor_rmse.png`` |

Paths: ``<name>_paths.png``; decisions: ``<name>_decisions.png`` (every flight experiment).

The four flight experiments run through :func:`hympc_train.experiments.flight` (the one
pipeline); ``predictor`` is its own runner (:func:`predictor`), which logs each predictor's
learning curve to ``predictor_curves.jsonl`` as it is done, so a resumed run measures only the
predictors missing (each predictor's curve is seeded on its own: the split changes no number).
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym

from hympc_env.registry import learns
from hympc_train import jsonio
from hympc_train.config import ExperimentConfig
from hympc_train.experiments import (
    Cell,
    ExperimentRequest,
    Flights,
    decisions_plot,
    flight_rows,
    paths_plot,
    write_csv,
    write_table,
)
from hympc_train.plots import plot_prediction, plot_sweep
from hympc_train.progress import progress_bar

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
"""The paper's figures (SPEC section 9), for the tables and the curves."""
PAPER_DISTANCES_M = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)


# --- policies ------------------------------------------------------------------------------------------
def policies_cells(ex: ExperimentConfig, methods: list[str]) -> list[Cell]:
    """One cell per method, the single gate."""
    return [Cell(m) for m in methods]


def policies_report(f: Flights) -> tuple[list[dict[str, Any]], list[Path]]:
    """The paper's table with its figures; paths and decisions of episode 0."""
    rows = flight_rows(f)

    def paper(row, key):
        return PAPER["policies"].get(row["method"], {}).get(key)

    files = [write_csv(rows, f.path(".csv")), write_table(rows, f.path(".md"), paper=paper)]
    return rows, files + [paths_plot(f), decisions_plot(f)]


# --- distance ------------------------------------------------------------------------------------------
def distance_cells(ex: ExperimentConfig, methods: list[str]) -> list[Cell]:
    """Each method from every ``distances_m`` in front of the gate plane."""
    return [
        Cell(m, float(d), reset_options={"axial_distance_m": float(d)}, sweep="distance_m")
        for m in methods
        for d in ex.distances_m
    ]


def distance_report(f: Flights) -> tuple[list[dict[str, Any]], list[Path]]:
    """The table with the paper's figures at its distances; the success and error curves."""
    rows = flight_rows(f)

    def paper(row, key):
        figs = PAPER["distance"].get(row["method"], {}).get(key)
        d = row["distance_m"]
        return figs[PAPER_DISTANCES_M.index(d)] if figs is not None and d in PAPER_DISTANCES_M else None

    files = [write_csv(rows, f.path(".csv"))]
    files.append(write_table(rows, f.path(".md"), "distance_m", "distance (m)", paper))
    files.append(decisions_plot(f, last=True))
    distances = f.cfg.experiments.distances_m
    curves = {
        m: {
            k: [v for d, v in zip(PAPER_DISTANCES_M, vals, strict=True) if d in distances]
            for k, vals in figs.items()
        }
        for m, figs in PAPER["distance"].items()
    }
    files.append(
        plot_sweep(
            rows,
            "distance_m",
            "initial axial distance (m)",
            [("error_mean_m", "traversal error (m)", "error_std_m"), ("success_rate", "success rate", None)],
            f.run_dir / "distance_curve.png",
            f"initial distance, {len(f.results[0])} episodes per point",
            curves if tuple(sorted(distances)) == tuple(distances) else None,
        )
    )
    return rows, files


# --- thrust --------------------------------------------------------------------------------------------
def thrust_cells(ex: ExperimentConfig, methods: list[str]) -> list[Cell]:
    """Each method with every simulated thrust factor."""
    return [
        Cell(m, float(k), env_overrides={"thrust_factor": float(k)}, sweep="thrust_factor")
        for m in methods
        for k in ex.thrust_factors
    ]


def thrust_report(f: Flights) -> tuple[list[dict[str, Any]], list[Path]]:
    """The table per thrust factor; error, time and success against the factor."""
    rows = flight_rows(f)
    files = [write_csv(rows, f.path(".csv"))]
    files.append(write_table(rows, f.path(".md"), "thrust_factor", "thrust factor k"))
    files.append(decisions_plot(f, last=True))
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
            f.run_dir / "thrust_curve.png",
            f"thrust degradation (MPC plans with full thrust), {len(f.results[0])} episodes per point",
        )
    )
    return rows, files


# --- multigate -----------------------------------------------------------------------------------------
def multigate_cells(ex: ExperimentConfig, methods: list[str]) -> list[Cell]:
    """Each method through ``multigate_gates`` gates."""
    return [Cell(m, env_overrides={"n_gates": ex.multigate_gates}) for m in methods]


def multigate_report(f: Flights) -> tuple[list[dict[str, Any]], list[Path]]:
    """One row per cell and gate with the paper's per-gate figures; paths and decisions."""
    rows = flight_rows(f, per_gate=True)

    def paper(row, key):
        figs = PAPER["multigate"].get(key)
        g = row["gate"]
        return figs[g] if isinstance(g, int) and g < len(figs) and row["method"].startswith("hympc") else None

    files = [write_csv(rows, f.path(".csv")), write_table(rows, f.path(".md"), "gate", "gate", paper)]
    return rows, files + [paths_plot(f), decisions_plot(f)]


# --- predictor accuracy --------------------------------------------------------------------------------
def predictor(request: ExperimentRequest) -> tuple[list[dict[str, Any]], list[Path]]:
    """Runner of the ``predictor`` experiment: the RMSE learning curve of every
    ``experiments.predictor_names`` predictor on held-out swings (with ``request.resume``, the
    curves already in ``predictor_curves.jsonl`` are read back)."""
    from hympc_env.gate_models import make_gate_model
    from hympc_env.prediction_accuracy import draw_swings, learning_curve

    cfg, run_dir, name = request.cfg, request.run_dir, request.name
    ex = cfg.experiments
    log = run_dir / f"{name}_curves.jsonl"
    done = _read_curves(log) if request.resume else {}
    model = make_gate_model(cfg.env.gate_models[0], cfg.env, cfg.env.gate_pivot_m)
    swings = draw_swings(model, ex.predictor_eval_swings, cfg.eval.seed)
    rows: list[dict[str, Any]] = []
    with progress_bar(cfg.run.progress) as bar, log.open("a" if request.resume else "w") as out:
        for predictor in ex.predictor_names:
            if predictor in done:
                rows.extend(done[predictor])
                continue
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
            new = [{"experiment": "predictor", "predictor": predictor, **r, "wall_s": wall} for r in curve]
            out.write(jsonio.dumps({"predictor": predictor, "rows": new}) + "\n")
            out.flush()
            rows.extend(new)
    title = f"gate prediction, {ex.predictor_eval_swings} held-out swings"
    files = [log, plot_prediction(rows, run_dir / "predictor_rmse.png", title)]
    files.append(write_csv(rows, run_dir / f"{name}.csv"))
    files.append(_predictor_table(rows, run_dir / f"{name}.md"))
    return rows, files


def _read_curves(path: Path) -> dict[str, list[dict[str, Any]]]:
    """Predictor -> its logged rows (a torn last line is skipped)."""
    done: dict[str, list[dict[str, Any]]] = {}
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                entry = json.loads(line)
                done[str(entry["predictor"])] = list(entry["rows"])
            except (json.JSONDecodeError, KeyError, TypeError):
                continue
    return done


def _predictor_table(rows: list[dict[str, Any]], path: Path) -> Path:
    horizons = sorted({r["horizon_s"] for r in rows})
    head = "| predictor | watched (s) | " + " | ".join(f"RMSE at {h:g} s (m)" for h in horizons) + " |"
    lines = [head, "| --- | --- | " + " | ".join("---" for _ in horizons) + " |"]
    seen = list(dict.fromkeys((r["predictor"], r["watched_s"]) for r in rows))
    first_stage = min(r["watched_s"] for r in rows)
    for name, watched in seen:
        if not learns(name) and watched != first_stage:
            continue  # does not learn: the same figure at every stage
        cells = {
            r["horizon_s"]: r["rmse_m"] for r in rows if r["predictor"] == name and r["watched_s"] == watched
        }
        when = f"{watched:g}" if learns(name) else "any"
        figures = " | ".join(f"{cells[h]:.4f}" for h in horizons)
        lines.append(f"| {name} | {when} | {figures} |")
    path.write_text("\n".join(lines) + "\n")
    return path
