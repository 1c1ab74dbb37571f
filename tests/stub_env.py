"""A stub of ``SwingingGateEnv`` with the same planning API, for fast trainer tests.

The trainer (search, policies, experiments, levels, bench, the CLI) touches the env only
through its Gymnasium interface and the planning API (``plan``, ``passing_time_grid``,
``action_to_decision``, ``decision_to_action``, ``drone_state``, ``gate_states``, ``true_gate_future``,
``time_s``, ``steps``, ``cfg``, ``watch_gates``, ``save_predictor``) and the ``info`` keys of
the last step. This env has all of them, with a world simple enough to step in microseconds:

- gate ``i``: a plane ``x = x_g + i * gate_spacing_m`` whose centre slides sideways,
  ``y_g(t) = A sin(w t + phi)`` at ``z = 3 m`` (A, phi drawn per gate at reset; w = 2 pi 0.5 Hz);
- the drone flies forward at a constant speed (crossing the first plane 0.6 s after a start at
  the default distance) and steers sideways as a first-order lag,
  ``y' = k (y_aim - y)``, ``k = 6 thrust_factor`` (1/s), toward
  ``y_aim = lambda y_g(t) + (1 - lambda) y_g(t + t_p)`` (``cost_mode="standard"``: ``y_g(t)``);
- ``plan`` integrates that model over the horizon for every candidate (exactly: the stub
  knows its gate) and scores ``R = 10 (1 - e / 0.4)`` at the first crossing (``-5`` if the
  horizon does not reach the plane).

The same seed gives the same episode. ``tests/test_stub_env.py`` checks that the stub's
planning API matches the real env's (names, shapes, info keys).
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from hympc_env.config import make_config
from hympc_env.envs.swinging_gate import (
    PlanResult,
    SwingingGateEnv,
    action_to_decision,
    decision_to_action,
)

STEP_DELAY_S = float(os.environ.get("HYMPC_STUB_STEP_DELAY_S", "0"))
"""Seconds each step sleeps (0): a test that must interrupt a run mid-way slows it down."""

GATE_Z_M = 3.0
GATE_FREQUENCY_HZ = 0.5
FIRST_CROSSING_S = 0.6
GAIN_PER_S = 6.0


class StubGateEnv(gym.Env):
    """See the module docstring. Takes every ``EnvConfig`` field as a keyword (most are unused)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        kwargs.pop("predictor_path", None)
        kwargs.pop("mpc_threads", None)
        self.cfg = make_config(**kwargs)
        self.render_mode = render_mode
        self.observation_space = gym.spaces.Box(-1000.0, 1000.0, (20,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        n = self.cfg.n_gates
        self.gate_x = self.cfg.gate_pivot_m[0] + self.cfg.gate_spacing_m * np.arange(n)
        self.amplitude = np.zeros(n)
        self.phase = np.zeros(n)
        self.pos = np.zeros(3)
        self.speed = 1.0
        self.time_s = 0.0
        self.steps = 0
        self.next_gate = 0
        self.errors = np.full(n, np.inf)
        self.times = np.full(n, np.inf)
        self.watched_s = 0.0

    # --- the world ---------------------------------------------------------------------------
    def _gate_y(self, t: np.ndarray | float, gate: int) -> np.ndarray:
        omega = 2 * math.pi * GATE_FREQUENCY_HZ
        return self.amplitude[gate] * np.sin(omega * np.asarray(t) + self.phase[gate])

    def _gain(self) -> float:
        return GAIN_PER_S * self.cfg.thrust_factor

    def _aim(self, t, lam, t_p, gate):
        if self.cfg.cost_mode == "standard":
            return self._gate_y(t, gate)
        return lam * self._gate_y(t, gate) + (1 - lam) * self._gate_y(t + t_p, gate)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        n = self.cfg.n_gates
        self.amplitude = rng.uniform(0.3, 1.0, size=n)
        self.phase = rng.uniform(0.0, 2 * math.pi, size=n)
        start = np.array(self.cfg.drone_start_m, dtype=float)
        distance = self.gate_x[0] - start[0]
        if options and "axial_distance_m" in options:
            start[0] = self.gate_x[0] - float(options["axial_distance_m"])
        self.speed = distance / FIRST_CROSSING_S
        self.pos = np.array([start[0], 0.0, GATE_Z_M])
        self.time_s, self.steps, self.next_gate = 0.0, 0, 0
        self.errors = np.full(n, np.inf)
        self.times = np.full(n, np.inf)
        return self._obs(), {}

    def _obs(self) -> np.ndarray:
        gate = self.gate_states()[min(self.next_gate, self.cfg.n_gates - 1)]
        return np.concatenate([gate - self.drone_state, self.drone_state]).astype(np.float32)

    @property
    def drone_state(self) -> np.ndarray:
        """``[p (3, m), v (3, m/s), q (4)]`` in the world frame."""
        return np.concatenate([self.pos, [self.speed, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]])

    def gate_states(self) -> np.ndarray:
        """(n_gates, 10) gate centres ``[p, v, q]``."""
        out = np.zeros((self.cfg.n_gates, 10))
        omega = 2 * math.pi * GATE_FREQUENCY_HZ
        for i in range(self.cfg.n_gates):
            out[i, :3] = (self.gate_x[i], self._gate_y(self.time_s, i), GATE_Z_M)
            out[i, 4] = self.amplitude[i] * omega * math.cos(omega * self.time_s + self.phase[i])
            out[i, 6] = 1.0
        return out

    def step(self, action):
        if STEP_DELAY_S:
            time.sleep(STEP_DELAY_S)
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (2,) or not np.all(np.isfinite(action)):
            raise ValueError(f"action must be 2 finite numbers, got {action!r}")
        clipped = bool(np.any(np.abs(action) > 1.0))
        lam, t_p = self.action_to_decision(np.clip(action, -1.0, 1.0))
        dt = self.cfg.dt_s
        gate = self.next_gate
        y_aim = float(self._aim(self.time_s, lam, t_p, gate))
        x_before, y_before = self.pos[0], self.pos[1]
        self.pos[1] += dt * self._gain() * (y_aim - self.pos[1])
        self.pos[0] += dt * self.speed
        self.time_s += dt
        self.steps += 1
        reward, terminated = -0.01, False
        if x_before < self.gate_x[gate] <= self.pos[0]:
            frac = (self.gate_x[gate] - x_before) / (self.pos[0] - x_before)
            t_cross = self.time_s - dt + frac * dt
            y_cross = y_before + frac * (self.pos[1] - y_before)
            error = abs(y_cross - float(self._gate_y(t_cross, gate)))
            self.errors[gate], self.times[gate] = error, t_cross
            reward += 10 * (1 - error / 0.4) if error < self.cfg.success_radius_m else -5.0
            self.next_gate += 1
            terminated = self.next_gate >= self.cfg.n_gates
        truncated = not terminated and self.steps >= 250
        info = {
            "gate_errors_m": self.errors.copy(),
            "gate_times_s": self.times.copy(),
            "gates_passed": int(np.sum(self.errors < self.cfg.success_radius_m)),
            "mpc_failures": 0,
            "mpc_ok": True,
            "crash": False,
            "action_clipped": clipped,
        }
        return self._obs(), reward, terminated, truncated, info

    # --- the planning API --------------------------------------------------------------------
    # the real env's maps and grid, not copies of them
    def passing_time_grid(self, step_s: float | None = None) -> np.ndarray:
        return SwingingGateEnv.passing_time_grid(self, step_s)

    def action_to_decision(self, action) -> tuple[float, float]:
        return action_to_decision(action, self.cfg.prediction_horizon_s)

    def decision_to_action(self, lam: float, t_p: float) -> np.ndarray:
        return decision_to_action(lam, t_p, self.cfg.prediction_horizon_s)

    def true_gate_future(self) -> np.ndarray:
        """The next gate's true poses (H+1, 10) from now (the stub's prediction is the truth)."""
        gate = min(self.next_gate, self.cfg.n_gates - 1)
        t = self.time_s + self.cfg.dt_s * np.arange(self.cfg.horizon_steps + 1)
        out = np.repeat(self.gate_states()[gate][None], t.size, axis=0)
        out[:, 1] = self._gate_y(t, gate)
        return out

    def plan(self, lambdas, passing_times_s, score_on=None) -> PlanResult:
        lam, t_p = np.broadcast_arrays(np.asarray(lambdas, float), np.asarray(passing_times_s, float))
        lam = np.clip(lam.reshape(-1), 0.0, 1.0)
        t_p = np.clip(t_p.reshape(-1), 0.0, self.cfg.prediction_horizon_s)
        batch, horizon, dt = lam.size, self.cfg.horizon_steps, self.cfg.dt_s
        gate = min(self.next_gate, self.cfg.n_gates - 1)
        states = np.zeros((batch, horizon + 1, 10))
        states[:, 0] = self.drone_state
        y = np.full(batch, self.pos[1])
        error = np.full(batch, np.nan)
        for k in range(horizon):
            t = self.time_s + k * dt
            y = y + dt * self._gain() * (self._aim(t, lam, t_p, gate) - y)
            x = self.pos[0] + (k + 1) * dt * self.speed
            states[:, k + 1] = states[:, 0]
            states[:, k + 1, 0], states[:, k + 1, 1] = x, y
            if x >= self.gate_x[gate] and np.all(np.isnan(error)):
                gate_y = self._gate_y(t + dt, gate) if score_on is None else score_on[k + 1, 1]
                error = np.abs(y - gate_y)
        crossed = np.isfinite(error)
        reward = np.where(crossed, 10 * (1 - np.nan_to_num(error, nan=0.0) / 0.4), -5.0)
        return PlanResult(
            lambdas=lam,
            passing_times_s=t_p,
            states=states,
            inputs=np.zeros((batch, horizon, 4)),
            reward=reward,
            crossed=crossed,
            predicted_error_m=error,
            ok=np.ones(batch, dtype=bool),
            solve_time_s=np.zeros(batch),
            gate_prediction=np.repeat(self.gate_states()[gate][None], horizon + 1, axis=0)
            if score_on is None
            else np.asarray(score_on)[: horizon + 1],
        )

    # --- gate predictor (nothing to learn here) ----------------------------------------------
    def watch_gates(self, seconds: float, seed: int | None = None) -> None:
        self.watched_s += float(seconds)

    def save_predictor(self, path: str) -> None:
        """One file per gate like the real env (``name.g<i>.pt`` with several gates)."""
        path = Path(path)
        names = (
            [path]
            if self.cfg.n_gates == 1
            else [path.with_name(f"{path.stem}.g{i}{path.suffix}") for i in range(self.cfg.n_gates)]
        )
        import torch

        # The keys of a real predictor file (the CLI checks them), without weights.
        state = {"net": {}, "optimizer": {}, "in_norm": {}, "out_norm": {}, "dt": self.cfg.dt_s}
        for name in names:
            torch.save({**state, "watched_s": self.watched_s}, str(name))

    def render(self):
        image = np.full((64, 96, 3), 255, dtype=np.uint8)
        column = int(np.clip(48 + 20 * self.pos[1], 0, 95))
        image[30:34, column] = (200, 30, 30)
        return image


if "StubGate-v0" not in gym.registry:
    gym.register("StubGate-v0", entry_point=StubGateEnv, max_episode_steps=250)
STUB_ID = "stub_env:StubGate-v0"
"""The id a config names (``env_id``); spawned workers import this module from ``tests/``."""
