"""Episodes over worker processes or Ray actors, results in task order.

Two backends fly the same ``(job, episode, seed)`` tasks:

- ``local`` (the default): ``workers=1`` flies in this process; ``workers=K`` uses K spawned
  processes (``ProcessPoolExecutor``).
- ``ray``: K Ray actors (K = ``workers``, at least one), on a local Ray instance started here
  (``address=None``: ``num_cpus=K``, no dashboard) or on a running cluster (``"auto"``, or
  ``"ray://host:10001"``; the cluster needs hympc installed, or this checkout on the
  ``PYTHONPATH`` its actors are given). ``pip install 'hympc[ray]'``. An initialised Ray is
  reused and left running for the next call; the actors are killed when the results are
  consumed (or the iterator is closed). Each actor takes one CPU, or an equal share of a
  cluster with fewer CPUs than actors. Actors on this host import the same hympc checkout as
  this process (Ray's current-folder entry on ``sys.path`` is overridden), and a mismatch is
  an error rather than silently different code.

Every worker process or actor builds its env (``gym.make("hympc_env:...")``) and policy once
per job and flies with ``mpc_threads=1``. At most ``2 * K`` tasks are in flight, and the
results are yielded strictly in the order the tasks were given. An episode's result depends
only on its ``(job, episode, seed)`` (see :mod:`hympc_train.rollout`), so a run gives identical
results for either backend and any number of workers.
"""

from __future__ import annotations

import itertools
import logging
import multiprocessing as mp
import os
import socket
from collections import deque
from collections.abc import Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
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


BACKENDS = ("local", "ray")
RAY_MISSING = "the ray backend needs the optional extra: pip install 'hympc[ray]'"


