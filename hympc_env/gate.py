"""Swinging gate (SPEC section 3): a damped pendulum in the world y-z plane.

    theta'' = -(g / L) sin(theta) - b theta'

The gate centre hangs at ``P + L [0, sin(theta), -cos(theta)]`` below the pivot ``P`` (world
frame, metres); its orientation is the rotation by ``theta`` about the world x axis, so the
gate normal stays ``alpha = [1, 0, 0]`` and the gate's own y axis (its width, 1.0 m by
default) is tangent to the swing. A gate *state* uses the drone's 10-vector layout:
``[centre position (3), centre velocity (3), orientation quaternion (w, x, y, z)]``.

The controller never reads ``theta``; it sees :func:`gate_state` vectors only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

GATE_NORMAL = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True)
class Pendulum:
    """Physical parameters of one swinging gate.

    pivot_m: pivot position P in the world frame (m).
    arm_length_m: pivot-to-centre distance L (m).
    damping_per_s: viscous damping b (1/s).
    gravity_mps2: g (m/s^2).
    """

    pivot_m: tuple[float, float, float]
    arm_length_m: float
    damping_per_s: float
    gravity_mps2: float

    def acceleration(self, theta: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
        """theta'' (rad/s^2)."""
        return -(self.gravity_mps2 / self.arm_length_m) * np.sin(theta) - self.damping_per_s * theta_dot

    def step(
        self, theta: np.ndarray, theta_dot: np.ndarray, dt: float, substeps: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Advance (theta, theta_dot) by ``dt`` seconds with RK4 in ``substeps`` stages.

        Scalars take a plain-float path (the same arithmetic, without numpy's per-call cost).
        """
        if np.ndim(theta) == 0 and np.ndim(theta_dot) == 0:
            return self._step_scalar(float(theta), float(theta_dot), dt, substeps)
        h = dt / substeps
        th = np.asarray(theta, dtype=np.float64)
        om = np.asarray(theta_dot, dtype=np.float64)
        for _ in range(substeps):
            k1t, k1o = om, self.acceleration(th, om)
            k2t, k2o = om + 0.5 * h * k1o, self.acceleration(th + 0.5 * h * k1t, om + 0.5 * h * k1o)
            k3t, k3o = om + 0.5 * h * k2o, self.acceleration(th + 0.5 * h * k2t, om + 0.5 * h * k2o)
            k4t, k4o = om + h * k3o, self.acceleration(th + h * k3t, om + h * k3o)
            th = th + (h / 6.0) * (k1t + 2 * k2t + 2 * k3t + k4t)
            om = om + (h / 6.0) * (k1o + 2 * k2o + 2 * k3o + k4o)
        return th, om

    def _step_scalar(self, th: float, om: float, dt: float, substeps: int) -> tuple[float, float]:
        h = dt / substeps
        w2 = self.gravity_mps2 / self.arm_length_m
        b = self.damping_per_s
        sin = math.sin
        for _ in range(substeps):
            k1t, k1o = om, -w2 * sin(th) - b * om
            t2, o2 = th + 0.5 * h * k1t, om + 0.5 * h * k1o
            k2t, k2o = o2, -w2 * sin(t2) - b * o2
            t3, o3 = th + 0.5 * h * k2t, om + 0.5 * h * k2o
            k3t, k3o = o3, -w2 * sin(t3) - b * o3
            t4, o4 = th + h * k3t, om + h * k3o
            k4t, k4o = o4, -w2 * sin(t4) - b * o4
            th = th + (h / 6.0) * (k1t + 2 * k2t + 2 * k3t + k4t)
            om = om + (h / 6.0) * (k1o + 2 * k2o + 2 * k3o + k4o)
        return th, om

    def rollout(self, theta: float, theta_dot: float, dt: float, n_steps: int, substeps: int) -> np.ndarray:
        """Gate states at ``0, dt, ..., n_steps * dt`` from (theta, theta_dot): (n_steps+1, 10)."""
        thetas = np.empty(n_steps + 1)
        rates = np.empty(n_steps + 1)
        _rollout_angles(
            float(theta),
            float(theta_dot),
            self.gravity_mps2 / self.arm_length_m,
            float(self.damping_per_s),
            float(dt),
            int(substeps),
            thetas,
            rates,
        )
        return gate_state(self, thetas, rates)

    def angle_from_state(self, state: np.ndarray) -> tuple[float, float]:
        """Recover (theta, theta_dot) from a gate state vector (used by the oracle only)."""
        theta = 2.0 * np.arctan2(state[7], state[6])
        tangent = np.array([np.cos(theta), np.sin(theta)])
        theta_dot = float(state[4:6] @ tangent) / self.arm_length_m
        return float(theta), theta_dot


