"""``spherical``: a gate on a rigid arm with two degrees of freedom (SPEC section 10).

The gate centre is a point mass at ``P + L r`` with the unit arm vector ``r`` (pivot to
centre). With gravity ``g_vec = [0, 0, -g]``, viscous damping ``b`` and the arm's tension
keeping ``|r| = 1``:

    r'' = (g_vec - (g_vec . r) r) / L - |r'|^2 r - b r'

State ``[r (3), r' (3, 1/s)]``, RK4 in the simulator's sub-steps; after each step ``r`` is
renormalised and ``r'`` made tangent again (removing the integrator's drift off the sphere).
Without damping the motion conserves the energy per unit mass ``L^2 |r'|^2 / 2 + g L r_z``
and the z-component of the angular momentum ``L^2 (r x r')_z`` (tests).

The gate frame is the minimal rotation taking the downward arm ``-e_z`` to ``r``:
``q = normalise(1 - r_z, r_y, -r_x, 0)``; for an arm in the y-z plane that is the planar
gate's orientation. The plane's normal (body x) tilts with the arm.

Initial state: the arm tilted by ``alpha ~ U[-theta_max, theta_max]`` about x and ``beta``
(same range) about y (``theta_max``: ``gate_spherical_tilt_max_rad``, else
``gate_theta_max_rad``), ``r = [sin(beta) cos(alpha), sin(alpha), -cos(alpha) cos(beta)]``, with
an angular velocity ``w = [w_x, w_y, 0]``, each ``U[-rate_max, rate_max]`` (rad/s),
``r' = w x r``: the gate swings on an ellipse-like orbit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numba as nb
import numpy as np

import hympc_env.kernel_cache  # noqa: F401  (caches the kernels below in the user's cache)
from hympc_env.gate_models.base import HangingGate
from hympc_env.validation import ranged


@dataclass(frozen=True)
class SphericalParams:
    """The ``spherical`` gate's own parameters (keywords ``gate_spherical_<field>``)."""

    rate_max_radps: float = ranged(1.0, ">= 0")
    """Initial angular-velocity components about x and y ~ U[-max, max] (rad/s)."""
    tilt_max_rad: float | None = ranged(None, ">= 0")
    """Initial tilts about x and y ~ U[-max, max] (rad; None: ``gate_theta_max_rad``)."""


