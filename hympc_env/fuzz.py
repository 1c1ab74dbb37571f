"""Fuzz the native vector env: random resets and actions, the Gymnasium contract checked.

``python -m hympc_env.fuzz --steps 100000`` steps every registered id's native vector env
(oracle and mlp gate predictors) with random, extreme, out-of-range and ``t_p = 0`` actions,
refused NaN actions, and seeded, unseeded and optioned resets, and checks after every call
(:class:`VectorChecker`):

- spaces and dtypes: observations ``(N, 20)`` float32 inside the observation space, finite;
  rewards ``(N,)`` finite; terminated and truncated ``(N,)`` bool;
- info masks: every key ``k`` has a bool mask ``_k`` of shape ``(N,)``; the keys of every call
  (``gate_index``, ``time_s``, ...) are present for every env, the keys of a step (``mpc_ok``,
  ``lambda``, ...) for every env that stepped (not for one that autoreset in that call);
- ``NextStep`` autoreset: the step after an env's episode ended resets it (reward 0, neither
  terminated nor truncated, step counter 0);
- a NaN action raises ``ValueError`` and changes nothing;
- determinism: every few resets the run since the last seeded reset is flown again in a
  fresh env and must give the same observations and rewards bit for bit.

It prints what it found and exits non-zero on any problem. The suite runs the same checks
as a Hypothesis state machine on small budgets (``tests/test_fuzz_vector_env.py``).
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

import hympc_env  # noqa: F401  (registers the ids)

EVERY_CALL_KEYS = (
    "gate_index",
    "gates_passed",
    "is_success",
    "mpc_failures",
    "time_s",
    "gate_errors_m",
    "thrust_factor",
)
"""Info keys every env has after every reset and step (an env just reset too)."""

STEP_KEYS = ("mpc_ok", "mpc_iterations", "lambda", "t_p_s", "crash", "crossed_gate")
"""Info keys every env that stepped (was not reset by autoreset in this call) has."""


@dataclass
class Problem:
    """One violated check."""

    env_id: str
    what: str
    call: int


@dataclass
class VectorChecker:
    """A native vector env and the checks of its contract; :attr:`problems` collects failures
    (``strict=True`` raises ``AssertionError`` at the first instead)."""

    env_id: str
    num_envs: int = 4
    kwargs: dict[str, Any] = field(default_factory=dict)
    strict: bool = False
    problems: list[Problem] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.env = gym.make_vec(self.env_id, num_envs=self.num_envs, **self.kwargs)
        self.calls = 0
        self.ended = np.zeros(self.num_envs, dtype=bool)
        self.log: list[tuple] | None = None  # the calls since the last seeded reset
        self.outputs: list[tuple[np.ndarray, np.ndarray]] = []

    # --- checks ---------------------------------------------------------------------------------
    def _fail(self, what: str) -> None:
        if self.strict:
            raise AssertionError(f"{self.env_id} (call {self.calls}): {what}")
        self.problems.append(Problem(self.env_id, what, self.calls))

    def _check_obs(self, obs: np.ndarray) -> None:
        space = self.env.observation_space
        if obs.shape != space.shape or obs.dtype != np.float32:
            self._fail(f"observation shape/dtype {obs.shape} {obs.dtype}")
        elif not np.all(np.isfinite(obs)):
            self._fail("non-finite observation")
        elif not space.contains(obs):
            self._fail("observation outside the observation space")

    def _check_masks(self, info: dict[str, Any]) -> None:
        n = self.num_envs
        for key, value in info.items():
            if key.startswith("_"):
                continue
            mask = info.get(f"_{key}")
            if mask is None or np.asarray(mask).shape != (n,) or np.asarray(mask).dtype != bool:
                self._fail(f"info key {key!r} without a bool mask of shape ({n},)")
            elif isinstance(value, dict):
                self._check_masks(value)

    def _check_info(self, info: dict[str, Any], stepped: np.ndarray | None = None) -> None:
        self._check_masks(info)
        for key in EVERY_CALL_KEYS:
            if key not in info or not np.all(info[f"_{key}"]):
                self._fail(f"info key {key!r} missing for some env")
        if stepped is not None and np.any(stepped):
            for key in STEP_KEYS:
                if key not in info or not np.all(np.asarray(info[f"_{key}"])[stepped]):
                    self._fail(f"info key {key!r} missing for an env that stepped")
                elif np.any(np.asarray(info[f"_{key}"])[~stepped]):
                    self._fail(f"info key {key!r} set for an env that was reset (NextStep)")

    # --- calls ------------------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict | None = None) -> None:
        self.calls += 1
        obs, info = self.env.reset(seed=seed, options=options)
        self._check_obs(obs)
        self._check_info(info)
        self.ended[:] = False
        if seed is not None:
            self.log, self.outputs = [("reset", seed, options)], [(obs.copy(), np.zeros(self.num_envs))]
        elif self.log is not None:
            self.log.append(("reset", None, options))
            self.outputs.append((obs.copy(), np.zeros(self.num_envs)))

    def step(self, actions: np.ndarray) -> None:
        self.calls += 1
        obs, rewards, terminated, truncated, info = self.env.step(actions)
        self._check_obs(obs)
        if rewards.shape != (self.num_envs,) or not np.all(np.isfinite(rewards)):
            self._fail(f"rewards {rewards!r}")
        for name, flags in (("terminated", terminated), ("truncated", truncated)):
            if flags.shape != (self.num_envs,) or flags.dtype != bool:
                self._fail(f"{name} shape/dtype {flags.shape} {flags.dtype}")
        was = self.ended
        self._check_info(info, stepped=~was)
        if np.any(rewards[was] != 0.0) or np.any(terminated[was] | truncated[was]):
            self._fail(f"NextStep autoreset: env(s) {np.flatnonzero(was).tolist()} were not reset cleanly")
        if np.any(np.asarray(info["time_s"])[was] != 0.0):
            self._fail("NextStep autoreset: a reset env's clock is not 0")
        self.ended = terminated | truncated
        if self.log is not None:
            self.log.append(("step", np.array(actions, copy=True)))
            self.outputs.append((obs.copy(), rewards.copy()))

    def step_nan(self, env_index: int) -> None:
        """A NaN action for one env must be refused and change nothing."""
        self.calls += 1
        actions = np.zeros((self.num_envs, 2), dtype=np.float32)
        actions[env_index, env_index % 2] = np.nan
        try:
            self.env.step(actions)
        except ValueError as exc:
            if f"[{env_index}]" not in str(exc):
                self._fail(f"NaN action refused without naming env {env_index}: {exc}")
        else:
            self._fail("a NaN action was accepted")

    def replay(self) -> None:
        """Fly the calls since the last seeded reset in a fresh env: the same outputs bit for bit."""
        if not self.log:
            return
        self.calls += 1
        twin = gym.make_vec(self.env_id, num_envs=self.num_envs, **self.kwargs)
        for call, (obs, rewards) in zip(self.log, self.outputs, strict=True):
            if call[0] == "reset":
                got_obs, _ = twin.reset(seed=call[1], options=call[2])
                got_rewards = np.zeros(self.num_envs)
            else:
                got_obs, got_rewards, *_ = twin.step(call[1])
            if not (np.array_equal(got_obs, obs) and np.array_equal(got_rewards, rewards)):
                self._fail("determinism: the same seed and actions gave other outputs")
                break
        twin.close()

    def close(self) -> None:
        self.env.close()


def random_actions(rng: np.random.Generator, n: int) -> np.ndarray:
    """Actions of one of four kinds: in range, at the bounds, out of range (clipped), t_p = 0."""
    kind = int(rng.integers(4))
    if kind == 0:
        return rng.uniform(-1, 1, (n, 2)).astype(np.float32)
    if kind == 1:
        return rng.choice([-1.0, 1.0], (n, 2)).astype(np.float32)
    if kind == 2:
        return rng.uniform(-50, 50, (n, 2)).astype(np.float32)
    actions = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
    actions[:, 1] = -1.0  # t_p = 0
    return actions


def random_options(rng: np.random.Generator) -> dict | None:
    kind = int(rng.integers(3))
    if kind == 0:
        return None
    if kind == 1:
        return {"axial_distance_m": float(rng.uniform(1.0, 6.0))}
    return {
        "start_position_m": [float(rng.uniform(-7, -2)), float(rng.uniform(-1, 1)), float(rng.uniform(1, 3))]
    }


def fuzz(checker: VectorChecker, steps: int, rng: np.random.Generator, replay_every: int = 50) -> None:
    """``steps`` vector steps of random calls on ``checker``."""
    checker.reset(seed=int(rng.integers(2**31)))
    done = 0
    while done < steps:
        r = rng.random()
        if r < 0.03:
            checker.reset(
                seed=int(rng.integers(2**31)) if rng.random() < 0.5 else None, options=random_options(rng)
            )
        elif r < 0.05:
            checker.step_nan(int(rng.integers(checker.num_envs)))
        elif r < 0.055 and checker.log is not None and len(checker.log) <= replay_every:
            checker.replay()
        else:
            checker.step(random_actions(rng, checker.num_envs))
            done += 1


def all_ids() -> list[str]:
    """The current id of every level: level 0 (one and three gates) and the levels 1-4."""
    from hympc_env.registration import CURRENT_IDS

    return list(CURRENT_IDS)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000, help="env steps in all (vector steps x N)")
    parser.add_argument("--num-envs", type=int, default=8)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--ids", default=None, help="comma-separated ids (default: every registered id)")
    args = parser.parse_args()
    ids = args.ids.split(",") if args.ids else all_ids()
    configs = [(env_id, predictor) for env_id in ids for predictor in ("oracle", "mlp")]
    per_config = max(1, -(-args.steps // (len(configs) * args.num_envs)))  # at least --steps in all
    rng = np.random.default_rng(args.seed)
    problems: list[Problem] = []
    start = time.perf_counter()
    total = 0
    for env_id, predictor in configs:
        kwargs = {"predictor": predictor}
        if predictor == "mlp":
            kwargs.update(predictor_hidden=32, predictor_replay=4, predictor_path=None)
        checker = VectorChecker(env_id, args.num_envs, kwargs)
        t0 = time.perf_counter()
        fuzz(checker, per_config, rng)
        checker.close()
        total += per_config * args.num_envs
        problems += checker.problems
        print(
            f"{env_id:<24} {predictor:<7} {per_config * args.num_envs:>7} env steps, "
            f"{checker.calls:>6} calls, {len(checker.problems)} problems, {time.perf_counter() - t0:6.0f} s",
            flush=True,
        )
    print(
        f"{total} env steps on {len(configs)} configurations in {time.perf_counter() - start:.0f} s: "
        f"{len(problems)} problems"
    )
    for p in problems[:50]:
        print(f"  {p.env_id} call {p.call}: {p.what}")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
