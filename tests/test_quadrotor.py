"""Quadrotor model (SPEC section 3): CasADi vs numpy agreement, hover, quaternions, physics."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hympc_env.config import EnvConfig
from hympc_env.quadrotor import (
    QUAT,
    QuadrotorSimulator,
    casadi_dynamics,
    hover_input,
    hover_state,
    normalize_quaternion,
    numpy_derivative,
    rk4_step,
    state_derivative,
)

CFG = EnvConfig()
G = CFG.gravity_mps2
DT = CFG.dt_s


def random_states(rng: np.random.Generator, n: int) -> np.ndarray:
    x = np.empty((n, 10))
    x[:, :3] = rng.uniform(-5.0, 5.0, (n, 3))
    x[:, 3:6] = rng.uniform(-4.0, 4.0, (n, 3))
    q = rng.normal(size=(n, 4))
    x[:, 6:] = q / np.linalg.norm(q, axis=1, keepdims=True)
    return x


def random_inputs(rng: np.random.Generator, n: int) -> np.ndarray:
    u = np.empty((n, 4))
    u[:, 0] = rng.uniform(CFG.thrust_min_mps2, CFG.thrust_max_mps2, n)
    u[:, 1:] = rng.uniform(-CFG.body_rate_max_radps, CFG.body_rate_max_radps, (n, 3))
    return u


def make_sim(thrust_factor: float = 1.0, substeps: int | None = None) -> QuadrotorSimulator:
    return QuadrotorSimulator(
        G,
        DT,
        CFG.sim_substeps if substeps is None else substeps,
        CFG.thrust_min_mps2,
        CFG.thrust_max_mps2,
        CFG.body_rate_max_radps,
        thrust_factor=thrust_factor,
    )


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def rotation_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def axis_quat(axis: str, angle: float) -> np.ndarray:
    q = np.zeros(4)
    q[0] = np.cos(0.5 * angle)
    q["xyz".index(axis) + 1] = np.sin(0.5 * angle)
    return q


# --- 1. model agreement ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def casadi_model():
    return casadi_dynamics(G, DT)


def test_casadi_f_matches_numpy_derivative(casadi_model):
    f, _ = casadi_model
    rng = np.random.default_rng(0)
    xs, us = random_states(rng, 100), random_inputs(rng, 100)
    for x, u in zip(xs, us, strict=True):
        sym = np.asarray(f(x, u)).reshape(-1)
        num = numpy_derivative(x, u, G)
        np.testing.assert_allclose(sym, num, rtol=0.0, atol=1e-9)


def test_casadi_step_matches_numpy_rk4(casadi_model):
    _, step = casadi_model
    rng = np.random.default_rng(1)
    xs, us = random_states(rng, 100), random_inputs(rng, 100)
    for x, u in zip(xs, us, strict=True):
        sym = np.asarray(step(x, u)).reshape(-1)
        num = rk4_step(lambda xx, uu: numpy_derivative(xx, uu, G), x, u, DT)
        np.testing.assert_allclose(sym, num, rtol=0.0, atol=1e-9)
        # and the step actually moves the state (the comparison is not vacuous)
        assert np.linalg.norm(num - x) > 1e-4


def test_casadi_step_with_substeps_matches_numpy():
    _, step = casadi_dynamics(G, DT, substeps=4)
    rng = np.random.default_rng(2)
    for x, u in zip(random_states(rng, 20), random_inputs(rng, 20), strict=True):
        sym = np.asarray(step(x, u)).reshape(-1)
        num = rk4_step(lambda xx, uu: numpy_derivative(xx, uu, G), x, u, DT, substeps=4)
        np.testing.assert_allclose(sym, num, rtol=0.0, atol=1e-9)


def test_numpy_derivative_matches_rotation_matrix_formula():
    """Independent check of eq. 1 with an explicit R(q) and quaternion product."""
    rng = np.random.default_rng(3)
    for x, u in zip(random_states(rng, 50), random_inputs(rng, 50), strict=True):
        q = x[QUAT]
        expected = np.concatenate(
            [
                x[3:6],
                rotation_matrix(q) @ np.array([0.0, 0.0, u[0]]) - np.array([0.0, 0.0, G]),
                0.5 * quat_mul(q, np.array([0.0, *u[1:]])),
            ]
        )
        np.testing.assert_allclose(numpy_derivative(x, u, G), expected, atol=1e-12)


def test_batched_derivative_equals_per_sample():
    rng = np.random.default_rng(4)
    xs, us = random_states(rng, 32), random_inputs(rng, 32)
    batched = numpy_derivative(xs, us, G)
    assert batched.shape == (32, 10)
    for i in range(32):
        np.testing.assert_allclose(batched[i], numpy_derivative(xs[i], us[i], G), rtol=0, atol=1e-15)
    # one input broadcast over many states
    one_u = numpy_derivative(xs, us[0], G)
    for i in range(32):
        np.testing.assert_allclose(one_u[i], numpy_derivative(xs[i], us[0], G), rtol=0, atol=1e-15)


def test_batched_simulator_step_equals_per_sample():
    rng = np.random.default_rng(5)
    xs, us = random_states(rng, 16), random_inputs(rng, 16)
    us[0, 0] = 50.0  # one out-of-bounds input, clipped per sample
    sim = make_sim()
    batched = sim.step(xs, us)
    assert batched.shape == (16, 10)
    for i in range(16):
        np.testing.assert_allclose(batched[i], sim.step(xs[i], us[i]), rtol=0, atol=1e-14)


def test_state_derivative_returns_ten_components():
    d = state_derivative(hover_state([0, 0, 0]), hover_input(G), G)
    assert len(d) == 10


# --- 2. hover ----------------------------------------------------------------------------------


@pytest.mark.parametrize("position", [(0.0, 0.0, 1.0), (-5.0, 0.0, 1.5), (3.0, -2.0, 7.0)])
def test_hover_is_equilibrium(position):
    x = hover_state(position)
    np.testing.assert_array_equal(x[:3], position)
    np.testing.assert_array_equal(x[3:], [0, 0, 0, 1, 0, 0, 0])
    u = hover_input(G)
    np.testing.assert_array_equal(u, [G, 0, 0, 0])
    np.testing.assert_allclose(np.array(state_derivative(x, u, G), dtype=float), 0.0, atol=1e-15)
    np.testing.assert_allclose(numpy_derivative(x, u, G), 0.0, atol=1e-15)
    sim = make_sim()
    state = x
    for _ in range(100):
        state = sim.step(state, u)
    np.testing.assert_allclose(state, x, atol=1e-12)


# --- 3. quaternion norm and clipping ---------------------------------------------------------------


@settings(max_examples=5, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    thrust_factor=st.floats(0.6, 1.0),
    substeps=st.integers(1, 4),
)
def test_quaternion_stays_unit_over_long_random_flight(seed, thrust_factor, substeps):
    """32 random-input flights of 200 steps (4 s), simulated as one batch."""
    rng = np.random.default_rng(seed)
    sim = make_sim(thrust_factor, substeps)
    x = normalize_quaternion(random_states(rng, 32))
    # inputs partly outside the bounds, to exercise the clip as well
    inputs = rng.uniform([0.0, -8.0, -8.0, -8.0], [25.0, 8.0, 8.0, 8.0], (200, 32, 4))
    for u in inputs:
        x = sim.step(x, u)
        assert np.all(np.isfinite(x))
        assert np.max(np.abs(np.linalg.norm(x[:, QUAT], axis=1) - 1.0)) < 1e-12


def test_unnormalised_rk4_drifts_but_simulator_renormalises():
    """The renormalisation is what keeps the norm: without it RK4 drifts at large rates."""
    rng = np.random.default_rng(7)
    x_raw = hover_state([0, 0, 1])
    x_sim = x_raw.copy()
    sim = make_sim()
    for u in random_inputs(rng, 150):
        x_raw = rk4_step(lambda xx, uu: numpy_derivative(xx, uu, G), x_raw, u, DT, CFG.sim_substeps)
        x_sim = sim.step(x_sim, u)
    assert abs(np.linalg.norm(x_raw[QUAT]) - 1.0) > 1e-12
    assert abs(np.linalg.norm(x_sim[QUAT]) - 1.0) < 1e-12


def test_normalize_quaternion_batched_and_copy():
    x = np.tile(hover_state([1, 2, 3]), (3, 1))
    x[:, 6:] = [[2.0, 0, 0, 0], [0, 3.0, 4.0, 0], [0, 0, 0, 0]]
    out = normalize_quaternion(x)
    np.testing.assert_allclose(out[0, 6:], [1, 0, 0, 0])
    np.testing.assert_allclose(out[1, 6:], [0, 0.6, 0.8, 0])
    np.testing.assert_array_equal(out[2, 6:], 0.0)  # zero quaternion left alone, no NaN
    np.testing.assert_array_equal(out[:, :6], x[:, :6])
    assert x[0, 6] == 2.0  # input untouched


def test_inputs_are_clipped_to_bounds():
    sim = make_sim()
    np.testing.assert_array_equal(sim.clip_input([100.0, 10.0, -10.0, 3.0]), [20.0, 6.0, -6.0, 3.0])
    np.testing.assert_array_equal(sim.clip_input([-1.0, -7.0, 7.0, -6.0]), [2.0, -6.0, 6.0, -6.0])
    x = hover_state([0, 0, 1])
    np.testing.assert_array_equal(sim.step(x, [100.0, 10.0, -10.0, 3.0]), sim.step(x, [20.0, 6.0, -6.0, 3.0]))
    # inside the bounds the input is applied unchanged
    u = np.array([12.0, 1.0, -2.0, 0.5])
    np.testing.assert_array_equal(sim.clip_input(u), u)


def test_thrust_factor_lowers_thrust_clip_only():
    sim = make_sim(thrust_factor=0.7)
    assert sim.u_high[0] == pytest.approx(0.7 * CFG.thrust_max_mps2)
    np.testing.assert_array_equal(sim.u_high[1:], CFG.body_rate_max_radps)
    np.testing.assert_array_equal(sim.u_low, [CFG.thrust_min_mps2, -6.0, -6.0, -6.0])
    np.testing.assert_allclose(sim.clip_input([20.0, 0, 0, 0]), [14.0, 0, 0, 0])
    # the degraded drone climbs slower under a full-thrust command
    x0 = hover_state([0, 0, 1])
    full, weak = make_sim(), sim
    xf, xw = x0, x0
    for _ in range(10):
        xf = full.step(xf, [20.0, 0, 0, 0])
        xw = weak.step(xw, [20.0, 0, 0, 0])
    t = 10 * DT
    assert xf[2] - 1.0 == pytest.approx(0.5 * (20.0 - G) * t**2, rel=1e-9)
    assert xw[2] - 1.0 == pytest.approx(0.5 * (14.0 - G) * t**2, rel=1e-9)


# --- 4. physics sanity ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("axis", "angle", "direction"),
    [
        ("y", 0.3, np.array([1.0, 0.0, 0.0])),  # nose down about body y -> forward (+x)
        ("y", -0.3, np.array([-1.0, 0.0, 0.0])),
        ("x", 0.3, np.array([0.0, -1.0, 0.0])),  # roll right about body x -> -y
        ("x", -0.3, np.array([0.0, 1.0, 0.0])),
    ],
)
def test_tilted_thrust_accelerates_horizontally(axis, angle, direction):
    x = hover_state([0, 0, 2])
    x[6:] = axis_quat(axis, angle)
    c = 12.0
    acc = numpy_derivative(x, np.array([c, 0, 0, 0]), G)[3:6]
    horizontal = acc.copy()
    horizontal[2] = 0.0
    np.testing.assert_allclose(horizontal, direction * c * np.sin(abs(angle)), atol=1e-12)
    assert acc[2] == pytest.approx(c * np.cos(angle) - G, abs=1e-12)


def test_free_fall_at_minimum_thrust():
    sim = make_sim()
    x0 = hover_state([0, 0, 5])
    x = x0
    n = 50
    for _ in range(n):
        x = sim.step(x, [0.0, 0.0, 0.0, 0.0])  # clipped to c_min
    t = n * DT
    a = CFG.thrust_min_mps2 - G
    assert x[2] == pytest.approx(5.0 + 0.5 * a * t**2, abs=1e-10)
    assert x[5] == pytest.approx(a * t, abs=1e-10)
    np.testing.assert_allclose(x[[0, 1, 3, 4]], 0.0, atol=1e-14)
    np.testing.assert_allclose(x[6:], [1, 0, 0, 0], atol=1e-14)


@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_constant_body_rate_from_level_gives_axis_rotation(axis):
    rate = 2.0
    u = np.array([G, 0.0, 0.0, 0.0])
    u[1 + "xyz".index(axis)] = rate
    sim = make_sim()
    x = hover_state([0, 0, 1])
    n = 25
    for _ in range(n):
        x = sim.step(x, u)
    np.testing.assert_allclose(x[6:], axis_quat(axis, rate * n * DT), atol=1e-9)


def test_body_rates_are_in_the_body_frame():
    """After pitching 90 deg, a body-x rate composes on the right: q(t) = q0 (x) q_x(w t)."""
    q0 = axis_quat("y", np.pi / 2)
    x = hover_state([0, 0, 1])
    x[6:] = q0
    sim = make_sim()
    n, rate = 20, 1.5
    for _ in range(n):
        x = sim.step(x, [G, rate, 0.0, 0.0])
    body = quat_mul(q0, axis_quat("x", rate * n * DT))
    world = quat_mul(axis_quat("x", rate * n * DT), q0)
    np.testing.assert_allclose(x[6:], body, atol=1e-9)
    assert np.linalg.norm(x[6:] - world) > 0.1


def test_positive_pitch_rate_moves_drone_forward():
    sim = make_sim()
    x = hover_state([0, 0, 1])
    for _ in range(10):
        x = sim.step(x, [G, 0.0, 1.0, 0.0])
    for _ in range(20):
        x = sim.step(x, [G, 0.0, 0.0, 0.0])
    assert x[3] > 0.1 and x[0] > 0.0
    assert abs(x[1]) < 1e-12 and abs(x[4]) < 1e-12
