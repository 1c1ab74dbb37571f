"""Fly a few methods on a candidate world, for calibrating a level (docs/BENCHMARK.md, "How the
levels were calibrated"): the success of each method on the calibration seeds
``SeedSequence([7, k])`` (neither training nor evaluation seeds).

    python scripts/probe_level.py SwingingGateUnknown-v0 decider,random --episodes 20 \\
        --set predictor_warmup_s=5.0
    python scripts/probe_level.py SwingingGateWindy-v0 decider,random --episodes 30 \\
        --set cold_predictor=False --set predictor_path=/tmp/pred_l4.pt --set "thrust_factor_range=[0.9, 1.0]"

``--set FIELD=VALUE`` changes any ``EnvConfig`` field of the id's world (YAML values); the
methods are policy names of ``hympc-train eval`` (each with its own env settings on top). A
predictor watched in a candidate world: ``--watch PATH`` first watches the gate for 60 s
(seed 0, the protocol's; ``--watch-s`` to change) in that world, saves it at PATH and flies
with it. On a course, each gate model's pass rate and median crossing error are printed too.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import yaml

import hympc_env  # noqa: F401
from hympc_train.policies import PolicySpec, make_policy, policy_env_overrides
from hympc_train.rollout import episode_seed, run_episode
from hympc_train.stats import wilson_interval

CALIBRATION_SEED = 7


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("env_id")
    parser.add_argument("methods", help="comma-separated policy names")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    parser.add_argument("--watch", help="watch the gate in this world first, save the predictor here")
    parser.add_argument("--watch-s", type=float, default=60.0, help="seconds watched (the protocol's 60)")
    args = parser.parse_args()
    world = {}
    for item in args.set:
        key, _, value = item.partition("=")
        world[key] = yaml.safe_load(value)
    world = {k: tuple(v) if isinstance(v, list) else v for k, v in world.items()}
    if args.watch:
        env = gym.make(args.env_id, **{**world, "cold_predictor": False, "predictor_path": None})
        env.unwrapped.watch_gates(args.watch_s, seed=0)
        env.unwrapped.save_predictor(args.watch)
        world = {**world, "cold_predictor": False, "predictor_path": args.watch}
    for method in args.methods.split(","):
        env = gym.make(args.env_id, **{**world, **policy_env_overrides(method)})
        policy = make_policy(PolicySpec(method))
        start = time.perf_counter()
        results, models = [], []
        for k in range(args.episodes):
            results.append(run_episode(env, policy, k, episode_seed(CALIBRATION_SEED, k)))
            models.append([gate.model.name for gate in env.unwrapped.gates])  # the episode's layout
        success = [r.success for r in results]
        lo, hi = wilson_interval(int(np.sum(success)), len(success))
        rate = f"{100 * np.mean(success):.0f} % [{100 * lo:.0f}, {100 * hi:.0f}] of {len(success)}"
        print(
            f"{args.env_id} {world} {method}: {rate} "
            f"({(time.perf_counter() - start) / len(success):.1f} s per episode)",
            flush=True,
        )
        if len(results[0].gate_success) > 1:  # a course: each gate model's pass rate and error
            rows: dict[str, list[tuple[bool, float]]] = {}
            for result, names in zip(results, models, strict=True):
                for name, ok, error in zip(names, result.gate_success, result.gate_errors_m, strict=True):
                    rows.setdefault(name, []).append((ok, error))
            per_model = ", ".join(
                f"{name} {100 * np.mean([ok for ok, _ in row]):.0f} % of {len(row)} "
                f"(median error {np.median([e for _, e in row]):.2f} m)"
                for name, row in sorted(rows.items())
            )
            print(f"  per gate model: {per_model}", flush=True)


if __name__ == "__main__":
    main()
