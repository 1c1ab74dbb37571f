"""Wall time of Algorithm 1 at one control step: the env's iLQR against plain CasADi IPOPT.

Measured in one run on the same states (oracle predictor, drone at rest at the start and
after a few steps of flight): one Algorithm-1 iteration (N = 5 lambdas x 51 t_p = 255
candidates in one planning call) and one full decision (all iterations plus the final
t_p choice), with the env's default solver (``mpc_solver='ilqr'``, all cores) and with
``mpc_solver='ipopt'`` (CasADi IPOPT, candidates one after another, neighbour warm starts).

    python benchmarks/search_step.py            # about 2 minutes (IPOPT dominates)
    python benchmarks/search_step.py --states 1 --skip-ipopt-decision
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym
import numpy as np

import hympc_env  # noqa: F401
from hympc_train.config import SearchConfig
from hympc_train.gaussian_search import gaussian_search


def fly_to(env, seed: int, steps: int) -> None:
    core = env.unwrapped
    env.reset(seed=seed)
    for _ in range(steps):
        env.step(core.decision_to_action(0.0, 0.6))


def time_iteration(core, cfg: SearchConfig, rng: np.random.Generator) -> tuple[float, int]:
    grid = core.passing_time_grid(cfg.tp_grid_step_s)
    lambdas = np.clip(rng.normal(cfg.mu0, cfg.sigma0, size=cfg.n_samples), 0, 1)
    start = time.perf_counter()
    plan = core.plan(lambdas[:, None], grid[None, :])
    return time.perf_counter() - start, plan.reward.size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=2, help="states to measure (0, 15, 30 steps in)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--skip-ipopt-decision", action="store_true", help="IPOPT: one iteration only")
    args = parser.parse_args()
    cfg = SearchConfig()
    print(
        f"machine: cpu_count={os.cpu_count()}; Algorithm 1 with N={cfg.n_samples}, grid step "
        f"{cfg.tp_grid_step_s} s, max_iters={cfg.max_iters}, sigma_tol={cfg.sigma_tol}"
    )
    envs = {
        "ilqr": gym.make("SwingingGate-v0", predictor="oracle", mpc_solver="ilqr"),
        "ipopt": gym.make("SwingingGate-v0", predictor="oracle", mpc_solver="ipopt"),
    }
    rows = {name: {"iteration": [], "decision": [], "candidates": [], "lam": [], "t_p": []} for name in envs}
    for k in range(args.states):
        steps = 15 * k
        for name, env in envs.items():
            core = env.unwrapped
            fly_to(env, args.seed, steps)
            it_s, n = time_iteration(core, cfg, np.random.default_rng([args.seed, k]))
            rows[name]["iteration"].append(it_s)
            if name == "ipopt" and args.skip_ipopt_decision:
                continue
            d = gaussian_search(core, cfg, np.random.default_rng([args.seed, k, 1]))
            rows[name]["decision"].append(d.wall_s)
            rows[name]["candidates"].append(d.candidates)
            rows[name]["lam"].append(d.lam)
            rows[name]["t_p"].append(d.t_p)
        print(
            f"state {k} ({steps} steps in): "
            + "; ".join(f"{name} iteration {rows[name]['iteration'][-1]:.3f} s" for name in envs),
            flush=True,
        )
    print(
        f"\n{'solver':<8} {'iteration s (255 cand.)':>24} {'decision s':>11} {'candidates':>11} "
        f"{'lambda*':>8} {'t_p*':>6}"
    )
    for name, r in rows.items():
        dec = f"{np.median(r['decision']):.3f}" if r["decision"] else "-"
        cand = f"{np.median(r['candidates']):.0f}" if r["candidates"] else "-"
        lam = ", ".join(f"{v:.2f}" for v in r["lam"]) or "-"
        tp = ", ".join(f"{v:.2f}" for v in r["t_p"]) or "-"
        print(f"{name:<8} {np.median(r['iteration']):>24.3f} {dec:>11} {cand:>11} {lam:>8} {tp:>6}")
    ratio_it = np.median(rows["ipopt"]["iteration"]) / np.median(rows["ilqr"]["iteration"])
    print(f"\nIPOPT / iLQR: one iteration {ratio_it:.1f}x", end="")
    if rows["ipopt"]["decision"]:
        ratio_dec = np.median(rows["ipopt"]["decision"]) / np.median(rows["ilqr"]["decision"])
        print(f", one decision {ratio_dec:.1f}x")
    else:
        print()


if __name__ == "__main__":
    main()
