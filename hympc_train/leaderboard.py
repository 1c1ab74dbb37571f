"""The levels leaderboard end to end (SPEC section 11), restartable: ``hympc-train leaderboard``.

What it runs, per level of :attr:`Plan.levels`:

* ``runs_hympc`` hyMPC runs: Algorithm 1's search of ``budget`` samples, its distillation,
  then its validation curve (``hympc-train curve``: networks distilled from the first
  ``budget i / curve_points`` samples, each flown on ``eval_episodes`` validation episodes);
* for each method of ``distilled`` (:data:`hympc_train.registry.DISTILLED`: ``hympc-ts``, the
  teacher-student networks; ``hympc-ens``), a step after each hyMPC run's distillation that
  distils its search again with the method's settings, flown as ``<method>@<run>``;
* ``runs_ppo`` PPO runs of ``ppo_steps`` and ``runs_sac`` SAC runs of ``sac_steps`` steps on one
  native vector env of ``envs``, with a validation evaluation every ``eval_freq`` steps (the
  learning curves; ``bench.eval_seed``'s validation seeds).

Run ``k`` of a method is trained with ``seed = k``. Each run is one job, and the jobs go to
``workers`` workers of the local process pool or of Ray (``backend="ray"``, one job per actor:
a cluster trains them side by side). A job runs ``hympc-train`` commands as child processes,
each on ``threads`` cores (``NUMBA_NUM_THREADS``; one BLAS, OpenMP and torch thread): on the 2
cores here, 2 jobs of 1 thread keep both cores busy where one job of 2 threads leaves one idle
through SB3's updates and the gate predictor's roll-outs (``benchmarks/side_by_side.py``:
1.61x). A job's output goes to ``<state>.logs/<key>.log``. On a Ray cluster every node runs
its jobs in the driver's folder with the driver's hympc (``PYTHONPATH``), so the nodes need
this checkout and ``runs/`` at the same paths (a shared file system), as the episode actors of
:mod:`hympc_train.parallel` do.

Then, in this process: every run flown on validation seeds (``eval.seed = 300000``) by the levels
experiment, the run of each level and method to ship chosen on them (:mod:`run_selection`,
``selected``), and the board: the levels experiment on the evaluation seeds with every run as
``<method>@<run>``, aggregated over runs and levels into ``board`` (``<state>_board/``:
``levels.md`` with every method's and run's row, ``levels_aggregate.md``, ``levels_verdicts.md``
and their plots). With ``fixed_boards`` (levels runs that already flew the fixed methods on the
same evaluation seeds with the same code) the board flies only hyMPC-Gaussian and the trained
runs and ``board`` merges them with the fixed boards' rows.

:func:`extend` starts a new state from a finished one: its plan with new options on top (e.g.
``distilled``), its training runs, and its board and validation flights as ``fixed_boards`` and
``fixed_validation``; a trained run or a fixed method with a row on a fixed board is not flown
again, so only what the options add is trained and flown (``hympc-train leaderboard --extend``).

Restartable: every step's run folder is appended to the state file (``<key> <folder>`` lines)
as soon as its command prints it. On a restart a complete step (its output file exists; a
levels evaluation's ``levels_summary.json``, written last) is skipped, an interrupted search,
SB3 run or levels evaluation continues with its own ``--resume`` (the result is that of an
uninterrupted run), an interrupted distillation (seconds) starts again, an interrupted curve
flies its missing points. The plan is saved next to the state file on the first start; a
restart takes it from there, and a different plan is an error (``fresh`` starts again from
nothing). How the jobs run (``workers``, ``threads``, ``backend``) may change between
restarts: the results do not depend on it.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hympc_train.config import BenchConfig
from hympc_train.levels_aggregate import FIXED

RUN_FOLDER = "run folder: "
QUIET = ("--set", "run.progress=false")
"""A job's commands write to a log file: no progress bars."""
PROGRAM_ENV = "HYMPC_LEADERBOARD_PROGRAM"
"""An environment variable naming another program to run the steps' commands with (the tests'
fake ``hympc-train``; space-separated words). Unset: ``python -m hympc_train``."""
VALIDATION_SEED = BenchConfig().eval_seed
"""``eval.seed`` of the validation flights: bench's ``eval_seed`` (300000, the calibration
seeds), the seeds of the SB3 runs' and the curves' validation evaluations."""


