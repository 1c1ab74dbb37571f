"""The numba iLQR solver against the CasADi reference MPC."""

from __future__ import annotations

import casadi as ca
import gymnasium as gym
import numpy as np
import pytest

import hympc_env  # noqa: F401
from hympc_env import fast_mpc
from hympc_env.config import EnvConfig
from hympc_env.fast_mpc import ILQRSolver
from hympc_env.mpc import MPCSolver
from hympc_env.quadrotor import casadi_dynamics, hover_state
from hympc_env.rewards import trajectory_reward

G, DT = 9.81, 0.02


@pytest.fixture(scope="module")
def casadi_jacobian():
    _, step = casadi_dynamics(G, DT)
    x = ca.SX.sym("x", 10)
    u = ca.SX.sym("u", 4)
    nxt = step(x, u)
    return ca.Function("rk4_with_jacobians", [x, u], [nxt, ca.jacobian(nxt, x), ca.jacobian(nxt, u)])


def test_model_and_jacobians_match_casadi(casadi_jacobian):
    rng = np.random.default_rng(0)
    for _ in range(100):
        x = rng.normal(size=10)
        x[6:10] /= np.linalg.norm(x[6:10])
        u = np.array([rng.uniform(2, 20), *rng.uniform(-6, 6, size=3)])
        nxt, jx, ju = (np.array(v) for v in casadi_jacobian(x, u))
        np.testing.assert_allclose(fast_mpc.rk4_step(x, u, G, DT), nxt.ravel(), atol=1e-9)
        a, b = fast_mpc.rk4_jacobians(x, u, G, DT)
        np.testing.assert_allclose(a, jx, atol=1e-9)
        np.testing.assert_allclose(b, ju, atol=1e-9)


def test_reaches_static_waypoint_and_respects_bounds():
    cfg = EnvConfig()
    solver = ILQRSolver(cfg)
    horizon = cfg.horizon_steps
    waypoint = hover_state([1.0, 0.5, 1.5])
    reference = np.tile(waypoint, (horizon, 1))
    weight = np.zeros((horizon, 10))
    weight[-10:, :3] = 100.0
    x = hover_state([0.0, 0.0, 1.0])
    guess = None
    sim = gym.make("SwingingGate-v0", predictor="oracle", mpc_solver="ilqr").unwrapped.sim
    for _ in range(100):
        sol = solver.solve(x, reference, weight, waypoint, np.asarray(cfg.q_target), guess)
        assert sol.ok
        assert np.all(sol.inputs >= solver.u_low - 1e-9) and np.all(sol.inputs <= solver.u_high + 1e-9)
        x = sim.step(x, sol.inputs[0])
        guess = solver.shift(sol.states, sol.inputs)
    assert np.linalg.norm(x[:3] - waypoint[:3]) < 0.1


def test_non_finite_parameters_fail_cleanly():
    cfg = EnvConfig()
    solver = ILQRSolver(cfg)
    reference = np.tile(hover_state([1.0, 0.0, 1.0]), (cfg.horizon_steps, 1))
    reference[3, 1] = np.nan
    sol = solver.solve(hover_state([0, 0, 1]), reference, np.ones((50, 10)), reference[0], np.ones(10))
    assert not sol.ok and "non-finite" in sol.status


def _closed_loop_states(n_states: int, seed: int):
    """States visited by the env flown with random decisions (oracle predictor, iLQR)."""
    env = gym.make("SwingingGate-v0", predictor="oracle", mpc_solver="ilqr")
    core = env.unwrapped
    rng = np.random.default_rng(seed)
    samples = []
    episode = 0
    while len(samples) < n_states:
        env.reset(seed=seed + episode)
        episode += 1
        for step in range(60):
            action = rng.uniform(-1, 1, size=2).astype(np.float32)
            if step % 6 == 3:
                lam = float(rng.choice([0.0, rng.uniform(0, 1)]))
                samples.append(
                    dict(
                        x0=core.drone_state,
                        lam=lam,
                        terms=core.cost_terms(np.full(51, lam), core.passing_time_grid()),
                        target=core.target_state(),
                        guess=core._shifted_plan(),
                        gate=core.gate_prediction()[: core.cfg.horizon_steps + 1],
                    )
                )
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated or len(samples) >= n_states:
                break
    return core, samples


def test_agrees_with_casadi_reference_on_closed_loop_states():
    """On 50 closed-loop states, both solvers pick (nearly) the same t_p for a lambda, with
    the same first control and R(Gamma) (the issue's acceptance test)."""
    core, samples = _closed_loop_states(50, seed=11)
    cfg = core.cfg
    fast = ILQRSolver(cfg)
    reference = MPCSolver(cfg, "fatrop")
    grid = core.passing_time_grid()
    u_range = fast.u_high - fast.u_low
    same_tp, control_ok, reward_close = 0, 0, 0
    for s in samples:
        terms = s["terms"]
        args = (s["x0"], terms.reference, terms.weight, s["target"], terms.terminal_weight)
        order = np.arange(grid.size)
        sol_fast = fast.solve_many(*args, guess=s["guess"], order=order)
        sol_ref = reference.solve_many(*args, guess=s["guess"], order=order)
        rewards = []
        for sols in (sol_fast, sol_ref):
            states = np.stack([q.states for q in sols])
            rewards.append(trajectory_reward(states, s["gate"], grid, cfg.dt_s, core.reward_params)[0])
        best_fast, best_ref = int(np.argmax(rewards[0])), int(np.argmax(rewards[1]))
        same_tp += abs(best_fast - best_ref) <= 1
        u_fast = sol_fast[best_ref].inputs[0]
        u_ref = sol_ref[best_ref].inputs[0]
        control_ok += bool(np.all(np.abs(u_fast - u_ref) <= 0.02 * u_range))
        r_fast, r_ref = rewards[0][best_ref], rewards[1][best_ref]
        reward_close += abs(r_fast - r_ref) <= 0.05 * abs(r_ref) + 0.05
    n = len(samples)
    assert same_tp >= 0.95 * n, (same_tp, n)
    assert control_ok >= 0.95 * n, (control_ok, n)
    assert reward_close >= 0.95 * n, (reward_close, n)
