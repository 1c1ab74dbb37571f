"""Quadrotor model (SPEC section 3, paper eq. 1): one definition, symbolic and numeric.

State ``x = [p(3), v(3), q(4)]`` in the world frame (x forward, z up; metres, m/s), with the
unit quaternion ``q = (w, x, y, z)`` rotating body to world. Input ``u = [c, wx, wy, wz]``:
mass-normalised collective thrust ``c`` in m/s^2 along the body z axis and body rates in rad/s.

    p' = v
    v' = R(q) [0, 0, c] - [0, 0, g]
    q' = 0.5 * q (x) (0, wx, wy, wz)

:func:`state_derivative` is written once with plain arithmetic on state components, so the
same code builds the CasADi expression used by the MPC (:func:`casadi_dynamics`) and
evaluates batched numpy arrays in the simulator (:class:`QuadrotorSimulator`). A test checks
that the two agree to 1e-9.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

STATE_DIM = 10
INPUT_DIM = 4
POS = slice(0, 3)
VEL = slice(3, 6)
QUAT = slice(6, 10)


def state_derivative(
    x: Sequence[Any], u: Sequence[Any], gravity: float, accel: Sequence[Any] | None = None
) -> list[Any]:
    """Time derivative of the state as a list of 10 components.

    ``x[i]`` and ``u[i]`` may be CasADi scalars (``SX``/``MX`` elements) or numpy arrays of
    any common shape (batched evaluation); only ``+ - *`` are used. ``accel`` is an extra
    world-frame acceleration (m/s^2, 3 components, e.g. wind) added to ``v'``; None adds nothing.
    """
    _px, _py, _pz, vx, vy, vz, qw, qx, qy, qz = (x[i] for i in range(STATE_DIM))
    c, wx, wy, wz = (u[i] for i in range(INPUT_DIM))
    # Third column of R(q) times c: body z axis in the world frame.
    ax = 2.0 * (qw * qy + qx * qz) * c
    ay = 2.0 * (qy * qz - qw * qx) * c
    az = (qw * qw - qx * qx - qy * qy + qz * qz) * c - gravity
    if accel is not None:
        ax, ay, az = ax + accel[0], ay + accel[1], az + accel[2]
    # q (x) (0, w): quaternion kinematics with body rates.
    dqw = 0.5 * (-wx * qx - wy * qy - wz * qz)
    dqx = 0.5 * (wx * qw + wz * qy - wy * qz)
    dqy = 0.5 * (wy * qw - wz * qx + wx * qz)
    dqz = 0.5 * (wz * qw + wy * qx - wx * qy)
    return [vx, vy, vz, ax, ay, az, dqw, dqx, dqy, dqz]


def rk4_step(f: Callable[[Any, Any], Any], x: Any, u: Any, dt: float, substeps: int = 1) -> Any:
    """Classic RK4 over ``dt`` in ``substeps`` equal stages; ``f(x, u) -> x'`` (vector form)."""
    h = dt / substeps
    for _ in range(substeps):
        k1 = f(x, u)
        k2 = f(x + 0.5 * h * k1, u)
        k3 = f(x + 0.5 * h * k2, u)
        k4 = f(x + h * k3, u)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


def numpy_derivative(
    x: np.ndarray, u: np.ndarray, gravity: float, accel: np.ndarray | None = None
) -> np.ndarray:
    """Batched numeric derivative: ``x`` of shape (..., 10), ``u`` of shape (..., 4);
    ``accel`` (3,) an extra world-frame acceleration (m/s^2) or None."""
    xs = np.moveaxis(np.asarray(x, dtype=np.float64), -1, 0)
    us = np.moveaxis(np.asarray(u, dtype=np.float64), -1, 0)
    d = state_derivative(xs, us, gravity, accel)
    return np.stack(np.broadcast_arrays(*d), axis=-1)


def casadi_dynamics(gravity: float, dt: float, substeps: int = 1, with_accel: bool = False):
    """CasADi functions ``(f, F)``: continuous ``f(x, u) -> x'`` and RK4 step ``F(x, u) -> x+``.

    ``F`` integrates over ``dt`` seconds with ``substeps`` RK4 stages and does not renormalise
    the quaternion (the MPC keeps it close to unit norm over its 1 s horizon). With
    ``with_accel`` both take a third argument, a constant extra acceleration ``a`` (3,)
    (``f(x, u, a)``, ``F(x, u, a)``).
    """
    import casadi as ca

    x = ca.SX.sym("x", STATE_DIM)
    u = ca.SX.sym("u", INPUT_DIM)
    if not with_accel:
        f = ca.Function("quad_f", [x, u], [ca.vertcat(*state_derivative(x, u, gravity))])
        x_next = rk4_step(lambda xx, uu: f(xx, uu), x, u, dt, substeps)
        return f, ca.Function("quad_F", [x, u], [x_next])
    a = ca.SX.sym("a", 3)
    f = ca.Function("quad_f", [x, u, a], [ca.vertcat(*state_derivative(x, u, gravity, a))])
    x_next = rk4_step(lambda xx, uu: f(xx, uu, a), x, u, dt, substeps)
    return f, ca.Function("quad_F", [x, u, a], [x_next])