@dataclass(frozen=True)
class Plan:
    """What the leaderboard trains and flies (saved as ``<state>.plan.json``)."""

    levels: tuple[int, ...] = (1, 2, 3, 4)
    budget: int = 3000
    """Algorithm-1 samples per search (the paper's)."""
    runs_hympc: int = 3
    runs_ppo: int = 5
    runs_sac: int = 3
    ppo_steps: int = 1_000_000
    sac_steps: int = 500_000
    """SAC's budget: about a PPO run's wall time (``hympc_train/hyperparams/sac.yml``)."""
    envs: int = 64
    """Envs of the native vector env of every SB3 run."""
    eval_freq: int = 100_000
    eval_episodes: int = 10
    """Episodes of each validation evaluation during SB3 training and of each point of a
    hyMPC run's validation curve."""
    curve_points: int = 6
    """Points of each hyMPC run's validation curve (``hympc-train curve``; 0: none)."""
    val_episodes: int = 20
    """Validation episodes per run that choose the run to ship."""
    episodes: int = 100
    """Evaluation episodes per level and method on the board."""
    train_episodes: int = 20
    """Training-seed episodes per constant (the best constant)."""
    gaussian_episodes: int = 20
    """Evaluation episodes of hyMPC-Gaussian per level (0: not flown)."""
    fixed_boards: tuple[str, ...] = ()
    """Levels runs with the fixed methods on the same evaluation seeds (see the module)."""
    distilled: tuple[str, ...] = ()
    """Distilled methods beside ``hympc-nn`` (:data:`hympc_train.registry.DISTILLED`): each hyMPC
    run's search distilled again with the method's settings, flown as ``<method>@<run>``."""
    fixed_validation: tuple[str, ...] = ()
    """Levels runs that flew trained runs of this plan on the validation seeds (the ones a
    fixed board holds): the choice of the run to ship reads them beside this plan's validation."""

    def __post_init__(self) -> None:
        for name in ("budget", "ppo_steps", "sac_steps", "envs", "eval_episodes", "val_episodes", "episodes"):
            if getattr(self, name) < 1:
                raise ValueError(f"leaderboard: {name} must be at least 1, got {getattr(self, name)}")
        for name in ("runs_hympc", "runs_ppo", "runs_sac", "eval_freq", "curve_points"):
            if getattr(self, name) < 0:
                raise ValueError(f"leaderboard: {name} must be at least 0, got {getattr(self, name)}")
        if not self.levels or any(n not in (1, 2, 3, 4) for n in self.levels):
            raise ValueError(f"leaderboard: levels must be among 1-4, got {list(self.levels)}")
        for kind, boards in (("fixed board", self.fixed_boards), ("fixed validation", self.fixed_validation)):
            for board in boards:
                if not (Path(board) / "levels.csv").is_file():
                    raise FileNotFoundError(f"leaderboard: {kind} {board}: no levels.csv (not a levels run)")
        from hympc_train.registry import DISTILLED

        for name in self.distilled:
            DISTILLED.get(name)  # (a ValueError naming the choices)

    def to_json(self) -> dict[str, Any]:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(self).items()}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Plan:
        unknown = set(data) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise ValueError(f"leaderboard plan: unknown keys {sorted(unknown)}")
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in data.items()})


# --- the state file ----------------------------------------------------------------------------------