@dataclass(frozen=True)
class SphericalGate(HangingGate):
    """pivot_m: P (m); arm_length_m: L (m); damping_per_s: b (1/s); gravity_mps2: g;
    theta_max_rad: initial tilts; rate_max_radps: initial angular-velocity components."""

    pivot_m: tuple[float, float, float]
    arm_length_m: float
    damping_per_s: float
    gravity_mps2: float
    theta_max_rad: float = math.pi / 4
    rate_max_radps: float = 1.0

    name: ClassVar[str] = "spherical"
    state_dim: ClassVar[int] = 6
    params: ClassVar[type] = SphericalParams

    @classmethod
    def from_config(cls, cfg, pivot_m):
        own = cfg.gate_params_of(cls.name)
        tilt = cfg.gate_theta_max_rad if own.tilt_max_rad is None else own.tilt_max_rad
        return cls(
            tuple(pivot_m),
            cfg.gate_arm_length_m,
            cfg.gate_damping_per_s,
            cfg.gravity_mps2,
            tilt,
            own.rate_max_radps,
        )

    def sample_initial(self, rng: np.random.Generator, count: int = 1) -> np.ndarray:
        alpha = rng.uniform(-self.theta_max_rad, self.theta_max_rad, size=count)
        beta = rng.uniform(-self.theta_max_rad, self.theta_max_rad, size=count)
        w = rng.uniform(-self.rate_max_radps, self.rate_max_radps, size=(count, 2))
        r = np.stack([np.sin(beta) * np.cos(alpha), np.sin(alpha), -np.cos(alpha) * np.cos(beta)], axis=1)
        omega = np.concatenate([w, np.zeros((count, 1))], axis=1)
        return np.concatenate([r, np.cross(omega, r)], axis=1)

    def step(self, state: np.ndarray, dt: float, substeps: int) -> np.ndarray:
        return self.rollout_states(state, dt, 1, substeps)[1]

    def rollout_states(self, state: np.ndarray, dt: float, n_steps: int, substeps: int) -> np.ndarray:
        out = np.empty((n_steps + 1, 6))
        _rollout(
            np.asarray(state, dtype=np.float64),
            self.gravity_mps2 / self.arm_length_m,
            float(self.damping_per_s),
            float(dt),
            int(substeps),
            out,
        )
        return out

    def pose(self, state: np.ndarray) -> np.ndarray:
        state = np.asarray(state, dtype=np.float64)
        r, r_dot = state[..., :3], state[..., 3:6]
        out = np.zeros(state.shape[:-1] + (10,))
        out[..., :3] = np.asarray(self.pivot_m) + self.arm_length_m * r
        out[..., 3:6] = self.arm_length_m * r_dot
        q = np.stack([1.0 - r[..., 2], r[..., 1], -r[..., 0], np.zeros_like(r[..., 0])], axis=-1)
        out[..., 6:10] = q / np.linalg.norm(q, axis=-1, keepdims=True)
        return out

    def state_from_pose(self, pose: np.ndarray) -> np.ndarray:
        r = (np.asarray(pose[:3]) - np.asarray(self.pivot_m)) / self.arm_length_m
        r = r / np.linalg.norm(r)
        r_dot = np.asarray(pose[3:6]) / self.arm_length_m
        return np.concatenate([r, r_dot - (r_dot @ r) * r])

    # --- invariants (tests) ----------------------------------------------------------------------
    def energy_per_mass(self, state: np.ndarray) -> float:
        """``L^2 |r'|^2 / 2 + g L r_z`` (m^2/s^2)."""
        length = self.arm_length_m
        return 0.5 * length**2 * float(state[3:6] @ state[3:6]) + self.gravity_mps2 * length * float(state[2])

    def angular_momentum_z(self, state: np.ndarray) -> float:
        """``L^2 (r x r')_z`` per unit mass (m^2/s)."""
        return self.arm_length_m**2 * float(state[0] * state[4] - state[1] * state[3])


@nb.njit(cache=True)
def _accel(s, w2, b, out):
    """r'' of the state s = [r, r'] (w2 = g / L)."""
    rx, ry, rz = s[0], s[1], s[2]
    vx, vy, vz = s[3], s[4], s[5]
    v2 = vx * vx + vy * vy + vz * vz
    gr = -w2 * rz  # (g_vec / L) . r
    out[0] = vx
    out[1] = vy
    out[2] = vz
    out[3] = -gr * rx - v2 * rx - b * vx
    out[4] = -gr * ry - v2 * ry - b * vy
    out[5] = -w2 - gr * rz - v2 * rz - b * vz


@nb.njit(cache=True)
def _rollout(s0, w2, b, dt, substeps, out):
    """Fill ``out`` (n+1, 6) with the states at 0, dt, ... from ``s0`` (RK4, projected)."""
    s = s0.copy()
    out[0] = s
    h = dt / substeps
    k1, k2, k3, k4, tmp = np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    for k in range(out.shape[0] - 1):
        for _ in range(substeps):
            _accel(s, w2, b, k1)
            for i in range(6):
                tmp[i] = s[i] + 0.5 * h * k1[i]
            _accel(tmp, w2, b, k2)
            for i in range(6):
                tmp[i] = s[i] + 0.5 * h * k2[i]
            _accel(tmp, w2, b, k3)
            for i in range(6):
                tmp[i] = s[i] + h * k3[i]
            _accel(tmp, w2, b, k4)
            for i in range(6):
                s[i] = s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            norm = math.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2])
            for i in range(3):
                s[i] /= norm
            radial = s[0] * s[3] + s[1] * s[4] + s[2] * s[5]
            for i in range(3):
                s[3 + i] -= radial * s[i]
        out[k + 1] = s


KERNELS = (_rollout,)
"""The kernels called from Python (:func:`hympc_env.kernel_cache.ensure_compiled`)."""


def warm_up() -> None:
    """Run :func:`_rollout` once (the argument types of :meth:`SphericalGate.rollout_states`)."""
    state = np.array([0.0, 0.0, -1.0, 0.1, 0.0, 0.0])
    _rollout(state, 4.9, 0.05, 0.02, 4, np.empty((2, 6)))
