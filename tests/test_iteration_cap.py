"""``mpc_max_iter`` caps the step's iLQR (the fast mode docs/PERFORMANCE.md measures); the
registered ids keep the converged solve."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import hympc_env  # noqa: F401
from hympc_env.levels import LEVELS


@pytest.mark.parametrize("env_id", ["SwingingGate-v0", *(lv.env_id for lv in LEVELS[1:])])
def test_registered_ids_keep_the_converged_solve(env_id):
    assert gym.make(env_id, predictor="oracle").unwrapped.cfg.mpc_max_iter == 100


@pytest.mark.parametrize("cap", [1, 2])
def test_a_cap_bounds_every_steps_iterations(cap):
    envs = gym.make_vec("SwingingGate-v0", num_envs=3, predictor="oracle", mpc_max_iter=cap)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    seen = []
    for _ in range(20):
        _, _, _, _, info = envs.step(rng.uniform(-1, 1, (3, 2)).astype(np.float32))
        seen.extend(np.asarray(info["mpc_iterations"])[info["_mpc_iterations"]].tolist())
    assert seen and max(seen) == cap
    converged = gym.make_vec("SwingingGate-v0", num_envs=3, predictor="oracle")
    converged.reset(seed=0)
    rng = np.random.default_rng(0)
    _, _, _, _, info = converged.step(rng.uniform(-1, 1, (3, 2)).astype(np.float32))
    assert max(np.asarray(info["mpc_iterations"])) > cap
