"""Does a long run's memory stay flat? The resident set size (RSS) of this process while the
native vector env (N = 64, mlp predictor: the shared predictor's replay memory, the episode
histories, the solver's warm starts) makes ``--env-steps`` env steps with random actions, then
while SB3's PPO trains ``--ppo-steps`` steps on it (rollout buffers, the optimiser, the
Monitor logs).

RSS is read from ``/proc/self/statm`` every ``--every`` env steps; the warm-up is the first
``--warmup`` fraction of each phase (the replay memory fills to its 20,000 transitions, numba
and torch load their code). Printed per phase: RSS after the warm-up, at the end, the largest,
and the growth after the warm-up in percent; every sample is appended to ``--out`` (CSV) as
it is taken, so a killed soak keeps what it measured (it does not resume: the process's own
memory is what it measures, so a rerun starts over). ::

    python benchmarks/soak.py                                  # 10^6 + 10^6 steps, about 1 hour
    python benchmarks/soak.py --env-steps 64000 --ppo-steps 0  # a quick look
    python benchmarks/soak.py --report runs/soak/rss.csv       # the samples as a Markdown table
"""

from __future__ import annotations

import argparse
import csv
import os
import time
from pathlib import Path

import numpy as np

PAGE = os.sysconf("SC_PAGE_SIZE")


def rss_mib() -> float:
    """This process's resident set size (MiB)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * PAGE / 2**20


def summary(name: str, samples: list[tuple[int, float]], warmup: float) -> dict:
    steps = np.array([s for s, _ in samples])
    rss = np.array([r for _, r in samples])
    after = rss[steps >= warmup * steps[-1]]
    base = after[0]
    growth = 100.0 * (rss[-1] - base) / base
    out = {
        "phase": name,
        "after_warmup_mib": base,
        "end_mib": rss[-1],
        "max_mib": rss.max(),
        "growth_pct": growth,
    }
    print(
        f"{name}: RSS {base:.0f} MiB after the warm-up, {rss[-1]:.0f} MiB at the end, "
        f"largest {rss.max():.0f} MiB: growth {growth:+.1f} %",
        flush=True,
    )
    return out


def report(path: Path, every: int = 100_000, warmup: float = 0.1) -> None:
    """Print the samples of a soak's CSV, about one per ``every`` steps and phase, as a
    Markdown table, with each phase's growth after the warm-up."""
    with path.open() as f:
        rows = list(csv.DictReader(f))
    print("| phase | steps | RSS (MiB) | wall (s) |\n| --- | --- | --- | --- |")
    for phase in ("env", "ppo"):
        mine = [r for r in rows if r["phase"] == phase]
        shown = -every
        for r in mine:
            if int(r["steps"]) - shown >= every or r is mine[-1] or r is mine[0]:
                steps, rss, wall = int(r["steps"]), float(r["rss_mib"]), float(r["wall_s"])
                print(f"| {phase} | {steps:,} | {rss:.0f} | {wall:.0f} |")
                shown = int(r["steps"])
    for phase in ("env", "ppo"):
        samples = [(int(r["steps"]), float(r["rss_mib"])) for r in rows if r["phase"] == phase]
        if samples:
            summary(phase, samples, warmup)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-steps", type=int, default=1_000_000)
    parser.add_argument("--ppo-steps", type=int, default=1_000_000)
    parser.add_argument("--n-envs", type=int, default=64)
    parser.add_argument("--every", type=int, default=6400, help="env steps between RSS samples")
    parser.add_argument("--warmup", type=float, default=0.1, help="fraction of a phase before growth counts")
    parser.add_argument("--out", default="runs/soak/rss.csv")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--report", type=Path, help="print the samples of this CSV and exit")
    args = parser.parse_args()
    if args.report is not None:
        report(args.report, warmup=args.warmup)
        return
    import gymnasium as gym

    import hympc_env  # noqa: F401

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    log = out.open("w", newline="")
    writer = csv.DictWriter(log, fieldnames=["phase", "steps", "rss_mib", "wall_s"])
    writer.writeheader()

    def record(phase: str, steps: int, rss: float) -> None:
        writer.writerow(
            {
                "phase": phase,
                "steps": steps,
                "rss_mib": round(rss, 2),
                "wall_s": round(time.perf_counter() - start, 1),
            }
        )
        log.flush()

    results = []
    start = time.perf_counter()
    if args.env_steps:
        envs = gym.make_vec("SwingingGate-v0", num_envs=args.n_envs, predictor_path="pretrained")
        rng = np.random.default_rng(args.seed)
        envs.reset(seed=args.seed)
        samples = [(0, rss_mib())]
        done = 0
        while done < args.env_steps:
            envs.step(rng.uniform(-1, 1, (args.n_envs, 2)).astype(np.float32))
            done += args.n_envs
            if done % args.every < args.n_envs:
                samples.append((done, rss_mib()))
                record("env", done, samples[-1][1])
        envs.close()
        results.append(summary("native vector env", samples, args.warmup))
    if args.ppo_steps:
        from stable_baselines3 import PPO
        from stable_baselines3.common.callbacks import BaseCallback

        from hympc_env.sb3 import make_sb3_vec_env

        class Sampler(BaseCallback):
            def __init__(self) -> None:
                super().__init__()
                self.samples = [(0, rss_mib())]

            def _on_step(self) -> bool:
                if self.num_timesteps % args.every < args.n_envs:
                    self.samples.append((self.num_timesteps, rss_mib()))
                    record("ppo", self.num_timesteps, self.samples[-1][1])
                return True

        venv = make_sb3_vec_env(
            "SwingingGate-v0", n_envs=args.n_envs, seed=args.seed, predictor_path="pretrained"
        )
        sampler = Sampler()
        PPO("MlpPolicy", venv, n_steps=128, seed=args.seed, verbose=0).learn(args.ppo_steps, callback=sampler)
        venv.close()
        results.append(summary("PPO on it", sampler.samples, args.warmup))
    log.close()
    print(f"{time.perf_counter() - start:.0f} s; samples in {out}")
    if any(r["growth_pct"] > 10.0 for r in results):
        raise SystemExit(1)


if __name__ == "__main__":
    main()
