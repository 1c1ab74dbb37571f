"""The one experiment pipeline: cells -> episodes through the worker pool -> an episode log
as they land -> resume -> results for the experiment's own tables and plots.

Every experiment of ``hympc-train eval --experiment`` flies its episodes through :func:`fly`
(the ``levels`` experiment and the flight experiments of :mod:`hympc_train.experiments`), so
every one resumes the same way:

- a :class:`FlightCell` is one method in one setting; its ``fields`` (e.g. ``{"cell":
  "high-mpc", "value": 2.0}`` or ``{"level": 1, "cell": "random"}``) name it in the log;
- every episode is appended to ``<name>_episodes.jsonl`` as it lands, one JSON object per
  line (the cell's fields, then :meth:`~hympc_train.rollout.EpisodeResult.summary`), flushed;
- with ``resume`` an episode already in the log (same fields, episode and seed) is read back
  instead of flown; a torn last line (a kill mid-write) is skipped and flown again. The same
  seed gives the same episode, so the split into sessions changes no number;
- episode 0's trace of a cell that asks for it is saved in ``traces/<trace_name>.npz`` as it
  lands; a logged episode 0 without its trace is flown again;
- ``<name>_sessions.json`` lists the wall time and methods of every session of the run.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from hympc_train import jsonio
from hympc_train.parallel import EpisodeJob, run_tasks
from hympc_train.rollout import EpisodeResult

LogKey = tuple[tuple[tuple[str, Any], ...], int, int]
"""A logged episode: (its cell's fields as items, episode, seed)."""


@dataclass(frozen=True)
class FlightCell:
    """One method flown in one setting: its log fields, its episode job and its seeds."""

    fields: dict[str, Any]
    """What names the cell in the episode log, in log order (JSON scalars)."""
    job: EpisodeJob
    seeds: tuple[tuple[int, int], ...]
    """``(episode, seed)`` pairs, in the order they are flown and returned."""
    trace_name: str | None = None
    """Save episode 0's trace as ``traces/<trace_name>.npz`` (None: keep it in memory only)."""

    def key(self, episode: int, seed: int) -> LogKey:
        return tuple(self.fields.items()), int(episode), int(seed)


@dataclass(frozen=True)
class Pool:
    """Where episodes fly (:func:`hympc_train.parallel.run_tasks`)."""

    workers: int = 1
    backend: str = "local"
    address: str | None = None


def slug(text: str) -> str:
    """``text`` as a file-name part: letters, digits, ``.`` and ``-`` kept, the rest ``_``."""
    return "".join(c if c.isalnum() or c in ".-" else "_" for c in text)


@dataclass
class EpisodeLog:
    """``<name>_episodes.jsonl`` of a run folder: what has been flown, appended as it lands."""

    path: Path
    fields: tuple[str, ...]
    """The fields that name a cell (read back from every logged line)."""
    done: dict[LogKey, EpisodeResult] = field(default_factory=dict)

    @classmethod
    def of(cls, run_dir: Path, name: str, fields: tuple[str, ...], resume: bool) -> EpisodeLog:
        """The log of experiment ``name`` in ``run_dir``; with ``resume`` what it holds is read."""
        log = cls(run_dir / f"{name}_episodes.jsonl", tuple(fields))
        if resume:
            log.done = log.read()
        return log

    def read(self) -> dict[LogKey, EpisodeResult]:
        """The logged episodes (a torn or foreign line is skipped)."""
        done: dict[LogKey, EpisodeResult] = {}
        if not self.path.is_file():
            return done
        for line in self.path.read_text().splitlines():
            try:
                row = json.loads(line)
                key = tuple((k, row[k]) for k in self.fields)
                result = EpisodeResult.from_summary(row)
            except (json.JSONDecodeError, KeyError, TypeError, ValueError):
                continue
            done[(key, result.episode, result.seed)] = result
        return done

    @contextmanager
    def writer(self, resume: bool) -> Iterator[IO[str]]:
        """The log open for appending (resume) or new; after a torn last line a newline first."""
        torn = resume and self.path.is_file() and self.path.stat().st_size > 0
        torn = torn and not self.path.read_bytes().endswith(b"\n")
        with self.path.open("a" if resume else "w") as f:
            if torn:
                f.write("\n")
            yield f


def fly(
    cells: list[FlightCell],
    log: EpisodeLog,
    out: IO[str],
    pool: Pool,
    bar: Any,
    title: str,
    traces: Path | None = None,
) -> list[list[EpisodeResult]]:
    """Fly every cell's episodes not in ``log.done``, appending each to ``out`` as it lands;
    return each cell's results in its seed order. ``traces``: the folder of the cells'
    saved episode-0 traces (``trace_name``)."""
    results: list[dict[int, EpisodeResult]] = [{} for _ in cells]
    tasks, owner = [], []
    for i, cell in enumerate(cells):
        for k, seed in cell.seeds:
            old = log.done.get(cell.key(k, seed))
            if old is not None and k == 0 and cell.trace_name is not None and traces is not None:
                old = _with_saved_trace(old, traces / f"{cell.trace_name}.npz")
            if old is not None:
                results[i][k] = old
            else:
                tasks.append((cell.job, k, seed))
                owner.append(i)
    task = bar.add_task(f"{title} ({len(cells)} cells)", total=len(tasks))
    start = time.perf_counter()
    for n, result in enumerate(run_tasks(tasks, pool.workers, pool.backend, pool.address)):
        cell = cells[owner[n]]
        key = cell.key(result.episode, result.seed)
        if key not in log.done:
            out.write(jsonio.dumps({**cell.fields, **result.summary()}) + "\n")
            out.flush()
            log.done[key] = result
        if cell.trace_name is not None and traces is not None and result.episode == 0 and result.trace:
            traces.mkdir(exist_ok=True)
            np.savez_compressed(traces / f"{cell.trace_name}.npz", **result.trace)
        results[owner[n]][result.episode] = result
        bar.update(task, completed=n + 1)
    bar.update(task, description=f"{title}: {time.perf_counter() - start:.0f} s")
    return [[r[k] for k, _ in cell.seeds] for cell, r in zip(cells, results, strict=True)]


def _with_saved_trace(result: EpisodeResult, path: Path) -> EpisodeResult | None:
    """``result`` with its saved trace, or None (fly it again) without one."""
    if not path.is_file():
        return None
    with np.load(path) as data:
        return dataclasses.replace(result, trace={k: data[k] for k in data.files})


def record_session(run_dir: Path, name: str, methods: list[str], wall_s: float, resume: bool) -> Path:
    """Append this session's wall time and methods to ``<name>_sessions.json`` (new unless
    ``resume``)."""
    path = run_dir / f"{name}_sessions.json"
    sessions = json.loads(path.read_text()) if resume and path.is_file() else []
    sessions.append({"methods": list(methods), "wall_s": wall_s})
    path.write_text(jsonio.dumps(sessions, indent=2))
    return path


__all__ = ["EpisodeLog", "FlightCell", "Pool", "fly", "record_session", "slug"]
