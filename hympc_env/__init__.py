"""hympc_env: the swinging-gate environments of hyMPC, with an MPC in the loop (a compiled
iLQR by default; CasADi with fatrop or IPOPT as the reference, ``mpc_solver``).

Importing the package registers ``SwingingGate-v0`` (one gate) and ``SwingingGates-v0``
(three gates), level 0, and the ids of the levels 1-4 of SPEC section 10
(:mod:`hympc_env.levels`). ``gym.make("hympc_env:SwingingGate-v0")`` imports it on demand,
which is what spawned worker processes need. Every id's ``vector_entry_point`` is the native
vector env (:mod:`hympc_env.envs.vector`): ``gym.make_vec(id, num_envs=N)``.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from hympc_env.config import ConfigError, EnvConfig, make_config
from hympc_env.envs.swinging_gate import (
    PlanResult,
    SwingingGateEnv,
    SwingingGatesEnv,
    action_to_decision,
    decision_to_action,
)
from hympc_env.levels import LEVELS, Level, get_level

__version__ = "0.1.0"

MAX_EPISODE_STEPS = 250
"""Time limit of the registered envs: 250 steps of 0.02 s = 5 s."""

_VECTOR = "hympc_env.envs.vector:SwingingGateVectorEnv"
"""The native vector env of every id (``gym.make_vec(id, num_envs=N)``)."""

for _env_id, _entry, _vector in (
    ("SwingingGate-v0", "hympc_env.envs.swinging_gate:SwingingGateEnv", _VECTOR),
    (
        "SwingingGates-v0",
        "hympc_env.envs.swinging_gate:SwingingGatesEnv",
        "hympc_env.envs.vector:SwingingGatesVectorEnv",
    ),
):
    if _env_id not in registry:
        register(
            id=_env_id,
            entry_point=_entry,
            vector_entry_point=_vector,
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs={"env_id": _env_id},
        )
for _level in LEVELS[1:]:
    if _level.env_id not in registry:
        register(
            id=_level.env_id,
            entry_point="hympc_env.envs.swinging_gate:SwingingGateEnv",
            vector_entry_point=_VECTOR,
            max_episode_steps=_level.max_episode_steps,
            kwargs={**_level.env_kwargs, "env_id": _level.env_id},
        )

__all__ = [
    "ConfigError",
    "EnvConfig",
    "LEVELS",
    "Level",
    "MAX_EPISODE_STEPS",
    "PlanResult",
    "SwingingGateEnv",
    "SwingingGatesEnv",
    "action_to_decision",
    "decision_to_action",
    "get_level",
    "make_config",
]
