"""The aggregates over runs and levels (``hympc_train.aggregates``) on hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hympc_train.aggregates import (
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


@pytest.mark.parametrize("bad", [[1.0, 2.0], [[np.nan]], np.zeros((0, 2))])
def test_bad_scores_are_clear_errors(bad):
    with pytest.raises(ValueError, match="scores must be"):
        iqm(bad)
