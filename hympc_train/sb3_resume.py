"""Training runs that survive a kill: ``hympc-train bench --resume RUN_DIR`` continues an SB3
run from its last resume point and ends with the model an uninterrupted run would have.

A resume point (``RUN_DIR/resume/``, written every ``bench.checkpoint_every`` steps, replaced
atomically) is taken at the start of a rollout, after the algorithm's update, and holds
everything the rest of the run depends on:

* the model with its optimiser state and SB3's own counters and last observations
  (``model.zip``), and an off-policy algorithm's replay buffer (``replay_buffer.pkl``);
* the random states of Python, numpy and torch (``state.pkl``): SB3 samples actions with
  torch's and shuffles minibatches with numpy's global generators;
* the envs as they are at that step, mid-episode: the vector env below SB3's ``VecMonitor``
  (the native env with its drones, gates, predictors and MPC warm starts) or each env below
  its ``Monitor`` (one env in process), pickled, with the monitors' episode counters and the
  length of their CSV logs (a resumed run truncates them there and appends, so an episode the
  killed run logged after the resume point is not logged twice);
* the callbacks' state: the next checkpoint, and with ``--eval-freq`` the next validation
  evaluation, the best score, the length of ``evaluations.csv`` and the best model of then.

Resuming rebuilds the envs as the run built them, puts this state back, loads the model on
them and lets SB3 learn the remaining steps (``reset_num_timesteps=False``). Subprocess envs
(``bench.vec_env=subproc`` with several envs) live in other processes: such a run takes no
resume points (it says so when it starts), and ``--resume`` trains it again from the start.
TensorBoard logs of a resumed run continue in a new ``tb/<algo>_<k>``.
"""

from __future__ import annotations

import csv
import os
import pickle
import random
import shutil
from pathlib import Path
from typing import Any

import numpy as np

RESUME_DIR = "resume"


def _monitors(venv) -> tuple[Any, list]:
    """``(VecMonitor or None, [Monitor, ...])`` of the training vec env."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    if isinstance(venv, VecMonitor):
        return venv, []
    if isinstance(venv, DummyVecEnv):
        return None, [env for env in venv.envs if isinstance(env, Monitor)]
    raise ValueError(
        f"a resumable run needs its envs in this process (the native vector env or one env), "
        f"not {type(venv).__name__}; train with bench.vec_env=native or --n-envs 1"
    )


def supports(venv) -> bool:
    """Whether a run on ``venv`` can take resume points (its envs live in this process)."""
    try:
        _monitors(venv)
    except ValueError:
        return False
    return True


def _csv_length(writer) -> int | None:
    if writer is None:
        return None
    writer.file_handler.flush()
    return writer.file_handler.tell()


def monitor_logs(folder: Path) -> dict[str, bytes]:
    """The monitor CSVs of ``folder`` as they are now (read before the envs are rebuilt, which
    starts new files)."""
    return {str(p.resolve()): p.read_bytes() for p in folder.glob("*.csv")} if folder.is_dir() else {}


def _truncate_and_append(writer, length: int | None, logs: dict[str, bytes]) -> None:
    """Put the monitor's CSV back as it was at the resume point (its first ``length`` bytes
    in the killed run's log) and keep writing after it."""
    if writer is None or length is None:
        return
    name = str(Path(writer.file_handler.name).resolve())
    writer.file_handler.close()
    with open(name, "wb") as f:
        f.write(logs.get(name, b"")[:length])
    writer.file_handler = open(name, "a", newline="\n")
    writer.logger = csv.DictWriter(writer.file_handler, fieldnames=writer.logger.fieldnames)


_MONITOR_FIELDS = (
    "rewards",
    "needs_reset",
    "episode_returns",
    "episode_lengths",
    "episode_times",
    "total_steps",
)
_VEC_MONITOR_FIELDS = ("episode_returns", "episode_lengths", "episode_count")


def env_state(venv) -> dict[str, Any]:
    """The training envs' state at this step (see the module docstring)."""
    vec_monitor, monitors = _monitors(venv)
    if vec_monitor is not None:
        return {
            "kind": "vec_monitor",
            "inner": pickle.dumps(vec_monitor.venv),
            "counters": {k: getattr(vec_monitor, k) for k in _VEC_MONITOR_FIELDS},
            "csv": _csv_length(vec_monitor.results_writer),
        }
    return {
        "kind": "monitors",
        "inner": [pickle.dumps(m.env) for m in monitors],
        "counters": [{k: getattr(m, k) for k in _MONITOR_FIELDS} for m in monitors],
        "csv": [_csv_length(m.results_writer) for m in monitors],
    }


