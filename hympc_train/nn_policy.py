"""The distilled ``hympc-nn`` policy (SPEC section 7): ``lambda = MLP_theta(o_t)``, ``t_p = MLP_rho(o_t)``.

Loads the ``policy.pt`` written by :func:`hympc_train.distill.train_policy_networks` and runs both
MLPs in numpy with cached float32 weights (the precision they were trained in; no torch call on the
decision path). Inputs are standardised in float64 and then cast, as in training. One decision is
needed every 20 ms; a single :meth:`NNPolicy.predict` takes well under 0.2 ms for the paper's
2 x 256 networks (about 0.05-0.1 ms on a 2-core CI machine).

The checkpoint format (:func:`make_checkpoint`, :func:`save_checkpoint`) is defined here, next to
its reader, so that inference never imports the trainer.
"""

from __future__ import annotations

import io
import math
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from hympc_env.validation import first_line
from hympc_train.config import INPUT_KINDS

#: Checkpoint format written by :func:`make_checkpoint` and read by :meth:`NNPolicy.from_checkpoint`.
CHECKPOINT_FORMAT = "hympc-nn-policy"
CHECKPOINT_VERSION = 1
#: Number of leading observation entries that form the paper's ``o_t`` (``inputs="relative"``).
RELATIVE_DIM = 10

_REQUIRED = (
    "lambda_net",
    "tp_net",
    "arch",
    "input_mean",
    "input_std",
    "output_scale",
    "inputs",
    "obs_dim",
    "prediction_horizon_s",
)


