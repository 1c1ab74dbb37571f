"""The CasADi MPC (SPEC section 4): closed loop, bounds, fatrop vs IPOPT, plan layout."""

from __future__ import annotations

import multiprocessing

import numpy as np
import pytest

from hympc_env.config import EnvConfig, make_config
from hympc_env.mpc import MPCSolver
from hympc_env.quadrotor import QuadrotorSimulator, casadi_dynamics, hover_input, hover_state

CFG = EnvConfig()
H = CFG.horizon_steps
Q_G = np.array(CFG.q_target)
U_LOW = np.array([CFG.thrust_min_mps2, -6.0, -6.0, -6.0])
U_HIGH = np.array([CFG.thrust_max_mps2, 6.0, 6.0, 6.0])


@pytest.fixture(scope="module")
def solvers():
    return {"fatrop": MPCSolver(EnvConfig(), "fatrop"), "ipopt": MPCSolver(EnvConfig(), "ipopt")}


def waypoint_problem(waypoint, weight=100.0, last=10):
    target = hover_state(waypoint)
    reference = np.tile(target, (H, 1))
    weights = np.zeros((H, 10))
    weights[-last:, :3] = weight
    return reference, weights, target


def make_sim():
    return QuadrotorSimulator(
        CFG.gravity_mps2,
        CFG.dt_s,
        CFG.sim_substeps,
        CFG.thrust_min_mps2,
        CFG.thrust_max_mps2,
        CFG.body_rate_max_radps,
    )


# --- closed loop ---------------------------------------------------------------------------------


def test_closed_loop_reaches_static_waypoint(solvers):
    """fatrop (the default back-end) in closed loop; IPOPT is checked against it below."""
    solver = solvers["fatrop"]
    assert solver.kind == "fatrop"
    waypoint = np.array([1.0, 0.5, 1.5])
    reference, weights, target = waypoint_problem(waypoint)
    sim = make_sim()
    x = hover_state([0.0, 0.0, 1.0])
    guess = None
    failures = 0
    for _ in range(100):  # 2 s
        sol = solver.solve(x, reference, weights, target, Q_G, guess=guess)
        failures += not sol.ok
        assert np.all(sol.inputs >= U_LOW - 1e-6) and np.all(sol.inputs <= U_HIGH + 1e-6)
        x = sim.step(x, sol.inputs[0])
        guess = MPCSolver.shift(sol.states, sol.inputs)
    assert failures == 0
    assert np.linalg.norm(x[:3] - waypoint) < 0.1
    assert np.linalg.norm(x[3:6]) < 0.2  # nearly at rest
    assert abs(np.linalg.norm(x[6:]) - 1.0) < 1e-12


@pytest.mark.parametrize("kind", ["fatrop", "ipopt"])
def test_solution_is_consistent_with_model_and_x0(solvers, kind):
    solver = solvers[kind]
    x0 = hover_state([0.0, 0.0, 1.0])
    x0[3:6] = [0.5, -0.2, 0.1]
    reference, weights, target = waypoint_problem([1.0, 0.5, 1.5])
    sol = solver.solve(x0, reference, weights, target, Q_G)
    assert sol.ok, sol.status
    assert sol.states.shape == (H + 1, 10)
    assert sol.inputs.shape == (H, 4)
    assert sol.iterations > 0
    assert sol.solve_time_s > 0.0
    np.testing.assert_allclose(sol.states[0], x0, atol=1e-8)
    _, step = casadi_dynamics(CFG.gravity_mps2, CFG.dt_s)
    for k in range(H):
        nxt = np.asarray(step(sol.states[k], sol.inputs[k])).reshape(-1)
        np.testing.assert_allclose(sol.states[k + 1], nxt, atol=1e-6)
    # the plan ends near the target it was asked for
    assert np.linalg.norm(sol.states[-1, :3] - target[:3]) < 0.3


@pytest.mark.parametrize("kind", ["fatrop", "ipopt"])
def test_terminal_weight_alone_pulls_final_state_to_target(solvers, kind):
    x0 = hover_state([0.0, 0.0, 1.0])
    target = hover_state([0.8, -0.4, 1.3])
    no_stage = np.zeros((H, 10))
    reference = np.tile(x0, (H, 1))
    sol = solvers[kind].solve(x0, reference, no_stage, target, 10 * Q_G)
    assert sol.ok
    assert np.linalg.norm(sol.states[-1, :3] - target[:3]) < 0.05
    # without the terminal weight the same problem stays at hover
    idle = solvers[kind].solve(x0, reference, no_stage, target, np.zeros(10))
    assert idle.ok
    np.testing.assert_allclose(idle.states[:, :3], np.tile(x0[:3], (H + 1, 1)), atol=1e-5)


