"""Episodes over local worker processes, results in episode order.

``workers=1`` flies in this process; ``workers=K`` uses K spawned processes, each building
its env (``gym.make("hympc_env:...")``) and policy once. Results come back in the order the
episodes were given, so a run is identical for any number of workers.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym

from hympc_train.policies import PolicySpec, make_policy
from hympc_train.rollout import EpisodeResult, run_episode


@dataclass(frozen=True)
class EpisodeJob:
    """Everything a worker needs to fly episodes: env id and kwargs, policy, what to record."""

    env_id: str
    env_kwargs: dict[str, Any]
    policy: PolicySpec
    record_samples: bool = False
    record_trace: bool = False
    reset_options: dict[str, Any] = field(default_factory=dict)
    """Passed to ``env.reset(seed=..., options=...)`` (e.g. ``axial_distance_m``)."""
    extra: dict[str, Any] = field(default_factory=dict)


_WORKER: dict[str, Any] = {}


def _setup(job: EpisodeJob) -> None:
    if _WORKER.get("job") != job:
        if "env" in _WORKER:
            _WORKER["env"].close()
        _WORKER["env"] = gym.make(job.env_id, **job.env_kwargs)
        _WORKER["policy"] = make_policy(job.policy)
        _WORKER["job"] = job


def _fly(job: EpisodeJob, episode: int, seed: int) -> EpisodeResult:
    _setup(job)
    return run_episode(
        _WORKER["env"],
        _WORKER["policy"],
        episode,
        seed,
        job.record_samples,
        job.record_trace,
        reset_options=job.reset_options or None,
    )


def _single_threaded(job: EpisodeJob) -> EpisodeJob:
    if job.env_kwargs.get("mpc_threads") is None:  # one thread per process
        return EpisodeJob(**{**job.__dict__, "env_kwargs": {**job.env_kwargs, "mpc_threads": 1}})
    return job


def run_episodes(
    job: EpisodeJob, episodes: Iterable[tuple[int, int]], workers: int = 1
) -> Iterator[EpisodeResult]:
    """Yield the results of ``(episode, seed)`` pairs of one job in the given order."""
    return run_tasks(((job, episode, seed) for episode, seed in episodes), workers)


def run_tasks(tasks: Iterable[tuple[EpisodeJob, int, int]], workers: int = 1) -> Iterator[EpisodeResult]:
    """Yield the results of ``(job, episode, seed)`` tasks in the given order.

    Tasks of different jobs (e.g. the cells of an experiment) share one pool; a worker
    rebuilds its env and policy when the job changes, so keep tasks of one job together.
    """
    if workers <= 1:
        for job, episode, seed in tasks:
            yield _fly(job, episode, seed)
        return
    ctx = mp.get_context("spawn")
    pending: list[Future] = []
    source = iter(tasks)
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        try:
            for job, episode, seed in source:
                pending.append(pool.submit(_fly, _single_threaded(job), episode, seed))
                if len(pending) >= 2 * workers:
                    break
            while pending:
                result = pending.pop(0).result()
                nxt = next(source, None)
                if nxt is not None:
                    pending.append(pool.submit(_fly, _single_threaded(nxt[0]), nxt[1], nxt[2]))
                yield result
        finally:
            for fut in pending:
                fut.cancel()
