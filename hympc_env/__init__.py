"""hympc_env: the swinging-gate environments of hyMPC, with a CasADi MPC in the loop.

Importing the package registers ``SwingingGate-v0`` (one gate) and ``SwingingGates-v0``
(three gates). ``gym.make("hympc_env:SwingingGate-v0")`` imports it on demand, which is what
spawned worker processes need.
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

__version__ = "0.1.0"

MAX_EPISODE_STEPS = 250
"""Time limit of the registered envs: 250 steps of 0.02 s = 5 s."""

for _env_id, _entry in (
    ("SwingingGate-v0", "hympc_env.envs.swinging_gate:SwingingGateEnv"),
    ("SwingingGates-v0", "hympc_env.envs.swinging_gate:SwingingGatesEnv"),
):
    if _env_id not in registry:
        register(id=_env_id, entry_point=_entry, max_episode_steps=MAX_EPISODE_STEPS)

__all__ = [
    "ConfigError",
    "EnvConfig",
    "MAX_EPISODE_STEPS",
    "PlanResult",
    "SwingingGateEnv",
    "SwingingGatesEnv",
    "action_to_decision",
    "decision_to_action",
    "make_config",
]