@pytest.mark.parametrize("kind", ["fatrop", "ipopt"])
def test_stage_weight_row_k_acts_on_state_k_plus_1(solvers, kind):
    """Row k of (r, W) is the reference of x_{k+1} (t = (k+1) d), not of x_k."""
    x0 = hover_state([0.0, 0.0, 1.0])
    row = 24
    reference = np.tile(hover_state([0.5, 0.0, 1.0]), (H, 1))
    weights = np.zeros((H, 10))
    weights[row, 0] = 1e5
    sol = solvers[kind].solve(x0, reference, weights, x0, np.zeros(10))
    assert sol.ok
    gaps = np.abs(sol.states[:, 0] - 0.5)
    assert int(np.argmin(gaps)) == row + 1
    assert gaps[row + 1] < 0.05


@pytest.mark.parametrize("kind", ["fatrop", "ipopt"])
def test_hover_problem_gives_hover(solvers, kind):
    x0 = hover_state([0.0, 0.0, 1.0])
    reference = np.tile(x0, (H, 1))
    weights = np.tile(Q_G, (H, 1))
    sol = solvers[kind].solve(x0, reference, weights, x0, Q_G)
    assert sol.ok
    np.testing.assert_allclose(sol.inputs, np.tile(hover_input(CFG.gravity_mps2), (H, 1)), atol=1e-4)
    np.testing.assert_allclose(sol.states, np.tile(x0, (H + 1, 1)), atol=1e-5)


@pytest.mark.parametrize("kind", ["fatrop", "ipopt"])
def test_aggressive_problem_respects_input_bounds(solvers, kind):
    reference, weights, target = waypoint_problem([3.0, 2.0, 4.0], weight=1000.0)
    sol = solvers[kind].solve(hover_state([0, 0, 1]), reference, weights, target, 10 * Q_G)
    assert sol.ok, sol.status
    assert np.all(sol.inputs >= U_LOW - 1e-6)
    assert np.all(sol.inputs <= U_HIGH + 1e-6)
    # the bounds are active (otherwise this test would not test them)
    assert sol.inputs[:, 0].max() > CFG.thrust_max_mps2 - 1e-3
    assert np.abs(sol.inputs[:, 1:]).max() > CFG.body_rate_max_radps - 1e-3


@pytest.mark.parametrize(
    ("waypoint", "weight", "scale"),
    [([1.0, 0.5, 1.5], 100.0, 1.0), ([3.0, 2.0, 4.0], 1000.0, 10.0), ([-1.0, 1.0, 0.5], 100.0, 1.0)],
)
def test_fatrop_and_ipopt_agree_on_first_control(solvers, waypoint, weight, scale):
    reference, weights, target = waypoint_problem(waypoint, weight=weight)
    x0 = hover_state([0, 0, 1])
    sol_f = solvers["fatrop"].solve(x0, reference, weights, target, scale * Q_G)
    sol_i = solvers["ipopt"].solve(x0, reference, weights, target, scale * Q_G)
    assert sol_f.ok and sol_i.ok
    relative = np.abs(sol_f.inputs[0] - sol_i.inputs[0]) / (U_HIGH - U_LOW)
    assert relative.max() < 1e-3, (sol_f.inputs[0], sol_i.inputs[0])


@pytest.mark.parametrize("kind", ["fatrop", "ipopt"])
def test_iteration_limit_reports_failure_without_raising(kind):
    cfg = make_config(horizon_steps=20, prediction_horizon_s=0.4)  # small, quick to build
    solver = MPCSolver(cfg, kind, max_iter=2)
    horizon = cfg.horizon_steps
    target = hover_state([3.0, 2.0, 4.0])
    weights = np.zeros((horizon, 10))
    weights[-5:, :3] = 1000.0
    sol = solver.solve(hover_state([0, 0, 1]), np.tile(target, (horizon, 1)), weights, target, Q_G)
    assert not sol.ok
    assert sol.states.shape == (horizon + 1, 10) and sol.inputs.shape == (horizon, 4)


def test_ipopt_non_finite_parameters_report_failure(solvers):
    reference, weights, target = waypoint_problem([1.0, 0.5, 1.5])
    x0 = hover_state([0, 0, 1])
    x0[0] = np.nan
    sol = solvers["ipopt"].solve(x0, reference, weights, target, Q_G)
    assert not sol.ok


