"""The paper's swinging gate (SPEC section 3, the ``planar`` gate model) and gate-plane
crossing detection (paper eq. 14). The other gate models are tested in test_gate_models.py."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hympc_env.config import EnvConfig
from hympc_env.gate_models import PlanarGate, opening_corners, point_in_opening
from hympc_env.traversal import GATE_NORMAL, find_crossings

CFG = EnvConfig()


def make_pendulum(damping: float = CFG.gate_damping_per_s) -> PlanarGate:
    return PlanarGate(CFG.gate_pivot_m, CFG.gate_arm_length_m, damping, CFG.gravity_mps2)


def gate_state(pend: PlanarGate, theta, theta_dot) -> np.ndarray:
    return pend.pose(np.stack(np.broadcast_arrays(np.float64(theta), np.float64(theta_dot)), axis=-1))


def rotate_x(v: np.ndarray, theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) @ v


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    w, r = q[0], q[1:]
    return v + 2.0 * np.cross(r, np.cross(r, v) + w * v)


# --- 5. pendulum -----------------------------------------------------------------------------------


def test_small_angle_matches_harmonic_oscillator():
    pend = make_pendulum(damping=0.0)
    theta0, dt, n = 0.01, CFG.dt_s, 100  # 2 s
    states = pend.rollout(np.array([theta0, 0.0]), dt, n, CFG.sim_substeps)
    assert states.shape == (n + 1, 10)
    t = dt * np.arange(n + 1)
    thetas = np.array([pend.state_from_pose(s)[0] for s in states])
    omega = np.sqrt(CFG.gravity_mps2 / CFG.gate_arm_length_m)
    expected = theta0 * np.cos(omega * t)
    # nonlinearity shifts the frequency by ~theta0^2/16 -> < 1e-6 rad over 2 s
    np.testing.assert_allclose(thetas, expected, rtol=0, atol=1e-6)
    # and the positions are those of the pendulum at that angle
    y_expected = CFG.gate_pivot_m[1] + CFG.gate_arm_length_m * np.sin(expected)
    np.testing.assert_allclose(states[:, 1], y_expected, atol=3e-6)


def test_pendulum_conserves_energy_without_damping_and_loses_it_with():
    def energy(pend, theta, theta_dot):
        length, g = pend.arm_length_m, pend.gravity_mps2
        return 0.5 * length**2 * theta_dot**2 + g * length * (1.0 - np.cos(theta))

    for damping in (0.0, CFG.gate_damping_per_s):
        pend = make_pendulum(damping)
        th, om = np.float64(0.7), np.float64(0.2)
        energies = [energy(pend, th, om)]
        for _ in range(250):
            th, om = pend.step(np.array([th, om]), CFG.dt_s, CFG.sim_substeps)
            energies.append(energy(pend, th, om))
        energies = np.array(energies)
        if damping == 0.0:
            np.testing.assert_allclose(energies, energies[0], rtol=1e-7)
        else:
            assert np.all(np.diff(energies) <= 1e-12)
            assert energies[-1] < 0.9 * energies[0]
            # dE/dt = -b L^2 theta'^2 < 0: the loss matches the damping rate to first order
            assert energies[-1] > energies[0] * np.exp(-2 * damping * 5.0) * 0.95


def test_compiled_rollout_repeats_the_step_exactly():
    pend = make_pendulum()
    rolled = pend.rollout_states(np.array([0.7, -0.3]), CFG.dt_s, 30, CFG.sim_substeps)
    state = np.array([0.7, -0.3])
    for k in range(1, 31):
        state = pend.step(state, CFG.dt_s, CFG.sim_substeps)
        np.testing.assert_allclose(rolled[k], state, rtol=0, atol=1e-14)


def test_gate_velocity_is_derivative_of_position():
    pend = make_pendulum()
    dt = 1e-3
    states = pend.rollout(np.array([0.6, -0.2]), dt, 400, 4)
    fd = (states[2:, :3] - states[:-2, :3]) / (2 * dt)
    np.testing.assert_allclose(states[1:-1, 3:6], fd, atol=1e-5)
    assert np.max(np.abs(states[:, 4])) > 0.5  # the gate actually moves
    np.testing.assert_array_equal(states[:, 3], 0.0)  # no motion along the normal
    np.testing.assert_array_equal(states[:, 0], CFG.gate_pivot_m[0])


@settings(max_examples=50, deadline=None)
@given(theta=st.floats(-3.0, 3.0), theta_dot=st.floats(-3.0, 3.0))
def test_state_from_pose_inverts_pose(theta, theta_dot):
    pend = make_pendulum()
    state = gate_state(pend, np.float64(theta), np.float64(theta_dot))
    th, om = pend.state_from_pose(state)
    assert th == pytest.approx(theta, abs=1e-12)
    assert om == pytest.approx(theta_dot, abs=1e-12)


@settings(max_examples=50, deadline=None)
@given(theta=st.floats(-1.5, 1.5), theta_dot=st.floats(-2.0, 2.0))
def test_gate_geometry_and_orientation(theta, theta_dot):
    pend = make_pendulum()
    state = gate_state(pend, np.float64(theta), np.float64(theta_dot))
    pivot = np.array(CFG.gate_pivot_m)
    length = CFG.gate_arm_length_m
    np.testing.assert_allclose(
        state[:3], pivot + length * np.array([0, np.sin(theta), -np.cos(theta)]), atol=1e-12
    )
    q = state[6:]
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_array_equal(q[2:], 0.0)  # rotation about x only
    # the gate normal stays the world x axis
    np.testing.assert_allclose(quat_rotate(q, np.array([1.0, 0, 0])), GATE_NORMAL, atol=1e-14)
    # the quaternion is the rotation by theta about x (arm hangs along the gate's -z)
    for v in np.eye(3):
        np.testing.assert_allclose(quat_rotate(q, v), rotate_x(v, theta), atol=1e-12)
    np.testing.assert_allclose(pivot + quat_rotate(q, np.array([0, 0, -length])), state[:3], atol=1e-12)


def test_gate_state_batched_shape_and_rest_state():
    pend = make_pendulum()
    th = np.zeros((2, 3))
    out = gate_state(pend, th, th)
    assert out.shape == (2, 3, 10)
    rest = pend.rest_pose()
    np.testing.assert_allclose(rest, [2.0, 0.0, 1.0, 0, 0, 0, 1, 0, 0, 0])
    np.testing.assert_array_equal(pend.normals(out), np.broadcast_to(GATE_NORMAL, (2, 3, 3)))
    np.testing.assert_array_equal(GATE_NORMAL, [1.0, 0.0, 0.0])


def test_rollout_starts_at_initial_condition():
    pend = make_pendulum()
    states = pend.rollout(np.array([0.3, 0.1]), CFG.dt_s, 5, 4)
    np.testing.assert_allclose(states[0], gate_state(pend, np.float64(0.3), np.float64(0.1)))
    th, om = pend.step(np.array([0.3, 0.1]), CFG.dt_s, 4)
    np.testing.assert_allclose(states[1], gate_state(pend, th, om))


def test_opening_corners_and_point_in_opening():
    pend = make_pendulum()
    theta = 0.4
    state = gate_state(pend, np.float64(theta), np.float64(0.0))
    corners = opening_corners(state, CFG.gate_width_m, CFG.gate_height_m)
    assert corners.shape == (5, 3)
    np.testing.assert_allclose(corners[0], corners[-1])
    np.testing.assert_allclose(corners[:4].mean(axis=0), state[:3], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(corners[1] - corners[0]), CFG.gate_width_m)
    np.testing.assert_allclose(np.linalg.norm(corners[2] - corners[1]), CFG.gate_height_m)
    gate_y = rotate_x(np.array([0.0, 1.0, 0.0]), theta)
    gate_z = rotate_x(np.array([0.0, 0.0, 1.0]), theta)
    centre = state[:3]
    assert point_in_opening(centre, state, 1.0, 0.8)
    assert point_in_opening(centre + 0.49 * gate_y, state, 1.0, 0.8)
    assert not point_in_opening(centre + 0.51 * gate_y, state, 1.0, 0.8)
    assert point_in_opening(centre - 0.39 * gate_z, state, 1.0, 0.8)
    assert not point_in_opening(centre - 0.41 * gate_z, state, 1.0, 0.8)
    # 0.45 m along the gate's own z is beyond the 0.4 m half-height
    assert not point_in_opening(centre + 0.45 * gate_z, state, 1.0, 0.8)


# --- 6. crossings -------------------------------------------------------------------------------


def line(start, velocity, dt, n):
    t = dt * np.arange(n)[:, None]
    return np.asarray(start, float) + t * np.asarray(velocity, float)


def test_straight_line_crossing_static_gate():
    dt = 0.1
    drone = line([-1.0, 0.1, 0.2], [2.0, 0.0, 0.0], dt, 11)
    gate = np.array([0.05, 0.0, 0.0])
    c = find_crossings(drone, gate, dt)
    assert bool(c.crossed)
    assert int(c.step) == 6  # samples 5 (x=0) and 6 (x=0.2)
    assert float(c.fraction) == pytest.approx(0.25, abs=1e-12)
    assert float(c.time_s) == pytest.approx(0.525, abs=1e-12)
    np.testing.assert_allclose(c.point_m, [0.05, 0.1, 0.2], atol=1e-12)
    np.testing.assert_allclose(c.gate_point_m, [0.05, 0.0, 0.0], atol=1e-12)
    assert float(c.error_m) == pytest.approx(np.sqrt(0.05), abs=1e-12)


def test_crossing_with_moving_gate():
    dt = 0.1
    drone = line([-1.0, 0.1, 0.2], [2.0, 0.0, 0.0], dt, 11)
    gate = line([0.4, 0.0, 0.0], [-1.0, 0.5, 0.0], dt, 11)  # gate comes towards the drone
    c = find_crossings(drone, gate, dt)
    t_star = 1.4 / 3.0  # -1 + 2 t = 0.4 - t
    assert bool(c.crossed)
    assert float(c.time_s) == pytest.approx(t_star, abs=1e-12)
    assert int(c.step) == 5
    np.testing.assert_allclose(c.gate_point_m, [0.4 - t_star, 0.5 * t_star, 0.0], atol=1e-12)
    assert float(c.error_m) == pytest.approx(np.hypot(0.1 - 0.5 * t_star, 0.2), abs=1e-12)


def test_no_crossing_gives_nans():
    dt = 0.1
    drone = line([-3.0, 0.0, 1.0], [1.0, 0.0, 0.0], dt, 20)  # reaches x = -1.1
    c = find_crossings(drone, np.zeros(3), dt)
    assert not bool(c.crossed)
    assert int(c.step) == -1
    assert np.isnan(c.time_s) and np.isnan(c.error_m)
    assert np.all(np.isnan(c.point_m)) and np.all(np.isnan(c.gate_point_m))


def test_backward_crossing_does_not_count():
    dt = 0.1
    drone = line([1.0, 0.0, 0.0], [-2.0, 0.0, 0.0], dt, 11)  # front to back
    c = find_crossings(drone, np.zeros(3), dt)
    assert not bool(c.crossed)
    assert np.isnan(c.time_s)


def test_back_then_forward_counts_only_the_forward_crossing():
    dt = 0.1
    x = np.array([0.5, 0.1, -0.1, -0.3, -0.1, 0.3, 0.5])
    drone = np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)
    c = find_crossings(drone, np.zeros(3), dt)
    assert bool(c.crossed)
    assert int(c.step) == 5
    assert float(c.time_s) == pytest.approx(0.4 + 0.1 * 0.25, abs=1e-12)


def test_first_of_several_crossings_is_reported():
    dt = 0.1
    x = np.array([-0.2, 0.2, -0.2, 0.6])
    drone = np.stack([x, np.zeros(4), np.zeros(4)], axis=1)
    c = find_crossings(drone, np.zeros(3), dt)
    assert int(c.step) == 1
    assert float(c.time_s) == pytest.approx(0.05, abs=1e-12)


def test_landing_exactly_on_the_plane_counts_with_fraction_one():
    dt = 0.1
    x = np.array([-0.2, -0.1, 0.0, 0.1])
    drone = np.stack([x, np.zeros(4), np.ones(4)], axis=1)
    c = find_crossings(drone, np.zeros(3), dt)
    assert bool(c.crossed)
    assert int(c.step) == 2
    assert float(c.fraction) == pytest.approx(1.0)
    assert float(c.time_s) == pytest.approx(0.2)
    assert float(c.error_m) == pytest.approx(1.0)


def test_batched_crossings_match_per_trajectory():
    rng = np.random.default_rng(0)
    dt, n, batch = 0.02, 51, 12
    starts = np.column_stack([rng.uniform(-2, -0.1, batch), rng.normal(size=(batch, 2))])
    vels = np.column_stack([rng.uniform(-1, 4, batch), rng.normal(size=(batch, 2))])
    drones = np.stack([line(s, v, dt, n) for s, v in zip(starts, vels, strict=True)])
    gate = line([0.0, 0.0, 1.0], [0.5, 1.0, 0.0], dt, n)  # (T, 3), shared
    batched = find_crossings(drones, gate, dt)
    assert batched.crossed.shape == (batch,)
    assert batched.point_m.shape == (batch, 3)
    assert 0 < batched.crossed.sum() < batch  # both classes present
    for i in range(batch):
        single = find_crossings(drones[i], gate, dt)
        assert bool(single.crossed) == bool(batched.crossed[i])
        assert int(single.step) == int(batched.step[i])
        np.testing.assert_allclose(single.time_s, batched.time_s[i], equal_nan=True)
        np.testing.assert_allclose(single.error_m, batched.error_m[i], equal_nan=True)
        np.testing.assert_allclose(single.point_m, batched.point_m[i], equal_nan=True)
    # per-trajectory gate positions (B, T, 3) give the same answer
    per_traj = find_crossings(drones, np.broadcast_to(gate, drones.shape), dt)
    np.testing.assert_allclose(per_traj.time_s, batched.time_s, equal_nan=True)


def test_crossing_with_other_normal():
    dt = 0.1
    drone = line([0.0, -1.0, 0.0], [0.0, 2.0, 0.0], dt, 11)
    c = find_crossings(drone, np.zeros(3), dt, normal=np.array([0.0, 1.0, 0.0]))
    assert float(c.time_s) == pytest.approx(0.5)
    c_x = find_crossings(drone, np.zeros(3), dt)
    assert not bool(c_x.crossed)