class State:
    """``<key> <run folder>`` lines, appended as steps print their folders (the last line of a
    key wins); safe to append from several processes (one short ``O_APPEND`` write each)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)

    def get(self, key: str) -> str | None:
        if not self.path.is_file():
            return None
        found = None
        for line in self.path.read_text().splitlines():
            name, _, value = line.partition(" ")
            if name == key and value:
                found = value
        return found

    def put(self, key: str, value: str) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("a") as f:
            f.write(f"{key} {value}\n")


# --- steps and jobs ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Step:
    """One ``hympc-train`` command; ``done``: the file in its run folder that says it is
    complete; ``resume``: the command that continues it (the folder appended), empty: start
    again. ``{key}`` in ``argv`` is the run folder of the earlier step ``key``."""

    key: str
    done: str
    argv: tuple[str, ...]
    resume: tuple[str, ...] = ()


@dataclass(frozen=True)
class Job:
    """Steps run one after the other in one worker (a search and its distillation)."""

    key: str
    steps: tuple[Step, ...]


DONE_EVAL = "levels_summary.json"
"""The file that says a levels evaluation is complete: ``eval`` writes it after every table
and plot (``levels.md`` comes before the aggregate and its plots, so an eval that failed in
them left a ``levels.md`` that a restart took for a complete board; the leaderboard's dry run
of 2026-12-18)."""


def _level_config(n: int) -> str:
    return f"levels/level{n}"


def jobs(plan: Plan, threads: int) -> list[Job]:
    """The training jobs, level by level: the hyMPC runs (search, distillation, validation
    curve), then PPO's, then SAC's."""
    out = []
    w = str(max(1, threads))
    for n in plan.levels:
        cfg = _level_config(n)
        for r in range(plan.runs_hympc):
            search = Step(
                f"search{n}_{r}",
                "search_summary.json",
                (
                    "search",
                    "--config",
                    cfg,
                    "--workers",
                    w,
                    "--budget",
                    str(plan.budget),
                    "--set",
                    f"seed={r}",
                    *QUIET,
                ),
                ("search", "--workers", w, "--resume"),
            )
            distill = Step(
                f"distill{n}_{r}",
                "policy.pt",
                (
                    "distill",
                    "--data",
                    f"{{search{n}_{r}}}",
                    "--config",
                    cfg,
                    "--set",
                    f"seed={r}",
                    *QUIET,
                ),
            )
            curve = Step(
                f"curve{n}_{r}",
                "curve_summary.json",
                (
                    "curve",
                    "--distill",
                    f"{{distill{n}_{r}}}",
                    "--points",
                    str(plan.curve_points),
                    "--workers",
                    w,
                    "--set",
                    f"bench.eval_episodes={plan.eval_episodes}",
                    *QUIET,
                ),
            )  # (no resume command: the same command continues in the distillation's folder)
            steps = (search, distill, curve) if plan.curve_points > 0 else (search, distill)
            out.append(Job(f"hympc{n}_{r}", steps + distilled_steps(plan, n, r)))
        for algo, runs, steps in (
            ("ppo", plan.runs_ppo, plan.ppo_steps),
            ("sac", plan.runs_sac, plan.sac_steps),
        ):
            for r in range(runs):
                argv = ("bench", "--agent", algo, "--timesteps", str(steps), "--n-envs", str(plan.envs))
                argv += (
                    "--config",
                    cfg,
                    "--workers",
                    w,
                    "--episodes",
                    "20",
                    "--eval-freq",
                    str(plan.eval_freq),
                )
                argv += ("--set", f"bench.eval_episodes={plan.eval_episodes}", "--set", f"seed={r}", *QUIET)
                out.append(
                    Job(
                        f"{algo}{n}_{r}",
                        (Step(f"{algo}{n}_{r}", "bench_summary.json", argv, ("bench", "--resume")),),
                    )
                )
    return out


def distilled_steps(plan: Plan, n: int, r: int) -> tuple[Step, ...]:
    """Level ``n`` run ``r``'s distilled methods (:attr:`Plan.distilled`): each distils the
    run's search with its settings; an interrupted one continues (``distill --resume``)."""
    from hympc_train.registry import DISTILLED

    out = []
    for name in plan.distilled:
        sets = [item for o in DISTILLED.get(name).overrides for item in ("--set", o)]
        argv = ("distill", "--data", f"{{search{n}_{r}}}", "--config", _level_config(n), "--set", f"seed={r}")
        argv += (*sets, "--set", f"run.name=level{n}-{name}", *QUIET)
        out.append(Step(f"{name}{n}_{r}", "policy.pt", argv, ("distill", "--resume")))
    return tuple(out)


def board_methods(boards: tuple[str, ...]) -> set[str]:
    """The methods with a row in any of these levels runs' ``levels.csv``."""
    import csv

    found: set[str] = set()
    for board in boards:
        with (Path(board) / "levels.csv").open(newline="") as f:
            found |= {row["method"] for row in csv.DictReader(f)}
    return found


