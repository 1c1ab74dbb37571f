"""Planning speed in one run on this machine: the fast planner against CasADi, env steps/s, collection.

1. Algorithm 1 in the loop (oracle predictor): a seeded flight where every control step runs
   Algorithm 1 with the env's fast planner (``mpc_solver="ilqr"``, warm starts from the
   previous step); the wall time of every 255-candidate iteration (N = 5 lambdas x 51 t_p,
   one planning call) and of every full decision; for each ``--chains`` (``mpc_plan_chains``:
   the default 2 chains on the scalar kernel, 8 in lanes of 4 on the kernel laid out over
   problems, which changes the warm starts and so the decisions slightly).
2. On the states where the flight's decisions started (``--states`` of them), the same
   first iteration (same lambdas) with the CasADi reference (fatrop) and with plain IPOPT,
   candidates one after another (each env solves its batch with its own warm starts), and
   optionally (``--reference-decision``) a full decision with IPOPT.
3. The MPC solve inside ``step`` (median of ``info["mpc_solve_time_s"]``) and env steps per
   second with a fixed action, for each gate predictor.
4. ``hympc-train search`` throughput (samples/s) with 1 and 2 local workers on the paper's
   search settings and a small budget (the mlp gate predictor pre-trained once, outside the
   timing).

    python benchmarks/planning.py                       # about 5 minutes
    python benchmarks/planning.py --states 1 --skip-collection
    python benchmarks/planning.py --collection-only --budget 240
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import hympc_env  # noqa: F401
from hympc_train.config import SearchConfig, load_config
from hympc_train.gaussian_search import gaussian_search


def timed_plans(core):
    """Wrap ``core.plan`` to record (batch size, seconds) of every call."""
    calls: list[tuple[int, float]] = []
    plan = core.plan

    def wrapper(lambdas, passing_times_s):
        start = time.perf_counter()
        out = plan(lambdas, passing_times_s)
        calls.append((out.reward.size, time.perf_counter() - start))
        return out

    core.plan = wrapper
    return calls


def in_loop(seed: int, steps: int, cfg: SearchConfig, chains: int):
    env = gym.make("SwingingGate-v0", predictor="oracle", mpc_plan_chains=chains)
    core = env.unwrapped
    calls = timed_plans(core)
    env.reset(seed=seed)
    rng = np.random.default_rng([seed, 0xA1])
    iterations, decisions, starts = [], [], []
    first_lambdas = []
    for _ in range(steps):
        snapshot = gym.make("SwingingGate-v0", predictor="oracle", mpc_plan_chains=chains).unwrapped
        snapshot.copy_flight_state(core)
        state_rng = np.random.Generator(np.random.PCG64())
        state_rng.bit_generator.state = rng.bit_generator.state
        first_lambdas.append(np.clip(state_rng.normal(cfg.mu0, cfg.sigma0, size=cfg.n_samples), 0.0, 1.0))
        starts.append(snapshot)
        n_before = len(calls)
        t0 = time.perf_counter()
        d = gaussian_search(core, cfg, rng)
        decisions.append(time.perf_counter() - t0)
        iterations += [t for b, t in calls[n_before:] if b > 51]
        _, _, terminated, truncated, _ = env.step(core.decision_to_action(d.lam, d.t_p))
        if terminated or truncated:
            break
    return iterations, decisions, starts, first_lambdas


def reference_iteration(solver: str, start, lambdas: np.ndarray, grid: np.ndarray) -> float:
    env = gym.make("SwingingGate-v0", predictor="oracle", mpc_solver=solver)
    core = env.unwrapped
    core.copy_flight_state(start)
    t0 = time.perf_counter()
    core.plan(lambdas[:, None], grid[None, :])
    return time.perf_counter() - t0


def reference_decision(solver: str, start, cfg: SearchConfig, seed: int) -> float:
    core = gym.make("SwingingGate-v0", predictor="oracle", mpc_solver=solver).unwrapped
    core.copy_flight_state(start)
    t0 = time.perf_counter()
    gaussian_search(core, cfg, np.random.default_rng(seed))
    return time.perf_counter() - t0


def step_speed(predictor: str, seeds: int = 3) -> tuple[float, float]:
    env = gym.make("SwingingGate-v0", predictor=predictor)
    core = env.unwrapped
    action = core.decision_to_action(0.0, 0.6)
    env.reset(seed=0)
    env.step(action)  # compile / warm up
    solves, n, t0 = [], 0, time.perf_counter()
    for seed in range(seeds):
        env.reset(seed=seed)
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(action)
            solves.append(float(info["mpc_solve_time_s"]))
            n += 1
            done = terminated or truncated
    return n / (time.perf_counter() - t0), statistics.median(solves)


def collection(budget: int, workers: int, predictor_file: Path, root: Path) -> float:
    from hympc_train.collect import collect
    from hympc_train.env_setup import PREDICTOR_FILE

    cfg = load_config(Path(__file__).resolve().parents[1] / "configs" / "paper.yaml")
    cfg = dataclasses.replace(
        cfg,
        search=dataclasses.replace(cfg.search, budget_samples=budget),
        run=dataclasses.replace(cfg.run, progress=False),
    )
    run_dir = root / f"collect_w{workers}"
    run_dir.mkdir(parents=True)
    shutil.copy(predictor_file, run_dir / PREDICTOR_FILE)
    summary = collect(cfg, run_dir, workers=workers)
    return summary["samples"] / summary["wall_s"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--steps", type=int, default=10, help="control steps of the in-loop flight")
    parser.add_argument("--states", type=int, default=2, help="states measured with CasADi and IPOPT")
    parser.add_argument("--reference-decision", action="store_true", help="also a full IPOPT decision")
    parser.add_argument("--budget", type=int, default=120, help="samples per collection run")
    parser.add_argument("--skip-collection", action="store_true")
    parser.add_argument("--collection-only", action="store_true", help="only section [4]")
    parser.add_argument(
        "--chains", default="2,8", help="mpc_plan_chains settings of [1] and [2] (first: IPOPT's states)"
    )
    args = parser.parse_args()
    chain_settings = [int(c) for c in args.chains.split(",")]
    cfg = SearchConfig()
    grid = np.arange(0.0, 1.0 + 1e-9, cfg.tp_grid_step_s)
    print(f"machine: {platform.processor() or platform.machine()}, cpu_count={os.cpu_count()}")
    n_cand = cfg.n_samples * grid.size
    print(f"Algorithm 1: N={cfg.n_samples} x {grid.size} t_p = {n_cand} candidates per iteration")

    if args.collection_only:
        return collection_section(args.budget)
    # warm-up: numba compilation and CasADi builds are not timed
    for chains in chain_settings:  # every kernel the settings use (serial and threaded)
        warm = gym.make("SwingingGate-v0", predictor="oracle", mpc_plan_chains=chains)
        warm.reset(seed=0)
        warm.unwrapped.plan(np.full(64, 0.5), np.linspace(0, 1, 64))

    loops = {c: in_loop(args.seed, args.steps, cfg, c) for c in chain_settings}
    for chains, (iters, decisions, _, _) in loops.items():
        print(f"\n[1] fast planner (iLQR) in the loop, {chains} chains, {len(decisions)} decisions:")
        print(
            f"    255-candidate iteration: median {statistics.median(iters):.3f} s, "
            f"mean {np.mean(iters):.3f} s, max {max(iters):.3f} s ({len(iters)} iterations)"
        )
        print(
            f"    full decision: median {statistics.median(decisions):.3f} s, mean {np.mean(decisions):.3f} s"
        )
    iters, decisions, starts, first_lambdas = loops[chain_settings[0]]

    picks = np.linspace(0, len(starts) - 1, max(1, args.states)).round().astype(int)
    print(f"\n[2] the first iteration at decision(s) {list(picks)}: fast vs CasADi fatrop vs IPOPT")
    fast_first = {}
    for chains in chain_settings:
        fast_first[chains] = []
        for i in picks:
            core = gym.make("SwingingGate-v0", predictor="oracle", mpc_plan_chains=chains).unwrapped
            core.copy_flight_state(starts[i])  # cold: no warm-start memory (the in-loop figure has it)
            t0 = time.perf_counter()
            core.plan(first_lambdas[i][:, None], grid[None, :])
            fast_first[chains].append(time.perf_counter() - t0)
    fatrop = [reference_iteration("fatrop", starts[i], first_lambdas[i], grid) for i in picks]
    ipopt = [reference_iteration("ipopt", starts[i], first_lambdas[i], grid) for i in picks]
    ref, slow = np.mean(fatrop), np.mean(ipopt)
    print(f"    CasADi fatrop:                {ref:.3f} s")
    print(f"    IPOPT serial:                 {slow:.3f} s")
    for chains in chain_settings:
        fast_med, cold = statistics.median(loops[chains][0]), np.mean(fast_first[chains])
        print(
            f"    fast, {chains} chains: cold (no memory) {cold:.3f} s, in the loop median {fast_med:.3f} s"
            f" per iteration: {ref / fast_med:.0f}x fatrop, {slow / fast_med:.0f}x IPOPT in the loop "
            f"({slow / cold:.0f}x cold)"
        )
    if args.reference_decision:
        ipopt_decision = reference_decision("ipopt", starts[picks[0]], cfg, args.seed)
        print(
            f"    full decision: IPOPT {ipopt_decision:.1f} s vs fast {statistics.median(decisions):.3f} s "
            f"({ipopt_decision / statistics.median(decisions):.0f}x)"
        )

    print("\n[3] env step with a fixed action (lambda = 0, t_p = 0.6 s), 3 episodes:")
    for predictor in ("oracle", "constant_velocity", "mlp"):
        rate, solve = step_speed(predictor)
        print(f"    {predictor:18s} {rate:6.0f} steps/s, MPC solve in step: median {1e3 * solve:.2f} ms")

    if not args.skip_collection:
        collection_section(args.budget)


def collection_section(budget: int) -> None:
    print(f"\n[4] hympc-train search throughput, paper settings, budget {budget} samples:")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        env = gym.make("SwingingGate-v0")
        env.unwrapped.watch_gates(60.0, seed=0)
        predictor_file = root / "gate_predictor.pt"
        env.unwrapped.save_predictor(str(predictor_file))
        rates = {w: collection(budget, w, predictor_file, root) for w in (1, 2)}
    print(f"    1 worker:  {rates[1]:.2f} samples/s")
    print(f"    2 workers: {rates[2]:.2f} samples/s ({rates[2] / rates[1]:.2f}x)")
    print(f"    3000 samples at 2 workers: about {3000 / rates[2] / 60:.0f} min")


if __name__ == "__main__":
    main()
