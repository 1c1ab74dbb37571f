"""Distillation step of Algorithm 2 (SPEC section 8): fit ``MLP_theta: o -> lambda`` and
``MLP_rho: o -> t_p`` on the decisions that Algorithm 1 collected.

Choices the paper and SPEC leave open, written down here:

- Inputs: ``inputs="relative"`` uses ``obs[:, :10]`` (the paper's ``o_t = x^g_t - x^q_t``),
  ``"full"`` all 20 entries of the env observation. Inputs are standardised with the mean and
  std of the *training split* (std floored at :data:`STD_FLOOR`); the normaliser is stored with
  the weights.
- Outputs: both nets have a linear output unit (no squashing, so targets at the bounds 0 and 1
  stay reachable); lambda is learned as is, t_p as ``t_p / prediction_horizon_s`` so both targets
  live in [0, 1]. The losses reported (CSV, result, checkpoint) are MSEs in these scaled units:
  multiply the t_p losses by ``prediction_horizon_s**2`` for s^2. :mod:`hympc_train.nn_policy`
  clips the outputs to [0, 1] and [0, T_p].
- Validation: whole episodes are held out (an episode is a distinct ``(episode, seed)`` pair, so
  episode ids that restart from 0 in different chunks or runs do not collide), chosen by a
  permutation drawn from ``seed``; with a single episode the split falls back to samples.
  ``val_fraction=0`` trains on everything and early-stops on the training loss.
- Training: both nets see the same shuffled mini-batches each epoch (separate Adam optimisers);
  after each epoch both are evaluated on the full training and validation splits in one pass
  (these full-pass losses are what the CSV and the plot show). Each net keeps the weights of its
  own best validation epoch (improvement means ``val < best - min_delta``); training stops when
  *neither* net has improved for ``patience`` epochs, or at ``max_epochs``. Ctrl-C stops training
  cleanly: the best weights so far are saved and the result says ``interrupted=True``.
- Determinism: initialisation and shuffling come from one ``torch.Generator`` seeded with
  ``seed``; training runs single-threaded with ``torch.use_deterministic_algorithms(True)``
  (both restored afterwards), in float32. The checkpoint holds no timings or paths, and is
  serialised through memory, so the same data, config and seed give a byte-identical
  ``policy.pt``.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import math
import time
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from hympc_train.config import INPUT_KINDS, DistillConfig, TrainConfig
from hympc_train.dataset import target_spread
from hympc_train.nn_policy import RELATIVE_DIM, make_checkpoint, make_ensemble_checkpoint, save_checkpoint
from hympc_train.plots import pyplot_agg, save_figure
from hympc_train.progress import progress_bar
from hympc_train.tb_log import EventLog

#: Floor of the input standard deviation used by the normaliser (input units).
STD_FLOOR = 1e-6
#: Keys that :func:`train_policy_networks` needs in ``data``.
REQUIRED_KEYS = ("obs", "lam", "t_p", "episode")
#: Keys that, when present, must have the same first dimension as ``obs``.
OPTIONAL_KEYS = ("t", "seed", "success", "traversal_error_m")

CHECKPOINT_NAME = "policy.pt"
METRICS_NAME = "distill_metrics.csv"
PLOT_NAME = "loss_curve.png"
METRICS_COLUMNS = ("epoch", "train_loss_lambda", "val_loss_lambda", "train_loss_tp", "val_loss_tp", "seconds")


@dataclass(frozen=True)
class DistillResult:
    """Outcome of :func:`train_policy_networks`. Losses are MSEs in scaled units
    (lambda as is, t_p divided by ``prediction_horizon_s``); NaN where there is no validation split."""

    checkpoint_path: Path
    """The saved ``policy.pt``."""
    metrics_path: Path
    """Per-epoch losses (CSV)."""
    plot_path: Path
    """Loss curves (PNG)."""
    best_epoch_lambda: int
    """1-based epoch whose MLP_theta weights were kept."""
    best_epoch_tp: int
    """1-based epoch whose MLP_rho weights were kept."""
    losses: dict[str, dict[str, float]]
    """``{"lambda": {...}, "tp": {...}}``, each with ``best_train``, ``best_val`` (at the net's kept
    epoch), ``final_train`` and ``final_val`` (at the last epoch run); as stored in the checkpoint."""
    epochs_run: int
    """Epochs trained (= rows in the metrics CSV)."""
    stopped_early: bool
    """True if early stopping ended training before ``max_epochs``."""
    interrupted: bool
    """True if training was stopped by Ctrl-C (the best weights so far were still saved)."""
    wall_time_s: float
    """Wall-clock time of the whole call (s)."""
    n_train: int
    """Training samples."""
    n_val: int
    """Validation samples."""
    split: str
    """``"episode"``, ``"sample"`` (single-episode fallback) or ``"none"`` (``val_fraction=0``)."""
    targets: dict[str, dict[str, float]]
    """``{"lambda": {...}, "tp": {...}}``, each with the target's ``variance`` and its
    ``step_noise`` over all samples, in the losses' units (:func:`hympc_train.dataset.target_spread`):
    a validation loss near ``step_noise`` is at what a network of ``o_t`` can learn."""

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly dict (paths as strings)."""
        out = dataclasses.asdict(self)
        for key in ("checkpoint_path", "metrics_path", "plot_path"):
            out[key] = str(out[key])
        return out