def python_env() -> dict[str, str]:
    """This environment with the hympc of this process first on ``PYTHONPATH``."""
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(
        [root, *[p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]]
    )
    return env


def child_env(threads: int) -> dict[str, str]:
    """The environment of a job's commands: the hympc of this process first on
    ``PYTHONPATH``, ``threads`` numba threads, one thread for BLAS and OpenMP (torch's is
    ``bench.torch_threads``, 1)."""
    env = python_env()
    env.update(
        NUMBA_NUM_THREADS=str(max(1, threads)),
        OMP_NUM_THREADS="1",
        OPENBLAS_NUM_THREADS="1",
        MKL_NUM_THREADS="1",
    )
    return env


def _die_with_parent() -> None:  # pragma: no cover - runs in the child
    """SIGTERM this process when its parent dies (Linux; a no-op elsewhere)."""
    try:
        import ctypes
        import signal

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def run_command(
    argv: list[str], key: str, state: State, log: Path | None, env: dict[str, str] | None, cwd: str
) -> str:
    """Run ``hympc-train argv``, its output to ``log`` (None: to stderr), its run folder
    recorded under ``key`` as soon as it is printed; returns the folder. A failing command is
    a ``RuntimeError`` naming the step and its log."""
    from hympc_env.machine import describe

    # -P: the child imports the driver's hympc (PYTHONPATH, child_env), not one in its folder
    program = os.environ.get(PROGRAM_ENV, "").split() or [sys.executable, "-P", "-m", "hympc_train"]
    cmd = [*program, *argv]
    out = log.open("a") if log is not None else sys.stderr
    folder = None
    started, clock = time.strftime("%Y-%m-%dT%H:%M:%S"), time.perf_counter()
    try:
        out.write(f"$ hympc-train {' '.join(argv)}   # started {started}\n# machine: {describe()}\n")
        out.flush()
        proc = subprocess.Popen(
            cmd,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
            cwd=cwd,
            preexec_fn=_die_with_parent if sys.platform == "linux" else None,
        )
        assert proc.stdout is not None
        for line in proc.stdout:
            out.write(line)
            out.flush()
            if line.startswith(RUN_FOLDER):
                folder = line[len(RUN_FOLDER) :].strip()
                state.put(key, folder)
        code = proc.wait()
        wall = time.perf_counter() - clock
        out.write(f"# exit {code} after {wall:.0f} s\n")
    finally:
        if log is not None:
            out.close()
    if code != 0:
        where = f"; its output: {log}" if log is not None else ""
        raise RuntimeError(
            f"leaderboard step {key} failed (exit {code}): hympc-train {' '.join(argv)}{where}"
        )
    if folder is None:
        raise RuntimeError(f"leaderboard step {key}: hympc-train {' '.join(argv)} printed no run folder")
    return folder


def run_step(
    step: Step, state: State, log: Path | None, env: dict[str, str] | None, cwd: str
) -> tuple[str, str]:
    """The step's run folder and what was done (``done``, ``continued``, ``ran``)."""
    folder = state.get(step.key)
    if folder and (Path(cwd) / folder / step.done).is_file():
        return folder, "done"
    if folder and (Path(cwd) / folder).is_dir() and step.resume:
        return run_command([*step.resume, folder], step.key, state, log, env, cwd), "continued"
    argv = [a.format(**_folders(a, state)) if "{" in a else a for a in step.argv]
    return run_command(argv, step.key, state, log, env, cwd), "ran"


def _folders(arg: str, state: State) -> dict[str, str]:
    import string

    keys = [name for _, name, _, _ in string.Formatter().parse(arg) if name]
    found = {k: state.get(k) for k in keys}
    missing = [k for k, v in found.items() if v is None]
    if missing:
        raise RuntimeError(f"leaderboard: step needs {missing} first")
    return found  # type: ignore[return-value]


def run_job(job: Job, state_path: str, log_dir: str, threads: int, cwd: str) -> tuple[str, float, list[str]]:
    """One job in a worker: its steps in order. Returns (key, wall s, what each step did)."""
    start = time.perf_counter()
    state, env = State(Path(state_path)), child_env(threads)
    Path(log_dir).mkdir(parents=True, exist_ok=True)
    did = []
    for step in job.steps:
        folder, what = run_step(step, state, Path(log_dir) / f"{job.key}.log", env, cwd)
        did.append(f"{step.key} {what} {folder}")
    return job.key, time.perf_counter() - start, did


