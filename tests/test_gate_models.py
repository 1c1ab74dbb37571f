"""Gate models of SPEC section 10: periods, invariants, geometry, tilted-plane crossings, and
that the online mlp predictor learns each model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hympc_env.config import EnvConfig
from hympc_env.gate_models import (
    GATE_MODELS,
    AxialGate,
    PlanarGate,
    SlidingGate,
    SphericalGate,
    SpringGate,
    body_axes,
    make_gate_model,
    point_in_opening,
)
from hympc_env.gate_models.base import quat_rotate
from hympc_env.prediction_accuracy import draw_swings, prediction_rmse
from hympc_env.predictors import MLPPredictor, OraclePredictor
from hympc_env.traversal import find_crossings

CFG = EnvConfig()
DT, SUB = CFG.dt_s, CFG.sim_substeps
PIVOT = CFG.gate_pivot_m
L, G = CFG.gate_arm_length_m, CFG.gravity_mps2


def undamped(cls, **kw):
    return cls(PIVOT, L, 0.0, G, **kw)


def zero_crossing_period(signal: np.ndarray, dt: float) -> float:
    """Mean period from the upward zero crossings of a sampled signal (linear interpolation)."""
    up = np.flatnonzero((signal[:-1] < 0) & (signal[1:] >= 0))
    times = (up + signal[up] / (signal[up] - signal[up + 1])) * dt
    return float(np.mean(np.diff(times)))


@pytest.mark.parametrize(
    "model",
    [undamped(PlanarGate), undamped(AxialGate), undamped(SpringGate, spring_per_s2=73.6)],
    ids=["planar", "axial", "spring"],
)
def test_small_angle_period(model):
    states = model.rollout_states(np.array([0.01, 0.0]), DT, 1500, SUB)  # 30 s
    expected = 2 * math.pi / math.sqrt(G / L + model.spring_per_s2)
    assert model.small_angle_period_s() == pytest.approx(expected)
    # the amplitude 0.01 rad shifts the period by ~theta^2/16 (pendulum): well below 1e-4
    assert zero_crossing_period(states[:, 0], DT) == pytest.approx(expected, rel=2e-4)


def test_spring_gate_is_too_fast_to_follow():
    """SPEC section 10: same swing, shorter period, accelerations beyond the drone's ~17 m/s^2."""
    spring, planar = undamped(SpringGate, spring_per_s2=73.6), undamped(PlanarGate)
    assert 1.3 < 1.0 / spring.small_angle_period_s() < 1.5  # Hz
    assert spring.small_angle_period_s() < 0.3 * planar.small_angle_period_s()
    poses = spring.rollout(np.array([math.pi / 4, 0.0]), 0.002, 1000, 1)
    accel = np.diff(poses[:, 3:6], axis=0) / 0.002
    lateral_capacity = math.sqrt(CFG.thrust_max_mps2**2 - G**2)
    assert np.max(np.linalg.norm(accel, axis=1)) > 4 * lateral_capacity


@pytest.mark.parametrize("cls", [PlanarGate, AxialGate, SpringGate])
def test_pendulum_energy_is_conserved_without_damping_and_lost_with_it(cls):
    kw = {"spring_per_s2": 40.0} if cls is SpringGate else {}
    free = cls(PIVOT, L, 0.0, G, **kw)
    states = free.rollout_states(np.array([0.7, 0.3]), DT, 500, SUB)
    energy = np.array([free.energy_per_ml2(s) for s in states])
    np.testing.assert_allclose(energy, energy[0], rtol=1e-6)
    damped = cls(PIVOT, L, 0.2, G, **kw)
    states = damped.rollout_states(np.array([0.7, 0.3]), DT, 500, SUB)
    energy = np.array([damped.energy_per_ml2(s) for s in states])
    assert np.all(np.diff(energy) <= 1e-12) and energy[-1] < 0.3 * energy[0]


