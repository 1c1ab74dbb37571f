"""Algorithm 1's closed-form update and one decision on the env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hympc_env  # noqa: F401
from hympc_train.config import SearchConfig
from hympc_train.gaussian_search import gaussian_search, weighted_update


def closed_form(lambdas, rewards, zeta):
    w = np.exp(zeta * (rewards - rewards.max()))
    mu = np.sum(w * lambdas) / np.sum(w)
    delta = (np.sum(w) ** 2 - np.sum(w**2)) / np.sum(w)
    return mu, np.sqrt(np.sum(w * (lambdas - mu) ** 2) / delta)


def test_update_matches_hand_computation():
    lambdas = np.array([0.1, 0.4, 0.5, 0.8, 0.95])
    rewards = np.array([-3.0, -1.0, -1.2, -2.5, -0.9])
    mu, sigma = weighted_update(lambdas, rewards, zeta=3.0, sigma_min=0.01)
    mu_ref, sigma_ref = closed_form(lambdas, rewards, 3.0)
    assert mu == pytest.approx(mu_ref, rel=1e-12)
    assert sigma == pytest.approx(sigma_ref, rel=1e-12)
    # with equal rewards: plain mean and the unbiased sample std
    mu, sigma = weighted_update(lambdas, np.zeros(5), zeta=3.0, sigma_min=0.0)
    assert mu == pytest.approx(lambdas.mean())
    assert sigma == pytest.approx(lambdas.std(ddof=1))


def test_all_weight_on_one_sample_jumps_to_it():
    lambdas = np.array([0.2, 0.7, 0.9])
    rewards = np.array([-99999.0, -1.0, -99999.0])  # two predicted failures (Omega)
    mu, sigma = weighted_update(lambdas, rewards, zeta=3.0, sigma_min=0.01)
    assert mu == pytest.approx(0.7)
    assert sigma == pytest.approx(0.01)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(0, 1), min_size=2, max_size=8),
    st.floats(-50, 0),
    st.floats(0.001, 0.2),
)
def test_std_floor_and_mean_in_hull(values, offset, floor):
    lambdas = np.array(values)
    rewards = -np.abs(lambdas - 0.3) * 10 + offset
    mu, sigma = weighted_update(lambdas, rewards, zeta=3.0, sigma_min=floor)
    assert sigma >= floor
    assert lambdas.min() - 1e-12 <= mu <= lambdas.max() + 1e-12


def test_update_rejects_mismatched_inputs():
    with pytest.raises(ValueError, match="rewards"):
        weighted_update(np.array([0.1, 0.2]), np.array([1.0]), 3.0, 0.01)


def test_decision_on_env_is_valid_and_deterministic():
    env = gym.make("SwingingGate-v0", predictor="oracle")
    core = env.unwrapped
    cfg = SearchConfig(n_samples=3, tp_grid_step_s=0.1, max_iters=2)
    decisions = []
    for _ in range(2):
        env.reset(seed=4)
        decisions.append(gaussian_search(core, cfg, np.random.default_rng(9)))
    a, b = decisions
    assert (a.lam, a.t_p, a.mu, a.sigma) == (b.lam, b.t_p, b.mu, b.sigma)
    assert 0.0 <= a.lam <= 1.0 and 0.0 <= a.t_p <= 1.0
    assert 1 <= a.iterations <= 2
    assert a.candidates == a.iterations * 3 * 11 + 11
    assert core.steps == 0  # planning does not advance time
