"""Figures of the experiments (matplotlib, Agg, PNG) and the flight GIF.

World frame, metres: x forward (towards the gates), y left, z up. A *trace* is what
:func:`hympc_train.rollout.run_episode` records with ``record_trace=True``: ``drone``
(T+1, 10), ``gates`` (T+1, n_gates, 10), ``lam`` and ``t_p`` (T,), ``time_s`` (T+1,).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hympc_env.gate_models import body_axes
from hympc_env.traversal import find_crossings


def pyplot_agg():
    """matplotlib.pyplot on the non-interactive Agg back-end."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path, title: str = "") -> Path:
    """Give ``fig`` its title, save it as PNG at ``path`` and close it."""
    plt = pyplot_agg()
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_paths(traces: dict[str, dict[str, np.ndarray]], path: Path, title: str = "") -> Path:
    """Top (x-y) and side (x-z) views of one flight per method: drone path, gate-centre path,
    crossing point (drone and gate centre at the interpolated crossing instant)."""
    plt = pyplot_agg()
    n = max(len(traces), 1)
    fig, axes = plt.subplots(2, n, figsize=(3.6 * n, 6.4), squeeze=False)
    for col, (label, trace) in enumerate(traces.items()):
        drone = trace["drone"][:, :3]
        gates = trace["gates"][:, :, :3]
        for row, (j, name) in enumerate(((1, "y (m)"), (2, "z (m)"))):
            ax = axes[row, col]
            for g in range(gates.shape[1]):
                ax.plot(
                    gates[:, g, 0],
                    gates[:, g, j],
                    color="tab:orange",
                    lw=1.0,
                    alpha=0.8,
                    label="gate centre" if g == 0 else None,
                )
                cross = find_crossings(drone, gates[:, g], 1.0, body_axes(trace["gates"][:, g])[0])
                if bool(cross.crossed):
                    ax.plot(*cross.gate_point_m[[0, j]], "s", color="tab:orange", ms=6)
                    ax.plot(
                        *cross.point_m[[0, j]],
                        "x",
                        color="tab:red",
                        ms=8,
                        mew=2,
                        label="crossing" if g == 0 else None,
                    )
            ax.plot(drone[:, 0], drone[:, j], color="tab:blue", lw=1.5, label="drone")
            ax.plot(drone[0, 0], drone[0, j], "o", color="tab:blue", ms=4)
            ax.set_xlabel("x (m)")
            ax.set_ylabel(name)
            ax.grid(alpha=0.3)
            if row == 0:
                ax.set_title(label, fontsize=10)
    axes[0, 0].legend(fontsize=7, loc="best")
    axes[0, 0].annotate("top view", (0.02, 0.02), xycoords="axes fraction", fontsize=7)
    axes[1, 0].annotate("side view", (0.02, 0.02), xycoords="axes fraction", fontsize=7)
    return save_figure(fig, path, title)


def plot_decisions(trace: dict[str, np.ndarray], path: Path, title: str = "") -> Path:
    """lambda and t_p chosen at every control step of one flight."""
    plt = pyplot_agg()
    t = trace["time_s"][:-1]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.0, 4.4), sharex=True)
    a1.plot(t, trace["lam"], color="tab:purple")
    a1.set_ylabel("lambda")
    a1.set_ylim(-0.05, 1.05)
    a1.grid(alpha=0.3)
    a2.plot(t, trace["t_p"], color="tab:green")
    a2.set_ylabel("t_p (s)")
    a2.set_xlabel("time (s)")
    a2.grid(alpha=0.3)
    if title:
        a1.set_title(title, fontsize=10)
    return save_figure(fig, path)