def _layers_from_state(state: dict[str, Any], n_hidden: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """``[(W, b), ...]`` in float32 from a ``Sequential`` state dict (Linear at even indices)."""
    out = []
    for i in range(n_hidden + 1):
        w = np.ascontiguousarray(state[f"{2 * i}.weight"].detach().cpu().numpy(), dtype=np.float32)
        b = np.ascontiguousarray(state[f"{2 * i}.bias"].detach().cpu().numpy(), dtype=np.float32)
        out.append((w, b))
    return out


class NNPolicy:
    """High-level decision ``(lambda, t_p)`` from one env observation, by the distilled MLPs.

    Attributes:
        path: the checkpoint this policy was loaded from.
        inputs: ``"relative"`` (the nets read ``obs[:10]``, o_t = x^g - x^q) or ``"full"`` (all 20 entries).
        prediction_horizon_s: T_p (s); ``t_p`` is clipped to ``[0, T_p]``.
        obs_dim: length of the env observation the nets were trained on (20).
        in_dim: number of observation entries the nets read (10 or 20).
        metadata: the checkpoint's training record (config, seed, best epochs, losses, sample counts).
    """

    def __init__(self, checkpoint: dict[str, Any], path: Path) -> None:
        self.path = Path(path)
        arch = checkpoint["arch"]
        self.inputs: str = str(checkpoint["inputs"])
        if self.inputs not in INPUT_KINDS:
            raise ValueError(f"{self.path}: unknown input kind {self.inputs!r}")
        self.prediction_horizon_s: float = float(checkpoint["prediction_horizon_s"])
        self.obs_dim: int = int(checkpoint["obs_dim"])
        self.in_dim: int = int(arch["in_dim"])
        expected_in = RELATIVE_DIM if self.inputs == "relative" else self.obs_dim
        if self.in_dim != expected_in:
            raise ValueError(f"{self.path}: in_dim {self.in_dim} does not match inputs={self.inputs!r}")
        n_hidden = int(arch["layers"])
        self._mean = np.asarray(checkpoint["input_mean"].cpu().numpy(), dtype=np.float64).copy()
        self._inv_std = 1.0 / np.asarray(checkpoint["input_std"].cpu().numpy(), dtype=np.float64)
        if self._mean.shape != (self.in_dim,) or self._inv_std.shape != (self.in_dim,):
            raise ValueError(f"{self.path}: normaliser shape does not match in_dim={self.in_dim}")
        scale = checkpoint["output_scale"]
        self._lam_scale = float(scale["lambda"])
        self._tp_scale = float(scale["t_p"])
        self._lam_layers = _layers_from_state(checkpoint["lambda_net"], n_hidden)
        self._tp_layers = _layers_from_state(checkpoint["tp_net"], n_hidden)
        # Both nets read the same input: stack their first layers into one matrix product.
        (w1l, b1l), (w1t, b1t) = self._lam_layers[0], self._tp_layers[0]
        if w1l.shape[1] != self.in_dim:
            raise ValueError(
                f"{self.path}: first layer expects {w1l.shape[1]} inputs, in_dim is {self.in_dim}"
            )
        self._w1 = np.ascontiguousarray(np.vstack([w1l, w1t]))
        self._b1 = np.concatenate([b1l, b1t])
        self._h1 = w1l.shape[0]
        # Output rows as vectors; scale factors to physical units (lambda as is, t_p in s).
        self._lam_out = (self._lam_layers[-1][0][0], float(self._lam_layers[-1][1][0]))
        self._tp_out = (self._tp_layers[-1][0][0], float(self._tp_layers[-1][1][0]))
        self.tp_bins: int | None = int(arch["tp_bins"]) if "tp_bins" in arch else None
        """MLP_rho a classifier over this many grid points of [0, T_p] (None: one output unit)."""
        if self.tp_bins is not None and self._tp_layers[-1][0].shape[0] != self.tp_bins:
            raise ValueError(
                f"{self.path}: MLP_rho has {self._tp_layers[-1][0].shape[0]} outputs, tp_bins {self.tp_bins}"
            )
        self.metadata: dict[str, Any] = {
            k: checkpoint.get(k)
            for k in (
                "distill_config",
                "seed",
                "n_samples",
                "n_train",
                "n_val",
                "n_episodes",
                "split",
                "best_epoch_lambda",
                "best_epoch_tp",
                "epochs_run",
                "stopped_early",
                "interrupted",
                "losses",
                "floored_inputs",
            )
        }

    # --- loading ------------------------------------------------------------------------------------
    @classmethod
    def from_checkpoint(cls, path: str | Path) -> NNPolicy:
        """Load a ``policy.pt``. Missing file: ``FileNotFoundError``; not a (readable) policy
        checkpoint: ``ValueError``; both name the path."""
        import torch

        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"NN policy checkpoint not found: {path}")
        try:
            checkpoint = torch.load(str(path), map_location="cpu", weights_only=True)
        except Exception as exc:  # corrupt zip, pickle with non-tensor objects, truncated file, ...
            reason = first_line(exc)
            if not zipfile.is_zipfile(path):
                reason = "not a torch file: no zip archive"
            elif "Weights only load failed" in reason:
                reason = "it holds objects other than tensors and plain values"
            raise ValueError(f"{path} is not a readable hympc NN policy checkpoint ({reason})") from exc
        return cls.from_dict(checkpoint, path)

    @classmethod
    def from_dict(cls, checkpoint: Any, path: str | Path) -> NNPolicy:
        """A policy from a loaded checkpoint dict (``path`` names it in errors): a ``ValueError``
        saying what is wrong with it."""
        path = Path(path)
        if not isinstance(checkpoint, dict) or checkpoint.get("format") != CHECKPOINT_FORMAT:
            found = checkpoint.get("format") if isinstance(checkpoint, dict) else type(checkpoint).__name__
            raise ValueError(f"{path} is not a hympc NN policy checkpoint (format {found!r})")
        version = checkpoint.get("format_version")
        if version != CHECKPOINT_VERSION:
            raise ValueError(f"{path}: unsupported NN policy checkpoint version {version!r}")
        missing = [k for k in _REQUIRED if k not in checkpoint]
        if missing:
            raise ValueError(f"{path}: NN policy checkpoint is missing {missing}")
        try:
            return cls(checkpoint, path)
        except (KeyError, TypeError, AttributeError, IndexError) as exc:
            raise ValueError(f"{path}: malformed NN policy checkpoint ({type(exc).__name__}: {exc})") from exc

    # --- inference ----------------------------------------------------------------------------------
    def _net_input(self, obs: np.ndarray) -> np.ndarray:
        """The entries the nets read, from a full observation (obs_dim) or, for ``relative``, o_t itself."""
        n = obs.shape[-1]
        if n == self.obs_dim:
            return obs[..., : self.in_dim]
        if n == self.in_dim:
            return obs
        raise ValueError(
            f"observation has {n} entries, expected {self.obs_dim}"
            + (f" (or {self.in_dim} for o_t)" if self.in_dim != self.obs_dim else "")
        )

    def predict(self, obs: np.ndarray) -> tuple[float, float]:
        """``(lambda in [0, 1], t_p in [0, prediction_horizon_s] s)`` for one observation of shape (20,).

        A 10-vector is accepted as o_t when ``inputs == "relative"``. Non-finite input: ``ValueError``.
        """
        x = np.asarray(obs, dtype=np.float64)
        if x.ndim != 1:
            raise ValueError(f"predict takes one observation of shape ({self.obs_dim},), got {x.shape}")
        x = ((self._net_input(x) - self._mean) * self._inv_std).astype(np.float32)
        h = self._w1 @ x
        h += self._b1
        if not math.isfinite(float(h.sum())):
            raise ValueError("observation contains NaN/inf")
        _elu_(h)
        hl, ht = h[: self._h1], h[self._h1 :]
        for (wl, bl), (wt, bt) in zip(self._lam_layers[1:-1], self._tp_layers[1:-1], strict=True):
            hl = wl @ hl
            hl += bl
            _elu_(hl)
            ht = wt @ ht
            ht += bt
            _elu_(ht)
        lam = (float(self._lam_out[0] @ hl) + self._lam_out[1]) * self._lam_scale
        if self.tp_bins is None:
            t_p = (float(self._tp_out[0] @ ht) + self._tp_out[1]) * self._tp_scale
        else:  # the most likely grid point
            w, b = self._tp_layers[-1]
            t_p = float(np.argmax(w @ ht + b)) / (self.tp_bins - 1) * self._tp_scale
        return min(max(lam, 0.0), 1.0), min(max(t_p, 0.0), self.prediction_horizon_s)

    __call__ = predict

    def _normalised(self, obs: np.ndarray) -> np.ndarray:
        """The nets' float32 input for observations of shape (N, 20) (or (N, in_dim))."""
        x = np.asarray(obs, dtype=np.float64)
        if x.ndim != 2:
            raise ValueError(f"predict_batch takes observations of shape (N, {self.obs_dim}), got {x.shape}")
        x = ((self._net_input(x) - self._mean) * self._inv_std).astype(np.float32)
        if not np.isfinite(x).all():
            raise ValueError("observations contain NaN/inf")
        return x

    def lambda_batch(self, obs: np.ndarray) -> np.ndarray:
        """``lambda (N,)``, clipped like :meth:`predict` (MLP_theta alone)."""
        lam = _forward(self._lam_layers, self._normalised(obs)).astype(np.float64) * self._lam_scale
        return np.clip(lam, 0.0, 1.0)

    def predict_batch(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(lambda (N,), t_p (N,) s)``, clipped like :meth:`predict`, for observations of shape (N, 20)."""
        x = self._normalised(obs)
        lam = _forward(self._lam_layers, x).astype(np.float64) * self._lam_scale
        if self.tp_bins is None:
            t_p = _forward(self._tp_layers, x).astype(np.float64) * self._tp_scale
        else:
            t_p = np.argmax(_forward(self._tp_layers, x, all_outputs=True), axis=1) / (self.tp_bins - 1)
            t_p = t_p * self._tp_scale
        return np.clip(lam, 0.0, 1.0), np.clip(t_p, 0.0, self.prediction_horizon_s)

    def tp_probabilities_batch(self, obs: np.ndarray) -> np.ndarray:
        """A ``classes`` head's probabilities over its ``tp_bins`` grid points, shape (N, bins)."""
        if self.tp_bins is None:
            raise ValueError(f"{self.path}: MLP_rho is a regression, it has no class probabilities")
        logits = _forward(self._tp_layers, self._normalised(obs), all_outputs=True).astype(np.float64)
        logits -= logits.max(axis=1, keepdims=True)
        p = np.exp(logits)
        return p / p.sum(axis=1, keepdims=True)

    def __repr__(self) -> str:
        return f"NNPolicy(path={str(self.path)!r}, inputs={self.inputs!r}, T_p={self.prediction_horizon_s} s)"


def _elu_(h: np.ndarray) -> np.ndarray:
    """ELU with alpha = 1 (torch.nn.ELU's default), in place: ``max(h, 0) + expm1(min(h, 0))``."""
    neg = np.minimum(h, 0.0)
    np.expm1(neg, out=neg)
    np.maximum(h, 0.0, out=h)
    h += neg
    return h


def _forward(
    layers: list[tuple[np.ndarray, np.ndarray]], x: np.ndarray, all_outputs: bool = False
) -> np.ndarray:
    """Batched forward pass: (N, in) -> (N,) in the net's (scaled) output units, or every
    output (N, outputs) with ``all_outputs``."""
    h = x
    for w, b in layers[:-1]:
        h = h @ w.T
        h += b
        _elu_(h)
    w, b = layers[-1]
    return h @ w.T + b if all_outputs else h @ w[0] + b[0]


class NNEnsemble:
    """k distilled policies flown as one: ``(lambda, t_p)`` is the mean of their decisions
    (each clipped as :meth:`NNPolicy.predict` clips it). ``policy.pt`` of an ensemble lists its
    members (``members``): their checkpoint files relative to it (a run folder's), or the
    checkpoints themselves (:func:`embed_ensemble`: one file to ship); the interface is
    :class:`NNPolicy`'s."""

    def __init__(self, members: list[NNPolicy], path: Path) -> None:
        if not members:
            raise ValueError(f"{path}: an ensemble needs at least one member")
        kinds = {(m.inputs, m.prediction_horizon_s, m.obs_dim, m.tp_bins or 0) for m in members}
        if len(kinds) > 1:
            raise ValueError(
                f"{path}: ensemble members differ in inputs, T_p, obs_dim or t_p head: {sorted(kinds)}"
            )
        self.path = Path(path)
        self.members = members
        first = members[0]
        self.inputs, self.prediction_horizon_s = first.inputs, first.prediction_horizon_s
        self.obs_dim, self.in_dim = first.obs_dim, first.in_dim
        self.tp_bins = first.tp_bins
        self.metadata = {**first.metadata, "ensemble": len(members)}

    def predict(self, obs: np.ndarray) -> tuple[float, float]:
        """The members' mean ``(lambda, t_p)`` for one observation (classifier heads: the most
        likely grid point of their mean probabilities)."""
        if self.tp_bins is not None:
            lam, t_p = self.predict_batch(np.asarray(obs, dtype=np.float64)[None])
            return float(lam[0]), float(t_p[0])
        decisions = [m.predict(obs) for m in self.members]
        return float(np.mean([d[0] for d in decisions])), float(np.mean([d[1] for d in decisions]))

    __call__ = predict

    def predict_batch(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The members' mean ``(lambda (N,), t_p (N,))``; with classifier heads t_p is the most
        likely grid point of the members' mean probabilities (a mean of their choices would
        fly between two passing times where members pick different ones)."""
        if self.tp_bins is None:
            decisions = [m.predict_batch(obs) for m in self.members]
            return np.mean([d[0] for d in decisions], axis=0), np.mean([d[1] for d in decisions], axis=0)
        lam = np.mean([m.lambda_batch(obs) for m in self.members], axis=0)
        p = np.mean([m.tp_probabilities_batch(obs) for m in self.members], axis=0)
        t_p = np.argmax(p, axis=1) / (self.tp_bins - 1) * self.members[0]._tp_scale
        return lam, np.clip(t_p, 0.0, self.prediction_horizon_s)

    def __repr__(self) -> str:
        return f"NNEnsemble(path={str(self.path)!r}, members={len(self.members)})"


ENSEMBLE_FORMAT = "hympc-nn-ensemble"


def make_ensemble_checkpoint(member_files: list[str], metadata: dict[str, Any]) -> dict[str, Any]:
    """An ensemble's ``policy.pt``: its members' files (relative paths) and a record."""
    return {
        "format": ENSEMBLE_FORMAT,
        "format_version": CHECKPOINT_VERSION,
        "members": list(member_files),
        **metadata,
    }


def embed_ensemble(path: str | Path) -> dict[str, Any]:
    """An ensemble ``policy.pt`` with its members' checkpoints inside instead of their file
    names (what is shipped: one file); any other checkpoint as it is."""
    import torch

    head = torch.load(str(path), map_location="cpu", weights_only=True)
    if not (isinstance(head, dict) and head.get("format") == ENSEMBLE_FORMAT):
        return head
    members = [
        m
        if isinstance(m, dict)
        else torch.load(str(Path(path).parent / m), map_location="cpu", weights_only=True)
        for m in head["members"]
    ]
    return {**head, "members": members}


def load(path: str | Path) -> NNPolicy | NNEnsemble:
    """Load a distilled policy checkpoint (see :meth:`NNPolicy.from_checkpoint`), or an
    ensemble's (:class:`NNEnsemble`)."""
    import torch

    path = Path(path)
    if path.is_file() and zipfile.is_zipfile(path):
        try:
            head = torch.load(str(path), map_location="cpu", weights_only=True)
        except Exception:  # let from_checkpoint say what is wrong
            head = None
        if isinstance(head, dict) and head.get("format") == ENSEMBLE_FORMAT:
            members = [
                NNPolicy.from_dict(m, f"{path} member {i}")
                if isinstance(m, dict)
                else NNPolicy.from_checkpoint(path.parent / m)
                for i, m in enumerate(head["members"])
            ]
            return NNEnsemble(members, path)
    return NNPolicy.from_checkpoint(path)


def make_checkpoint(
    lambda_net: dict[str, Any],
    tp_net: dict[str, Any],
    *,
    arch: dict[str, Any],
    input_mean: np.ndarray,
    input_std: np.ndarray,
    inputs: str,
    obs_dim: int,
    prediction_horizon_s: float,
    metadata: dict[str, Any],
) -> dict[str, Any]:
    """The checkpoint dict: the two ``Sequential`` state dicts, ``arch`` (``in_dim``, ``hidden``,
    ``layers``, ``activation``), the input normaliser (float64), the output scales (lambda as is,
    t_p in units of ``prediction_horizon_s``) and, after these, the training record ``metadata``
    (what :attr:`NNPolicy.metadata` reads back)."""
    import torch

    return {
        "format": CHECKPOINT_FORMAT,
        "format_version": CHECKPOINT_VERSION,
        "lambda_net": lambda_net,
        "tp_net": tp_net,
        "arch": arch,
        "input_mean": torch.from_numpy(np.array(input_mean, dtype=np.float64)),
        "input_std": torch.from_numpy(np.array(input_std, dtype=np.float64)),
        "output_scale": {"lambda": 1.0, "t_p": float(prediction_horizon_s)},
        "inputs": inputs,
        "obs_dim": int(obs_dim),
        "prediction_horizon_s": float(prediction_horizon_s),
        **metadata,
    }


def save_checkpoint(checkpoint: dict[str, Any], path: Path) -> None:
    """``torch.save`` through memory (so the bytes do not depend on the file name), written atomically."""
    import torch

    buffer = io.BytesIO()
    torch.save(checkpoint, buffer)
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(buffer.getvalue())
    os.replace(tmp, path)
