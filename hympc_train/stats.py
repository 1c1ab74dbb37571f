"""95 % confidence intervals for the leaderboards (SPEC section 10's protocol).

- Success rates: the Wilson score interval (good at rates near 0 and 1, where the normal
  approximation fails, and never outside [0, 1]).
- Means of traversal errors and times: the percentile bootstrap over episodes, with a fixed
  generator (``seed``) so the same table comes out every time.
"""

from __future__ import annotations

import math

import numpy as np

Z_95 = 1.959963984540054
"""The standard normal's 97.5 % quantile."""


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a binomial rate; ``(nan, nan)`` for no trials."""
    if trials <= 0:
        return (math.nan, math.nan)
    p = successes / trials
    denom = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    # the interval holds p exactly (rounding would put 0 just outside it at k = 0)
    return (min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half)))


def bootstrap_mean_interval(
    values, level: float = 0.95, resamples: int = 2000, seed: int = 0
) -> tuple[float, float]:
    """Percentile-bootstrap interval of the mean of ``values``; ``(nan, nan)`` if empty, the
    value twice for a single sample."""
    x = np.asarray(list(values), dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return (math.nan, math.nan)
    if x.size == 1:
        return (float(x[0]), float(x[0]))
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(resamples, x.size))].mean(axis=1)
    alpha = (1.0 - level) / 2.0
    lo, hi = np.quantile(means, [alpha, 1.0 - alpha])
    return (float(lo), float(hi))


def mean_fields(values, name: str, unit: str = "", seed: int = 0) -> dict[str, float]:
    """``{name}_mean{unit}``, ``{name}_lo{unit}``, ``{name}_hi{unit}``: the mean of ``values``
    (NaN if empty) and its 95 % percentile-bootstrap interval (:func:`bootstrap_mean_interval`),
    the fields every summary and the levels tables write."""
    values = np.asarray(values, dtype=float)
    lo, hi = bootstrap_mean_interval(values, seed=seed)
    return {
        f"{name}_mean{unit}": float(values.mean()) if values.size else math.nan,
        f"{name}_lo{unit}": lo,
        f"{name}_hi{unit}": hi,
    }


def episode_returns(results) -> np.ndarray:
    """The finite episode returns of ``results`` (logs written before returns were kept have
    NaN there)."""
    returns = np.array([r.episode_return for r in results], dtype=float)
    return returns[np.isfinite(returns)]