def plot_sweep(
    rows: Sequence[dict[str, Any]],
    x_key: str,
    x_label: str,
    panels: Sequence[tuple[str, str, str | None]],
    path: Path,
    title: str = "",
    paper: dict[str, dict[str, Sequence[float]]] | None = None,
) -> Path:
    """One panel per ``(y_key, y_label, err_key)``, one line per method, ``x_key`` on the x axis.

    ``paper`` optionally adds the paper's figures as dashed lines: ``{method: {y_key: values}}``
    at the same x values.
    """
    plt = pyplot_agg()
    fig, axes = plt.subplots(1, len(panels), figsize=(4.4 * len(panels), 3.6), squeeze=False)
    methods = list(dict.fromkeys(r["method"] for r in rows))
    for ax, (y_key, y_label, err_key) in zip(axes[0], panels, strict=True):
        for i, method in enumerate(methods):
            sel = [r for r in rows if r["method"] == method]
            x = np.array([r[x_key] for r in sel], dtype=float)
            y = np.array([r[y_key] for r in sel], dtype=float)
            color = f"C{i}"
            if err_key is not None:
                err = np.array([r[err_key] for r in sel], dtype=float)
                ax.errorbar(x, y, yerr=err, marker="o", capsize=3, color=color, label=method)
            else:
                ax.plot(x, y, marker="o", color=color, label=method)
            ref = (paper or {}).get(method, {}).get(y_key)
            if ref is not None:
                ax.plot(
                    x,
                    np.asarray(ref, dtype=float)[: len(x)],
                    ls="--",
                    marker=".",
                    color=color,
                    alpha=0.6,
                    label=f"{method} (paper)",
                )
        ax.set_xlabel(x_label)
        ax.set_ylabel(y_label)
        if y_key == "success_rate":
            ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    return save_figure(fig, path, title)


def plot_prediction(rows: Sequence[dict[str, Any]], path: Path, title: str = "") -> Path:
    """Gate-prediction RMSE against seconds watched, one panel per look-ahead."""
    plt = pyplot_agg()
    horizons = sorted({float(r["horizon_s"]) for r in rows})
    fig, axes = plt.subplots(1, len(horizons), figsize=(4.4 * len(horizons), 3.6), squeeze=False)
    names = list(dict.fromkeys(r["predictor"] for r in rows))
    for ax, h in zip(axes[0], horizons, strict=True):
        for i, name in enumerate(names):
            sel = [r for r in rows if r["predictor"] == name and float(r["horizon_s"]) == h]
            x = np.array([r["watched_s"] for r in sel], dtype=float)
            y = np.maximum(np.array([r["rmse_m"] for r in sel], dtype=float), 1e-6)
            ax.plot(x, y, marker="o", color=f"C{i}", label=name)
        ax.set_yscale("log")
        ax.set_xlabel("gate watched (s)")
        ax.set_ylabel(f"position RMSE at {h:g} s (m)")
        ax.grid(alpha=0.3, which="both")
    axes[0, 0].legend(fontsize=7)
    return save_figure(fig, path, title)


def write_gif(frames: Sequence[np.ndarray], path: Path, fps: int) -> Path:
    """An animated GIF of RGB frames (H, W, 3) uint8 at ``fps`` frames per second."""
    from hympc_env.rendering import write_video

    if Path(path).suffix.lower() != ".gif":
        raise ValueError(f"{path}: a GIF file name ends with .gif")
    return write_video(list(frames), path, fps)


def plot_level_success(rows: Sequence[dict[str, Any]], path: Path, title: str = "") -> Path:
    """Success rate with its 95 % interval per method, one panel per level (``levels`` rows)."""
    plt = pyplot_agg()
    levels = list(dict.fromkeys(r["level"] for r in rows))
    fig, axes = plt.subplots(1, len(levels), figsize=(3.4 * len(levels), 3.6), squeeze=False, sharex=True)
    for ax, level in zip(axes[0], levels, strict=True):
        mine = [r for r in rows if r["level"] == level]
        y = np.arange(len(mine))[::-1]
        rate = np.array([100 * r["success_rate"] for r in mine])
        err = np.array(
            [
                [100 * (r["success_rate"] - r["success_lo"]), 100 * (r["success_hi"] - r["success_rate"])]
                for r in mine
            ]
        ).T
        reference = {"privileged": "tab:green", "decider": "tab:olive", "random": "tab:grey"}
        colours = [reference.get(r["method"], "tab:blue") for r in mine]
        ax.barh(y, rate, xerr=err, color=colours, alpha=0.8, capsize=3)
        ax.set_yticks(y, [r["method"] for r in mine], fontsize=8)
        ax.set_xlim(0, 100)
        ax.set_xlabel("success (%) with 95 % CI")
        ax.axvline(40, color="grey", lw=0.8, ls=":")
        ax.set_title(f"level {level}", fontsize=10)
        ax.grid(alpha=0.3, axis="x")
    return save_figure(fig, path, title)