def hover_state(position: Sequence[float]) -> np.ndarray:
    """State at rest and level at ``position`` (m)."""
    x = np.zeros(STATE_DIM)
    x[POS] = position
    x[6] = 1.0
    return x


def hover_input(gravity: float) -> np.ndarray:
    """Input that keeps a level drone at rest: thrust ``g`` and zero body rates."""
    return np.array([gravity, 0.0, 0.0, 0.0])


def normalize_quaternion(x: np.ndarray) -> np.ndarray:
    """Return a copy of ``x`` (..., 10) with its quaternion part renormalised to unit norm."""
    out = np.array(x, dtype=np.float64, copy=True)
    q = out[..., QUAT]
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    out[..., QUAT] = q / np.where(norm > 0.0, norm, 1.0)
    return out


class QuadrotorSimulator:
    """Numeric simulator of the model above: RK4 with ``substeps`` stages per ``dt``.

    Inputs are clipped to the *simulated* bounds: thrust in ``[c_min, thrust_factor * c_max]``
    (the robustness test degrades the real maximum thrust while the MPC still plans with
    ``c_max``) and body rates in ``[-w_max, w_max]``. The quaternion is renormalised after
    every step.
    """

    def __init__(
        self,
        gravity: float,
        dt: float,
        substeps: int,
        thrust_min: float,
        thrust_max: float,
        body_rate_max: float,
        thrust_factor: float = 1.0,
    ) -> None:
        self.gravity = gravity
        self.dt = dt
        self.substeps = substeps
        self.u_low = np.array([thrust_min, -body_rate_max, -body_rate_max, -body_rate_max])
        self.u_high = np.array([thrust_factor * thrust_max, body_rate_max, body_rate_max, body_rate_max])

    def clip_input(self, u: np.ndarray) -> np.ndarray:
        """Input actually applied by the simulated motors."""
        return np.clip(np.asarray(u, dtype=np.float64), self.u_low, self.u_high)

    def set_thrust_factor(self, thrust_factor: float, thrust_max: float) -> None:
        """Degrade (or restore) the simulated maximum thrust to ``thrust_factor * thrust_max``."""
        self.u_high = self.u_high.copy()
        self.u_high[0] = thrust_factor * thrust_max

    def step(self, x: np.ndarray, u: np.ndarray, accel: np.ndarray | None = None) -> np.ndarray:
        """State after one ``dt`` from ``x`` under the clipped input ``u``; ``accel`` (3,) is
        an extra world-frame acceleration held over the step (wind, m/s^2), None for none."""
        u_applied = self.clip_input(u)
        x = np.asarray(x, dtype=np.float64)
        a = None if accel is None else [float(v) for v in accel]
        if x.ndim == 1:  # one state: plain floats are faster than numpy's per-call cost
            u_list = u_applied.tolist()

            def f(xx, _uu):
                return np.array(state_derivative(xx.tolist(), u_list, self.gravity, a))
        else:

            def f(xx, uu):
                return numpy_derivative(xx, uu, self.gravity, a)

        x_next = rk4_step(f, x, u_applied, self.dt, self.substeps)
        return normalize_quaternion(x_next)

    def step_many(
        self, x: np.ndarray, u: np.ndarray, u_high: np.ndarray, accel: np.ndarray | None = None
    ) -> np.ndarray:
        """:meth:`step` of N drones at once (a vector env's): states (N, 10), inputs (N, 4),
        each drone's simulated input upper bounds (N, 4) (its thrust factor), its extra
        acceleration (N, 3) or None. Row i is what :meth:`step` gives for drone i alone."""
        u_applied = np.clip(np.asarray(u, dtype=np.float64), self.u_low, u_high)
        a = None if accel is None else [accel[:, 0], accel[:, 1], accel[:, 2]]

        def f(xx, uu):
            return numpy_derivative(xx, uu, self.gravity, a)

        return normalize_quaternion(
            rk4_step(f, np.asarray(x, dtype=np.float64), u_applied, self.dt, self.substeps)
        )
