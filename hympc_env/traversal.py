"""Gate-plane crossing, traversal error and success (SPEC sections 3 and 10, paper eq. 14).

A trajectory crosses the gate plane between samples ``k-1`` and ``k`` when the signed
distance ``s_k = (p^q_k - p^g_k) . n_k`` goes from negative to non-negative (``n_k`` is the
gate's normal at sample ``k``: +x for the paper's gate, moving and tilting for the levels'
gates). The crossing instant is interpolated linearly in ``s``,
``t* = t_{k-1} + d * s_{k-1} / (s_{k-1} - s_k)``, and the **traversal error** is the distance
between the drone and the gate centre, both interpolated to ``t*``. The same code serves the
simulated flight (two samples at a time) and predicted MPC trajectories (batched).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GATE_NORMAL = np.array([1.0, 0.0, 0.0])
"""The normal of the paper's gate (SPEC section 3: ``alpha = [1, 0, 0]``)."""


@dataclass(frozen=True)
class Crossing:
    """Batched crossing result; arrays of shape (B,).

    crossed: whether the plane is crossed at all.
    step: index ``k`` of the first sample on or past the plane (``-1`` if not crossed).
    fraction: interpolation fraction in [0, 1] between samples ``k-1`` and ``k``.
    time_s: crossing instant relative to sample 0 (s), NaN if not crossed.
    error_m: traversal error (m), NaN if not crossed.
    point_m: (B, 3) interpolated drone position at the crossing, NaN if not crossed.
    gate_point_m: (B, 3) interpolated gate centre at the crossing, NaN if not crossed.
    """

    crossed: np.ndarray
    step: np.ndarray
    fraction: np.ndarray
    time_s: np.ndarray
    error_m: np.ndarray
    point_m: np.ndarray
    gate_point_m: np.ndarray


def find_crossings(
    drone_pos: np.ndarray,
    gate_pos: np.ndarray,
    dt: float,
    normal: np.ndarray = GATE_NORMAL,
) -> Crossing:
    """First crossing of the gate plane along each trajectory.

    drone_pos: (B, T, 3) or (T, 3) drone positions at ``0, dt, ..., (T-1) dt`` (m).
    gate_pos: gate centre positions broadcastable to ``drone_pos`` (m).
    normal: the plane's normal, (3,) or per sample, broadcastable to ``drone_pos``.
    Only a crossing from behind (negative side) to the front counts.
    """
    drone_pos = np.asarray(drone_pos, dtype=np.float64)
    squeeze = drone_pos.ndim == 2
    if squeeze:
        drone_pos = drone_pos[None]
    gate_pos = np.broadcast_to(np.asarray(gate_pos, dtype=np.float64), drone_pos.shape)
    normal = np.broadcast_to(np.asarray(normal, dtype=np.float64), drone_pos.shape)
    signed = np.sum((drone_pos - gate_pos) * normal, axis=-1)  # (B, T)
    before, after = signed[:, :-1], signed[:, 1:]
    is_cross = (before < 0.0) & (after >= 0.0)
    crossed = is_cross.any(axis=1)
    first = np.argmax(is_cross, axis=1)  # index of the interval (k-1, k)
    rows = np.arange(signed.shape[0])
    s0 = before[rows, first]
    s1 = after[rows, first]
    denom = np.where(crossed, s0 - s1, 1.0)
    frac = np.where(crossed, s0 / denom, 0.0)
    p0, p1 = drone_pos[rows, first], drone_pos[rows, first + 1]
    g0, g1 = gate_pos[rows, first], gate_pos[rows, first + 1]
    point = p0 + frac[:, None] * (p1 - p0)
    gate_point = g0 + frac[:, None] * (g1 - g0)
    error = np.linalg.norm(point - gate_point, axis=1)
    nan = np.nan
    result = Crossing(
        crossed=crossed,
        step=np.where(crossed, first + 1, -1),
        fraction=frac,
        time_s=np.where(crossed, (first + frac) * dt, nan),
        error_m=np.where(crossed, error, nan),
        point_m=np.where(crossed[:, None], point, nan),
        gate_point_m=np.where(crossed[:, None], gate_point, nan),
    )
    if squeeze:
        return Crossing(*(np.asarray(getattr(result, f)[0]) for f in result.__dataclass_fields__))
    return result
