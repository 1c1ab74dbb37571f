"""Setting up the env a run flies: its registered id and its pre-trained gate predictor.

``search``, ``eval``, ``bench`` and the experiments all start here, so that none of them
imports another command's module for it.
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import gymnasium as gym

from hympc_env.predictors import predictor_file
from hympc_env.registry import learns
from hympc_train.config import TrainConfig

PREDICTOR_FILE = "gate_predictor.pt"


def env_id_for(cfg: TrainConfig, n_gates: int | None = None) -> str:
    """The registered id (``module:id`` form, for spawned workers) of ``cfg``: its level's,
    or level 0's for ``n_gates`` gates (default ``cfg.env.n_gates``); ``cfg.env_id`` if set."""
    if cfg.env_id is not None:
        return cfg.env_id
    if cfg.level is not None:
        from hympc_env.levels import get_level

        return f"hympc_env:{get_level(cfg.level).env_id}"
    n_gates = cfg.env.n_gates if n_gates is None else n_gates
    return "hympc_env:SwingingGates-v1" if n_gates > 1 else "hympc_env:SwingingGate-v1"


def registered_spec(env_id: str) -> gym.envs.registration.EnvSpec:
    """The spec of a ``module:id`` (or plain) env id, importing the module as ``gym.make``
    would; gymnasium's errors (NameNotFound, ModuleNotFoundError) propagate."""
    import importlib

    module, _, name = env_id.rpartition(":")
    if module:
        importlib.import_module(module)  # registers its ids
    return gym.spec(name)


def prepare_gate_predictor(cfg: TrainConfig, run_dir: Path, overrides: dict | None = None) -> str | None:
    """The mlp gate predictor a run flies: ``"pretrained"`` (the id's shipped one, as
    ``gym.make(id)`` loads it) when the run is the registered task (same world, watch time and
    seed as the shipped predictor: :func:`hympc_env.pretrained.is_registered_task`), else one
    trained by watching the gate in ``run_dir`` (once per run folder).

    Returns what every episode passes as ``predictor_path``, or None for other predictors and
    for a cold predictor (which starts every episode untrained). The shipped predictor is also
    copied into ``run_dir`` (``gate_predictor.pt``, or one file per gate), so that a later
    command can be given it with ``--gate-predictor``.
    """
    env_kwargs = {**dataclasses.asdict(cfg.env), **(overrides or {})}
    if not learns(env_kwargs.get("predictor")) or env_kwargs.get("cold_predictor"):
        return None
    from hympc_env.pretrained import is_registered_task

    watched = dataclasses.replace(cfg.env, **(overrides or {}))
    env_id = env_id_for(cfg, watched.n_gates)
    if is_registered_task(env_id, watched, cfg.search.predictor_pretrain_s, cfg.seed):
        from hympc_env.pretrained import find, is_per_gate

        shipped = find(env_id, "gate_predictor")
        n = watched.n_gates if is_per_gate(shipped) else 1
        for i in range(watched.n_gates):  # a copy in the run folder, for --gate-predictor later
            shutil.copyfile(
                predictor_file(shipped, i % n, n),
                predictor_file(run_dir / PREDICTOR_FILE, i, watched.n_gates),
            )
        print(f"gate predictor: the shipped one of {env_id.split(':')[-1]}, as gym.make loads it")
        return "pretrained"
    path = run_dir / PREDICTOR_FILE
    if missing_predictor_files(path, cfg.env.n_gates):
        env = gym.make(env_id, **{**env_kwargs, "predictor_path": None})
        env.unwrapped.watch_gates(cfg.search.predictor_pretrain_s, seed=cfg.seed)
        env.unwrapped.save_predictor(str(path))
        env.close()
    return str(path)


def missing_predictor_files(path: str | Path, n_gates: int) -> list[str]:
    """The files of the predictor saved at ``path`` that are not there: ``path`` itself for one
    gate, else each gate's ``name.g<i>.pt`` (:func:`hympc_env.predictors.predictor_file`)."""
    files = (predictor_file(path, i, n_gates) for i in range(n_gates))
    return [f for f in files if not Path(f).exists()]


def gate_predictor_path(cfg: TrainConfig, run_dir: Path, gate_predictor: str | None) -> str | None:
    """The given pre-trained gate predictor (checked to exist: for ``n_gates`` > 1 its file of
    every gate, ``name.g<i>.pt``), or one trained in ``run_dir``; None for a cold predictor
    (it starts every episode untrained)."""
    if cfg.env.cold_predictor:
        return None
    if gate_predictor == "pretrained":  # the id's shipped predictor (a run on the registered task)
        return gate_predictor
    if gate_predictor is not None:
        if missing := missing_predictor_files(gate_predictor, cfg.env.n_gates):
            raise FileNotFoundError(f"gate predictor checkpoint not found: {', '.join(missing)}")
        return gate_predictor
    return prepare_gate_predictor(cfg, run_dir, {"predictor": "mlp"})
