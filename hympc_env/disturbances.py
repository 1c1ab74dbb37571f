"""Disturbances of the levels (SPEC section 10): wind and gate sensing noise.

Wind is an extra acceleration on the drone (m/s^2, world frame), held over each control step:

    a_w(t) = a_mean + g(t)

``a_mean`` is drawn per episode uniformly in the horizontal disc of radius
``wind_mean_mps2``; each axis of the gust ``g`` is an Ornstein-Uhlenbeck process

    dg = -g / tau dt + sigma sqrt(2 / tau) dW

with stationary standard deviation ``sigma`` (m/s^2) and correlation time ``tau`` (s),
started from its stationary distribution and advanced with the exact discretisation
``g_{k+1} = e^{-dt/tau} g_k + sigma sqrt(1 - e^{-2 dt/tau}) xi_k``, ``xi_k ~ N(0, I)``, so
its stationary mean is 0, its variance ``sigma^2`` and its autocorrelation at lag ``s``
``e^{-s / tau}`` for any ``dt``. The MPC's model does not include the wind unless a policy
is privileged (then it is told the current ``a_w`` as a constant over its horizon).

Gate sensing noise: the gate pose the controller sees (observation, predictor, MPC
references) is the truth plus independent Gaussian noise on the centre position
(``sigma_p`` m) and velocity (``sigma_v`` m/s) at every step; traversal is judged on the truth.
"""

from __future__ import annotations

import math

import numpy as np


def uniform_in_disc(rng: np.random.Generator, radius: float) -> np.ndarray:
    """A point drawn uniformly in the horizontal disc of ``radius``: ``[x, y, 0]``."""
    r = radius * math.sqrt(rng.uniform())
    angle = rng.uniform(0.0, 2.0 * math.pi)
    return np.array([r * math.cos(angle), r * math.sin(angle), 0.0])


class OrnsteinUhlenbeck:
    """Independent OU processes on ``size`` axes, stepped exactly by ``dt``.

    sigma: stationary standard deviation; tau_s: correlation time (s).
    """

    def __init__(self, sigma: float, tau_s: float, dt: float, size: int = 3) -> None:
        if sigma < 0 or tau_s <= 0 or dt <= 0:
            raise ValueError(f"OU needs sigma >= 0, tau > 0, dt > 0; got {sigma}, {tau_s}, {dt}")
        self.sigma = float(sigma)
        self.decay = math.exp(-dt / tau_s)
        self.kick = self.sigma * math.sqrt(1.0 - self.decay**2)
        self.value = np.zeros(size)

    def reset(self, rng: np.random.Generator) -> np.ndarray:
        """Start from the stationary distribution N(0, sigma^2)."""
        self.value = self.sigma * rng.standard_normal(self.value.size)
        return self.value.copy()

    def step(self, rng: np.random.Generator) -> np.ndarray:
        self.value = self.decay * self.value + self.kick * rng.standard_normal(self.value.size)
        return self.value.copy()


class Wind:
    """Per-episode mean plus OU gusts (see the module docstring)."""

    def __init__(
        self, mean_radius_mps2: float, gust_sigma_mps2: float, gust_time_s: float, dt: float
    ) -> None:
        self.mean_radius = float(mean_radius_mps2)
        self.gust = OrnsteinUhlenbeck(gust_sigma_mps2, gust_time_s, dt)
        self.mean = np.zeros(3)
        self.acceleration = np.zeros(3)

    def reset(self, rng: np.random.Generator) -> np.ndarray:
        """Draw the episode's mean and the first gust; returns the current acceleration."""
        self.mean = uniform_in_disc(rng, self.mean_radius)
        self.acceleration = self.mean + self.gust.reset(rng)
        return self.acceleration.copy()

    def step(self, rng: np.random.Generator) -> np.ndarray:
        """Advance the gust by one control step; returns the new acceleration (m/s^2)."""
        self.acceleration = self.mean + self.gust.step(rng)
        return self.acceleration.copy()


def noisy_poses(
    poses: np.ndarray, rng: np.random.Generator, sigma_position_m: float, sigma_velocity_mps: float
) -> np.ndarray:
    """``poses`` (n, 10) with Gaussian noise on the centre position and velocity (a copy)."""
    out = np.array(poses, dtype=np.float64, copy=True)
    n = out.shape[0]
    out[:, 0:3] += sigma_position_m * rng.standard_normal((n, 3))
    out[:, 3:6] += sigma_velocity_mps * rng.standard_normal((n, 3))
    return out
