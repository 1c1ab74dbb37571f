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
_CHUNK = re.compile(r"chunk_(\d{6})\.npz$")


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
        """Write one episode's samples atomically."""
        missing = [k for k in KEYS if k not in arrays]
        if missing:
            raise ValueError(f"chunk for episode {episode} lacks {missing}")
        final = self.folder / f"chunk_{episode:06d}.npz"
        tmp = self.folder / f".chunk_{episode:06d}.tmp.npz"
        np.savez(tmp, **{k: arrays[k] for k in KEYS})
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
    parts: dict[str, list[np.ndarray]] = {k: [] for k in KEYS}
    for path in paths:
        with np.load(path) as data:
            for key in KEYS:
                parts[key].append(data[key])
    return {k: np.concatenate(v) for k, v in parts.items()}
