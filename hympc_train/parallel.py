"""Episodes over worker processes or Ray actors, results in task order.

Two backends fly the same ``(job, episode, seed)`` tasks:

- ``local`` (the default): ``workers=1`` flies in this process; ``workers=K`` uses K spawned
  processes (a ``multiprocessing`` spawn ``Pool``; a worker that dies is an error, not a hang).
- ``ray``: K Ray actors (K = ``workers``, at least one) in a ``ray.util.ActorPool``, on a local
  Ray instance started here (``address=None``: ``num_cpus=K``, no dashboard) or on a running
  cluster (``"auto"``, ``"host:6379"`` or ``"ray://host:10001"``). ``pip install 'hympc[ray]'``.
  An initialised Ray is reused and left running for the next call; the actors are killed when
  the results are consumed (or the iterator is closed). Each actor takes one CPU, or an equal
  share of a cluster with fewer CPUs than actors. The actors of a cluster get Ray's runtime
  environment ``env_vars={"PYTHONPATH": ...}`` with this checkout (unless hympc is installed)
  and this process's ``PYTHONPATH`` in front of the cluster's own, so the cluster needs hympc
  installed or this checkout at the same path (same host or a shared file system).

  Every actor reports a digest of the hympc sources it imports (``hympc_env`` and
  ``hympc_train``, all ``.py`` files); one that differs from this process's is an error rather
  than silently different code. Ray puts the driver's current folder first on the actors'
  ``sys.path``, so run from a folder that holds no other hympc checkout.

  Debug hook: each result of the Ray backend is logged at ``DEBUG`` level on the
  ``hympc_train.parallel`` logger with the id of the Ray node whose actor flew it (the record's
  ``ray_node_id`` attribute; the tests check with it that episodes spread over a cluster).

Every worker process or actor builds its env (``gym.make("hympc_env:...")``) and policy once
per job and flies with ``mpc_threads=1``. At most ``2 * K`` tasks are in flight (submitted and
not yet yielded), and the results are yielded strictly in the order the tasks were given;
closing the iterator early (e.g. the budget is reached) or an error stops the workers at once.
An episode's result depends only on its ``(job, episode, seed)`` (see
:mod:`hympc_train.rollout`), so a run gives identical results for either backend and any
number of workers.
"""

from __future__ import annotations

import dataclasses
import hashlib
import logging
import multiprocessing as mp
import os
import socket
from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from multiprocessing.pool import AsyncResult
from pathlib import Path
from typing import Any

import gymnasium as gym

from hympc_env.kernel_cache import ensure_compiled
from hympc_train.policies import PolicySpec, make_policy
from hympc_train.rollout import EpisodeResult, run_episode

_LOG = logging.getLogger(__name__)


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
        return dataclasses.replace(job, env_kwargs={**job.env_kwargs, "mpc_threads": 1})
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
    ensure_compiled()  # once here, so that the workers load the kernels, not compile them each
    before = {process.pid for process in mp.active_children()}
    pool = mp.get_context("spawn").Pool(workers)
    processes = {process.pid for process in mp.active_children()} - before  # the pool's workers

    def result_of(pending: AsyncResult) -> EpisodeResult:
        # A pool replaces a worker that died and never answers for its task: fail instead of waiting.
        while not pending.ready():
            pending.wait(1.0)
            if not pending.ready() and not processes <= {p.pid for p in mp.active_children()}:
                raise RuntimeError("a worker process died (killed, out of memory or crashed)")
        return pending.get()

    pending: deque[AsyncResult] = deque()  # in task order
    finished = False
    try:
        for job, episode, seed in tasks:
            pending.append(pool.apply_async(_fly, (_single_threaded(job), episode, seed)))
            if len(pending) >= 2 * workers:
                yield result_of(pending.popleft())
        while pending:
            yield result_of(pending.popleft())
        finished = True
    finally:
        if finished:
            pool.close()  # idle workers exit
        else:  # the caller stopped early or a task failed: do not wait for episodes nobody reads
            pool.terminate()
        pool.join()


# --- Ray -----------------------------------------------------------------------------------------------
def _import_ray():
    try:
        import ray
    except ImportError:
        raise ImportError(RAY_MISSING) from None
    return ray