def _run_job_args(args: tuple) -> tuple[str, float, list[str]]:
    return run_job(*args)


def run_jobs(
    todo: list[Job],
    state_path: Path,
    log_dir: Path,
    workers: int,
    threads: int,
    backend: str,
    address: str | None,
) -> Iterator[tuple[str, float, list[str]]]:
    """Run the jobs on ``workers`` workers (local processes or Ray tasks), yield each as it
    ends. A job that fails does not stop the others: when all have ended, a ``RuntimeError``
    names every failed job (the next start continues them with their ``--resume``)."""
    from hympc_train.parallel import check_backend

    check_backend(backend)
    cwd = os.getcwd()
    tasks = [(job, str(state_path), str(log_dir), threads, cwd) for job in todo]
    if backend == "ray":
        results = _run_ray(tasks, workers, address)
    elif workers <= 1:
        results = (_call(task) for task in tasks)
    else:
        results = _run_pool(tasks, workers)
    failed = []
    for result in results:
        if isinstance(result, BaseException):
            failed.append(str(result))
        else:
            yield result
    if failed:
        raise RuntimeError(f"{len(failed)} of {len(todo)} jobs failed: " + "; ".join(failed))


def _call(task: tuple) -> tuple[str, float, list[str]] | Exception:
    try:
        return _run_job_args(task)
    except Exception as exc:  # reported with the others once every job has ended
        return exc


def _run_pool(tasks: list[tuple], workers: int) -> Iterator[tuple[str, float, list[str]] | Exception]:
    import multiprocessing as mp

    before = {process.pid for process in mp.active_children()}
    # a worker (and through it its command) dies with this process, even if it is SIGKILLed
    pool = mp.get_context("spawn").Pool(workers, initializer=_die_with_parent)
    processes = {process.pid for process in mp.active_children()} - before  # the pool's workers
    finished = False
    try:
        pending = [pool.apply_async(_call, (t,)) for t in tasks]
        while pending:
            ready = [p for p in pending if p.ready()]
            if not ready:
                pending[0].wait(1.0)
                # a pool replaces a worker that died and never answers for its job: fail instead
                if not processes <= {p.pid for p in mp.active_children()}:
                    raise RuntimeError("a leaderboard worker process died (killed, out of memory or crashed)")
                continue
            for p in ready:
                pending.remove(p)
                yield p.get()
        finished = True
    finally:
        if finished:
            pool.close()
        else:
            pool.terminate()  # the workers' commands die with them (PR_SET_PDEATHSIG)
        pool.join()


def _run_ray(
    tasks: list[tuple], workers: int, address: str | None
) -> Iterator[tuple[str, float, list[str]] | Exception]:
    from hympc_train.parallel import _actor_runtime_env, _import_ray

    ray = _import_ray()
    if not ray.is_initialized():
        kwargs: dict[str, Any] = {"address": address, "ignore_reinit_error": True}
        if address is None:
            kwargs.update(address="local", num_cpus=workers, include_dashboard=False, log_to_driver=False)
        ray.init(**kwargs)
    options: dict[str, Any] = {"num_cpus": 1, "max_retries": 0}
    runtime_env = _actor_runtime_env(address)
    if runtime_env is not None:
        options["runtime_env"] = runtime_env
    remote = ray.remote(_call).options(**options)
    pending = [remote.remote(t) for t in tasks]
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            try:
                yield ray.get(ready[0])
            except ray.exceptions.RayError as exc:  # the task's worker died
                yield RuntimeError(f"a Ray task died: {str(exc).splitlines()[0]}")
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)


# --- the whole leaderboard ------------------------------------------------------------------------------


