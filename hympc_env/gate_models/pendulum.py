"""One-degree-of-freedom pendulum gates: ``planar`` (the paper's, SPEC section 3), ``axial``
and ``spring`` (SPEC section 10).

All three integrate the angle ``theta`` of the arm from the downward vertical,

    theta'' = -(g / L) sin(theta) - kappa theta - b theta'

with RK4 in the simulator's sub-steps (state ``[theta (rad), theta' (rad/s)]``); ``kappa`` is
a torsion spring (1/s^2, zero for ``planar`` and ``axial``), ``b`` the damping (1/s). The
gate centre hangs ``L`` from the pivot ``P`` and its frame is the rotation that takes the
downward arm to the current arm:

| model | arm direction | orientation | plane normal |
| --- | --- | --- | --- |
| ``planar`` | ``[0, sin th, -cos th]`` (in y-z) | ``theta`` about +x | +x always |
| ``spring`` | as ``planar`` (``kappa > 0``) | ``theta`` about +x | +x always |
| ``axial`` | ``[sin th, 0, -cos th]`` (in x-z) | ``-theta`` about +y | ``[cos th, 0, sin th]`` |

The axial gate's opening contains its arm, so it pitches with it: its normal is the gate's
body x axis ``R_y(-theta) e_x = [cos th, 0, sin th]`` (SPEC section 10 writes ``R_y(th) e_x``
with the rotation's sign left open; this is the one that keeps the arm in the opening).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

import numba as nb
import numpy as np

import hympc_env.kernel_cache  # noqa: F401  (caches the kernels below in the user's cache)
from hympc_env.gate_models.base import HangingGate
from hympc_env.validation import ranged


@dataclass(frozen=True)
class PlanarGate(HangingGate):
    """The paper's swinging gate: a damped pendulum in the world y-z plane (SPEC section 3).

    pivot_m: pivot P (m, world); arm_length_m: L (m); damping_per_s: b (1/s);
    gravity_mps2: g (m/s^2); theta_max_rad, theta_dot_max_radps: initial
    ``theta ~ U[-max, max]``, ``theta' ~ U[-max, max]``; spring_per_s2: kappa (1/s^2);
    theta_min_rad: with it > 0, ``|theta| ~ U[min, max]`` with a random sign instead.
    """

    pivot_m: tuple[float, float, float]
    arm_length_m: float
    damping_per_s: float
    gravity_mps2: float
    theta_max_rad: float = math.pi / 4
    theta_dot_max_radps: float = math.pi / 20
    spring_per_s2: float = 0.0
    theta_min_rad: float = 0.0

    name: ClassVar[str] = "planar"
    state_dim: ClassVar[int] = 2
    fixed_normal: ClassVar[bool] = True

    @classmethod
    def from_config(cls, cfg, pivot_m):
        return cls(
            tuple(pivot_m),
            cfg.gate_arm_length_m,
            cfg.gate_damping_per_s,
            cfg.gravity_mps2,
            cfg.gate_theta_max_rad,
            cfg.gate_theta_dot_max_radps,
            0.0,
            cfg.gate_theta_min_rad,
        )

    # --- geometry --------------------------------------------------------------------------------
    def pose(self, state: np.ndarray) -> np.ndarray:
        state = np.asarray(state, dtype=np.float64)
        return self._pose(state[..., 0], state[..., 1])

    def _pose(self, theta: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
        s, c = np.sin(theta), np.cos(theta)
        length = self.arm_length_m
        out = np.zeros(np.shape(theta) + (10,))
        out[..., 0] = self.pivot_m[0]
        out[..., 1] = self.pivot_m[1] + length * s
        out[..., 2] = self.pivot_m[2] - length * c
        out[..., 4] = length * c * theta_dot
        out[..., 5] = length * s * theta_dot
        out[..., 6] = np.cos(0.5 * theta)
        out[..., 7] = np.sin(0.5 * theta)
        return out

    def rest_pose(self) -> np.ndarray:
        return self._pose(np.float64(0.0), np.float64(0.0))

    def state_from_pose(self, pose: np.ndarray) -> np.ndarray:
        theta = 2.0 * np.arctan2(pose[7], pose[6])
        tangent = np.array([np.cos(theta), np.sin(theta)])
        theta_dot = float(pose[4:6] @ tangent) / self.arm_length_m
        return np.array([float(theta), theta_dot])

    def oracle_state(self, state: np.ndarray, pose: np.ndarray) -> np.ndarray:
        """high-MPC reads the angle and rate off the gate's pose (the numbers of v0)."""
        return self.state_from_pose(pose)

    # --- dynamics --------------------------------------------------------------------------------
    @property
    def omega2_per_s2(self) -> float:
        """g / L (1/s^2)."""
        return self.gravity_mps2 / self.arm_length_m

    def acceleration(self, theta: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
        """theta'' (rad/s^2)."""
        return (
            -self.omega2_per_s2 * np.sin(theta)
            - self.spring_per_s2 * np.asarray(theta)
            - self.damping_per_s * np.asarray(theta_dot)
        )

    def sample_initial(self, rng: np.random.Generator, count: int = 1) -> np.ndarray:
        """All angles first, then all rates (one draw each of ``count`` values)."""
        if self.theta_min_rad > 0:
            magnitude = rng.uniform(self.theta_min_rad, self.theta_max_rad, size=count)
            theta = np.where(rng.integers(0, 2, size=count) == 1, magnitude, -magnitude)
        else:
            theta = rng.uniform(-self.theta_max_rad, self.theta_max_rad, size=count)
        rate = rng.uniform(-self.theta_dot_max_radps, self.theta_dot_max_radps, size=count)
        return np.stack([theta, rate], axis=1)

    def apply_reset_options(self, state: np.ndarray, options: dict[str, float]) -> np.ndarray:
        out = np.array(state, dtype=np.float64, copy=True)
        if "gate_theta_rad" in options:
            out[0] = float(options["gate_theta_rad"])
        if "gate_theta_dot_radps" in options:
            out[1] = float(options["gate_theta_dot_radps"])
        return out

    def step(self, state: np.ndarray, dt: float, substeps: int) -> np.ndarray:
        """RK4 in ``substeps`` stages on plain floats (the arithmetic of v0)."""
        th, om = float(state[0]), float(state[1])
        h = dt / substeps
        w2, kappa, b = self.omega2_per_s2, self.spring_per_s2, self.damping_per_s
        sin = math.sin
        for _ in range(substeps):
            k1t, k1o = om, -w2 * sin(th) - kappa * th - b * om
            t2, o2 = th + 0.5 * h * k1t, om + 0.5 * h * k1o
            k2t, k2o = o2, -w2 * sin(t2) - kappa * t2 - b * o2
            t3, o3 = th + 0.5 * h * k2t, om + 0.5 * h * k2o
            k3t, k3o = o3, -w2 * sin(t3) - kappa * t3 - b * o3
            t4, o4 = th + h * k3t, om + h * k3o
            k4t, k4o = o4, -w2 * sin(t4) - kappa * t4 - b * o4
            th = th + (h / 6.0) * (k1t + 2 * k2t + 2 * k3t + k4t)
            om = om + (h / 6.0) * (k1o + 2 * k2o + 2 * k3o + k4o)
        return np.array([th, om])

    def rollout_states(self, state: np.ndarray, dt: float, n_steps: int, substeps: int) -> np.ndarray:
        """:meth:`step` repeated, compiled (the same arithmetic): states (n_steps + 1, 2)."""
        thetas = np.empty(n_steps + 1)
        rates = np.empty(n_steps + 1)
        _rollout_angles(
            float(state[0]),
            float(state[1]),
            self.omega2_per_s2,
            float(self.spring_per_s2),
            float(self.damping_per_s),
            float(dt),
            int(substeps),
            thetas,
            rates,
        )
        return np.stack([thetas, rates], axis=1)

    def rollout(self, state: np.ndarray, dt: float, n_steps: int, substeps: int) -> np.ndarray:
        states = self.rollout_states(state, dt, n_steps, substeps)
        return self._pose(states[:, 0], states[:, 1])

    # --- invariants (tests) ----------------------------------------------------------------------
    def energy_per_ml2(self, state: np.ndarray) -> float:
        """Mechanical energy over m L^2 (1/s^2): ``theta'^2 / 2 + (g/L)(1 - cos th) + kappa th^2 / 2``."""
        th, om = float(state[0]), float(state[1])
        return 0.5 * om * om + self.omega2_per_s2 * (1.0 - math.cos(th)) + 0.5 * self.spring_per_s2 * th * th

    def small_angle_period_s(self) -> float:
        """``2 pi / sqrt(g / L + kappa)`` (s), undamped."""
        return 2.0 * math.pi / math.sqrt(self.omega2_per_s2 + self.spring_per_s2)


@dataclass(frozen=True)
class SpringParams:
    """The ``spring`` gate's own parameter (keyword ``gate_spring_per_s2``)."""

    per_s2: float = ranged(73.6, ">= 0")
    """kappa: theta'' = -(g/L) sin th - kappa th - b th' (1/s^2); with L = 2 m the small-angle
    frequency is sqrt(g/L + kappa) / 2 pi = 1.41 Hz (the pendulum's 0.35 Hz)."""


@dataclass(frozen=True)
class SpringGate(PlanarGate):
    """The planar pendulum with a torsion spring ``kappa`` (SPEC section 10): the same
    amplitudes, a shorter period, accelerations beyond what the drone can follow."""

    name: ClassVar[str] = "spring"
    params: ClassVar[type] = SpringParams

    @classmethod
    def from_config(cls, cfg, pivot_m):
        """The planar pendulum's parameters and its own spring (:class:`SpringParams`)."""
        own = cfg.gate_params_of(cls.name)
        return dataclasses.replace(super().from_config(cfg, pivot_m), spring_per_s2=own.per_s2)


@dataclass(frozen=True)
class AxialGate(PlanarGate):
    """The planar pendulum turned to swing in the x-z plane, along the flight axis (SPEC
    section 10): the centre comes and goes along x and the opening pitches with the arm."""

    name: ClassVar[str] = "axial"
    fixed_normal: ClassVar[bool] = False

    def _pose(self, theta: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
        s, c = np.sin(theta), np.cos(theta)
        length = self.arm_length_m
        out = np.zeros(np.shape(theta) + (10,))
        out[..., 0] = self.pivot_m[0] + length * s
        out[..., 1] = self.pivot_m[1]
        out[..., 2] = self.pivot_m[2] - length * c
        out[..., 3] = length * c * theta_dot
        out[..., 5] = length * s * theta_dot
        out[..., 6] = np.cos(0.5 * theta)
        out[..., 8] = -np.sin(0.5 * theta)
        return out

    def state_from_pose(self, pose: np.ndarray) -> np.ndarray:
        theta = -2.0 * np.arctan2(pose[8], pose[6])
        tangent = np.array([np.cos(theta), np.sin(theta)])
        theta_dot = float(pose[[3, 5]] @ tangent) / self.arm_length_m
        return np.array([float(theta), theta_dot])


@nb.njit(cache=True)
def _rollout_angles(th, om, w2, kappa, b, dt, substeps, thetas, rates):
    """:meth:`PlanarGate.step` repeated (the same arithmetic, compiled): fills
    ``thetas``/``rates`` (n+1,) from (th, om)."""
    thetas[0], rates[0] = th, om
    h = dt / substeps
    for k in range(thetas.shape[0] - 1):
        for _ in range(substeps):
            k1t, k1o = om, -w2 * math.sin(th) - kappa * th - b * om
            t2, o2 = th + 0.5 * h * k1t, om + 0.5 * h * k1o
            k2t, k2o = o2, -w2 * math.sin(t2) - kappa * t2 - b * o2
            t3, o3 = th + 0.5 * h * k2t, om + 0.5 * h * k2o
            k3t, k3o = o3, -w2 * math.sin(t3) - kappa * t3 - b * o3
            t4, o4 = th + h * k3t, om + h * k3o
            k4t, k4o = o4, -w2 * math.sin(t4) - kappa * t4 - b * o4
            th = th + (h / 6.0) * (k1t + 2 * k2t + 2 * k3t + k4t)
            om = om + (h / 6.0) * (k1o + 2 * k2o + 2 * k3o + k4o)
        thetas[k + 1], rates[k + 1] = th, om


KERNELS = (_rollout_angles,)
"""The kernels called from Python (:func:`hympc_env.kernel_cache.ensure_compiled`)."""


def warm_up() -> None:
    """Run :func:`_rollout_angles` once (the argument types of :meth:`PlanarGate.rollout_states`)."""
    _rollout_angles(0.1, 0.0, 4.9, 0.0, 0.05, 0.02, 4, np.empty(2), np.empty(2))