def test_spherical_conserves_energy_and_vertical_angular_momentum():
    free = undamped(SphericalGate)
    start = free.sample_initial(np.random.default_rng(3), 1)[0]
    states = free.rollout_states(start, DT, 1000, SUB)  # 20 s
    energy = np.array([free.energy_per_mass(s) for s in states])
    lz = np.array([free.angular_momentum_z(s) for s in states])
    assert abs(lz[0]) > 0.1  # an orbit, not a planar swing
    np.testing.assert_allclose(energy, energy[0], rtol=1e-6)
    np.testing.assert_allclose(lz, lz[0], rtol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(states[:, :3], axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(states[:, :3] * states[:, 3:], axis=1), 0.0, atol=1e-12)
    damped = SphericalGate(PIVOT, L, 0.2, G)
    states = damped.rollout_states(start, DT, 1000, SUB)
    energy = np.array([damped.energy_per_mass(s) for s in states])
    assert energy[-1] < energy[0] - 0.5 * (energy[0] - (-G * L))  # more than half the swing energy gone


def test_spherical_swing_in_the_y_z_plane_is_the_planar_pendulum():
    theta, rate = 0.6, -0.4
    planar = undamped(PlanarGate).rollout(np.array([theta, rate]), DT, 200, SUB)
    r = np.array([0.0, math.sin(theta), -math.cos(theta)])
    r_dot = rate * np.array([0.0, math.cos(theta), math.sin(theta)])
    spherical = undamped(SphericalGate).rollout(np.concatenate([r, r_dot]), DT, 200, SUB)
    np.testing.assert_allclose(spherical, planar, atol=1e-7)


def _finite_difference_velocity(model, state):
    dt = 1e-4
    states = model.rollout_states(state, dt, 400, 4)
    poses = model.pose(states)
    fd = (poses[2:, :3] - poses[:-2, :3]) / (2 * dt)
    np.testing.assert_allclose(poses[1:-1, 3:6], fd, atol=1e-5)
    return poses


@pytest.mark.parametrize("name", list(GATE_MODELS))
def test_pose_velocity_is_the_derivative_of_position_and_quaternions_are_unit(name):
    model = make_gate_model(name, CFG.replace(gate_sliding_vertical_m=0.3), PIVOT)
    state = model.sample_initial(np.random.default_rng(1), 1)[0]
    poses = _finite_difference_velocity(model, state)
    np.testing.assert_allclose(np.linalg.norm(poses[:, 6:10], axis=1), 1.0, atol=1e-12)
    assert model.rest_pose().shape == (10,)
    assert model.normals(poses).shape == (poses.shape[0], 3)


@settings(max_examples=40, deadline=None)
@given(theta=st.floats(-1.2, 1.2), rate=st.floats(-2.0, 2.0))
def test_axial_gate_geometry(theta, rate):
    model = AxialGate(PIVOT, L, 0.05, G)
    pose = model.pose(np.array([theta, rate]))
    arm = np.array([math.sin(theta), 0.0, -math.cos(theta)])
    np.testing.assert_allclose(pose[:3], np.asarray(PIVOT) + L * arm, atol=1e-12)
    normal, width, height = body_axes(pose)
    np.testing.assert_allclose(normal, [math.cos(theta), 0.0, math.sin(theta)], atol=1e-12)
    np.testing.assert_allclose(model.normals(pose), normal, atol=1e-12)
    np.testing.assert_allclose(width, [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(height, -arm, atol=1e-12)  # the opening contains the arm
    # the centre moves along the normal: the plane comes and goes at L theta'
    np.testing.assert_allclose(pose[3:6], L * rate * normal, atol=1e-12)
    np.testing.assert_allclose(model.state_from_pose(pose), [theta, rate], atol=1e-12)


def test_spherical_frame_is_the_minimal_rotation_of_the_downward_arm():
    model = undamped(SphericalGate)
    for state in model.sample_initial(np.random.default_rng(0), 20):
        pose = model.pose(state)
        r = state[:3]
        np.testing.assert_allclose(quat_rotate(pose[6:10], np.array([0.0, 0.0, -1.0])), r, atol=1e-12)
        axis_of_rotation = np.cross([0.0, 0.0, -1.0], r)
        # minimal: the rotation axis is perpendicular to both arms (no twist about the arm)
        q = pose[6:10]
        np.testing.assert_allclose(np.cross(q[1:], axis_of_rotation), 0.0, atol=1e-12)
        np.testing.assert_allclose(model.state_from_pose(pose), state, atol=1e-12)


@pytest.mark.parametrize("tilt", [None, 0.4])
def test_spherical_initial_tilts_stay_within_their_bound(tilt):
    cfg = EnvConfig().replace(gate_models=("spherical",), gate_spherical_tilt_max_rad=tilt)
    model = make_gate_model("spherical", cfg, PIVOT)
    bound = cfg.gate_theta_max_rad if tilt is None else tilt
    r = model.sample_initial(np.random.default_rng(0), 2000)[:, :3]
    alpha, beta = np.arcsin(r[:, 1]), np.arctan2(r[:, 0], -r[:, 2])  # about x, about y
    for angle in (alpha, beta):
        assert np.all(np.abs(angle) <= bound + 1e-12) and np.max(np.abs(angle)) > 0.95 * bound


def test_sliding_gate_draws_its_motion_per_episode_and_hides_it_from_the_pose():
    model = SlidingGate((2.0, 0.0, 1.0), (0.5, 1.0), (0.5, 1.5), 0.2)
    states = model.sample_initial(np.random.default_rng(0), 200)
    phase, omega, amplitude, vertical = states.T
    assert np.all((0 <= phase) & (phase < 2 * math.pi))
    assert np.all((0.5 <= omega / (2 * math.pi)) & (omega / (2 * math.pi) <= 1.5))
    assert np.all((0.5 <= amplitude) & (amplitude <= 1.0)) and np.all(np.abs(vertical) <= 0.2)
    poses = model.rollout(states[0], DT, 100, SUB)
    t = DT * np.arange(101)
    np.testing.assert_allclose(poses[:, 1], amplitude[0] * np.sin(phase[0] + omega[0] * t), atol=1e-12)
    np.testing.assert_allclose(poses[:, 2], 1.0 + vertical[0] * np.cos(phase[0] + omega[0] * t), atol=1e-12)
    np.testing.assert_array_equal(model.normals(poses), np.broadcast_to([1.0, 0.0, 0.0], (101, 3)))
    assert model.state_from_pose(poses[0]) is None
    with pytest.raises(ValueError, match="model state"):
        OraclePredictor(model, DT, SUB).observe(poses[0])


def test_registry_builds_every_model_from_the_config_and_rejects_unknown_names():
    assert set(GATE_MODELS) == {"planar", "axial", "spring", "spherical", "sliding"}
    for name in GATE_MODELS:
        model = make_gate_model(name, CFG, PIVOT)
        assert model.name == name
        np.testing.assert_allclose(model.anchor_m, [2.0, 0.0, 1.0])
    assert make_gate_model("spring", CFG, PIVOT).spring_per_s2 == CFG.gate_spring_per_s2
    assert make_gate_model("planar", CFG, PIVOT).spring_per_s2 == 0.0
    with pytest.raises(ValueError, match="unknown gate model 'hoop'"):
        make_gate_model("hoop", CFG, PIVOT)


# --- crossings of a moving, tilted plane (SPEC section 10) ----------------------------------------


def test_crossing_a_plane_tilted_by_45_degrees():
    """Plane through the origin with normal (1, 0, 1)/sqrt 2; the drone flies along x at
    z = 0.5: s = (x + 0.5) / sqrt 2 changes sign at x = -0.5, not at x = 0."""
    dt = 0.1
    x = -1.0 + 0.2 * np.arange(11)  # -1.0 .. 1.0
    drone = np.stack([x, np.zeros(11), np.full(11, 0.5)], axis=1)
    normal = np.array([1.0, 0.0, 1.0]) / math.sqrt(2)
    c = find_crossings(drone, np.zeros(3), dt, normal)
    assert int(c.step) == 3  # x = -0.6 -> -0.4
    assert float(c.time_s) == pytest.approx(0.25, abs=1e-12)
    np.testing.assert_allclose(c.point_m, [-0.5, 0.0, 0.5], atol=1e-12)
    assert float(c.error_m) == pytest.approx(math.sqrt(0.5), abs=1e-12)


def test_crossing_a_moving_plane_whose_normal_turns():
    """Hand-made two-sample case: the gate moves and pitches between the samples; the instant
    is interpolated linearly in s = (p^q - p^g) . n_k, with each sample's own normal."""
    dt = 0.02
    drone = np.array([[0.0, 0.0, 1.0], [0.1, 0.0, 1.0]])
    gate = np.array([[0.2, 0.0, 1.0], [0.0, 0.0, 1.1]])
    n0 = np.array([1.0, 0.0, 0.0])
    n1 = np.array([math.cos(0.3), 0.0, math.sin(0.3)])
    s0 = (drone[0] - gate[0]) @ n0  # -0.2
    s1 = (drone[1] - gate[1]) @ n1  # 0.1 cos 0.3 - 0.1 sin 0.3 > 0
    frac = s0 / (s0 - s1)
    c = find_crossings(drone, gate, dt, np.stack([n0, n1]))
    assert bool(c.crossed) and 0 < frac < 1
    assert float(c.time_s) == pytest.approx(frac * dt, abs=1e-15)
    point = drone[0] + frac * (drone[1] - drone[0])
    centre = gate[0] + frac * (gate[1] - gate[0])
    assert float(c.error_m) == pytest.approx(np.linalg.norm(point - centre), abs=1e-15)
    # with the fixed normal +x the same samples cross at another instant
    fixed = find_crossings(drone, gate, dt)
    assert float(fixed.time_s) != pytest.approx(float(c.time_s), abs=1e-6)


def test_a_gate_sweeping_past_a_hovering_drone_is_a_crossing():
    """The axial gate can come to the drone: s turns positive with the drone still."""
    model = AxialGate((0.0, 0.0, 2.0), L, 0.0, G)
    poses = model.rollout(np.array([0.5, 0.0]), DT, 40, SUB)  # swings from +x back through 0
    drone = np.tile([0.3, 0.0, 0.05], (poses.shape[0], 1))
    c = find_crossings(drone, poses[:, :3], DT, model.normals(poses))
    assert bool(c.crossed) and float(c.error_m) < 0.4


def test_opening_test_uses_the_pitched_gates_own_axes():
    model = AxialGate(PIVOT, L, 0.0, G)
    pose = model.pose(np.array([0.5, 0.0]))
    _, width, height = body_axes(pose)
    centre = pose[:3]
    assert point_in_opening(centre + 0.39 * height, pose, 1.0, 0.8)
    assert not point_in_opening(centre + 0.41 * height, pose, 1.0, 0.8)
    assert not point_in_opening(centre + np.array([0.0, 0.0, 0.41]) * math.cos(0.5), pose, 1.0, 0.6)
    assert point_in_opening(centre + 0.49 * width, pose, 1.0, 0.8)


# --- prediction ------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(GATE_MODELS))
def test_oracle_predicts_every_model_exactly(name):
    model = make_gate_model(name, CFG, PIVOT)
    swings = draw_swings(model, 2, seed=5)
    rmse = prediction_rmse(OraclePredictor(model, DT, SUB), model, swings, DT, SUB, (0.5, 1.0), 2.0)
    assert max(rmse.values()) < 1e-6


# 1-s RMSE (m) of this mlp after watching 30 s of 5-s swings, measured: planar 0.034, axial
# 0.034, spring 0.067, spherical 0.22, sliding 0.60 (untrained: 1.8-2.8 m). The sliding gate's
# amplitude and frequency change per episode and two states barely show them: it stays hard.
LEARNED_1S_RMSE_M = {"planar": 0.1, "axial": 0.1, "spring": 0.2, "spherical": 0.4, "sliding": 0.9}
LEARNED_FRACTION = {"planar": 0.1, "axial": 0.1, "spring": 0.1, "spherical": 0.2, "sliding": 0.5}


@pytest.mark.parametrize("name", list(GATE_MODELS))
def test_mlp_predictor_learns_every_model(name):
    """SPEC section 10: the online mlp learns each model from watching (1-s RMSE)."""
    model = make_gate_model(name, CFG, PIVOT)
    predictor = MLPPredictor(DT, hidden=64, replay=16, seed=0)
    held_out = draw_swings(model, 2, seed=123)
    before = prediction_rmse(predictor, model, held_out, DT, SUB, (1.0,), 3.0)[1.0]
    rng = np.random.default_rng(7)
    for _ in range(5):  # 25 s of watching, a new initial state every 5 s
        states = model.rollout_states(model.sample_initial(rng, 1)[0], DT, 250, SUB)
        poses = model.pose(states)
        predictor.reset(poses[0])
        for pose in poses[1:]:
            predictor.observe(pose)
    after = prediction_rmse(predictor, model, held_out, DT, SUB, (1.0,), 3.0)[1.0]
    assert after < LEARNED_1S_RMSE_M[name]
    assert after < LEARNED_FRACTION[name] * before
