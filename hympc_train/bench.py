"""``hympc-train bench``: train a Stable-Baselines3 agent on the env, then evaluate it like ``eval``.

Training runs ``bench.n_envs`` copies of the config's env (its ``env`` section, the mlp gate
predictor pre-trained once by watching the gate). With ``bench.vec_env: native`` (the default)
they are one :class:`~hympc_env.envs.vector.SwingingGateVectorEnv` in this process (one batched
MPC solve per step over every core, one gate predictor shared by the envs) behind SB3's
``VecEnv`` API and ``VecMonitor`` (:mod:`hympc_env.sb3`); with ``subproc`` (how the PPO/SAC
rows of docs/BENCHMARK.md were trained) a ``SubprocVecEnv`` of single envs (spawn), each in
SB3's ``Monitor``. Either way ``monitor/`` holds CSV logs with the episode return, length,
wall time and ``gates_passed``. The model is
saved as ``model.zip`` with ``agent.json`` (algorithm, timesteps, wall time) next to it, and
every ``bench.checkpoint_every`` steps into ``checkpoints/``. Then the model flies the
evaluation episodes of ``eval`` (same seeds, same metrics, :func:`hympc_train.evaluate.evaluate`)
deterministically, so that its row stands next to hyMPC's. ``learning_curve.png`` shows the
episode return and the success rate (all gates passed) against training timesteps.

Seeds: the vec env is seeded with ``seed`` (env ``i`` gets ``seed + i``) and the algorithm with
``seed``; with several subprocess envs the training is reproducible up to the order in which
torch's CPU kernels reduce, so the same seed gives the same model on the same machine.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np

from hympc_env.registry import learns
from hympc_train import jsonio
from hympc_train.config import TrainConfig
from hympc_train.env_setup import env_id_for, gate_predictor_path, registered_spec
from hympc_train.evaluate import evaluate
from hympc_train.registry import ALGOS


def _require_sb3():
    try:
        import stable_baselines3  # noqa: F401
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise RuntimeError("hympc-train bench needs Stable-Baselines3: pip install 'hympc[sb3]'") from exc


HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
"""rl-zoo3-format hyperparameter files, one per algorithm (``ppo.yml``, ``sac.yml``, ``td3.yml``)."""


def hyperparameters(algo: str, env_id: str) -> dict[str, Any]:
    """The shipped hyperparameters of ``algo`` on ``env_id`` (``module:Id`` accepted; a
    previous version of an id uses its current version's; an id not listed, the ``default``
    entry), as in the rl-zoo3 file."""
    import yaml

    from hympc_env.levels import get_level

    path = HYPERPARAMS_DIR / f"{algo}.yml"
    if not path.is_file():
        raise ValueError(f"no shipped hyperparameters for {algo!r} ({path} missing)")
    table = yaml.safe_load(path.read_text())
    bare = env_id.split(":", 1)[-1]
    if bare not in table:
        try:
            current = get_level(bare.replace("Gates-", "Gate-")).env_id
            bare = current if "Gates-" not in bare else current.replace("Gate-", "Gates-")
        except ValueError:
            pass
    return dict(table.get(bare, table["default"]))


def _net_arch(policy_kwargs: str | None) -> list[int]:
    """``net_arch`` of rl-zoo3's ``policy_kwargs`` string ``"dict(net_arch=[64, 64])"``, read
    without evaluating it."""
    import ast

    if not policy_kwargs:
        return [64, 64]
    call = ast.parse(policy_kwargs, mode="eval").body
    if not (isinstance(call, ast.Call) and isinstance(call.func, ast.Name) and call.func.id == "dict"):
        raise ValueError(f"policy_kwargs {policy_kwargs!r}: expected dict(net_arch=[...])")
    kwargs = {k.arg: ast.literal_eval(k.value) for k in call.keywords}
    return [int(n) for n in kwargs.get("net_arch", [64, 64])]


def model_settings(algo: str, cfg: TrainConfig, env_id: str) -> dict[str, Any]:
    """The keyword arguments of the SB3 model: the id's shipped hyperparameters
    (:func:`hyperparameters`), with the ``bench`` fields that are set on top."""
    entry = ALGOS.get(algo)
    b = cfg.bench
    shipped = hyperparameters(algo, env_id)

    def pick(field: str, key: str) -> Any:
        value = getattr(b, field)
        return value if value is not None else shipped[key]

    net_arch = list(b.net_arch) if b.net_arch is not None else _net_arch(shipped.get("policy_kwargs"))
    settings: dict[str, Any] = {
        "learning_rate": float(pick("learning_rate", "learning_rate")),
        "gamma": float(pick("gamma", "gamma")),
        "policy_kwargs": {"net_arch": net_arch},
    }
    if entry.on_policy:
        settings["n_steps"] = int(pick("ppo_n_steps", "n_steps"))
        settings["batch_size"] = int(pick("ppo_batch_size", "batch_size"))
    else:
        settings["learning_starts"] = int(pick("off_policy_learning_starts", "learning_starts"))
        settings["buffer_size"] = int(pick("off_policy_buffer_size", "buffer_size"))
        steps = b.off_policy_gradient_steps
        settings["gradient_steps"] = int(steps if steps is not None else shipped.get("gradient_steps", 1))
    return settings


def make_model(algo: str, venv, cfg: TrainConfig, tensorboard_log: str | None = None):
    """The SB3 algorithm ``algo`` (``registry.ALGOS``) on CPU with :func:`model_settings` for
    the run's id."""
    entry = ALGOS.get(algo)
    settings = model_settings(algo, cfg, env_id_for(cfg))
    common = {"seed": cfg.seed, "device": "cpu", "verbose": 0, "tensorboard_log": tensorboard_log}
    return entry.load()("MlpPolicy", venv, **settings, **common)


