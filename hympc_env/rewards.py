"""Rewards: the trajectory reward ``R(Gamma)`` of Algorithm 1 and the env's task reward.

``R(Gamma)`` (SPEC section 6, paper eq. 14-16) scores a *predicted* drone trajectory against
the *predicted* gate trajectory over the MPC horizon, with ``psi_t = exp(-varrho (t - t_c)^2)``:

| class | R(Gamma) | psi centred on t_c |
| --- | --- | --- |
| crossed, error < epsilon | ``-sum_t psi_t ||p^q_t - p^g_t||^2 - t_p`` | ``t_p`` |
| crossed, error >= epsilon | the same ``- Omega`` | ``t_p`` |
| not crossed | ``-sum_t psi_t ||p^q_t - p^g_t||^2`` | ``t_H`` |

The sum runs over ``t_1 .. t_H``; positions in metres, times in seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hympc_env.traversal import GATE_NORMAL, find_crossings


@dataclass(frozen=True)
class TrajectoryRewardParams:
    """Parameters of ``R(Gamma)``.

    spread_per_s2: varrho, temporal spread of psi (1/s^2).
    success_radius_m: epsilon, accuracy threshold on the predicted traversal error (m).
    failure_penalty: Omega, subtracted from crossed-but-failed trajectories.
    """

    spread_per_s2: float = 10.0
    success_radius_m: float = 0.3
    failure_penalty: float = 99999.0


def trajectory_reward(
    drone_traj: np.ndarray,
    gate_traj: np.ndarray,
    passing_time_s: np.ndarray,
    dt: float,
    params: TrajectoryRewardParams,
    normals: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``R(Gamma)`` for a batch of predicted trajectories.

    drone_traj: (B, H+1, >=3) predicted drone states at ``0, d, ..., H d`` (positions first).
    gate_traj: (H+1, >=3) or (B, H+1, >=3) predicted gate states on the same times.
    passing_time_s: (B,) the candidates' ``t_p``.
    normals: the gate plane's normal at each time, (H+1, 3), or one (3,); default +x.
    Returns ``(reward (B,), crossed (B,), predicted traversal error (B,) in m, NaN if not crossed)``.
    """
    drone_pos = np.asarray(drone_traj, dtype=np.float64)[..., :3]
    gate_pos = np.asarray(gate_traj, dtype=np.float64)[..., :3]
    gate_pos = np.broadcast_to(gate_pos, drone_pos.shape)
    t_p = np.asarray(passing_time_s, dtype=np.float64).reshape(-1)
    horizon = drone_pos.shape[1] - 1
    crossing = find_crossings(drone_pos, gate_pos, dt, GATE_NORMAL if normals is None else normals)
    times = dt * np.arange(1, horizon + 1)  # t_1 .. t_H
    centre = np.where(crossing.crossed, t_p, horizon * dt)
    psi = np.exp(-params.spread_per_s2 * (times[None, :] - centre[:, None]) ** 2)
    dist2 = np.sum((drone_pos[:, 1:] - gate_pos[:, 1:]) ** 2, axis=-1)
    tracking = -np.sum(psi * dist2, axis=1)
    failed = crossing.crossed & ~(crossing.error_m < params.success_radius_m)
    reward = tracking - np.where(crossing.crossed, t_p, 0.0)
    reward = reward - np.where(failed, params.failure_penalty, 0.0)
    return reward, crossing.crossed, crossing.error_m