@nb.njit(cache=True)
def _rollout_angles(th, om, w2, b, dt, substeps, thetas, rates):
    """:meth:`Pendulum._step_scalar` repeated (the same arithmetic, compiled): fills
    ``thetas``/``rates`` (n+1,) from (th, om)."""
    thetas[0], rates[0] = th, om
    h = dt / substeps
    for k in range(thetas.shape[0] - 1):
        for _ in range(substeps):
            k1t, k1o = om, -w2 * math.sin(th) - b * om
            t2, o2 = th + 0.5 * h * k1t, om + 0.5 * h * k1o
            k2t, k2o = o2, -w2 * math.sin(t2) - b * o2
            t3, o3 = th + 0.5 * h * k2t, om + 0.5 * h * k2o
            k3t, k3o = o3, -w2 * math.sin(t3) - b * o3
            t4, o4 = th + h * k3t, om + h * k3o
            k4t, k4o = o4, -w2 * math.sin(t4) - b * o4
            th = th + (h / 6.0) * (k1t + 2 * k2t + 2 * k3t + k4t)
            om = om + (h / 6.0) * (k1o + 2 * k2o + 2 * k3o + k4o)
        thetas[k + 1], rates[k + 1] = th, om


def gate_state(pendulum: Pendulum, theta: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
    """Gate state vectors (..., 10) for angles ``theta`` (rad) and rates ``theta_dot`` (rad/s)."""
    theta = np.asarray(theta, dtype=np.float64)
    theta_dot = np.asarray(theta_dot, dtype=np.float64)
    s, c = np.sin(theta), np.cos(theta)
    length = pendulum.arm_length_m
    out = np.zeros(theta.shape + (10,))
    out[..., 0] = pendulum.pivot_m[0]
    out[..., 1] = pendulum.pivot_m[1] + length * s
    out[..., 2] = pendulum.pivot_m[2] - length * c
    out[..., 4] = length * c * theta_dot
    out[..., 5] = length * s * theta_dot
    out[..., 6] = np.cos(0.5 * theta)
    out[..., 7] = np.sin(0.5 * theta)
    return out


def rest_state(pendulum: Pendulum) -> np.ndarray:
    """Gate state hanging at rest (theta = 0)."""
    return gate_state(pendulum, np.float64(0.0), np.float64(0.0))


def opening_corners(state: np.ndarray, width_m: float, height_m: float) -> np.ndarray:
    """World coordinates (5, 3) of the opening's corners (closed loop) for drawing.

    The opening spans ``width_m`` along the gate's own y axis and ``height_m`` along its z.
    """
    theta = 2.0 * np.arctan2(state[7], state[6])
    axis_y = np.array([0.0, np.cos(theta), np.sin(theta)])
    axis_z = np.array([0.0, -np.sin(theta), np.cos(theta)])
    hw, hh = 0.5 * width_m, 0.5 * height_m
    offsets = [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh), (-hw, -hh)]
    return np.array([state[:3] + a * axis_y + b * axis_z for a, b in offsets])


def point_in_opening(point: np.ndarray, state: np.ndarray, width_m: float, height_m: float) -> bool:
    """Whether a world ``point`` on the gate plane lies inside the rectangular opening."""
    theta = 2.0 * np.arctan2(state[7], state[6])
    rel = np.asarray(point, dtype=np.float64) - state[:3]
    along_y = rel[1] * np.cos(theta) + rel[2] * np.sin(theta)
    along_z = -rel[1] * np.sin(theta) + rel[2] * np.cos(theta)
    return bool(abs(along_y) <= 0.5 * width_m and abs(along_z) <= 0.5 * height_m)