@dataclass
class Leaderboard:
    """The leaderboard of ``plan`` recorded in ``state`` (see the module docstring)."""

    plan: Plan
    state_path: Path = Path("runs/levels_leaderboard.state")
    workers: int = 2
    threads: int = 1
    eval_workers: int = 2
    backend: str = "local"
    address: str | None = None
    echo: Callable[[str], None] = field(default=lambda line: print(line, flush=True))

    @property
    def log_dir(self) -> Path:
        return self.state_path.with_name(self.state_path.name + ".logs")

    def _beside(self, suffix: str) -> str:
        return str(self.state_path.with_name(self.state_path.stem + suffix))

    @property
    def artifacts_file(self) -> str:
        """Level id -> ``<method>@<run>`` -> artefact (``experiments.levels_artifacts``)."""
        return self._beside("_artifacts.yaml")

    @property
    def selected_file(self) -> str:
        """The run of each level and method to ship (:mod:`hympc_train.run_selection`)."""
        return self._beside("_selected.json")

    @property
    def board_dir(self) -> str:
        """The board over runs and levels (``scripts/aggregate_levels.py`` of the board's
        flights, merged with ``fixed_boards`` if there are some)."""
        return self._beside("_board")

    def train(self) -> None:
        todo = jobs(self.plan, self.threads)
        self.echo(
            f"{len(todo)} training jobs on {self.workers} workers ({self.backend}), logs in {self.log_dir}/"
        )
        for i, (key, wall, did) in enumerate(
            run_jobs(
                todo, self.state_path, self.log_dir, self.workers, self.threads, self.backend, self.address
            ),
            1,
        ):
            self.echo(f"[{i}/{len(todo)}] {key}: {'; '.join(did)} ({wall / 60:.1f} min)")

    def artifacts(self) -> dict[str, dict[str, str]]:
        """Level id -> ``<method>@<run>`` -> artefact, from the state."""
        from hympc_env.levels import get_level

        state, out = State(self.state_path), {}
        for n in self.plan.levels:
            entries = {}
            for method, key, runs, name in (
                ("hympc-nn", "distill", self.plan.runs_hympc, "policy.pt"),
                *((m, m, self.plan.runs_hympc, "policy.pt") for m in self.plan.distilled),
                ("ppo", "ppo", self.plan.runs_ppo, "model.zip"),
                ("sac", "sac", self.plan.runs_sac, "model.zip"),
            ):
                for r in range(runs):
                    folder = state.get(f"{key}{n}_{r}")
                    if folder is None:
                        raise RuntimeError(f"leaderboard: {key}{n}_{r} has no run folder; train first")
                    entries[f"{method}@{r}"] = f"{folder}/{name}"
            out[get_level(n).env_id] = entries
        return out

    def trained_methods(self) -> list[str]:
        p = self.plan
        return [
            *(f"hympc-nn@{r}" for r in range(p.runs_hympc)),
            *(f"{m}@{r}" for m in p.distilled for r in range(p.runs_hympc)),
            *(f"ppo@{r}" for r in range(p.runs_ppo)),
            *(f"sac@{r}" for r in range(p.runs_sac)),
        ]

    def to_fly(self, fixed: tuple[str, ...]) -> list[str]:
        """The trained runs without a row in the levels runs ``fixed`` (the same seeds give the
        same episodes, so a run already flown there is not flown again)."""
        have = board_methods(fixed)
        return [m for m in self.trained_methods() if m not in have]

    def eval_steps(self) -> tuple[Step, Step]:
        """The validation flights of every run and the board (levels experiments), complete
        when their summary is written (:data:`DONE_EVAL`)."""
        p = self.plan
        levels = "[" + ", ".join(str(n) for n in p.levels) + "]"
        common = (
            "--config",
            "paper",
            "--workers",
            str(self.eval_workers),
            "--set",
            f"experiments.levels={levels}",
        )
        common += ("--set", f"experiments.levels_artifacts={self.artifacts_file}")
        resume = ("eval", "--experiment", "levels", "--resume")
        validation = Step(
            "validation",
            DONE_EVAL,
            (
                "eval",
                "--experiment",
                "levels",
                "--episodes",
                str(p.val_episodes),
                "--methods",
                ",".join(self.to_fly(p.fixed_validation)),
                *common,
            )
            + ("--set", f"eval.seed={VALIDATION_SEED}"),
            resume,
        )
        flown = (
            [] if p.fixed_boards else list(FIXED)  # the methods without a training seed
        )
        flown += ["hympc-gaussian"] if p.gaussian_episodes > 0 else []
        flown = [m for m in flown if m not in board_methods(p.fixed_boards)]
        board = Step(
            "levels",
            DONE_EVAL,
            (
                "eval",
                "--experiment",
                "levels",
                "--episodes",
                str(p.episodes),
                "--methods",
                ",".join([*flown, *self.to_fly(p.fixed_boards)]),
            )
            + common
            + ("--set", f"experiments.levels_train_episodes={p.train_episodes}")
            + ("--set", f"experiments.levels_gaussian_episodes={max(1, p.gaussian_episodes)}"),
            resume,
        )
        return validation, board

    def evaluate(self) -> str:
        """Validation flights, the selection, the board; returns the board's folder."""
        import yaml

        p, state, cwd = self.plan, State(self.state_path), os.getcwd()
        Path(self.artifacts_file).parent.mkdir(parents=True, exist_ok=True)
        Path(self.artifacts_file).write_text(yaml.safe_dump(self.artifacts(), sort_keys=False))
        validation, board_step = self.eval_steps()
        flown = (
            [run_step(validation, state, None, python_env(), cwd)[0]]
            if self.to_fly(p.fixed_validation)
            else []
        )
        self._script("select_runs.py", *flown, *p.fixed_validation, self.artifacts_file, self.selected_file)
        board, _ = run_step(board_step, state, None, python_env(), cwd)
        # the board over runs in one place whether or not the fixed methods came from earlier
        # boards (whose single-run rows of the trained methods are dropped): ship_pretrained.py
        # --board and an outside agent's merge (docs/BENCHMARK.md) read it
        bases = dict.fromkeys(m.split("@")[0] for m in self.trained_methods())
        drop = ("--drop", ",".join(bases)) if p.fixed_boards else ()
        self._script(
            "aggregate_levels.py",
            self.board_dir,
            *p.fixed_boards,
            board,
            "--artifacts",
            self.artifacts_file,
            *drop,
        )
        self.echo(
            f"leaderboard: {self.board_dir}/levels.md (every method's and run's row), "
            f"over runs: {self.board_dir}/levels_aggregate.md and levels_verdicts.md; "
            f"the board's flights: {board}"
        )
        return board

    def _script(self, name: str, *args: str) -> None:
        """Run ``scripts/<name>`` of this checkout with the hympc of this process first on its
        path, as the jobs' commands are (:func:`python_env`): a script's own folder is on its
        path, the checkout's root is not, and hympc need not be installed."""
        script = Path(__file__).resolve().parent.parent / "scripts" / name
        if not script.is_file():
            raise FileNotFoundError(
                f"{script}: the leaderboard needs the repository's scripts/ (run from a checkout)"
            )
        subprocess.run([sys.executable, str(script), *args], check=True, stdout=sys.stderr, env=python_env())

    @property
    def pid_file(self) -> Path:
        """``<state>.pid``: the process running this leaderboard, while it runs."""
        return self.state_path.with_name(self.state_path.name + ".pid")

    def running(self) -> int | None:
        """The pid of a live process running this leaderboard, or None."""
        return running_pid(self.pid_file)

    def run(self) -> str:
        """Train, then fly the validation and the board; one process per state at a time (a
        second start on the same state is a ``RuntimeError`` naming the running one)."""
        other = self.running()
        if other is not None and other != os.getpid():
            raise RuntimeError(
                f"leaderboard {self.state_path} is already running (pid {other}); stop it first"
            )
        self.pid_file.parent.mkdir(parents=True, exist_ok=True)
        self.pid_file.write_text(f"{os.getpid()}\n")
        try:
            self.train()
            return self.evaluate()
        finally:
            if self.pid_file.is_file() and self.pid_file.read_text().split()[:1] == [str(os.getpid())]:
                self.pid_file.unlink()

    def status(self) -> list[dict[str, Any]]:
        """Every step of the plan, how far it got and its wall times
        (:func:`hympc_train.leaderboard_status.status_rows`)."""
        from hympc_train.leaderboard_status import status_rows

        return status_rows(self)


