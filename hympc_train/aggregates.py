"""Aggregates over training runs and levels (SPEC section 11; Agarwal et al. 2021, "Deep RL at
the edge of the statistical precipice", the estimators of ``rliable``).

Scores are normalised scores (random actions 0, the privileged decider 1), one array per
method of shape ``(runs, levels)``: entry ``[i, m]`` is run ``i``'s score on level ``m``.
Methods may have different numbers of runs, never different levels.

- :func:`iqm`: the interquartile mean of all run x level scores (the mean of the middle 50 %,
  ``int(0.25 n)`` cut from each end, as ``scipy.stats.trim_mean(x, 0.25)``);
- :func:`probability_of_improvement`: ``P(X > Y)``, per level the probability that a random run
  of X scores above a random run of Y (ties count a half), averaged over levels;
- :func:`score_profile`: the fraction of run x level scores above each threshold ``tau``
  (a performance profile);
- :func:`stratified_interval`: a 95 % percentile interval of any of them from the stratified
  bootstrap: the runs are resampled with replacement within each level, independently per
  method, with a fixed generator (the same table every time). A method of one run (a
  :class:`OneRun`: the fixed methods, which have no training seed) has no runs to resample;
  its draws take each level's success from its evaluation episodes instead (the Jeffreys
  posterior of the rate, on the grid of rates its episodes can give; SPEC section 11: a fixed
  method's interval is over its episodes), so every row has an interval.

``rliable`` itself is not a dependency: it pulls pandas, statsmodels, arch and seaborn into a
project that needs these few estimators; ``tests/test_aggregates.py`` checks them against
hand-computed cases.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

Scores = np.ndarray
"""``(runs, levels)`` normalised scores of one method."""


def _scores(x) -> Scores:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 2 or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"scores must be (runs, levels) with at least one of each, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("scores must be finite")
    return a


def iqm(scores) -> float:
    """Interquartile mean of all run x level scores."""
    x = np.sort(_scores(scores).ravel())
    cut = int(0.25 * x.size)
    return float(x[cut : x.size - cut].mean())


def mean_score(scores) -> float:
    """Mean of all run x level scores."""
    return float(_scores(scores).mean())


def probability_of_improvement(x, y) -> float:
    """``P(X > Y)`` averaged over levels: per level ``(1 / (N K)) sum_ij S(x_i, y_j)`` with
    ``S = 1`` if ``x_i > y_j``, ``1/2`` if equal, else 0."""
    a, b = _scores(x), _scores(y)
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"X and Y must have the same levels, got {a.shape[1]} and {b.shape[1]}")
    greater = (a[:, None, :] > b[None, :, :]).mean(axis=(0, 1))
    equal = (a[:, None, :] == b[None, :, :]).mean(axis=(0, 1))
    return float(np.mean(greater + 0.5 * equal))


def score_profile(scores, taus: Sequence[float]) -> np.ndarray:
    """Fraction of run x level scores above each ``tau`` (a performance profile), per level
    first and then averaged (levels weigh the same whatever their number of runs)."""
    x = _scores(scores)
    t = np.asarray(taus, dtype=np.float64)
    return (x[None, :, :] > t[:, None, None]).mean(axis=1).mean(axis=1)


@dataclass(frozen=True)
class OneRun:
    """A method of one run, whose interval comes from its evaluation episodes: per level its
    success rate over ``episodes`` episodes, normalised as ``(success - low) / (high - low)``
    (``low``: random actions' success, ``high``: the decider's, both held fixed, as the
    normalised score's Wilson interval of section 10 holds them). Each bootstrap draw takes
    every level's success from its Jeffreys posterior, ``Beta(k + 1/2, n - k + 1/2)`` for ``k``
    successes in ``n`` episodes, rounded to a whole number of successes: its central 95 % is
    the Jeffreys interval to within half an episode, close to the Wilson interval of the
    per-level rows, and unlike resampling the episodes (a binomial draw around the observed
    rate) it does not collapse to a point at 0 or 100 %.

    The rounding keeps the draws on the rates that ``n`` episodes can give, as the point
    estimates are: a draw equals an equal score of another method as often as the posterior
    puts it within half an episode (a tie, counted a half by
    :func:`probability_of_improvement` as in the point estimate), and a rate of 0 or 100 % is
    drawn as itself about two times in three. Without it no draw reaches 0 or 100 %: a method
    at 100 % had an upper bound below its own score, and one tied at 0 % with runs at 0 %
    drew P = 0 every time against a point estimate of 1/2, an interval that left out the
    point (the leaderboard's dry run of 2026-12-18)."""

    success: np.ndarray
    """(levels,) success rates in [0, 1]."""
    episodes: np.ndarray
    """(levels,) evaluation episodes behind each rate (at least 1)."""
    low: np.ndarray
    """(levels,) the success that scores 0."""
    high: np.ndarray
    """(levels,) the success that scores 1 (above ``low``)."""

    def __post_init__(self) -> None:
        arrays = [
            np.asarray(getattr(self, k), dtype=np.float64) for k in ("success", "episodes", "low", "high")
        ]
        if len({a.shape for a in arrays}) != 1 or arrays[0].ndim != 1 or arrays[0].size < 1:
            raise ValueError(
                "OneRun: success, episodes, low and high must be (levels,) alike, "
                f"got {[a.shape for a in arrays]}"
            )
        success, episodes, low, high = arrays
        if not np.all(np.isfinite(np.concatenate(arrays))):
            raise ValueError("OneRun: values must be finite")
        if np.any(episodes < 1) or np.any(episodes != np.round(episodes)):
            raise ValueError(f"OneRun: episodes must be whole numbers of at least 1, got {episodes.tolist()}")
        if np.any((success < 0) | (success > 1)) or np.any(high <= low):
            raise ValueError("OneRun: success must lie in [0, 1] and high above low on every level")
        for name, a in zip(("success", "episodes", "low", "high"), arrays, strict=True):
            object.__setattr__(self, name, a)

    @property
    def scores(self) -> Scores:
        """(1, levels) normalised scores."""
        return ((self.success - self.low) / (self.high - self.low))[None, :]

    def draw(self, rng: np.random.Generator) -> Scores:
        """(1, levels) normalised scores of successes drawn from their Jeffreys posteriors and
        rounded to whole numbers of successes."""
        n = self.episodes
        k = np.round(self.success * n)
        success = np.round(rng.beta(k + 0.5, n - k + 0.5) * n) / n
        return ((success - self.low) / (self.high - self.low))[None, :]


def _resample(x: Scores | OneRun, rng: np.random.Generator) -> Scores:
    if isinstance(x, OneRun):
        return x.draw(rng)
    runs, levels = x.shape
    picks = rng.integers(0, runs, size=(runs, levels))
    return np.take_along_axis(x, picks, axis=0)


def stratified_interval(
    statistic: Callable[..., float | np.ndarray],
    *methods,
    level: float = 0.95,
    resamples: int = 2000,
    seed: int = 0,
) -> tuple[np.ndarray | float, np.ndarray | float]:
    """The percentile interval of ``statistic(*methods)`` from the stratified bootstrap (each
    method's runs resampled within each level). A method given as a :class:`OneRun` is drawn
    from its episodes instead; one given as a ``(1, levels)`` array has nothing to resample,
    and it stays at its point value in every draw."""
    arrays = [m if isinstance(m, OneRun) else _scores(m) for m in methods]
    rng = np.random.default_rng(seed)
    draws = np.array([statistic(*(_resample(a, rng) for a in arrays)) for _ in range(resamples)])
    alpha = (1.0 - level) / 2.0
    lo, hi = np.quantile(draws, [alpha, 1.0 - alpha], axis=0)
    if np.ndim(lo) == 0:
        return float(lo), float(hi)
    return lo, hi


__all__ = [
    "OneRun",
    "iqm",
    "mean_score",
    "probability_of_improvement",
    "score_profile",
    "stratified_interval",
]