# --- data checks and split ---------------------------------------------------------------------------


def validate_data(data: dict[str, np.ndarray], prediction_horizon_s: float = 1.0) -> int:
    """Check the arrays :func:`train_policy_networks` uses; return the number of samples.

    Raises ``ValueError`` for missing keys (all named), an empty data set, arrays of different
    lengths, an ``obs`` that is not ``(n, >=10)``, NaN/inf in ``obs``, ``lam`` or ``t_p`` (key named),
    and targets outside ``lam in [0, 1]`` or ``t_p in [0, prediction_horizon_s]``.
    """
    if not isinstance(data, dict):
        raise ValueError(f"data must be a dict of numpy arrays, got {type(data).__name__}")
    missing = [k for k in REQUIRED_KEYS if k not in data]
    if missing:
        raise ValueError(f"distillation data is missing key(s) {missing} (has {sorted(data)})")
    obs = np.asarray(data["obs"])
    if obs.ndim != 2 or obs.shape[1] < RELATIVE_DIM:
        raise ValueError(f"data['obs'] must have shape (n, 20), got {obs.shape}")
    n = obs.shape[0]
    if n == 0:
        raise ValueError("distillation data is empty (0 samples)")
    lengths = {k: len(np.asarray(data[k])) for k in (*REQUIRED_KEYS, *OPTIONAL_KEYS) if k in data}
    if len(set(lengths.values())) > 1:
        raise ValueError(f"distillation data arrays have different lengths: {lengths}")
    for key in ("lam", "t_p", "episode"):
        if np.asarray(data[key]).ndim != 1:
            raise ValueError(f"data[{key!r}] must be 1-d, got shape {np.asarray(data[key]).shape}")
    for key in ("obs", "lam", "t_p"):
        values = np.asarray(data[key], dtype=np.float64)
        bad = ~np.isfinite(values)
        if bad.any():
            rows = np.flatnonzero(bad.reshape(n, -1).any(axis=1))
            raise ValueError(
                f"data[{key!r}] has {int(bad.sum())} NaN/inf value(s), first at sample {int(rows[0])}"
            )
    tol = 1e-6
    lam = np.asarray(data["lam"], dtype=np.float64)
    if lam.min() < -tol or lam.max() > 1 + tol:
        raise ValueError(f"data['lam'] must lie in [0, 1], got [{lam.min():.6g}, {lam.max():.6g}]")
    t_p = np.asarray(data["t_p"], dtype=np.float64)
    if t_p.min() < -tol or t_p.max() > prediction_horizon_s * (1 + tol) + tol:
        raise ValueError(
            f"data['t_p'] must lie in [0, prediction_horizon_s={prediction_horizon_s}] s, "
            f"got [{t_p.min():.6g}, {t_p.max():.6g}] (wrong prediction_horizon_s?)"
        )
    return n