def running_pid(pid_file: Path) -> int | None:
    """The pid in ``pid_file`` if that process is alive and runs hympc (its command line says
    so, where ``/proc`` tells), else None (no file, a stale one after a kill, a reused pid)."""
    try:
        pid = int(Path(pid_file).read_text().split()[0])
        os.kill(pid, 0)
    except (OSError, ValueError, IndexError):
        return None
    cmdline = Path(f"/proc/{pid}/cmdline")
    if cmdline.is_file() and b"hympc" not in cmdline.read_bytes():
        return None
    return pid


def load_plan(
    state_path: Path, given: dict[str, Any] | None = None, fresh: bool = False, save: bool = True
) -> Plan:
    """The plan of the leaderboard recorded in ``state_path``: the saved one on a restart
    (a field of ``given`` that differs from it is an error), the defaults with ``given`` on the
    first start or with ``fresh``, which also empties the state."""
    given = dict(given or {})
    plan_path = state_path.with_name(state_path.name + ".plan.json")
    if fresh:
        state_path.parent.mkdir(parents=True, exist_ok=True)
        state_path.write_text("")
        plan_path.unlink(missing_ok=True)
    if plan_path.is_file():
        saved = Plan.from_json(json.loads(plan_path.read_text()))
        asked = dataclasses.replace(saved, **given)
        diff = [name for name in given if getattr(asked, name) != getattr(saved, name)]
        if diff:
            raise ValueError(
                f"{plan_path}: this leaderboard was started with "
                + ", ".join(f"{name} = {getattr(saved, name)!r}" for name in diff)
                + "; restart it without these options, or start again with --fresh"
            )
        return saved
    plan = dataclasses.replace(Plan(), **given)
    if not save:  # (--status of a leaderboard not started: nothing is written)
        return plan
    plan_path.parent.mkdir(parents=True, exist_ok=True)
    plan_path.write_text(json.dumps(plan.to_json(), indent=2) + "\n")
    return plan