def _package_dirs() -> list[Path]:
    """The folders this process imports ``hympc_env`` and ``hympc_train`` from."""
    import hympc_env
    import hympc_train

    return [Path(os.path.realpath(pkg.__file__)).parent for pkg in (hympc_env, hympc_train)]


def _code() -> tuple[str, str, list[str]]:
    """Host, digest of the hympc sources (every ``.py`` file) and their folders, in this process."""
    folders = _package_dirs()
    digest = hashlib.sha256()
    for folder in folders:
        for file in sorted(folder.rglob("*.py")):
            digest.update(file.relative_to(folder.parent).as_posix().encode() + b"\0")
            digest.update(file.read_bytes() + b"\0")
    return socket.gethostname(), digest.hexdigest(), [str(folder) for folder in folders]


class _EpisodeActor:
    """A Ray actor flying tasks like a worker process (its own env and policy cache)."""

    def __init__(self) -> None:
        import ray

        self.node_id = ray.get_runtime_context().get_node_id()

    def code(self) -> tuple[str, str, list[str]]:
        return _code()

    def fly(self, index: int, job: EpisodeJob, episode: int, seed: int) -> tuple[int, str, EpisodeResult]:
        return index, self.node_id, _fly(job, episode, seed)


def _actor_runtime_env(address: str | None) -> dict[str, Any] | None:
    """The actors' environment: a local Ray instance started by this process inherits its
    environment (``PYTHONPATH`` included), a running cluster does not, so its actors get this
    checkout and this process's ``PYTHONPATH`` in front of the cluster's own."""
    if address is None:
        return None
    parts = []
    for folder in _package_dirs():
        root = str(folder.parent)
        if folder.parent.name not in ("site-packages", "dist-packages") and root not in parts:
            parts.append(root)
    parts += [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p and p not in parts]
    if not parts:
        return None
    return {"env_vars": {"PYTHONPATH": os.pathsep.join([*parts, "${PYTHONPATH}"])}}


def _check_actors(ray: Any, actors: list[Any]) -> None:
    """Fail clearly if an actor imports other hympc sources than this process."""
    host, digest, folders = _code()
    hint = (
        "Ray puts the driver's current folder first on the actors' sys.path, so run from a folder "
        "that holds no other hympc checkout; a cluster needs this hympc installed or this checkout "
        f"at {Path(folders[0]).parent}"
    )
    try:
        reports = ray.get([actor.code.remote() for actor in actors])
    except ray.exceptions.RayActorError as exc:  # e.g. another hympc without this actor class
        raise RuntimeError(f"Ray actors could not start; if they import another hympc: {hint}") from exc
    for actor_host, actor_digest, actor_folders in reports:
        if actor_digest != digest:
            raise RuntimeError(
                f"Ray actors on {actor_host} import other hympc code ({', '.join(actor_folders)}) than "
                f"this process on {host} ({', '.join(folders)}): {hint}"
            )


def _run_ray(
    tasks: Iterable[tuple[EpisodeJob, int, int]], workers: int, address: str | None
) -> Iterator[EpisodeResult]:
    ray = _import_ray()
    from ray.util import ActorPool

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
    actor_cls = ray.remote(_EpisodeActor).options(**options)
    actors = [actor_cls.remote() for _ in range(workers)]
    try:
        _check_actors(ray, actors)
        pool = ActorPool(actors)
        source = enumerate(tasks)
        done: dict[int, tuple[str, EpisodeResult]] = {}  # finished ahead of the next to yield
        submitted = next_index = 0

        def submit() -> bool:
            nonlocal submitted
            task = next(source, None)
            if task is None:
                return False
            index, (job, episode, seed) = task
            pool.submit(lambda actor, t: actor.fly.remote(*t), (index, _single_threaded(job), episode, seed))
            submitted += 1
            return True

        while submitted < 2 * workers and submit():
            pass
        while next_index < submitted:
            # Free actors as soon as they finish (unordered), yield in task order.
            while next_index not in done:
                index, node_id, result = pool.get_next_unordered()
                done[index] = (node_id, result)
            node_id, result = done.pop(next_index)
            next_index += 1
            submit()
            _LOG.debug(
                "episode %d (seed %d) flown on Ray node %s",
                result.episode,
                result.seed,
                node_id,
                extra={"ray_node_id": node_id},
            )
            yield result
    finally:
        for actor in actors:
            ray.kill(actor)
