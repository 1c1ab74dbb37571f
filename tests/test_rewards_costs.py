"""R(Gamma) (SPEC section 6) and the hybrid / standard MPC cost numbers (SPEC section 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hympc_env.config import EnvConfig, make_config
from hympc_env.gate_models import PlanarGate
from hympc_env.mpc_cost import (
    hybrid_cost_terms,
    interpolate_states,
    standard_cost_terms,
    temporal_weight,
)
from hympc_env.rewards import TrajectoryRewardParams, trajectory_reward

CFG = EnvConfig()
H = CFG.horizon_steps
DT = CFG.dt_s

# --- 7. trajectory reward -------------------------------------------------------------------------


def hand_reward(drone, gate, t_p, dt, varrho, centre, crossed, success, omega):
    """R(Gamma) written out term by term."""
    total = 0.0
    for k in range(1, len(drone)):
        t = k * dt
        psi = math.exp(-varrho * (t - centre) ** 2)
        d2 = sum((drone[k][i] - gate[k][i]) ** 2 for i in range(3))
        total -= psi * d2
    if crossed:
        total -= t_p
        if not success:
            total -= omega
    return total


def straight(x0, dx, y, n):
    traj = np.zeros((n, 10))
    traj[:, 0] = x0 + dx * np.arange(n)
    traj[:, 1] = y
    traj[:, 2] = 1.0
    traj[:, 6] = 1.0
    return traj


@pytest.fixture
def small_problem():
    """H = 4 steps of 0.25 s, static gate at (0, 0, 1)."""
    dt, n = 0.25, 5
    gate = np.zeros((n, 10))
    gate[:, 2] = 1.0
    gate[:, 6] = 1.0
    success = straight(-0.6, 0.4, 0.1, n)  # crosses at t = 0.375 with error 0.1
    failure = straight(-0.6, 0.4, 0.5, n)  # crosses with error 0.5 > 0.3
    never = straight(-2.0, 0.2, 0.1, n)  # reaches x = -1.2
    return dt, gate, np.stack([success, failure, never])


def test_trajectory_reward_three_classes(small_problem):
    dt, gate, drones = small_problem
    params = TrajectoryRewardParams()
    assert (params.spread_per_s2, params.success_radius_m, params.failure_penalty) == (10.0, 0.3, 99999.0)
    t_p = np.array([0.5, 0.25, 0.75])
    reward, crossed, error = trajectory_reward(drones, gate, t_p, dt, params)
    np.testing.assert_array_equal(crossed, [True, True, False])
    np.testing.assert_allclose(error[:2], [0.1, 0.5], atol=1e-12)
    assert np.isnan(error[2])
    t_h = 4 * dt
    expected = [
        hand_reward(drones[0], gate, 0.5, dt, 10.0, 0.5, True, True, 99999.0),
        hand_reward(drones[1], gate, 0.25, dt, 10.0, 0.25, True, False, 99999.0),
        hand_reward(drones[2], gate, 0.75, dt, 10.0, t_h, False, False, 99999.0),
    ]
    np.testing.assert_allclose(reward, expected, rtol=1e-12)
    # spot values: the failure is dominated by -Omega, the non-crossing has no -t_p
    assert reward[1] < -99999.0
    assert -10.0 < reward[0] < -0.5
    # not crossed: psi centred on t_H, independent of t_p
    r_other, _, _ = trajectory_reward(drones[2:], gate, np.array([0.0]), dt, params)
    np.testing.assert_allclose(r_other, reward[2:], rtol=1e-14)
    # crossed: psi centred on t_p (a different t_p changes the sum, not only the -t_p term)
    r_shift, _, _ = trajectory_reward(drones[:1], gate, np.array([0.75]), dt, params)
    expected_shift = hand_reward(drones[0], gate, 0.75, dt, 10.0, 0.75, True, True, 99999.0)
    np.testing.assert_allclose(r_shift, [expected_shift], rtol=1e-12)


def test_trajectory_reward_uses_positions_only_and_batched_gate(small_problem):
    dt, gate, drones = small_problem
    params = TrajectoryRewardParams()
    t_p = np.array([0.5, 0.25, 0.75])
    base, _, _ = trajectory_reward(drones, gate, t_p, dt, params)
    noisy = drones.copy()
    noisy[:, :, 3:] += np.random.default_rng(0).normal(size=noisy[:, :, 3:].shape)
    r_noisy, _, _ = trajectory_reward(noisy, np.broadcast_to(gate, drones.shape), t_p, dt, params)
    np.testing.assert_allclose(r_noisy, base, rtol=1e-14)
    r_pos, _, _ = trajectory_reward(drones[..., :3], gate[:, :3], t_p, dt, params)
    np.testing.assert_allclose(r_pos, base, rtol=1e-14)


def test_trajectory_reward_parameters_are_used(small_problem):
    dt, gate, drones = small_problem
    params = TrajectoryRewardParams(spread_per_s2=2.0, success_radius_m=0.6, failure_penalty=7.0)
    t_p = np.array([0.5, 0.25, 0.75])
    reward, _, _ = trajectory_reward(drones, gate, t_p, dt, params)
    expected = [
        hand_reward(drones[0], gate, 0.5, dt, 2.0, 0.5, True, True, 7.0),
        hand_reward(drones[1], gate, 0.25, dt, 2.0, 0.25, True, True, 7.0),  # 0.5 < 0.6 now
        hand_reward(drones[2], gate, 0.75, dt, 2.0, 4 * dt, False, False, 7.0),
    ]
    np.testing.assert_allclose(reward, expected, rtol=1e-12)


def test_trajectory_reward_prefers_the_accurate_trajectory():
    params = TrajectoryRewardParams()
    gate = np.zeros((H + 1, 10))
    gate[:, 2] = 1.5
    gate[:, 6] = 1.0
    good = straight(-1.0, 2.0 * DT, 0.05, H + 1)
    bad = straight(-1.0, 2.0 * DT, 0.25, H + 1)
    good[:, 2] = bad[:, 2] = 1.5
    reward, crossed, error = trajectory_reward(np.stack([good, bad]), gate, np.array([0.5, 0.5]), DT, params)
    assert crossed.all()
    np.testing.assert_allclose(error, [0.05, 0.25], atol=1e-12)
    assert reward[0] > reward[1]


# --- 8. cost builder -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def gates():
    pend = PlanarGate(CFG.gate_pivot_m, CFG.gate_arm_length_m, CFG.gate_damping_per_s, CFG.gravity_mps2)
    prediction = pend.rollout(np.array([0.5, 0.2]), DT, CFG.prediction_steps, CFG.sim_substeps)  # (P+1, 10)
    gate_now = pend.pose(np.array([-0.3, 0.4]))  # differs from prediction[0]
    return gate_now, prediction


def temporal(t_ref):
    times = DT * np.arange(1, H + 1)
    return np.exp(-CFG.temporal_spread_per_s2 * (times - t_ref) ** 2)


def test_pure_following(gates):
    gate_now, prediction = gates
    t_p = 0.4
    terms = hybrid_cost_terms(CFG, np.array([1.0]), np.array([t_p]), gate_now, prediction)
    assert terms.reference.shape == (1, H, 10)
    assert terms.weight.shape == (1, H, 10)
    assert terms.terminal_weight.shape == (1, 10)
    q_f = np.array(CFG.q_follow)
    np.testing.assert_allclose(terms.weight[0], temporal(t_p)[:, None] * q_f[None, :], rtol=1e-14)
    positive = terms.weight[0] > 0
    assert positive.sum() == H * np.count_nonzero(q_f)
    np.testing.assert_allclose(terms.reference[0][positive], np.broadcast_to(gate_now, (H, 10))[positive])
    np.testing.assert_array_equal(terms.terminal_weight[0], 0.0)


def test_pure_passing(gates):
    gate_now, prediction = gates
    t_p = 0.4  # a grid point: the predicted state at t_p is sample 20
    terms = hybrid_cost_terms(CFG, np.array([0.0]), np.array([t_p]), gate_now, prediction)
    np.testing.assert_allclose(terms.weight[0], temporal(t_p)[:, None] * np.array(CFG.q_pass)[None, :])
    np.testing.assert_allclose(terms.reference[0], np.broadcast_to(prediction[20], (H, 10)), atol=1e-12)
    np.testing.assert_array_equal(terms.terminal_weight[0], CFG.q_target)


def test_weights_peak_at_passing_time(gates):
    gate_now, prediction = gates
    for t_p in (0.0, 0.3, 1.0):
        terms = hybrid_cost_terms(CFG, np.array([0.0]), np.array([t_p]), gate_now, prediction)
        peak = int(np.argmax(terms.weight[0, :, 1]))
        # t_k = (k+1) d for row k; t_p = 0 peaks at the first state x_1
        assert abs((peak + 1) * DT - max(t_p, DT)) < 1e-9


def quadratic(terms, b, x, target):
    """sum_k (x_k - r_k)^T W_k (x_k - r_k) + terminal, for x (H+1, 10) (row 0 = x_0 unused)."""
    stage = np.sum(terms.weight[b] * (x[1:] - terms.reference[b]) ** 2)
    return stage + np.sum(terms.terminal_weight[b] * (x[-1] - target) ** 2)


def direct_hybrid(cfg, lam, t_p, gate_now, gate_pass, x, target):
    """lambda * c_follow + (1 - lambda) * c_pass without L_u, written from the SPEC."""
    times = cfg.dt_s * np.arange(1, cfg.horizon_steps + 1)
    t_f = t_p if cfg.follow_time_s is None else cfg.follow_time_s
    xi_f = np.exp(-cfg.temporal_spread_per_s2 * (times - t_f) ** 2)
    xi_p = np.exp(-cfg.temporal_spread_per_s2 * (times - t_p) ** 2)
    q_f, q_p, q_g = (np.array(v) for v in (cfg.q_follow, cfg.q_pass, cfg.q_target))
    follow = np.sum(xi_f[:, None] * q_f * (x[1:] - gate_now) ** 2)
    passing = np.sum(xi_p[:, None] * q_p * (x[1:] - gate_pass) ** 2) + np.sum(q_g * (x[-1] - target) ** 2)
    return lam * follow + (1.0 - lam) * passing


@pytest.mark.parametrize(
    "cfg",
    [
        CFG,
        make_config(
            q_follow=[1, 50, 80, 2, 5, 20, 3, 10, 4, 1], q_pass=[0, 100, 100, 0, 10, 10, 10, 10, 10, 10]
        ),
        make_config(follow_time_s=0.1),
    ],
    ids=["defaults", "q_follow!=q_pass", "t_f fixed"],
)
@pytest.mark.parametrize("lam", [0.0, 0.25, 0.5, 0.9, 1.0])
def test_hybrid_quadratic_equals_mixture_up_to_constant(gates, cfg, lam):
    gate_now, prediction = gates
    t_p = 0.37  # between grid points
    terms = hybrid_cost_terms(cfg, np.array([lam]), np.array([t_p]), gate_now, prediction)
    gate_pass = interpolate_states(prediction, DT, np.array([t_p]))[0]
    rng = np.random.default_rng(11)
    target = rng.normal(size=10)
    diffs = []
    values = []
    for _ in range(3):
        x = rng.normal(scale=2.0, size=(H + 1, 10))
        q = quadratic(terms, 0, x, target)
        d = direct_hybrid(cfg, lam, t_p, gate_now, gate_pass, x, target)
        diffs.append(q - d)
        values.append(d)
    scale = max(abs(v) for v in values)
    assert max(diffs) - min(diffs) < 1e-9 * scale
    # the quadratic form is not constant itself (the check is not vacuous)
    assert max(values) - min(values) > 1e-3 * scale


def test_hybrid_batch_matches_single_and_clips_lambda(gates):
    gate_now, prediction = gates
    lam = np.array([0.0, 0.3, 1.0, 0.7])
    t_p = np.array([0.2, 0.55, 0.9, 0.0])
    batch = hybrid_cost_terms(CFG, lam, t_p, gate_now, prediction)
    assert batch.reference.shape == (4, H, 10)
    for b in range(4):
        one = hybrid_cost_terms(CFG, lam[b : b + 1], t_p[b : b + 1], gate_now, prediction)
        np.testing.assert_allclose(batch.reference[b], one.reference[0])
        np.testing.assert_allclose(batch.weight[b], one.weight[0])
        np.testing.assert_allclose(batch.terminal_weight[b], one.terminal_weight[0])
    high = hybrid_cost_terms(CFG, np.array([1.7]), np.array([0.2]), gate_now, prediction)
    one = hybrid_cost_terms(CFG, np.array([1.0]), np.array([0.2]), gate_now, prediction)
    np.testing.assert_array_equal(high.weight, one.weight)
    low = hybrid_cost_terms(CFG, np.array([-0.5]), np.array([0.2]), gate_now, prediction)
    zero = hybrid_cost_terms(CFG, np.array([0.0]), np.array([0.2]), gate_now, prediction)
    np.testing.assert_array_equal(low.terminal_weight, zero.terminal_weight)


def test_temporal_weight():
    times = np.array([0.0, 0.5, 1.0])
    w = temporal_weight(times, np.array([0.5, 0.0]), 10.0)
    np.testing.assert_allclose(w, [[np.exp(-2.5), 1.0, np.exp(-2.5)], [1.0, np.exp(-2.5), np.exp(-10.0)]])


def test_interpolate_states(gates):
    _, prediction = gates
    grid = DT * np.arange(prediction.shape[0])
    np.testing.assert_allclose(interpolate_states(prediction, DT, grid), prediction, rtol=0, atol=1e-14)
    # between samples: positions and velocities are linear, the quaternion is renormalised
    mid = interpolate_states(prediction, DT, np.array([2.5 * DT]))[0]
    np.testing.assert_allclose(mid[:6], 0.5 * (prediction[2, :6] + prediction[3, :6]), atol=1e-14)
    q = 0.5 * (prediction[2, 6:] + prediction[3, 6:])
    np.testing.assert_allclose(mid[6:], q / np.linalg.norm(q), atol=1e-14)
    assert np.linalg.norm(mid[6:]) == pytest.approx(1.0, abs=1e-14)
    # clamped outside the sampled range
    out = interpolate_states(prediction, DT, np.array([-1.0, 5.0]))
    np.testing.assert_allclose(out[0], prediction[0], atol=1e-14)
    np.testing.assert_allclose(out[1], prediction[-1], atol=1e-14)


def test_standard_cost_terms(gates):
    _, prediction = gates
    terms = standard_cost_terms(CFG, prediction, batch=3)
    assert terms.reference.shape == (3, H, 10)
    np.testing.assert_array_equal(terms.weight, np.broadcast_to(CFG.q_pass, (3, H, 10)))
    np.testing.assert_array_equal(terms.terminal_weight, np.broadcast_to(CFG.q_target, (3, 10)))
    # x_k tracks the predicted gate at t_k = k d
    np.testing.assert_allclose(terms.reference[0], prediction[1 : H + 1], atol=1e-12)
    np.testing.assert_array_equal(terms.reference[1], terms.reference[0])
    # writable, independent copies
    terms.reference[0, 0, 0] = 123.0
    assert terms.reference[1, 0, 0] != 123.0
    # a shorter prediction: the last predicted state is held
    short = standard_cost_terms(CFG, prediction[:11])
    held = np.broadcast_to(prediction[10], (H - 10, 10))
    np.testing.assert_allclose(short.reference[0, 10:], held, atol=1e-12)
