"""The registered ids, their versions, and the task each one is.

**The id is the task.** ``gym.make(id)`` with no keyword is exactly the env that
``hympc-train eval``, ``bench`` and the levels leaderboard score on. Where the protocol flies
the mlp gate predictor after watching the gate (every level), the current version of the id
loads the shipped, watched predictor by default (``predictor_path="pretrained"``; the course:
one per gate); ``predictor_path=None`` gives the untrained one.

Version history (Gymnasium's rule: a change of an id's behaviour is a new version; the old
version stays registered and reproducible):

- ``SwingingGateCourse-v1`` (issue 23): a new world, calibrated like levels 2 and 4. In v0
  every gate's model was drawn per gate from all five, the spherical one included, and its
  predictors started untrained; watched predictors alone left the decider at 55-65 %, since
  each gate's predictor had to learn several models. In v1 the course has four models in a
  fixed order (planar, axial, spring, sliding, planar: ``course_models_in_order``), each
  gate's predictor watched its gates for 60 s through the noise (shipped, one per gate), the
  noise is level 2's (0.05 m, 0.2 m/s), there is no wind, the gates are 6.5-8 m apart and the
  slide is gentler (0.5-0.8 m at 0.4-0.8 Hz). The v0 world stays registered with its shipped
  networks.
- ``SwingingGateUnknown-v1``, ``SwingingGateWindy-v1`` (issue 23): a new world, calibrated so
  that the privileged decider (SPEC section 11) can pass. In v0 the predictor started every
  episode untrained, and even a decision layer told the gate's true future passed only about
  half the episodes (the MPC plans with the prediction, which no agent controls). In v1 the
  predictor watched that level's gates for 60 s, through the level's own sensing noise, before
  flying (shipped, as for level 1), and level 4's wind and motor are milder (wind 1.5 + 1.0
  m/s^2 instead of 2 + 1.5, thrust factor 0.9-1.0 instead of 0.75-0.95). The v0 worlds stay
  registered with their shipped networks and PPO agents, which were trained on them
  (docs/BENCHMARK.md).
- ``SwingingGate-v1``, ``SwingingGates-v1``, ``SwingingGateAgile-v1`` (issue 22): the shipped
  watched gate predictor by default; ``SwingingGates-v1`` loads level 0's for each of its
  three gates (the same pendulum). Otherwise the same world as v0.
- ``SwingingGate-v0``, ``SwingingGates-v0``, ``SwingingGateAgile-v0``: an mlp predictor with 0
  updates by default (what ``gym.make`` gave before; level 0's recorded episodes,
  ``tests/reference/``, replay with it). The shipped artefacts were trained and scored on the
  v1 task (their runs loaded the same watched predictor) and are filed under the v0 names.
"""

from __future__ import annotations

from typing import Any

from gymnasium.envs.registration import register, registry

from hympc_env.config import EnvConfig, make_config
from hympc_env.levels import LEVELS

MAX_EPISODE_STEPS = 250
"""Time limit of level 0's ids: 250 steps of 0.02 s = 5 s."""

_SINGLE = "hympc_env.envs.swinging_gate:SwingingGateEnv"
_MULTI = "hympc_env.envs.swinging_gate:SwingingGatesEnv"
_VECTOR = "hympc_env.envs.vector:SwingingGateVectorEnv"
_MULTI_VECTOR = "hympc_env.envs.vector:SwingingGatesVectorEnv"
_PRETRAINED = {"predictor_path": "pretrained"}


def _ids() -> list[tuple[str, str, str, int, dict[str, Any], bool]]:
    """(id, entry point, vector entry point, time limit, kwargs, current) of every id."""
    out = []
    for level in LEVELS:
        entries = [(level.env_id, _SINGLE, _VECTOR, {})]
        if level.number == 0:
            entries.append((level.env_id.replace("Gate-", "Gates-"), _MULTI, _MULTI_VECTOR, {"n_gates": 3}))
        for env_id, entry, vector, extra in entries:
            current = {**level.env_kwargs, **extra, **level.task_kwargs}
            out.append((env_id, entry, vector, level.max_episode_steps, current, True))
            for old in level.previous_ids:
                old_id = old if extra == {} else old.replace("Gate-", "Gates-")
                out.append(
                    (old_id, entry, vector, level.max_episode_steps, {**level.env_kwargs, **extra}, False)
                )
        for old in level.previous_worlds:
            world = {**old.env_kwargs, **old.task_kwargs}
            out.append((old.env_id, _SINGLE, _VECTOR, old.max_episode_steps, world, False))
    return out


CURRENT_IDS: tuple[str, ...] = tuple(i[0] for i in _ids() if i[5])
"""The ids to use: level 0 with one and three gates, levels 1-4 (each one's current version)."""
PREVIOUS_IDS: tuple[str, ...] = tuple(i[0] for i in _ids() if not i[5])
"""Older versions, registered for reproducibility (see the version history above)."""


def register_all() -> None:
    """Register every id (current and previous versions) with its native vector env."""
    for env_id, entry, vector, limit, kwargs, _ in _ids():
        if env_id not in registry:
            register(
                id=env_id,
                entry_point=entry,
                vector_entry_point=vector,
                max_episode_steps=limit,
                kwargs={**kwargs, "env_id": env_id},
            )


def registered_kwargs(env_id: str) -> dict[str, Any]:
    """The keyword arguments ``gym.make(env_id)`` passes to the env (without ``env_id``)."""
    bare = env_id.split(":", 1)[-1]
    for name, _, _, _, kwargs, _ in _ids():
        if name == bare:
            return dict(kwargs)
    raise ValueError(f"{env_id!r} is not a hympc id; registered: {', '.join(CURRENT_IDS + PREVIOUS_IDS)}")


def registered_config(env_id: str) -> EnvConfig:
    """The :class:`EnvConfig` of ``gym.make(env_id)`` (``predictor_path`` as registered:
    ``"pretrained"`` stands for the id's shipped predictor)."""
    return make_config(**registered_kwargs(env_id))


__all__ = [
    "CURRENT_IDS",
    "MAX_EPISODE_STEPS",
    "PREVIOUS_IDS",
    "register_all",
    "registered_config",
    "registered_kwargs",
]
