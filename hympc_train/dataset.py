"""Algorithm 2's dataset, written in chunks as it is collected.

A dataset is a folder of ``chunk_<episode>.npz`` files, one per collected episode, each with
the arrays ``obs`` (n, 20) float32 (indices 0-9 are the paper's ``o_t``), ``lam``, ``t_p``
(s), ``t`` (s, time in episode), ``episode``, ``seed``, ``success`` and
``traversal_error_m`` (the episode's outcome, repeated per sample). Chunks are written to a
temporary name and renamed, so an interrupted run never leaves a half-written chunk; a resumed
run continues after the last complete chunk.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

KEYS = ("obs", "lam", "t_p", "t", "episode", "seed", "success", "traversal_error_m")
_CHUNK = re.compile(r"chunk_(\d{6,})\.npz$")


class ChunkedDataset:
    """Chunks of one dataset folder."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)

    def chunks(self) -> list[tuple[int, Path]]:
        """``(episode, path)`` of every complete chunk, by episode."""
        found = []
        for path in self.folder.iterdir():
            match = _CHUNK.match(path.name)
            if match:
                found.append((int(match.group(1)), path))
        return sorted(found)

    def counts(self) -> dict[int, int]:
        """Samples per stored episode."""
        out = {}
        for episode, path in self.chunks():
            with np.load(path) as data:
                out[episode] = int(data["lam"].shape[0])
        return out

    def append(self, episode: int, arrays: dict[str, np.ndarray]) -> Path:
        """Write one episode's samples atomically (:data:`KEYS`, and any other per-sample
        arrays given, e.g. the dagger recipe's ``label_sigma``)."""
        missing = [k for k in KEYS if k not in arrays]
        if missing:
            raise ValueError(f"chunk for episode {episode} lacks {missing}")
        final = self.folder / f"chunk_{episode:06d}.npz"
        tmp = self.folder / f".chunk_{episode:06d}.tmp.npz"
        np.savez(tmp, **arrays)
        os.replace(tmp, final)
        return final

    def load(self) -> dict[str, np.ndarray]:
        """All chunks concatenated in episode order."""
        return load_dataset(self.folder)


def load_dataset(folder: str | Path) -> dict[str, np.ndarray]:
    """Concatenate the chunks of a dataset folder (or a run folder with ``data/``)."""
    folder = Path(folder)
    if (folder / "data").is_dir():
        folder = folder / "data"
    if not folder.is_dir():
        raise FileNotFoundError(f"no dataset folder at {folder}")
    paths = [p for _, p in ChunkedDataset(folder).chunks()]
    if not paths:
        raise FileNotFoundError(f"no chunk_*.npz files in {folder}; run `hympc-train search` first")
    parts: dict[str, list[np.ndarray]] = {}
    for path in paths:
        with np.load(path) as data:
            for key in data.files:
                parts.setdefault(key, []).append(data[key])
    return {k: np.concatenate(v) for k, v in parts.items() if len(v) == len(paths)}  # in every chunk


def target_spread(data: dict[str, np.ndarray], prediction_horizon_s: float) -> dict[str, dict[str, float]]:
    """How much of each distillation target a network of ``o_t`` can learn, in the
    distillation's scaled units (``lambda`` as is, ``tp`` = ``t_p / prediction_horizon_s``).

    For each target: ``variance`` over all samples, and ``step_noise``: half the mean squared
    change between consecutive samples of one episode (von Neumann's estimate of the variance
    of what changes from one control step to the next). ``o_t`` moves little in one control
    step, so a target that is a smooth function of it changes little too; ``step_noise`` is
    then the part no network of ``o_t`` can follow, and a held-out MSE near it is at the
    targets' floor. NaN where no episode has two samples.
    """
    episode = np.asarray(data["episode"])
    same = episode[1:] == episode[:-1]
    out = {}
    for name, values in (
        ("lambda", np.asarray(data["lam"], dtype=np.float64)),
        ("tp", np.asarray(data["t_p"], dtype=np.float64) / prediction_horizon_s),
    ):
        steps = np.diff(values)[same]
        out[name] = {
            "variance": float(values.var()),
            "step_noise": float(0.5 * np.mean(steps**2)) if steps.size else float("nan"),
        }
    return out