def split_indices(
    data: dict[str, np.ndarray], val_fraction: float, seed: int
) -> tuple[np.ndarray, np.ndarray, str]:
    """Train and validation sample indices (sorted) and the split kind.

    Whole episodes (distinct ``(episode, seed)`` pairs, ``seed`` optional) are held out:
    ``round(val_fraction * n_episodes)`` of them, at least 1 and at most ``n_episodes - 1``,
    drawn by a ``numpy`` permutation seeded with ``seed``. One episode: the same rule on samples.
    """
    n = len(data["episode"])
    everything = np.arange(n)
    if val_fraction <= 0.0:
        return everything, everything[:0], "none"
    episode = np.asarray(data["episode"], dtype=np.int64)
    run_seed = np.asarray(data["seed"], dtype=np.int64) if "seed" in data else np.zeros_like(episode)
    keys = np.stack([episode, run_seed], axis=1)
    unique, group = np.unique(keys, axis=0, return_inverse=True)
    group = group.reshape(-1)
    rng = np.random.default_rng(seed)
    if len(unique) >= 2:
        n_val = min(max(1, round(val_fraction * len(unique))), len(unique) - 1)
        val_groups = rng.permutation(len(unique))[:n_val]
        val_mask = np.isin(group, val_groups)
        kind = "episode"
    else:
        if n < 2:
            raise ValueError("need at least 2 samples for a validation split (or set val_fraction=0)")
        n_val = min(max(1, round(val_fraction * n)), n - 1)
        val_mask = np.zeros(n, dtype=bool)
        val_mask[rng.permutation(n)[:n_val]] = True
        kind = "sample"
    return everything[~val_mask], everything[val_mask], kind


def select_inputs(obs: np.ndarray, inputs: str) -> np.ndarray:
    """The network input columns of ``obs`` (``(n, 20)`` -> ``(n, 10)`` or ``(n, 20)``)."""
    if inputs == "relative":
        return obs[:, :RELATIVE_DIM]
    if inputs == "full":
        return obs
    raise ValueError(f"inputs must be one of {INPUT_KINDS}, got {inputs!r}")


# --- networks ----------------------------------------------------------------------------------------


def make_mlp(in_dim: int, hidden: int, layers: int, outputs: int = 1) -> torch.nn.Sequential:
    """``layers`` x ``hidden`` ELU MLP with ``outputs`` linear output units (float32)."""
    modules: list[torch.nn.Module] = []
    width = in_dim
    for _ in range(layers):
        modules += [torch.nn.Linear(width, hidden), torch.nn.ELU()]
        width = hidden
    modules.append(torch.nn.Linear(width, outputs))
    return torch.nn.Sequential(*modules)


def _init_mlp(net: torch.nn.Sequential, generator: torch.Generator) -> None:
    """PyTorch's default Linear initialisation, U(-1/sqrt(fan_in), 1/sqrt(fan_in)), from ``generator``."""
    with torch.no_grad():
        for layer in net:
            if isinstance(layer, torch.nn.Linear):
                bound = 1.0 / math.sqrt(layer.in_features)
                layer.weight.uniform_(-bound, bound, generator=generator)
                layer.bias.uniform_(-bound, bound, generator=generator)


@contextlib.contextmanager
def _deterministic_torch() -> Iterator[None]:
    """Single thread and deterministic algorithms for the duration; previous settings restored."""
    threads = torch.get_num_threads()
    deterministic = torch.are_deterministic_algorithms_enabled()
    warn_only = torch.is_deterministic_algorithms_warn_only_enabled()
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    try:
        yield
    finally:
        torch.use_deterministic_algorithms(deterministic, warn_only=warn_only)
        torch.set_num_threads(threads)


# --- outputs: CSV and plot ---------------------------------------------------------------------------


def _fmt(value: float) -> str:
    return "" if math.isnan(value) else repr(float(value))