def restore_env_state(venv, state: dict[str, Any], logs: dict[str, bytes]) -> None:
    """Put the envs of a freshly built training vec env back at ``state`` (``logs``: the
    monitor CSVs of the killed run, :func:`monitor_logs`)."""
    vec_monitor, monitors = _monitors(venv)
    if state["kind"] == "vec_monitor":
        if vec_monitor is None:
            raise ValueError("the resume point was taken on a native vector env; this run's envs differ")
        vec_monitor.venv.close()
        vec_monitor.venv = pickle.loads(state["inner"])
        for key, value in state["counters"].items():
            setattr(vec_monitor, key, value)
        _truncate_and_append(vec_monitor.results_writer, state["csv"], logs)
        return
    if len(monitors) != len(state["inner"]):
        raise ValueError(f"the resume point has {len(state['inner'])} envs, this run {len(monitors)}")
    for monitor, inner, counters, length in zip(
        monitors, state["inner"], state["counters"], state["csv"], strict=True
    ):
        monitor.env.close()
        monitor.env = pickle.loads(inner)
        for key, value in counters.items():
            setattr(monitor, key, value)
        _truncate_and_append(monitor.results_writer, length, logs)


def rng_state() -> dict[str, Any]:
    import torch

    # SB3 shuffles minibatches with numpy's legacy global generator: its state is what must be kept
    return {"python": random.getstate(), "numpy": np.random.get_state(), "torch": torch.get_rng_state()}  # noqa: NPY002


def restore_rng_state(state: dict[str, Any]) -> None:
    import torch

    random.setstate(state["python"])
    np.random.set_state(state["numpy"])  # noqa: NPY002
    torch.set_rng_state(state["torch"])


def save_resume_point(run_dir: Path, model, callbacks_state: dict[str, Any]) -> Path:
    """Write ``run_dir/resume/`` for ``model`` at this step, atomically (a kill while writing
    leaves the previous resume point)."""
    final = run_dir / RESUME_DIR
    tmp = run_dir / f".{RESUME_DIR}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    model.save(str(tmp / "model.zip"))
    if getattr(model, "replay_buffer", None) is not None:
        model.save_replay_buffer(str(tmp / "replay_buffer.pkl"))
    state = {
        "num_timesteps": int(model.num_timesteps),
        "rng": rng_state(),
        "envs": env_state(model.get_env()),
        "callbacks": callbacks_state,
    }
    with open(tmp / "state.pkl", "wb") as f:
        pickle.dump(state, f)
        f.flush()
        os.fsync(f.fileno())
    old = run_dir / f".{RESUME_DIR}.old"
    shutil.rmtree(old, ignore_errors=True)
    if final.exists():
        final.rename(old)
    tmp.rename(final)
    shutil.rmtree(old, ignore_errors=True)
    return final


def has_resume_point(run_dir: Path) -> bool:
    return (run_dir / RESUME_DIR / "state.pkl").is_file()


def load_resume_point(run_dir: Path, algo_class, venv, logs: dict[str, bytes], **load_kwargs):
    """``(model, state)``: the model of ``run_dir``'s resume point on ``venv`` (whose envs are
    put back at that step; ``logs``: :func:`monitor_logs` before ``venv`` was built), and the
    saved state (callbacks, timesteps)."""
    folder = run_dir / RESUME_DIR
    with open(folder / "state.pkl", "rb") as f:
        state = pickle.load(f)
    restore_env_state(venv, state["envs"], logs)
    model = algo_class.load(str(folder / "model.zip"), env=venv, force_reset=False, **load_kwargs)
    if (folder / "replay_buffer.pkl").is_file():
        model.load_replay_buffer(str(folder / "replay_buffer.pkl"))
    restore_rng_state(state["rng"])  # after load: loading reseeds the global generators
    return model, state


__all__ = ["has_resume_point", "load_resume_point", "monitor_logs", "save_resume_point", "supports"]
