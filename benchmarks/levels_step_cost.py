"""What an env step costs on each level, as the leaderboard's SB3 runs step them: the native
vector env of 64 of each level's id (``SwingingGateAgile-v1``, ``-Unknown-v1``, ``-Course-v1``,
``-Windy-v1``) on one numba thread (a leaderboard job's, ``NUMBA_NUM_THREADS=1`` with two jobs
side by side on 2 cores), seeded random actions with autoreset, ``--steps`` vector steps after a
warm-up; env steps/s and the ratio to level 1's, measured in the same run, ``--repeats`` times
in turn (the machine's speed drifts).

It answers whether a level's runs cost more than level 1's, which ``hympc-train leaderboard
--status`` assumes they do not when it times a level's runs by another level's::

    NUMBA_NUM_THREADS=1 python benchmarks/levels_step_cost.py     # about 2 minutes
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import hympc_env  # noqa: F401  (registers the envs)
from hympc_env.levels import get_level

N = 64


def steps_per_s(env_id: str, steps: int, warmup: int, seed: int = 0) -> float:
    """Env steps/s (summed over the N envs) of ``env_id``'s native vector env."""
    envs = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point")
    rng = np.random.default_rng(seed)
    try:
        envs.reset(seed=seed)
        for _ in range(warmup):
            envs.step(rng.uniform(-1, 1, (N, 2)).astype(np.float32))
        start = time.perf_counter()
        for _ in range(steps):
            envs.step(rng.uniform(-1, 1, (N, 2)).astype(np.float32))
        return N * steps / (time.perf_counter() - start)
    finally:
        envs.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40, help="measured vector steps per level")
    parser.add_argument("--warmup", type=int, default=10, help="vector steps before timing")
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    ids = [get_level(n).env_id for n in (1, 2, 3, 4)]
    rates: dict[str, list[float]] = {i: [] for i in ids}
    for _ in range(args.repeats):
        for env_id in ids:
            rates[env_id].append(steps_per_s(env_id, args.steps, args.warmup))
    base = float(np.median(rates[ids[0]]))
    print(f"| level | id | env steps/s ({N} envs, {args.repeats} runs) | median | vs level 1 |")
    print("| --- | --- | --- | --- | --- |")
    for n, env_id in enumerate(ids, start=1):
        median = float(np.median(rates[env_id]))
        runs = ", ".join(f"{r:.0f}" for r in rates[env_id])
        print(f"| {n} | {env_id} | {runs} | {median:.0f} | {median / base:.2f}x |")


if __name__ == "__main__":
    main()