def write_loss_plot(history: list[dict[str, float]], path: Path, best_epochs: tuple[int, int]) -> None:
    """Loss curves of both nets (train and validation, log y) to a PNG, kept epochs as vertical lines."""
    fig, ax = pyplot_agg().subplots(figsize=(7.0, 4.2))
    epochs = [row["epoch"] for row in history]
    styles = [
        ("train_loss_lambda", "MLP_theta (lambda) train", "C0", "-"),
        ("val_loss_lambda", "MLP_theta (lambda) val", "C0", "--"),
        ("train_loss_tp", "MLP_rho (t_p / T_p) train", "C1", "-"),
        ("val_loss_tp", "MLP_rho (t_p / T_p) val", "C1", "--"),
    ]
    for key, label, color, style in styles:
        values = np.array([row[key] for row in history], dtype=np.float64)
        if not np.all(np.isnan(values)):
            ax.plot(epochs, np.maximum(values, 1e-12), style, color=color, label=label)
    for best, color in zip(best_epochs, ("C0", "C1"), strict=True):
        if best > 0:
            ax.axvline(best, color=color, alpha=0.3, linewidth=1)
    ax.set_yscale("log")
    ax.set_xlabel("epoch")
    ax.set_ylabel("MSE (scaled targets)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(fig, path, "Algorithm 2 distillation (vertical lines: kept epochs)")


# --- training ------------------------------------------------------------------------------------------


def _mse(net: torch.nn.Module, x: torch.Tensor, y: torch.Tensor, chunk: int = 8192) -> float:
    """Mean squared error of ``net`` on the whole of ``(x, y)``; NaN if empty. A net with several
    outputs is a classifier over the grid ``0, 1 / (bins - 1), ..., 1``: its most likely grid
    point is compared with ``y``."""
    if len(x) == 0:
        return float("nan")
    total = 0.0
    with torch.no_grad():
        for start in range(0, len(x), chunk):
            out = net(x[start : start + chunk])
            guess = out.squeeze(-1) if out.shape[-1] == 1 else out.argmax(-1).double() / (out.shape[-1] - 1)
            err = guess - y[start : start + chunk]
            total += float(torch.sum(err.double() ** 2))
    return total / len(x)


def _loss(net: torch.nn.Module, x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """The training loss: MSE for one output; for a classifier over the grid of ``bins``
    points, the cross-entropy of the grid point nearest ``y`` (in [0, 1])."""
    out = net(x)
    if out.shape[-1] == 1:
        return torch.mean((out.squeeze(-1) - y) ** 2)
    classes = torch.round(y * (out.shape[-1] - 1)).long()
    return torch.nn.functional.cross_entropy(out, classes)


def train_policy_networks(
    data: dict[str, np.ndarray],
    cfg: DistillConfig,
    seed: int,
    out_dir: Path,
    prediction_horizon_s: float = 1.0,
    progress: bool = True,
) -> DistillResult:
    """Algorithm 2, lines 9-10: fit ``MLP_theta: o -> lambda`` and ``MLP_rho: o -> t_p`` by MSE.

    Args:
        data: the Algorithm 1 buffer, arrays with one row per decision: ``obs`` (n, 20) env
            observations, ``lam`` (n,) in [0, 1], ``t_p`` (n,) in [0, prediction_horizon_s] s,
            ``episode`` (n,) episode ids; ``seed`` (n,) if present refines the episode grouping;
            ``t``, ``success``, ``traversal_error_m`` are only length-checked.
        cfg: hyper-parameters.
        seed: seeds the validation split, the initialisation and the shuffling.
        out_dir: created if needed; receives ``policy.pt``, ``distill_metrics.csv`` (written
            epoch by epoch) and ``loss_curve.png``.
        prediction_horizon_s: T_p (s); t_p targets are divided by it, predictions are clipped to it.
        progress: show a rich progress bar (on stderr).

    Returns:
        A :class:`DistillResult`. Raises ``ValueError`` for bad data (see :func:`validate_data`).
    """
    started = time.perf_counter()
    if not (math.isfinite(prediction_horizon_s) and prediction_horizon_s > 0):
        raise ValueError(f"prediction_horizon_s must be a finite number > 0 (s), got {prediction_horizon_s}")
    n = validate_data(data, prediction_horizon_s)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    checkpoint_path = out_dir / CHECKPOINT_NAME
    metrics_path = out_dir / METRICS_NAME
    plot_path = out_dir / PLOT_NAME

    obs = np.asarray(data["obs"], dtype=np.float64)
    x_all = select_inputs(obs, cfg.inputs)
    y_lam = np.asarray(data["lam"], dtype=np.float64)
    y_tp = np.asarray(data["t_p"], dtype=np.float64) / prediction_horizon_s
    train_idx, val_idx, split = split_indices(data, cfg.val_fraction, seed)

    mean = x_all[train_idx].mean(axis=0)
    raw_std = x_all[train_idx].std(axis=0)
    std = np.maximum(raw_std, STD_FLOOR)
    floored = [int(i) for i in np.flatnonzero(raw_std < STD_FLOOR)]
    if floored:
        warnings.warn(
            f"input column(s) {floored} are (nearly) constant in the training split; their std is floored "
            f"at {STD_FLOOR}, so the policy will be very sensitive to them at run time",
            RuntimeWarning,
            stacklevel=2,
        )

    def tensors(idx: np.ndarray) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        x = torch.from_numpy(((x_all[idx] - mean) / std).astype(np.float32))
        return (
            x,
            torch.from_numpy(y_lam[idx].astype(np.float32)),
            torch.from_numpy(y_tp[idx].astype(np.float32)),
        )

    x_tr, lam_tr, tp_tr = tensors(train_idx)
    x_va, lam_va, tp_va = tensors(val_idx)
    has_val = len(val_idx) > 0
    in_dim = x_all.shape[1]

    history: list[dict[str, float]] = []
    interrupted = False
    stopped_early = False
    kind = "val" if has_val else "train"  # the loss that early stopping (and the progress bar) watch
    with _deterministic_torch():
        generator = torch.Generator().manual_seed(int(seed))
        nets = {
            "lambda": make_mlp(in_dim, cfg.hidden, cfg.layers),
            "tp": make_mlp(in_dim, cfg.hidden, cfg.layers, cfg.tp_bins if cfg.tp_head == "classes" else 1),
        }
        for net in nets.values():
            _init_mlp(net, generator)
        optims = {
            k: torch.optim.Adam(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
            for k, net in nets.items()
        }
        targets_tr = {"lambda": lam_tr, "tp": tp_tr}
        targets_va = {"lambda": lam_va, "tp": tp_va}
        best = {k: math.inf for k in nets}
        best_epoch = {k: 0 for k in nets}
        best_row: dict[str, dict[str, float]] = {}
        best_state = {k: {n_: t.clone() for n_, t in net.state_dict().items()} for k, net in nets.items()}
        since_improved = 0

        events = EventLog(out_dir, "distill")
        try:
            with progress_bar(progress) as bar, metrics_path.open("w", newline="") as fh, events:
                task = bar.add_task("distill", total=cfg.max_epochs)
                writer = csv.writer(fh)
                writer.writerow(METRICS_COLUMNS)
                fh.flush()
                for epoch in range(1, cfg.max_epochs + 1):
                    t0 = time.perf_counter()
                    try:
                        order = torch.randperm(len(x_tr), generator=generator)
                        for start in range(0, len(order), cfg.batch_size):
                            batch = order[start : start + cfg.batch_size]
                            xb = x_tr[batch]
                            for k, net in nets.items():
                                loss = _loss(net, xb, targets_tr[k][batch])
                                optims[k].zero_grad(set_to_none=True)
                                loss.backward()
                                optims[k].step()
                    except KeyboardInterrupt:
                        interrupted = True
                        break
                    row: dict[str, float] = {"epoch": epoch}
                    for k, net in nets.items():
                        row[f"train_loss_{k}"] = _mse(net, x_tr, targets_tr[k])
                        row[f"val_loss_{k}"] = _mse(net, x_va, targets_va[k])
                    improved = False
                    for k, net in nets.items():
                        monitor = row[f"{kind}_loss_{k}"]
                        if monitor < best[k] - cfg.min_delta:
                            best[k] = monitor
                            best_epoch[k] = epoch
                            best_row[k] = dict(row)
                            best_state[k] = {n_: t.clone() for n_, t in net.state_dict().items()}
                            improved = True
                    row["seconds"] = time.perf_counter() - t0
                    history.append(row)
                    writer.writerow(
                        [epoch] + [_fmt(row[c]) for c in METRICS_COLUMNS[1:5]] + [f"{row['seconds']:.6f}"]
                    )
                    fh.flush()
                    events.scalars(epoch, {f"distill/{c}": row[c] for c in METRICS_COLUMNS[1:5]})
                    bar.update(
                        task,
                        advance=1,
                        description=f"distill ({kind} lam {row[f'{kind}_loss_lambda']:.2e} "
                        f"t_p {row[f'{kind}_loss_tp']:.2e})",
                    )
                    since_improved = 0 if improved else since_improved + 1
                    if since_improved >= cfg.patience:
                        stopped_early = epoch < cfg.max_epochs
                        break
        except KeyboardInterrupt:
            interrupted = True

        if not history:
            raise RuntimeError("distillation was interrupted before the first epoch finished; nothing saved")
        for k, net in nets.items():
            net.load_state_dict(best_state[k])

        last = history[-1]
        losses = {
            k: {
                "best_train": best_row[k][f"train_loss_{k}"],
                "best_val": best_row[k][f"val_loss_{k}"],
                "final_train": last[f"train_loss_{k}"],
                "final_val": last[f"val_loss_{k}"],
            }
            for k in nets
        }
        record = {
            "distill_config": dataclasses.asdict(cfg),
            "seed": int(seed),
            "n_samples": int(n),
            "n_train": len(train_idx),
            "n_val": len(val_idx),
            "n_episodes": int(len(np.unique(np.asarray(data["episode"])))),
            "split": split,
            "floored_inputs": floored,
            "best_epoch_lambda": best_epoch["lambda"],
            "best_epoch_tp": best_epoch["tp"],
            "epochs_run": len(history),
            "stopped_early": stopped_early,
            "interrupted": interrupted,
            "losses": losses,
        }
        checkpoint = make_checkpoint(
            {k: v.clone() for k, v in nets["lambda"].state_dict().items()},
            {k: v.clone() for k, v in nets["tp"].state_dict().items()},
            arch={
                "in_dim": in_dim,
                "hidden": cfg.hidden,
                "layers": cfg.layers,
                "activation": "elu",
                **({"tp_bins": cfg.tp_bins} if cfg.tp_head == "classes" else {}),
            },
            input_mean=mean,
            input_std=std,
            inputs=cfg.inputs,
            obs_dim=int(obs.shape[1]),
            prediction_horizon_s=prediction_horizon_s,
            metadata=record,
        )
        save_checkpoint(checkpoint, checkpoint_path)
    write_loss_plot(history, plot_path, (best_epoch["lambda"], best_epoch["tp"]))

    return DistillResult(
        checkpoint_path=checkpoint_path,
        metrics_path=metrics_path,
        plot_path=plot_path,
        best_epoch_lambda=best_epoch["lambda"],
        best_epoch_tp=best_epoch["tp"],
        losses=losses,
        epochs_run=len(history),
        stopped_early=stopped_early,
        interrupted=interrupted,
        wall_time_s=time.perf_counter() - started,
        n_train=len(train_idx),
        n_val=len(val_idx),
        split=split,
        targets=target_spread(data, prediction_horizon_s),
    )


def fit_networks(
    data: dict[str, np.ndarray],
    cfg: DistillConfig,
    seed: int,
    out_dir: Path,
    prediction_horizon_s: float = 1.0,
    progress: bool = True,
) -> DistillResult:
    """:func:`train_policy_networks`, or with ``cfg.ensemble = k > 1`` k of them (seeds
    ``seed + i``, folders ``out_dir/member_i``) and an ensemble ``policy.pt`` that flies the
    mean of their decisions (:class:`hympc_train.nn_policy.NNEnsemble`, the members' best
    validation losses in its record); the result is the first member's, with the ensemble's
    checkpoint and the members' wall times summed (they are fitted one after the other)."""
    if cfg.ensemble == 1:
        return train_policy_networks(data, cfg, seed, out_dir, prediction_horizon_s, progress)
    out_dir = Path(out_dir)
    results = [
        train_policy_networks(data, cfg, seed + i, out_dir / f"member_{i}", prediction_horizon_s, progress)
        for i in range(cfg.ensemble)
    ]
    members = [f"member_{i}/{CHECKPOINT_NAME}" for i in range(cfg.ensemble)]
    record = {
        "seed": int(seed),
        "member_losses": [{k: v["best_val"] for k, v in r.losses.items()} for r in results],
    }
    save_checkpoint(make_ensemble_checkpoint(members, record), out_dir / CHECKPOINT_NAME)
    wall = sum(r.wall_time_s for r in results)
    return dataclasses.replace(results[0], checkpoint_path=out_dir / CHECKPOINT_NAME, wall_time_s=wall)


SUMMARY_NAME = "distill_summary.json"


def distill_run(
    cfg: TrainConfig, data: dict[str, np.ndarray], out_dir: Path, progress: bool
) -> DistillResult:
    """:func:`train_policy_networks` with a run's config (``cfg.distill``, its seed and T_p),
    its result also written to ``out_dir/distill_summary.json``."""
    from hympc_train import jsonio

    result = fit_networks(
        data,
        cfg.distill,
        seed=cfg.seed,
        out_dir=out_dir,
        prediction_horizon_s=cfg.env.prediction_horizon_s,
        progress=progress,
    )
    (Path(out_dir) / SUMMARY_NAME).write_text(jsonio.dumps(result.to_dict(), indent=2))
    return result
