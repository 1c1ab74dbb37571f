"""The validation learning curve of a distillation: hyMPC-NN's success against search samples.

``hympc-train curve --distill RUN`` (SPEC section 11's learning curves for hyMPC): the networks
are distilled again, with the run's own settings and seed, from the first ``k`` samples of the
run's search data (collection order), for ``k = N i / points``, ``i = 1..points`` (``N``: the
samples of the data; the last point is the run's own ``policy.pt``), and each is flown on
validation episodes: ``bench.eval_seed``'s seeds, the ones every SB3 run's ``evaluations.csv``
is flown on, disjoint from the evaluation seeds. The search's own episodes are no such curve:
they are flown by the exploring Gaussian policy on training seeds.

Written into the distillation's folder, next to its ``policy.pt`` (as ``bench --eval-freq``
writes ``evaluations.csv`` next to ``model.zip``):

- ``validation_curve.csv``: ``samples, episodes, success_rate, error_mean_m, time_mean_s,
  wall_s`` (the point's distillation and flights, s), one row per point;
- ``curve/k<samples>/``: each point's ``policy.pt`` and ``distill_summary.json`` (not the
  last point's), its episodes and their summary;
- ``curve_summary.json`` once every point is in the table.

Restartable: the same command again flies only the points not in the table (a point killed
mid-way starts again; its distillation is deterministic, so the table is the uninterrupted
one's).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import time
from pathlib import Path
from typing import Any

from hympc_train.config import TrainConfig

TABLE = "validation_curve.csv"
SUMMARY = "curve_summary.json"
SETTINGS = "settings.json"
"""In ``curve/``: the points, episodes and validation seed the curve was started with."""
COLUMNS = ("samples", "episodes", "success_rate", "error_mean_m", "time_mean_s", "wall_s")


def curve_points(n_samples: int, points: int) -> list[int]:
    """The sample counts of the curve: ``round(n_samples * i / points)``, ``i = 1..points``,
    without repeats (fewer samples than points give fewer points)."""
    if points < 1:
        raise ValueError(f"curve: points must be at least 1, got {points}")
    if n_samples < 1:
        raise ValueError("curve: the distillation's data has no samples")
    return sorted({max(1, round(n_samples * i / points)) for i in range(1, points + 1)})


def read_table(path: Path) -> dict[int, dict[str, float]]:
    """``samples -> row`` of a ``validation_curve.csv`` (empty if there is none)."""
    if not path.is_file():
        return {}
    with path.open() as f:
        return {int(r["samples"]): {k: float(v) for k, v in r.items()} for r in csv.DictReader(f)}


def validation_config(cfg: TrainConfig, episodes: int) -> TrainConfig:
    """``cfg`` flying ``episodes`` validation episodes (``bench.eval_seed``), quietly; an error if
    those seeds meet the evaluation seeds."""
    from hympc_train.evaluate import evaluation_seeds

    val = dataclasses.replace(
        cfg,
        run=dataclasses.replace(cfg.run, progress=False),
        eval=dataclasses.replace(cfg.eval, seed=cfg.bench.eval_seed, episodes=episodes),
    )
    final = {s for _, s in evaluation_seeds(cfg, cfg.eval.episodes)}
    if final & {s for _, s in evaluation_seeds(val, episodes)}:
        raise ValueError("bench.eval_seed gives seeds of the evaluation episodes too; choose another")
    return val


def distill_curve(
    cfg: TrainConfig,
    run_dir: Path,
    points: int,
    episodes: int,
    workers: int = 1,
    echo=print,
) -> list[dict[str, float]]:
    """Fly the curve of the distillation in ``run_dir`` (see the module); returns its rows.

    ``cfg``: the run's configuration (its ``config.yaml``, with any overrides)."""
    from hympc_train.dataset import load_dataset
    from hympc_train.distill import CHECKPOINT_NAME, distill_run
    from hympc_train.env_setup import gate_predictor_path
    from hympc_train.evaluate import evaluate

    checkpoint = run_dir / CHECKPOINT_NAME
    source = run_dir / "data_source.txt"
    if not checkpoint.is_file() or not source.is_file():
        raise FileNotFoundError(
            f"{run_dir}: not a complete distillation (needs {CHECKPOINT_NAME} and data_source.txt)"
        )
    data = load_dataset(source.read_text().strip())
    n = int(data["lam"].shape[0])
    ks = curve_points(n, points)
    val = validation_config(cfg, episodes)
    table = run_dir / TABLE
    folder = run_dir / "curve"
    folder.mkdir(exist_ok=True)
    _check_settings(folder / SETTINGS, {"points": ks, "episodes": episodes, "eval_seed": cfg.bench.eval_seed})
    rows = read_table(table)
    predictor = None
    start = time.perf_counter()
    for k in ks:
        if k in rows:
            continue
        clock = time.perf_counter()
        point = folder / f"k{k:05d}"
        point.mkdir(exist_ok=True)
        policy = checkpoint
        if k < n:
            prefix = {key: value[:k] for key, value in data.items()}
            policy = distill_run(cfg, prefix, point, progress=False).checkpoint_path
        if predictor is None:
            predictor = gate_predictor_path(cfg, folder, None) or ""
        summary, _ = evaluate(
            val, point, "hympc-nn", checkpoint=str(policy), gate_predictor=predictor or None,
            episodes=episodes, workers=workers, backend="local",
        )  # fmt: skip
        row = {
            "samples": k,
            "episodes": summary["episodes"],
            "success_rate": summary["success_rate"],
            "error_mean_m": summary["error_mean_m"],
            "time_mean_s": summary["time_mean_s"],
            "wall_s": time.perf_counter() - clock,
        }
        rows[k] = {key: float(v) for key, v in row.items()}
        _write_table(table, [rows[j] for j in sorted(rows)])
        echo(f"curve: {k} samples: {summary['success_rate']:.0%} of {episodes} validation episodes")
    done = [rows[k] for k in ks]
    record: dict[str, Any] = {
        "points": ks,
        "episodes": episodes,
        "eval_seed": cfg.bench.eval_seed,
        "success_rate": [r["success_rate"] for r in done],
        "wall_s": sum(r["wall_s"] for r in done),
        "this_session_s": time.perf_counter() - start,
    }
    (run_dir / SUMMARY).write_text(json.dumps(record, indent=2) + "\n")
    return done


def _check_settings(path: Path, settings: dict[str, Any]) -> None:
    """Save the curve's settings on its first start; a restart with others is an error (its
    table would mix them)."""
    if path.is_file():
        saved = json.loads(path.read_text())
        diff = [name for name in settings if saved.get(name) != settings[name]]
        if diff:
            raise ValueError(
                f"{path.parent.parent}: its curve was started with "
                + ", ".join(f"{name} = {saved.get(name)}" for name in diff)
                + f"; run it with those, or delete {TABLE} and curve/ to start again"
            )
        return
    path.write_text(json.dumps(settings) + "\n")


def _write_table(path: Path, rows: list[dict[str, float]]) -> None:
    """The whole table, replaced at once (a kill leaves the old one or the new one)."""
    tmp = path.with_name(f".{path.name}.tmp")
    with tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: int(v) if k in ("samples", "episodes") else v for k, v in row.items()})
    os.replace(tmp, path)
