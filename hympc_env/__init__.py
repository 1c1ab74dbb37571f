"""hympc_env: the swinging-gate environments of hyMPC, with an MPC in the loop (a compiled
iLQR by default; CasADi with fatrop or IPOPT as the reference, ``mpc_solver``).

Importing the package registers ``SwingingGate-v1`` (one gate) and ``SwingingGates-v1``
(three gates), level 0, and the ids of the levels 1-4 of SPEC section 10
(:mod:`hympc_env.levels`), with their previous versions (:mod:`hympc_env.registration`:
the id is the task, and the version history). ``gym.make("hympc_env:SwingingGate-v1")``
imports it on demand, which is what spawned worker processes need. Every id's
``vector_entry_point`` is the native vector env (:mod:`hympc_env.envs.vector`):
``gym.make_vec(id, num_envs=N)``.
"""

from __future__ import annotations

from hympc_env.config import ConfigError, EnvConfig, make_config
from hympc_env.envs.swinging_gate import (
    PlanResult,
    SwingingGateEnv,
    SwingingGatesEnv,
    action_to_decision,
    decision_to_action,
)
from hympc_env.levels import LEVELS, Level, get_level
from hympc_env.registration import CURRENT_IDS, MAX_EPISODE_STEPS, PREVIOUS_IDS, register_all

__version__ = "0.1.0"

register_all()

__all__ = [
    "CURRENT_IDS",
    "ConfigError",
    "EnvConfig",
    "LEVELS",
    "Level",
    "MAX_EPISODE_STEPS",
    "PREVIOUS_IDS",
    "PlanResult",
    "SwingingGateEnv",
    "SwingingGatesEnv",
    "action_to_decision",
    "decision_to_action",
    "get_level",
    "make_config",
]