EVAL_KEYS = ("validation", "levels")
"""The state keys of the flights (the others are training steps)."""


def extend(old_state: Path, state_path: Path, given: dict[str, Any] | None = None) -> Plan:
    """Start the leaderboard ``state_path`` from the finished one ``old_state``: its plan with
    ``given`` on top (e.g. ``distilled``), its training runs (the same steps are complete, so
    only the new ones train), and its board and validation flights as :attr:`Plan.fixed_boards`
    and :attr:`Plan.fixed_validation` (so only the new runs fly). A run folder that is not where
    the old state says, relative to this folder, is looked for relative to the folder that holds
    the old state's ``runs/`` (a packed leaderboard, ``results/levels_leaderboard/``). Returns
    the new plan (saved beside ``state_path``); a restart is :func:`load_plan` of ``state_path``."""
    old_state = Path(old_state)
    old_plan = old_state.with_name(old_state.name + ".plan.json")
    if not old_plan.is_file():
        raise FileNotFoundError(f"--extend: {old_plan} not found (not a leaderboard state)")
    if Path(state_path).is_file() and Path(state_path).read_text().strip():
        raise FileExistsError(
            f"--extend: {state_path} already holds a leaderboard; restart it without --extend"
        )
    home = old_state.parent.parent  # <pack>/runs/<state>: the folder its "runs/..." paths are in

    def where(folder: str) -> str:
        return folder if Path(folder).exists() or not (home / folder).exists() else str(home / folder)

    old = State(old_state)
    keys = dict.fromkeys(line.split()[0] for line in old_state.read_text().splitlines() if line.strip())
    flights = {}
    for key in EVAL_KEYS:
        folder = old.get(key)
        if folder is None or not (Path(where(folder)) / DONE_EVAL).is_file():
            raise ValueError(f"--extend: {old_state} has no complete {key} flights; finish it first")
        flights[key] = where(folder)
    plan = dataclasses.replace(
        Plan.from_json(json.loads(old_plan.read_text())),
        fixed_boards=(flights["levels"],),
        fixed_validation=(flights["validation"],),
        **(given or {}),
    )
    state_path = Path(state_path)
    state_path.parent.mkdir(parents=True, exist_ok=True)
    state_path.write_text("".join(f"{k} {where(old.get(k))}\n" for k in keys if k not in EVAL_KEYS))
    plan_path = state_path.with_name(state_path.name + ".plan.json")
    plan_path.write_text(json.dumps(plan.to_json(), indent=2) + "\n")
    return plan
