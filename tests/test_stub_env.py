"""The stub env of the trainer tests has the real env's planning API (names, shapes, info keys)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env
from stub_env import STUB_ID

import hympc_env  # noqa: F401

API = (
    "plan",
    "passing_time_grid",
    "action_to_decision",
    "decision_to_action",
    "drone_state",
    "gate_states",
    "true_gate_future",
    "time_s",
    "steps",
    "cfg",
    "watch_gates",
    "save_predictor",
)


def test_the_stub_has_the_planning_api_of_the_real_env():
    real = gym.make("SwingingGate-v0", predictor="oracle")
    stub = gym.make(STUB_ID, predictor="oracle")
    for env in (real, stub):
        env.reset(seed=1)
    r, s = real.unwrapped, stub.unwrapped
    for name in API:
        assert hasattr(r, name) and hasattr(s, name), name
    np.testing.assert_array_equal(r.passing_time_grid(0.1), s.passing_time_grid(0.1))
    action = np.array([0.3, -0.4], dtype=np.float32)
    assert r.action_to_decision(action) == s.action_to_decision(action)
    np.testing.assert_array_equal(r.decision_to_action(0.2, 0.7), s.decision_to_action(0.2, 0.7))
    lam, t_p = np.array([0.0, 0.5, 1.0]), np.array([0.2, 0.4, 0.6])
    plans = r.plan(lam, t_p), s.plan(lam, t_p)
    for field in plans[0].__dataclass_fields__:
        a, b = (np.asarray(getattr(p, field)) for p in plans)
        assert a.shape == b.shape and a.dtype.kind == b.dtype.kind, field
    assert r.drone_state.shape == s.drone_state.shape and r.gate_states().shape == s.gate_states().shape
    infos = [env.step(action)[4] for env in (real, stub)]
    assert set(infos[1]) <= set(infos[0])
    for key in infos[1]:
        assert np.shape(infos[0][key]) == np.shape(infos[1][key]), key


def test_the_stub_is_a_gymnasium_env_and_deterministic():
    check_env(gym.make(STUB_ID).unwrapped, skip_render_check=True)
    traces = []
    for _ in range(2):
        env = gym.make(STUB_ID)
        obs, _ = env.reset(seed=5)
        trace = [obs]
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(np.array([-1.0, 0.2], np.float32))
            trace.append(obs)
            done = terminated or truncated
        traces.append(np.array(trace))
    np.testing.assert_array_equal(*traces)
    assert terminated and np.isfinite(info["gate_errors_m"][0])


def test_timing_the_gate_is_what_the_stub_rewards():
    """Planning the passing time (lambda 0, best t_p) beats following the gate (lambda 1)."""
    env = gym.make(STUB_ID)
    errors = {}
    for name, lam in (("pass", 0.0), ("follow", 1.0)):
        out = []
        for seed in range(10):
            env.reset(seed=seed)
            core, done = env.unwrapped, False
            while not done:
                grid = core.passing_time_grid(0.05)
                t_p = grid[core.plan(lam, grid).best()]
                _, _, terminated, truncated, info = env.step(core.decision_to_action(lam, t_p))
                done = terminated or truncated
            out.append(info["gate_errors_m"][0])
        errors[name] = np.mean(out)
    assert errors["pass"] < 0.5 * errors["follow"], errors
