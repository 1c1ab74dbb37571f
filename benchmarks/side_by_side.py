"""Two training runs side by side on one thread each against one run on every core: the
throughput of ``hympc-train leaderboard``'s jobs (hympc_train/leaderboard.py), measured with
the leaderboard's own PPO settings on level 1 (64 native envs, 128 steps per rollout). ::

    python benchmarks/side_by_side.py            # about 8 min on 2 cores
    python benchmarks/side_by_side.py --steps 65536

Prints the training steps per second of one run with ``NUMBA_NUM_THREADS`` = the machine's
cores, of each of two runs started together with one thread each, and the ratio of their sum
to the single run's (the same run's steps, so the same work; only the threads differ). Each
run is ``hympc-train bench`` in its own process; its ``train_wall_s`` (bench_summary.json)
counts the training only, not the start-up and kernel compilation.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path


def _start(root: Path, seed: int, steps: int, threads: int) -> subprocess.Popen:
    from hympc_train.leaderboard import child_env

    argv = [sys.executable, "-P", "-m", "hympc_train", "bench", "--agent", "ppo", "--timesteps", str(steps)]
    argv += ["--n-envs", "64", "--config", "levels/level1", "--episodes", "1", "--workers", "1"]
    argv += ["--set", f"seed={seed}", "--set", f"run.root={root}", "--set", "run.progress=false"]
    argv += ["--set", "bench.checkpoint_every=0"]
    return subprocess.Popen(
        argv, env=child_env(threads), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )


def _rate(root: Path, seed: int, steps: int) -> float:
    (summary,) = root.glob(f"bench/*_s{seed}/bench_summary.json")
    return steps / json.loads(summary.read_text())["training"]["train_wall_s"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=49152, help="training steps per run")
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        one = _start(root / "one", 0, args.steps, cores)
        if one.wait() != 0:
            raise SystemExit("the single run failed")
        single = _rate(root / "one", 0, args.steps)
        runs = [_start(root / "two", seed, args.steps, 1) for seed in (1, 2)]
        if any(run.wait() != 0 for run in runs):
            raise SystemExit("a side-by-side run failed")
        pair = [_rate(root / "two", seed, args.steps) for seed in (1, 2)]
    print(f"one run, {cores} threads: {single:.0f} steps/s")
    print(f"two runs side by side, 1 thread each: {pair[0]:.0f} + {pair[1]:.0f} = {sum(pair):.0f} steps/s")
    print(f"side by side / one run: {sum(pair) / single:.2f}x")


if __name__ == "__main__":
    main()
