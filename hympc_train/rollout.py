"""Fly one seeded episode with a policy; what ``search`` and ``eval`` both run.

Episode ``k`` of a run with seed ``s`` is reset with :func:`episode_seed` ``(s, k)`` and
uses no other state, so an episode's result does not depend on which process flies it or
what it flew before (the env's seeded reset returns the gate predictor to its pre-trained
state).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from hympc_train.jsonio import number
from hympc_train.policies import Policy


def episode_seed(run_seed: int, episode: int) -> int:
    """Seed of episode ``episode`` in a run seeded with ``run_seed``."""
    return int(np.random.SeedSequence([int(run_seed), int(episode)]).generate_state(1)[0])


@dataclass
class EpisodeResult:
    """Outcome of one episode (per-gate arrays have one entry per gate; inf = not crossed)."""

    episode: int
    seed: int
    policy: str
    success: bool
    gate_errors_m: list[float]
    gate_times_s: list[float]
    gate_success: list[bool]
    crash: bool
    steps: int
    mpc_failures: int
    decision_wall_s: float
    wall_s: float
    episode_return: float = math.nan
    """The sum of the env's rewards over the episode (NaN for logs written before it was kept)."""
    samples: dict[str, np.ndarray] = field(default_factory=dict)
    trace: dict[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def from_summary(cls, row: dict[str, Any]) -> EpisodeResult:
        """The result back from :meth:`summary` (no samples, no trace)."""
        return cls(
            episode=int(row["episode"]),
            seed=int(row["seed"]),
            policy=str(row["policy"]),
            success=bool(row["success"]),
            gate_errors_m=[number(e, math.inf) for e in row["gate_errors_m"]],  # null: not crossed
            gate_times_s=[number(t, math.inf) for t in row["gate_times_s"]],
            gate_success=[bool(g) for g in row["gate_success"]],
            crash=bool(row["crash"]),
            steps=int(row["steps"]),
            mpc_failures=int(row["mpc_failures"]),
            decision_wall_s=number(row["decision_wall_s"]),
            wall_s=number(row["wall_s"]),
            episode_return=number(row.get("return")),
        )

    def summary(self) -> dict[str, Any]:
        """JSON-friendly fields (no arrays)."""
        return {
            "episode": self.episode,
            "seed": self.seed,
            "policy": self.policy,
            "success": self.success,
            "gate_errors_m": self.gate_errors_m,
            "gate_times_s": self.gate_times_s,
            "gate_success": self.gate_success,
            "crash": self.crash,
            "steps": self.steps,
            "mpc_failures": self.mpc_failures,
            "decision_wall_s": self.decision_wall_s,
            "wall_s": self.wall_s,
            "return": self.episode_return,
            "samples": int(next(iter(self.samples.values())).shape[0]) if self.samples else 0,
        }


def _episode_result(
    core,
    policy: Policy,
    episode: int,
    seed: int,
    info: dict[str, Any],
    steps: int,
    decision_s: float,
    wall_s: float,
    episode_return: float,
) -> EpisodeResult:
    """The :class:`EpisodeResult` of an episode whose last step returned ``info``."""
    errors = np.asarray(info["gate_errors_m"], dtype=float)
    radius = core.cfg.success_radius_m
    gate_success = [bool(e < radius) for e in errors]
    return EpisodeResult(
        episode=episode,
        seed=seed,
        policy=policy.name,
        success=all(gate_success),
        gate_errors_m=[float(e) for e in errors],
        gate_times_s=[float(t) for t in info["gate_times_s"]],
        gate_success=gate_success,
        crash=bool(info.get("crash", False)),
        steps=steps,
        mpc_failures=int(info["mpc_failures"]),
        decision_wall_s=decision_s / max(steps, 1),
        wall_s=wall_s,
        episode_return=float(episode_return),
    )


def run_episodes_vector(
    env_id: str,
    env_kwargs: dict[str, Any],
    make_policy: Callable[[], Policy],
    episodes: list[tuple[int, int]],
    n_envs: int,
    reset_options: dict[str, Any] | None = None,
) -> Iterator[EpisodeResult]:
    """Fly ``(episode, seed)`` pairs up to ``n_envs`` at a time in one native vector env
    (:class:`~hympc_env.envs.vector.SwingingGateVectorEnv`, each env with its own predictors
    and its own policy from ``make_policy``): one batched MPC solve per step for all flying
    envs. Each episode is exactly what :func:`run_episode` flies for it (env i is the single
    env reset with the episode's seed); results are yielded in the given order.
    """
    pending = list(episodes)
    n_envs = max(1, min(int(n_envs), len(pending)))
    if not pending:
        return
    venv = gym.make_vec(
        env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", share_predictor=False, **env_kwargs
    )
    policies = [make_policy() for _ in range(n_envs)]
    flying: dict[int, dict[str, Any]] = {}
    done: dict[int, EpisodeResult] = {}
    order = [episode for episode, _ in pending]
    queue = list(reversed(pending))
    next_out = 0

    def start(i: int) -> None:
        episode, seed = queue.pop()
        t0 = time.perf_counter()
        obs, _ = venv.reset_env(i, seed=seed, options=reset_options)
        policies[i].reset(venv.envs[i], seed)
        flying[i] = {"episode": episode, "seed": seed, "obs": obs, "steps": 0, "decision_s": 0.0}
        flying[i].update(start=t0, **{"return": 0.0})

    try:
        for i in range(n_envs):
            start(i)
        while flying:
            ids = sorted(flying)
            actions = np.empty((len(ids), 2), dtype=np.float32)
            for row, i in enumerate(ids):
                core, state = venv.envs[i], flying[i]
                t0 = time.perf_counter()
                lam, t_p, _ = policies[i].decide(core, state["obs"])
                state["decision_s"] += time.perf_counter() - t0
                actions[row] = core.decision_to_action(lam, t_p)
            for i, (obs, reward, terminated, truncated, info) in zip(
                ids, venv.step_envs(ids, actions), strict=True
            ):
                state = flying[i]
                state["obs"] = obs
                state["steps"] += 1
                state["return"] += float(reward)
                if terminated or truncated:
                    wall = time.perf_counter() - state["start"]
                    done[state["episode"]] = _episode_result(
                        venv.envs[i], policies[i], state["episode"], state["seed"], info, state["steps"],
                        state["decision_s"], wall, state["return"],
                    )  # fmt: skip
                    del flying[i]
                    if queue:
                        start(i)
            while next_out < len(order) and order[next_out] in done:
                yield done.pop(order[next_out])
                next_out += 1
    finally:
        venv.close()


def run_episode(
    env: gym.Env,
    policy: Policy,
    episode: int,
    seed: int,
    record_samples: bool = False,
    record_trace: bool = False,
    reset_options: dict[str, Any] | None = None,
    frames: list[np.ndarray] | None = None,
) -> EpisodeResult:
    """Fly one episode; optionally keep Algorithm 2's samples ``(o_t, lambda, t_p, t)``: the
    decision taken, or the ``label`` a policy returns in its info (the dagger recipe's expert).

    ``record_trace`` keeps the drone and gate states (world frame, m, m/s) and the decisions
    at every step; ``frames`` (a list) collects ``env.render()`` images before the first and
    after every step (the env needs ``render_mode="rgb_array"``).
    """
    core = env.unwrapped
    start = time.perf_counter()
    obs, _ = env.reset(seed=seed, options=reset_options)
    if frames is not None:
        frames.append(env.render())
    policy.reset(core, seed)
    rows: dict[str, list] = {"obs": [], "lam": [], "t_p": [], "t": []}
    trace: dict[str, list] = {
        "drone": [core.drone_state],
        "gates": [core.gate_states()],
        "lam": [],
        "t_p": [],
        "time_s": [core.time_s],
    }
    decision_s = 0.0
    steps = 0
    episode_return = 0.0
    info: dict[str, Any] = {}
    while True:
        t0 = time.perf_counter()
        lam, t_p, extra = policy.decide(core, obs)
        decision_s += time.perf_counter() - t0
        if record_samples:  # a policy that flies one decision may label the state with another
            label = extra.get("label", (lam, t_p))
            rows["obs"].append(obs)
            rows["lam"].append(label[0])
            rows["t_p"].append(label[1])
            rows["t"].append(core.time_s)
            for key in ("label_sigma", "expert_flew"):
                if key in extra:
                    rows.setdefault(key, []).append(extra[key])
        obs, reward, terminated, truncated, info = env.step(core.decision_to_action(lam, t_p))
        steps += 1
        episode_return += float(reward)
        if frames is not None:
            frames.append(env.render())
        if record_trace:
            trace["drone"].append(core.drone_state)
            trace["gates"].append(core.gate_states())
            trace["lam"].append(lam)
            trace["t_p"].append(t_p)
            trace["time_s"].append(core.time_s)
        if terminated or truncated:
            break
    result = _episode_result(
        core, policy, episode, seed, info, steps, decision_s, time.perf_counter() - start, episode_return
    )
    if record_samples:
        n = len(rows["lam"])
        result.samples = {
            "obs": np.asarray(rows["obs"], dtype=np.float32).reshape(n, -1),
            "lam": np.asarray(rows["lam"], dtype=np.float64),
            "t_p": np.asarray(rows["t_p"], dtype=np.float64),
            "t": np.asarray(rows["t"], dtype=np.float64),
            "episode": np.full(n, episode, dtype=np.int64),
            "seed": np.full(n, seed, dtype=np.int64),
            "success": np.full(n, result.success, dtype=bool),
            "traversal_error_m": np.full(n, float(result.gate_errors_m[0]), dtype=np.float64),
            **{k: np.asarray(rows[k], dtype=np.float64) for k in ("label_sigma", "expert_flew") if k in rows},
        }
    if record_trace:
        result.trace = {k: np.asarray(v, dtype=np.float64) for k, v in trace.items()}
    return result