def _progress_callback(
    bar, task, every: int, run_dir: Path, algo: str, state: dict[str, Any] | None = None, wall=None, others=()
):
    """The progress bar, the checkpoints (``checkpoints/<algo>_<steps>_steps.zip`` every
    ``every`` steps) and the resume points (:mod:`hympc_train.sb3_resume`: at the first
    rollout start after each checkpoint, after the update); ``state``: a resumed run's."""
    from stable_baselines3.common.callbacks import BaseCallback

    from hympc_train.sb3_resume import save_resume_point, supports

    class _Callback(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next_save = every if every > 0 else None
            self.resume_due = False
            if state is not None:
                self.next_save, self.resume_due = state["next_save"], state["resume_due"]

        def _on_step(self) -> bool:
            bar.update(task, completed=self.num_timesteps)
            if self.next_save is not None and self.num_timesteps >= self.next_save:
                path = run_dir / "checkpoints" / f"{algo}_{self.num_timesteps}_steps.zip"
                path.parent.mkdir(exist_ok=True)
                self.model.save(str(path))
                self.next_save += every
                self.resume_due = True
            return True

        def _on_training_start(self) -> None:
            self.resumable = supports(self.model.get_env())
            if not self.resumable:
                print("resume points: none (the envs run in subprocesses); bench --resume would train again")

        def _on_rollout_start(self) -> None:
            if self.resume_due and self.resumable:
                self.resume_due = False
                saved = {"next_save": self.next_save, "resume_due": False, "wall_s": wall() if wall else 0.0}
                saved["others"] = [other.state() for other in others]
                save_resume_point(run_dir, self.model, saved)

    return _Callback()


def _protocol_eval_callback(
    cfg: TrainConfig,
    run_dir: Path,
    algo: str,
    gate_predictor: str | None,
    state: dict[str, Any] | None = None,
):
    """Every ``bench.eval_freq`` steps: ``bench.eval_episodes`` episodes of the eval protocol on
    validation seeds (``bench.eval_seed``, disjoint from the final evaluation's), flown by the
    current model, logged as ``eval/*`` to TensorBoard and ``evaluations.csv``; the best model
    so far (success, then the lower mean error) is ``best_model.zip``. ``state``: a resumed
    run's (:meth:`state` at its resume point: the table is cut back to it and the best model
    of then is put back)."""
    from stable_baselines3.common.callbacks import BaseCallback

    from hympc_train.evaluate import evaluation_seeds

    b = cfg.bench
    quiet = dataclasses.replace(
        cfg,
        run=dataclasses.replace(cfg.run, progress=False),
        eval=dataclasses.replace(cfg.eval, seed=b.eval_seed),
    )
    final = {s for _, s in evaluation_seeds(cfg, cfg.eval.episodes)}
    if final & {s for _, s in evaluation_seeds(quiet, b.eval_episodes)}:
        raise ValueError("bench.eval_seed gives seeds of the final evaluation too; choose another")
    table = run_dir / "evaluations.csv"

    class _Callback(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next_eval = b.eval_freq
            self.best: tuple[float, float] | None = None
            if state is not None:
                self.next_eval, self.best = state["next_eval"], state["best"]
                if table.exists():
                    table.write_bytes(table.read_bytes()[: state["table_bytes"]])
                if state["best_model"] is not None:
                    (run_dir / "best_model.zip").write_bytes(state["best_model"])

        def state(self) -> dict[str, Any]:
            """What a resume point keeps of this callback."""
            best = run_dir / "best_model.zip"
            return {
                "next_eval": self.next_eval,
                "best": self.best,
                "table_bytes": table.stat().st_size if table.exists() else 0,
                "best_model": best.read_bytes() if self.best is not None and best.exists() else None,
            }

        def _on_step(self) -> bool:
            if self.num_timesteps < self.next_eval:
                return True
            self.next_eval += b.eval_freq
            folder = run_dir / "evals" / f"{self.num_timesteps:08d}"
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / "model.zip"
            self.model.save(str(path))
            summary, _ = evaluate(
                quiet, folder, "agent", agent=str(path), gate_predictor=gate_predictor,
                episodes=b.eval_episodes, workers=1, backend="local",
            )  # fmt: skip
            error = summary["error_mean_m"] if np.isfinite(summary["error_mean_m"]) else np.inf
            for key in ("success_rate", "error_mean_m", "time_mean_s"):
                if np.isfinite(summary[key]):
                    self.logger.record(f"eval/{key}", summary[key])
            self.logger.dump(self.num_timesteps)
            new = not table.exists()
            with table.open("a") as f:
                if new:
                    f.write("timesteps,episodes,success_rate,error_mean_m,time_mean_s\n")
                f.write(
                    f"{self.num_timesteps},{summary['episodes']},{summary['success_rate']},"
                    f"{summary['error_mean_m']},{summary['time_mean_s']}\n"
                )
            score = (summary["success_rate"], -error)
            if self.best is None or score > self.best:
                self.best = score
                shutil.copyfile(path, run_dir / "best_model.zip")
            return True

    return _Callback()


def training_env_kwargs(cfg: TrainConfig, run_dir: Path, gate_predictor: str | None = None) -> dict[str, Any]:
    """The keywords ``bench`` makes its training envs with (``gym.make_vec(env_id_for(cfg),
    **kwargs)``): the run's env config and its gate predictor (``"pretrained"`` when the run
    is the registered task: then the envs are ``gym.make(id)``'s)."""
    predictor_path = gate_predictor_path(cfg, run_dir, gate_predictor) if learns(cfg.env.predictor) else None
    return {**dataclasses.asdict(cfg.env), "predictor_path": predictor_path, "mpc_threads": 1}


def train_agent(
    cfg: TrainConfig,
    run_dir: Path,
    algo: str,
    timesteps: int | None = None,
    n_envs: int | None = None,
    gate_predictor: str | None = None,
    resume: bool = False,
) -> tuple[Path, dict[str, Any]]:
    """Train ``algo`` on the env; returns the model path and the training summary.

    ``resume``: continue the run in ``run_dir`` from its last resume point
    (:mod:`hympc_train.sb3_resume`; from the start if it has none, not at all if its training
    finished), to the model the uninterrupted run gives."""
    from hympc_train.sb3_resume import has_resume_point, load_resume_point, monitor_logs

    if resume and (run_dir / "agent.json").is_file() and (run_dir / "model.zip").is_file():
        return run_dir / "model.zip", json.loads((run_dir / "agent.json").read_text())
    resuming = resume and has_resume_point(run_dir)
    _require_sb3()
    import torch
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    from hympc_train.progress import progress_bar

    ALGOS.get(algo)  # ValueError naming the choices
    b = cfg.bench
    timesteps = b.timesteps if timesteps is None else timesteps
    n_envs = b.n_envs if n_envs is None else n_envs
    if timesteps < 1 or n_envs < 1:
        raise ValueError(f"--timesteps and --n-envs must be positive, got {timesteps} and {n_envs}")
    torch.set_num_threads(b.torch_threads)
    env_kwargs = training_env_kwargs(cfg, run_dir, gate_predictor)
    predictor_path = env_kwargs["predictor_path"]
    monitor_dir = run_dir / "monitor"
    logs = monitor_logs(monitor_dir) if resuming else {}
    start = time.perf_counter()
    if b.vec_env == "native":
        from hympc_env.sb3 import make_sb3_vec_env

        if registered_spec(env_id_for(cfg)).vector_entry_point is None:
            raise ValueError(
                f"{env_id_for(cfg)} has no native vector env (vector_entry_point); "
                "train on subprocess envs with --set bench.vec_env=subproc"
            )

        monitor_dir.mkdir(parents=True, exist_ok=True)
        env_kwargs["mpc_threads"] = None  # one process: the batched solve uses every core
        venv = make_sb3_vec_env(
            env_id_for(cfg),
            n_envs,
            seed=cfg.seed,
            monitor_file=str(monitor_dir / "vec.monitor.csv"),
            **env_kwargs,
        )
    else:
        venv = make_vec_env(
            env_id_for(cfg),
            n_envs=n_envs,
            seed=cfg.seed,
            env_kwargs=env_kwargs,
            monitor_dir=str(monitor_dir),
            monitor_kwargs={"info_keywords": ("gates_passed",)},
            vec_env_cls=SubprocVecEnv if n_envs > 1 else None,
            vec_env_kwargs={"start_method": "spawn"} if n_envs > 1 else None,
        )
    try:
        from stable_baselines3.common.callbacks import CallbackList

        from hympc_train.tb_log import tensorboard_available

        tensorboard_log = str(run_dir / "tb") if tensorboard_available() else None
        if tensorboard_log is None:
            print(
                "TensorBoard: not installed (pip install 'hympc[log]'); "
                "monitor/ and evaluations.csv hold the curves"
            )
        saved: dict[str, Any] | None = None
        if resuming:
            model, point = load_resume_point(
                run_dir, ALGOS.get(algo).load(), venv, logs, device="cpu", tensorboard_log=tensorboard_log
            )
            saved = point["callbacks"]
            print(f"resumed at step {model.num_timesteps} of {timesteps}")
        else:
            model = make_model(algo, venv, cfg, tensorboard_log)
        with progress_bar(cfg.run.progress) as bar:
            task = bar.add_task(f"train {algo}", total=timesteps, completed=model.num_timesteps)
            before = saved["wall_s"] if saved else 0.0

            def wall() -> float:
                return before + time.perf_counter() - start

            others = []
            if b.eval_freq > 0:
                others.append(
                    _protocol_eval_callback(
                        cfg,
                        run_dir,
                        algo,
                        predictor_path,
                        saved["others"][0] if saved and saved.get("others") else None,
                    )
                )
            progress = _progress_callback(bar, task, b.checkpoint_every, run_dir, algo, saved, wall, others)
            callbacks = [progress, *others]
            model.learn(
                total_timesteps=timesteps - model.num_timesteps,
                callback=CallbackList(callbacks),
                tb_log_name=algo,
                reset_num_timesteps=not resuming,
            )
        model_path = run_dir / "model.zip"
        model.save(str(model_path))
    finally:
        venv.close()
    wall = (saved["wall_s"] if saved else 0.0) + time.perf_counter() - start
    summary = {
        "algo": algo,
        "label": algo,
        "timesteps": int(model.num_timesteps),
        "n_envs": n_envs,
        "vec_env": b.vec_env,
        "train_wall_s": wall,
        "gate_predictor": predictor_path,
        "env_id": env_id_for(cfg),
        "hyperparameters": {
            **model_settings(algo, cfg, env_id_for(cfg)),
            "source": str(HYPERPARAMS_DIR / f"{algo}.yml"),
        },
    }
    (run_dir / "agent.json").write_text(jsonio.dumps(summary, indent=2))
    plot_learning_curve(
        monitor_dir,
        run_dir / "learning_curve.png",
        cfg.env.n_gates,
        f"{algo} on {env_id_for(cfg)}",
    )
    return model_path, summary


def learning_curve(monitor_dir: Path, n_gates: int) -> dict[str, np.ndarray]:
    """Episodes of the Monitor CSVs in wall-time order: cumulative timesteps, return, success.

    Reads SB3's ``*.monitor.csv`` files (a ``#{json}`` line with ``t_start``, then ``r,l,t,...``)
    without pandas.
    """
    import csv

    episodes = []
    for path in sorted(Path(monitor_dir).glob("*.monitor.csv")):
        with path.open() as f:
            header = json.loads(f.readline().lstrip("#"))
            for row in csv.DictReader(f):
                episodes.append(
                    (
                        header["t_start"] + float(row["t"]),
                        int(row["l"]),
                        float(row["r"]),
                        float(row.get("gates_passed") or 0) >= n_gates,
                    )
                )
    episodes.sort()
    arr = np.array([e[1:] for e in episodes], dtype=float).reshape(-1, 3)
    return {"timesteps": np.cumsum(arr[:, 0]), "return": arr[:, 1], "success": arr[:, 2]}


def plot_learning_curve(monitor_dir: Path, path: Path, n_gates: int, title: str) -> Path:
    """Episode return and success rate (moving averages over 20 episodes) vs timesteps."""
    from hympc_train.plots import pyplot_agg, save_figure

    plt = pyplot_agg()
    curve = learning_curve(monitor_dir, n_gates)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.0, 3.4))
    x = curve["timesteps"]
    for ax, key, label in ((a1, "return", "episode return"), (a2, "success", "success rate")):
        y = curve[key]
        ax.plot(x, y, ".", alpha=0.3, ms=3)
        if y.size:
            w = min(20, y.size)
            smooth = np.convolve(y, np.ones(w) / w, mode="valid")
            ax.plot(x[w - 1 :], smooth, "-", lw=1.5, label=f"mean of {w}")
            ax.legend(fontsize=7)
        ax.set_xlabel("timesteps")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    a2.set_ylim(-0.05, 1.05)
    return save_figure(fig, path, title)


def bench(
    cfg: TrainConfig,
    run_dir: Path,
    algo: str,
    timesteps: int | None = None,
    n_envs: int | None = None,
    gate_predictor: str | None = None,
    episodes: int | None = None,
    workers: int | None = None,
    resume: bool = False,
) -> dict[str, Any]:
    """Train, then evaluate on the eval protocol; returns the evaluation summary (with training).
    ``resume``: continue the interrupted run in ``run_dir`` (:func:`train_agent`)."""
    model_path, training = train_agent(cfg, run_dir, algo, timesteps, n_envs, gate_predictor, resume)
    summary, _ = evaluate(
        cfg,
        run_dir,
        "agent",
        agent=str(model_path),
        gate_predictor=training["gate_predictor"],
        episodes=episodes,
        workers=workers,
    )
    summary["training"] = training
    (run_dir / "bench_summary.json").write_text(jsonio.dumps(summary, indent=2))
    return summary
