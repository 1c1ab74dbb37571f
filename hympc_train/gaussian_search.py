"""Algorithm 1 of the paper: Gaussian policy search over lambda at one control step.

Each iteration draws N lambdas from ``N(mu, sigma^2)`` (clipped to [0, 1]); for each, every
``t_p`` on the grid ``0, step, ..., T_p`` is planned by the env's planning API (all N x G
candidates in one call) and scored with ``R(Gamma)``; ``R_i = max_j R_ij`` and its ``t_j``
are kept. The Gaussian is refitted in closed form (paper eq. 18-19) with soft-max weights
``w_i = exp(zeta (R_i - max R))`` (eq. 17; the raw R the paper prints would be negative):

    mu    = sum w_i lambda_i / sum w_i
    sigma = sqrt( sum w_i (lambda_i - mu)^2 / Delta ),  Delta = ((sum w)^2 - sum w^2) / sum w

(the unbiased weighted standard deviation), floored at ``sigma_min``. Iterations stop when
sigma < ``sigma_tol`` or after ``max_iters``. The decision is ``lambda* = mu`` (or a sample)
and the ``t_p`` on the grid that is best for it (one more planning call).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from hympc_train.config import SearchConfig


@dataclass(frozen=True)
class Decision:
    """Output of one Algorithm-1 run.

    lam, t_p: the decision (t_p in s). mu, sigma: final Gaussian. iterations: Algorithm-1
    iterations run. reward: R(Gamma) of the decision's plan. candidates: MPC problems solved.
    wall_s: wall time of the whole decision (s).
    """

    lam: float
    t_p: float
    mu: float
    sigma: float
    iterations: int
    reward: float
    candidates: int
    wall_s: float


def weighted_update(
    lambdas: np.ndarray, rewards: np.ndarray, zeta: float, sigma_min: float
) -> tuple[float, float]:
    """Closed-form refit (mu, sigma) of the Gaussian from samples and their rewards."""
    lambdas = np.asarray(lambdas, dtype=np.float64)
    rewards = np.asarray(rewards, dtype=np.float64)
    if lambdas.shape != rewards.shape or lambdas.size == 0:
        raise ValueError("weighted_update needs as many rewards as lambdas (at least one)")
    weights = np.exp(zeta * (rewards - np.max(rewards)))
    total = weights.sum()
    mu = float(np.sum(weights * lambdas) / total)
    denom = total**2 - np.sum(weights**2)
    if denom <= 1e-12 * total**2:  # all weight on one sample: no spread left to measure
        return mu, sigma_min
    variance = np.sum(weights * (lambdas - mu) ** 2) * total / denom
    return mu, float(max(np.sqrt(variance), sigma_min))


def gaussian_search(core, cfg: SearchConfig, rng: np.random.Generator) -> Decision:
    """Run Algorithm 1 from the current state of the unwrapped env ``core``."""
    start = time.perf_counter()
    grid = core.passing_time_grid(cfg.tp_grid_step_s)
    mu, sigma = cfg.mu0, cfg.sigma0
    candidates = 0
    iterations = 0
    for iterations in range(1, cfg.max_iters + 1):  # noqa: B007  (used after the loop)
        lambdas = np.clip(rng.normal(mu, sigma, size=cfg.n_samples), 0.0, 1.0)
        plan = core.plan(lambdas[:, None], grid[None, :])
        candidates += plan.reward.size
        rewards = plan.reward.reshape(cfg.n_samples, grid.size).max(axis=1)
        mu, sigma = weighted_update(lambdas, rewards, cfg.zeta, cfg.sigma_min)
        if sigma < cfg.sigma_tol:
            break
    lam = mu if cfg.output == "mean" else float(np.clip(rng.normal(mu, sigma), 0.0, 1.0))
    final = core.plan(lam, grid)
    candidates += final.reward.size
    best = final.best()
    return Decision(
        lam=float(lam),
        t_p=float(final.passing_times_s[best]),
        mu=float(mu),
        sigma=float(sigma),
        iterations=iterations,
        reward=float(final.reward[best]),
        candidates=candidates,
        wall_s=time.perf_counter() - start,
    )
