"""Flight sanity check: ``lambda = 0`` and the best ``t_p`` from the planning API at every step.

This is the high-MPC behaviour (pure passing, passing time searched on the grid) and checks
that the env, the MPC, the predictor and ``R(Gamma)`` fit together: with the oracle predictor
the drone should pass the gate (traversal error < 0.4 m) in at least 9 of 10 seeded episodes.

    python -m hympc_env --episodes 10 --predictor oracle
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from hympc_env.registry import PREDICTORS as _PREDICTORS
from hympc_env.registry import SOLVERS as _SOLVERS


@dataclass(frozen=True)
class FlightResult:
    """Outcome of one flight; errors and times per gate (inf if a gate was not crossed)."""

    seed: int
    gate_errors_m: np.ndarray
    gate_times_s: np.ndarray
    success: bool
    crash: bool
    steps: int
    mpc_failures: int
    wall_s: float


def fly_best_passing_time(
    env: gym.Env, seed: int, lam: float = 0.0, grid_step_s: float | None = None
) -> FlightResult:
    """Fly one episode choosing, at every step, the ``t_p`` with the highest ``R(Gamma)``."""
    core = env.unwrapped
    grid = core.passing_time_grid(grid_step_s)
    env.reset(seed=seed)
    start = time.perf_counter()
    steps, info = 0, {}
    while True:
        result = core.plan(lam, grid)
        best = result.best()
        _, _, terminated, truncated, info = env.step(
            core.decision_to_action(lam, result.passing_times_s[best])
        )
        steps += 1
        if terminated or truncated:
            break
    errors = np.asarray(info["gate_errors_m"], dtype=float)
    radius = core.cfg.success_radius_m
    return FlightResult(
        seed=seed,
        gate_errors_m=errors,
        gate_times_s=np.asarray(info["gate_times_s"], dtype=float),
        success=bool(np.all(errors < radius)),
        crash=bool(info.get("crash", False)),
        steps=steps,
        mpc_failures=int(info["mpc_failures"]),
        wall_s=time.perf_counter() - start,
    )


PREDICTORS = _PREDICTORS.names()
"""The predictor choices (:data:`hympc_env.registry.PREDICTORS`)."""
SOLVERS = _SOLVERS.names()
"""The solver choices (:data:`hympc_env.registry.SOLVERS`)."""


def run_flight_check(
    episodes: int = 1,
    seed: int = 0,
    predictor: str = "oracle",
    env_id: str = "SwingingGate-v1",
    mpc_solver: str | None = None,
    lam: float = 0.0,
    grid_step: float | None = None,
    min_success: int | None = None,
    video: str | None = None,
) -> int:
    """Fly ``episodes`` seeded episodes (seeds ``seed``, ``seed + 1``, ...), print one line
    each and a summary; return the exit code: 1 if fewer than ``min_success`` passed, else 0.
    ``python -m hympc_env`` and ``hympc-train fly`` both call this. ``video``: also write the
    flights' ``rgb_array`` frames (every second control step, 25 frames/s) to this ``.gif`` or
    ``.mp4`` file."""
    import hympc_env  # noqa: F401  (registers the envs)

    env_kwargs: dict[str, Any] = {"predictor": predictor}
    if mpc_solver is not None:
        env_kwargs["mpc_solver"] = mpc_solver
    if video is not None and Path(video).suffix.lower() not in (".gif", ".mp4"):
        raise ValueError(f"--video {video}: use a .gif or .mp4 file name")
    env = gym.make(env_id, render_mode="rgb_array" if video else None, **env_kwargs)
    frames: list[np.ndarray] = []
    if video is not None:
        env = _FrameRecorder(env, frames, every=2)
    results = []
    print(f"{'seed':>4} {'error_m':>8} {'time_s':>7} {'success':>7} {'steps':>5} {'wall_s':>6}")
    for k in range(episodes):
        res = fly_best_passing_time(env, seed + k, lam=lam, grid_step_s=grid_step)
        results.append(res)
        errors = " ".join(f"{e:.3f}" for e in res.gate_errors_m)
        times = " ".join(f"{t:.2f}" for t in res.gate_times_s)
        print(
            f"{res.seed:>4} {errors:>8} {times:>7} {str(res.success):>7} {res.steps:>5} {res.wall_s:>6.1f}",
            flush=True,
        )
    env.close()
    if video is not None:
        from hympc_env.rendering import write_video

        print(f"video: {write_video(frames, video, fps=25)} ({len(frames)} frames)")
    n_ok = sum(r.success for r in results)
    all_errors = np.concatenate([r.gate_errors_m for r in results])
    print(
        f"passed {n_ok}/{len(results)}; traversal errors (m): "
        + ", ".join(f"{e:.3f}" for e in all_errors)
        + f"; mean {np.mean(all_errors):.3f} m"
    )
    return 1 if min_success is not None and n_ok < min_success else 0


class _FrameRecorder(gym.Wrapper):
    """Keeps every ``every``-th ``rgb_array`` frame (after reset and steps) in ``frames``."""

    def __init__(self, env: gym.Env, frames: list[np.ndarray], every: int) -> None:
        super().__init__(env)
        self.frames, self.every, self.count = frames, every, 0

    def reset(self, **kwargs: Any):
        out = self.env.reset(**kwargs)
        self.frames.append(self.env.render())
        return out

    def step(self, action):
        out = self.env.step(action)
        self.count += 1
        if self.count % self.every == 0 or out[2] or out[3]:
            self.frames.append(self.env.render())
        return out


def main(argv: list[str] | None = None) -> int:
    """``python -m hympc_env [options]``: the options of :func:`run_flight_check`."""
    parser = argparse.ArgumentParser(prog="python -m hympc_env", description=__doc__.split("\n")[0])
    parser.add_argument("--episodes", type=int, default=1, help="number of seeded episodes")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    parser.add_argument("--predictor", default="oracle", choices=PREDICTORS)
    parser.add_argument("--env-id", default="SwingingGate-v1")
    parser.add_argument("--mpc-solver", default=None, choices=SOLVERS, help="default: ilqr")
    parser.add_argument("--lam", type=float, default=0.0, help="lambda (0 = pure passing)")
    parser.add_argument(
        "--grid-step", type=float, default=None, help="t_p grid step in s (default: dt = 0.02)"
    )
    parser.add_argument("--min-success", type=int, default=None, help="exit 1 if fewer episodes succeed")
    parser.add_argument("--video", default=None, help="also write the flights to this .gif or .mp4 file")
    return run_flight_check(**vars(parser.parse_args(argv)))
