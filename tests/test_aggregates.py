"""The aggregates over runs and levels (``hympc_train.aggregates``) on hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hympc_train.aggregates import (
    OneRun,
    iqm,
    mean_score,
    probability_of_improvement,
    score_profile,
    stratified_interval,
)


def test_iqm_is_the_mean_of_the_middle_half():
    assert iqm([[1, 2, 3, 4, 5, 6, 7, 8]]) == 4.5  # 3, 4, 5, 6
    assert iqm([[1, 2], [3, 100]]) == 2.5  # n = 4: one cut from each end
    assert iqm([[7.0]]) == 7.0
    assert mean_score([[1, 2], [3, 100]]) == 26.5


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-2, 2), min_size=1, max_size=40), st.integers(1, 4))
def test_iqm_ignores_the_outer_quarters(values, levels):
    x = np.array(values * levels).reshape(-1, levels)
    flat = np.sort(x.ravel())
    assert flat[0] - 1e-12 <= iqm(x) <= flat[-1] + 1e-12
    if flat.size < 4:  # nothing is cut
        assert iqm(x) == pytest.approx(flat.mean())
    else:  # the largest score made far larger moves nothing
        far = x.copy()
        far.flat[np.argmax(x)] = 1e6
        assert iqm(far) == pytest.approx(iqm(x), abs=1e-12)


def test_probability_of_improvement_by_hand():
    assert probability_of_improvement([[1.0], [3.0]], [[2.0], [2.0]]) == 0.5  # 2 of 4 pairs
    assert probability_of_improvement([[2.0]], [[2.0]]) == 0.5  # a tie counts a half
    assert probability_of_improvement([[1.0, 0.0]], [[0.0, 1.0]]) == 0.5  # 1 on one level, 0 on the other
    x, y = [[0.9, 0.8], [0.7, 0.6], [0.5, 0.4]], [[0.1, 0.2], [0.3, 0.95]]
    # level 0: every x above every y (1); level 1: 0.8, 0.6, 0.4 above 0.2 only (3 of 6)
    assert probability_of_improvement(x, y) == pytest.approx((1.0 + 0.5) / 2)
    assert probability_of_improvement(x, y) + probability_of_improvement(y, x) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="same levels"):
        probability_of_improvement([[1.0, 2.0]], [[1.0]])


def test_score_profile_by_hand():
    profile = score_profile([[0.0, 0.5], [1.0, 1.0]], [0.25, 0.75, 1.0])
    # level 0: runs 0 and 1; level 1: 0.5 and 1; tau 0.25: (1/2 + 2/2) / 2
    assert profile.tolist() == [0.75, 0.5, 0.0]


def test_the_bootstrap_resamples_runs_within_each_level():
    same_per_level = [[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]]
    assert stratified_interval(mean_score, same_per_level) == (0.5, 0.5)  # levels never mix
    one_run = [[0.2, 0.4]]
    assert stratified_interval(iqm, one_run) == (iqm(one_run), iqm(one_run))
    rng = np.random.default_rng(1)
    x, y = rng.normal(0.6, 0.1, (5, 4)), rng.normal(0.5, 0.1, (3, 4))
    lo, hi = stratified_interval(probability_of_improvement, x, y)
    assert lo < probability_of_improvement(x, y) < hi and 0.0 <= lo <= hi <= 1.0
    assert stratified_interval(probability_of_improvement, x, y) == (lo, hi)  # seeded
    profile_lo, profile_hi = stratified_interval(lambda s: score_profile(s, [0.5, 0.6]), x)
    assert profile_lo.shape == (2,) and np.all(profile_lo <= profile_hi)


def test_a_method_of_one_run_is_resampled_over_its_episodes():
    one = OneRun(success=[0.5, 0.9], episodes=[100, 20], low=[0.1, 0.5], high=[0.9, 1.0])
    assert one.scores == pytest.approx(np.array([[0.5, 0.8]]))
    draws = np.array([one.draw(np.random.default_rng(k))[0] for k in range(4000)])
    # the Jeffreys posteriors: level 1 Beta(50.5, 50.5) (mean 0.5, std 0.0495) mapped by 1 / 0.8,
    # level 2 Beta(18.5, 2.5) (mean 18.5 / 21, std 0.0690) by 1 / 0.5
    assert draws.mean(axis=0) == pytest.approx([0.5, (18.5 / 21 - 0.5) / 0.5], abs=0.01)
    beta_std = [np.sqrt(50.5**2 / (101**2 * 102)), np.sqrt(18.5 * 2.5 / (21**2 * 22))]
    assert draws.std(axis=0) == pytest.approx([beta_std[0] / 0.8, beta_std[1] / 0.5], rel=0.06)
    # at 100 % the interval does not collapse to a point (a binomial resample would)
    full = OneRun(success=[1.0], episodes=[100], low=[0.2], high=[0.9])
    lo, hi = stratified_interval(mean_score, full)
    assert lo < hi < mean_score(full.scores) + 1e-12
    lo, hi = stratified_interval(mean_score, one)
    assert lo < mean_score(one.scores) < hi
    assert stratified_interval(mean_score, one) == (lo, hi)  # seeded
    # against runs: the runs resampled, the one run drawn from its episodes
    runs = np.array([[0.3, 0.9], [0.7, 0.7]])
    p_lo, p_hi = stratified_interval(probability_of_improvement, runs, one)
    assert 0.0 <= p_lo < probability_of_improvement(runs, one.scores) < p_hi <= 1.0


def test_one_runs_draws_keep_the_point_estimate_inside_the_interval_at_0_and_100_percent():
    # the leaderboard's dry run of 2026-12-18 (1 episode per method): the planner at 100 % had
    # an upper bound below its score, and P(hympc-nn > standard-mpc) of three runs at 0 % against
    # standard MPC at 0 % was 0.50 [0.00, 0.00]; the draws are now on the episodes' grid
    for n in (1, 20, 100):
        full = OneRun(success=[1.0, 1.0], episodes=[n, n], low=[0.0, 0.2], high=[1.0, 0.9])
        for statistic in (mean_score, iqm):
            lo, hi = stratified_interval(statistic, full)
            assert lo < hi == statistic(full.scores)  # not a point, and its top is the score
        draws = np.array([full.draw(np.random.default_rng(k))[0] for k in range(2000)])
        assert np.all(np.isin(np.round(draws[:, 0] * n, 9), np.arange(n + 1)))  # whole successes
        assert 0.6 < np.mean(draws[:, 0] == 1.0) < 0.9  # 100 % drawn as itself about 2 in 3
    zero = OneRun(success=[0.0, 0.0], episodes=[100, 100], low=[0.0, 0.0], high=[1.0, 1.0])
    runs_at_zero = np.zeros((3, 2))
    p = probability_of_improvement(runs_at_zero, zero.scores)
    lo, hi = stratified_interval(probability_of_improvement, runs_at_zero, zero)
    assert p == 0.5 and lo < 0.5 and hi == 0.5  # ties in the draws as in the point estimate
    for a, b in ((zero, runs_at_zero), (zero, zero)):
        lo, hi = stratified_interval(probability_of_improvement, a, b)
        assert lo <= probability_of_improvement(np.zeros((1, 2)), np.zeros((1, 2))) <= hi


@pytest.mark.parametrize(
    "fields, match",
    [
        ({"episodes": [0, 20]}, "whole numbers of at least 1"),
        ({"episodes": [10.5, 20]}, "whole numbers"),
        ({"success": [1.2, 0.5]}, r"\[0, 1\]"),
        ({"high": [0.1, 1.0]}, "high above low"),
        ({"low": [0.1]}, "alike"),
        ({"success": [np.nan, 0.5]}, "finite"),
    ],
)
def test_bad_one_run_is_a_clear_error(fields, match):
    args = {"success": [0.5, 0.9], "episodes": [100, 20], "low": [0.1, 0.5], "high": [0.9, 1.0], **fields}
    with pytest.raises(ValueError, match=match):
        OneRun(**args)


@pytest.mark.parametrize("bad", [[1.0, 2.0], [[np.nan]], np.zeros((0, 2))])
def test_bad_scores_are_clear_errors(bad):
    with pytest.raises(ValueError, match="scores must be"):
        iqm(bad)
