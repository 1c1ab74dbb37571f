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
from hympc_env.quadrotor import casadi_dynamics, hover_state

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


def test_structured_jacobians_equal_the_full_forward_mode_bit_for_bit():
    """The Jacobian that skips the position and velocity columns writes exactly what the full
    forward mode computes (so skipping them changed no solve), at rest and in flight."""
    rng = np.random.default_rng(1)
    for k in range(300):
        x = rng.normal(size=10) * (10.0 if k % 3 else 0.01)
        u = rng.normal(size=4) * 6.0
        if k % 5 == 0:
            x[3:6], u[1:] = 0.0, 0.0  # hover-like: many exact zeros
        a_ext = np.array([0.0, 0.0, -G]) + (rng.normal(size=3) if k % 2 else 0.0)
        out = [(np.empty((10, 10)), np.empty((10, 4))) for _ in range(2)]
        fast_mpc._rk4_jac_ws(x, u, a_ext, DT, *out[0], *fast_mpc._jac_workspace())
        fast_mpc._rk4_jac_dense(x, u, a_ext, DT, *out[1], *fast_mpc._jac_workspace())
        for mine, full in zip(out[0], out[1], strict=True):
            np.testing.assert_array_equal(mine.view(np.int64), full.view(np.int64))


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


# The agreement with the CasADi reference on closed-loop states: tests/test_planner_agreement.py.