def _solve_nan_in_child(solver, queue):
    reference, weights, target = waypoint_problem([1.0, 0.5, 1.5])
    reference[3, 1] = np.nan  # e.g. a diverged gate predictor
    sol = solver.solve(hover_state([0, 0, 1]), reference, weights, target, Q_G)
    queue.put(bool(sol.ok))


def test_fatrop_non_finite_parameters_report_failure_instead_of_hanging(solvers):
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(target=_solve_nan_in_child, args=(solvers["fatrop"], queue), daemon=True)
    child.start()
    child.join(timeout=3.0)
    hung = child.is_alive()
    if hung:
        child.kill()
        child.join()
    assert not hung, "MPCSolver('fatrop').solve did not return within 3 s on a NaN reference"
    assert queue.get(timeout=1.0) is False


def test_unknown_solver_raises():
    with pytest.raises(ValueError, match="unknown MPC solver"):
        MPCSolver(EnvConfig(), "osqp")


# --- plan layout ------------------------------------------------------------------------------


def test_pack_unpack_round_trip_and_layout(solvers):
    solver = solvers["fatrop"]
    rng = np.random.default_rng(0)
    states = rng.normal(size=(H + 1, 10))
    inputs = rng.normal(size=(H, 4))
    z = solver.pack(states, inputs)
    assert z.shape == (solver.n_var,) == (14 * H + 10,)
    # stage ordering [x0, u0, x1, u1, ..., xH]
    np.testing.assert_array_equal(z[:10], states[0])
    np.testing.assert_array_equal(z[10:14], inputs[0])
    np.testing.assert_array_equal(z[14:24], states[1])
    np.testing.assert_array_equal(z[-10:], states[H])
    s2, u2 = solver.unpack(z)
    np.testing.assert_array_equal(s2, states)
    np.testing.assert_array_equal(u2, inputs)
    np.testing.assert_array_equal(solver.pack(s2, u2), z)
    assert solver.n_eq == 10 * (H + 1)


def test_initial_guess_is_hover_in_place(solvers):
    x0 = hover_state([1.0, 2.0, 3.0])
    states, inputs = solvers["fatrop"].initial_guess(x0)
    np.testing.assert_array_equal(states, np.tile(x0, (H + 1, 1)))
    np.testing.assert_array_equal(inputs, np.tile(hover_input(CFG.gravity_mps2), (H, 1)))


def test_shift_drops_first_stage_and_repeats_last():
    states = np.arange(4 * 10, dtype=float).reshape(4, 10)
    inputs = np.arange(3 * 4, dtype=float).reshape(3, 4)
    s, u = MPCSolver.shift(states, inputs)
    assert s.shape == states.shape and u.shape == inputs.shape
    np.testing.assert_array_equal(s[:-1], states[1:])
    np.testing.assert_array_equal(s[-1], states[-1])
    np.testing.assert_array_equal(u[:-1], inputs[1:])
    np.testing.assert_array_equal(u[-1], inputs[-1])
    s[0, 0] = -1.0  # a new array, the plan it came from is untouched
    assert states[1, 0] == 10.0


@pytest.mark.parametrize("kind", ["fatrop", "ipopt"])
def test_warm_start_with_solution_is_accepted(solvers, kind):
    solver = solvers[kind]
    reference, weights, target = waypoint_problem([1.0, 0.5, 1.5])
    x0 = hover_state([0, 0, 1])
    cold = solver.solve(x0, reference, weights, target, Q_G)
    warm = solver.solve(x0, reference, weights, target, Q_G, guess=(cold.states, cold.inputs))
    assert cold.ok and warm.ok
    assert warm.iterations <= cold.iterations
    relative = np.abs(warm.inputs[0] - cold.inputs[0]) / (U_HIGH - U_LOW)
    assert relative.max() < 1e-3
    # a guess outside the bounds is clipped, and its x_0 replaced by the given x0
    bad_states = cold.states.copy()
    bad_states[0] += 5.0
    bad_inputs = cold.inputs.copy()
    bad_inputs[:, 0] = 100.0
    sol = solver.solve(x0, reference, weights, target, Q_G, guess=(bad_states, bad_inputs))
    assert sol.ok
    np.testing.assert_allclose(sol.states[0], x0, atol=1e-8)
    np.testing.assert_array_equal(bad_states[0], cold.states[0] + 5.0)  # guess not modified