def check_backend(backend: str) -> None:
    """Raise ``ValueError`` for an unknown backend, ``ImportError`` if ``ray`` is not installed."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    if backend == "ray":
        _import_ray()


def run_episodes(
    job: EpisodeJob,
    episodes: Iterable[tuple[int, int]],
    workers: int = 1,
    backend: str = "local",
    address: str | None = None,
) -> Iterator[EpisodeResult]:
    """Yield the results of ``(episode, seed)`` pairs of one job in the given order."""
    return run_tasks(((job, episode, seed) for episode, seed in episodes), workers, backend, address)


def run_tasks(
    tasks: Iterable[tuple[EpisodeJob, int, int]],
    workers: int = 1,
    backend: str = "local",
    address: str | None = None,
) -> Iterator[EpisodeResult]:
    """Yield the results of ``(job, episode, seed)`` tasks in the given order.

    Tasks of different jobs (e.g. the cells of an experiment) share one pool; a worker
    rebuilds its env and policy when the job changes, so keep tasks of one job together.
    ``backend`` is ``"local"`` (processes) or ``"ray"`` (``workers`` actors; ``address``: None
    starts a local Ray instance, ``"auto"`` joins the running cluster, or ``"ray://host:10001"``).
    The backend is checked here, before any task is flown.
    """
    check_backend(backend)
    if backend == "ray":
        return _run_ray(tasks, max(1, workers), address)
    return _run_local(tasks, workers)


def _run_local(tasks: Iterable[tuple[EpisodeJob, int, int]], workers: int) -> Iterator[EpisodeResult]:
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
            unfinished = [fut for fut in pending if not fut.done()]
            for fut in pending:
                fut.cancel()
            if unfinished:  # the caller stopped early (e.g. the budget is reached): do not
                # wait for episodes nobody will read; stop the workers now
                for process in list(getattr(pool, "_processes", {}).values()):
                    process.terminate()


# --- Ray -----------------------------------------------------------------------------------------------
def _import_ray():
    try:
        import ray
    except ImportError:
        raise ImportError(RAY_MISSING) from None
    return ray


def _where() -> tuple[str, str, str]:
    """Host and the files ``hympc_train`` and ``hympc_env`` are imported from, in this process."""
    import hympc_env
    import hympc_train

    return (
        socket.gethostname(),
        os.path.realpath(hympc_train.__file__),
        os.path.realpath(hympc_env.__file__),
    )


def _package_roots() -> list[str]:
    """Folders this process imports ``hympc_train`` and ``hympc_env`` from, unless installed."""
    roots = []
    for file in _where()[1:]:
        root = str(Path(file).parents[1])
        if Path(root).name not in ("site-packages", "dist-packages") and root not in roots:
            roots.append(root)
    return roots


def _actor_class(ray: Any) -> Any:
    """The Ray actor class, flying tasks like a worker process (its own env and policy cache).

    Defined here, so it is pickled by value: an actor first puts this process's hympc
    checkout in front of its ``sys.path`` (Ray puts the current folder first, which may hold
    another checkout), and only then imports hympc, as a spawned process does.
    """

    class EpisodeActor:
        def __init__(self, host: str, roots: list[str]) -> None:
            import socket
            import sys

            if socket.gethostname() == host:
                for root in reversed(roots):
                    if root in sys.path:
                        sys.path.remove(root)
                    sys.path.insert(0, root)

        def fly(self, job: EpisodeJob, episode: int, seed: int) -> EpisodeResult:
            from hympc_train.parallel import _fly

            return _fly(job, episode, seed)

        def where(self) -> tuple[str, str, str]:
            from hympc_train.parallel import _where

            return _where()

    return ray.remote(EpisodeActor)


def _actor_runtime_env(address: str | None) -> dict[str, Any] | None:
    """The actors' environment: a local Ray instance started by this process inherits its
    environment (``PYTHONPATH`` included), a running cluster does not, so its actors get this
    checkout and this process's ``PYTHONPATH`` in front of the cluster's own."""
    if address is None:
        return None
    parts = _package_roots()
    parts += [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p and p not in parts]
    if not parts:
        return None
    return {"env_vars": {"PYTHONPATH": os.pathsep.join([*parts, "${PYTHONPATH}"])}}


def _check_actors(ray: Any, actors: list[Any]) -> None:
    """Fail clearly if an actor on this host imports another hympc checkout than this process."""
    here = _where()
    for host, *files in ray.get([actor.where.remote() for actor in actors]):
        if host == here[0] and files != list(here[1:]):
            raise RuntimeError(
                f"Ray actors import {files[0]}, this process {here[1]}: put the same checkout first "
                f"on PYTHONPATH (e.g. PYTHONPATH={Path(here[1]).parents[1]}) and run from a folder "
                "that holds no other hympc checkout"
            )


def _run_ray(
    tasks: Iterable[tuple[EpisodeJob, int, int]], workers: int, address: str | None
) -> Iterator[EpisodeResult]:
    ray = _import_ray()
    if not ray.is_initialized():
        kwargs: dict[str, Any] = {"address": address, "ignore_reinit_error": True}
        kwargs["logging_level"] = logging.WARNING
        if address is None:  # "local": a new instance, even if RAY_ADDRESS or `ray start` say otherwise
            kwargs.update(address="local", num_cpus=workers, include_dashboard=False, log_to_driver=False)
        ray.init(**kwargs)
    # One CPU per actor, or an equal share of a smaller cluster (actors never wait for CPUs).
    cpus = min(1.0, float(ray.cluster_resources().get("CPU", workers)) / workers)
    options: dict[str, Any] = {"num_cpus": cpus}
    runtime_env = _actor_runtime_env(address)
    if runtime_env is not None:
        options["runtime_env"] = runtime_env
    actor_cls = _actor_class(ray)
    here = (socket.gethostname(), _package_roots())
    actors = [actor_cls.options(**options).remote(*here) for _ in range(workers)]
    try:
        _check_actors(ray, actors)
        pending: deque = deque()
        source = iter(tasks)
        counter = itertools.count()

        def submit(task: tuple[EpisodeJob, int, int]) -> None:
            job, episode, seed = task
            actor = actors[next(counter) % workers]  # round-robin; each actor runs its calls in order
            pending.append(actor.fly.remote(_single_threaded(job), episode, seed))

        for task in itertools.islice(source, 2 * workers):
            submit(task)
        while pending:
            result = ray.get(pending.popleft())
            nxt = next(source, None)
            if nxt is not None:
                submit(nxt)
            yield result
    finally:
        for actor in actors:
            ray.kill(actor)
