"""The hybrid MPC cost of SPEC section 4 (paper eq. 6-9), as numbers for one solver.

    c_follow = sum_t [L_u + xi_f(t) (x_t - x^g_{t0})^T Q_f (x_t - x^g_{t0})]
    c_pass   = sum_t [L_u + xi_p(t) (x_t - xbar^g_{t_p})^T Q_p (x_t - xbar^g_{t_p})]
               + (x_H - x_target)^T Q_g (x_H - x_target)
    C        = lambda c_follow + (1 - lambda) c_pass,    xi(t) = exp(-eta (t - t_ref)^2)

lambda = 1 is pure following of the gate's current state, lambda = 0 pure passing of its
predicted state at t_p. Both terms are diagonal quadratics, so C equals (up to a constant)

    sum_{k=1..H} (x_k - r_k)^T diag(W_k) (x_k - r_k) + (x_H - x_target)^T diag(w_H) (x_H - x_target)
    + sum_{k=0..H-1} L_u(u_k)

with ``W_k = lambda xi_f(t_k) Q_f + (1 - lambda) xi_p(t_k) Q_p``,
``r_k = W_k^{-1} (lambda xi_f(t_k) Q_f x^g_{t0} + (1 - lambda) xi_p(t_k) Q_p xbar^g_{t_p})`` and
``w_H = (1 - lambda) Q_g``. :func:`hybrid_cost_terms` computes ``(r, W, w_H)`` for a batch of
decisions; :func:`standard_cost_terms` the standard-MPC baseline (the predicted gate at every
step, uniform weight Q_p, terminal target). ``t_k = k d`` is the time of state ``x_k``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hympc_env.config import EnvConfig


@dataclass(frozen=True)
class CostTerms:
    """Numbers the MPC solver takes; leading axis B over candidates.

    reference: (B, H, 10) r_k for states x_1..x_H.
    weight: (B, H, 10) diagonal W_k.
    terminal_weight: (B, 10) diagonal weight of (x_H - x_target).
    """

    reference: np.ndarray
    weight: np.ndarray
    terminal_weight: np.ndarray


def interpolate_states(states: np.ndarray, dt: float, times: np.ndarray) -> np.ndarray:
    """States (T, 10) sampled at ``0, dt, ...`` evaluated at ``times`` (B,) by linear
    interpolation (clamped to the sampled range), quaternions renormalised. With states
    (B, T, 10), row b is evaluated at ``times[b]`` (one trajectory per time)."""
    states = np.asarray(states, dtype=np.float64)
    times = np.asarray(times, dtype=np.float64).reshape(-1)
    n_samples = states.shape[-2]
    pos = np.clip(times / dt, 0.0, n_samples - 1.0)
    lo = np.minimum(np.floor(pos).astype(int), n_samples - 2)
    frac = (pos - lo)[:, None]
    if states.ndim == 2:
        before, after = states[lo], states[lo + 1]
    else:
        rows = np.arange(states.shape[0])
        before, after = states[rows, lo], states[rows, lo + 1]
    out = (1.0 - frac) * before + frac * after
    quat = out[:, 6:10]
    out[:, 6:10] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    return out


def temporal_weight(times: np.ndarray, centre: np.ndarray, spread: float) -> np.ndarray:
    """xi(t) = exp(-spread (t - centre)^2), times (H,), centre (B,) -> (B, H)."""
    return np.exp(-spread * (times[None, :] - np.asarray(centre)[:, None]) ** 2)


def hybrid_cost_terms(
    cfg: EnvConfig,
    lam: np.ndarray,
    passing_time_s: np.ndarray,
    gate_now: np.ndarray,
    gate_prediction: np.ndarray,
) -> CostTerms:
    """``(r, W, w_H)`` of the hybrid cost for B decisions ``(lambda, t_p)``.

    gate_now: (10,) gate state x^g_{t0} observed now.
    gate_prediction: (P+1, 10) predicted gate states at ``0, d, ..., T_p``.
    Or one gate per decision (B envs at once): gate_now (B, 10), gate_prediction (B, P+1, 10);
    row b is then exactly what env b's own call gives.
    """
    lam = np.clip(np.asarray(lam, dtype=np.float64).reshape(-1), 0.0, 1.0)
    t_p = np.asarray(passing_time_s, dtype=np.float64).reshape(-1)
    t_f = t_p if cfg.follow_time_s is None else np.full_like(t_p, cfg.follow_time_s)
    times = cfg.dt_s * np.arange(1, cfg.horizon_steps + 1)
    xi_f = lam[:, None] * temporal_weight(times, t_f, cfg.temporal_spread_per_s2)
    xi_p = (1.0 - lam)[:, None] * temporal_weight(times, t_p, cfg.temporal_spread_per_s2)
    q_f = np.asarray(cfg.q_follow, dtype=np.float64)
    q_p = np.asarray(cfg.q_pass, dtype=np.float64)
    gate_pass = interpolate_states(gate_prediction, cfg.dt_s, t_p)  # (B, 10)
    w_follow = xi_f[:, :, None] * q_f  # (B, H, 10)
    w_pass = xi_p[:, :, None] * q_p
    weight = w_follow + w_pass
    gate_now = np.asarray(gate_now, dtype=np.float64)
    now = gate_now[None, None, :] if gate_now.ndim == 1 else gate_now[:, None, :]
    weighted_ref = w_follow * now + w_pass * gate_pass[:, None, :]
    safe = weight > 1e-12
    reference = np.where(safe, weighted_ref / np.where(safe, weight, 1.0), gate_pass[:, None, :])
    terminal = (1.0 - lam)[:, None] * np.asarray(cfg.q_target, dtype=np.float64)
    return CostTerms(reference=reference, weight=weight, terminal_weight=terminal)


def standard_cost_terms(cfg: EnvConfig, gate_prediction: np.ndarray, batch: int = 1) -> CostTerms:
    """Standard-MPC baseline: track the predicted gate state at every horizon step with the
    uniform weight Q_p (no temporal spread), plus the terminal target with Q_g.

    Beyond T_p the last predicted gate state is held.
    """
    times = cfg.dt_s * np.arange(1, cfg.horizon_steps + 1)
    reference = interpolate_states(gate_prediction, cfg.dt_s, times)  # (H, 10)
    weight = np.broadcast_to(np.asarray(cfg.q_pass, dtype=np.float64), reference.shape)
    terminal = np.asarray(cfg.q_target, dtype=np.float64)
    return CostTerms(
        reference=np.broadcast_to(reference, (batch, *reference.shape)).copy(),
        weight=np.broadcast_to(weight, (batch, *reference.shape)).copy(),
        terminal_weight=np.broadcast_to(terminal, (batch, 10)).copy(),
    )
