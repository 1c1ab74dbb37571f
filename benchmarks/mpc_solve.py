"""Benchmark the env's MPC solve time against plain IPOPT, and the env's step rate.

On the same closed-loop states (the env flown by its own MPC with the oracle predictor and a
fixed decision ``lambda = 0, t_p = 0.5 s``), every step is solved by

* ours: the env's ``MPCSolver(cfg, "fatrop")`` (timed inside ``env.step``), and
* plain IPOPT: ``MPCSolver(cfg, "ipopt")`` with the project's default IPOPT options,

each warm-started from its own shifted previous solution. Then the env's steps per second
with a fixed action (zeros) are measured for the oracle and mlp predictors.

    python benchmarks/mpc_solve.py                      # default run, well under 2 minutes
    python benchmarks/mpc_solve.py --episodes 5 --steps 400 --seed 3
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import casadi as ca
import gymnasium as gym
import numpy as np

import hympc_env  # noqa: F401  (registers the envs)
from hympc_env.mpc import MPCSolver

TARGET_MEDIAN_MS = 3.0
LAMBDA, PASSING_TIME_S = 0.0, 0.5


def machine_info() -> str:
    cpus = os.cpu_count()
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        usable = cpus
    return (
        f"machine: {platform.machine()} {platform.processor() or ''}".rstrip()
        + f", cpu_count={cpus} (usable {usable}), python {platform.python_version()}, "
        + f"casadi {ca.__version__}, numpy {np.__version__}"
    )


def cpu_ticks() -> tuple[int, int] | None:
    """(steal, total) jiffies of all CPUs from /proc/stat, or None off Linux."""
    try:
        with open("/proc/stat") as f:
            fields = [int(v) for v in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    return (fields[7] if len(fields) > 7 else 0), sum(fields)


class CpuTimed:
    """Wrap ``solver.solve`` to also record the process CPU time of each call (ms)."""

    def __init__(self, solver: MPCSolver) -> None:
        self.inner = solver.solve
        self.cpu_ms: list[float] = []
        solver.solve = self  # instance attribute: only this object is affected

    def __call__(self, *args, **kwargs):
        start = time.process_time()
        out = self.inner(*args, **kwargs)
        self.cpu_ms.append(1e3 * (time.process_time() - start))
        return out


def closed_loop(episodes: int, max_steps: int, seed: int) -> dict[str, np.ndarray]:
    """Fly the env with a fixed decision; solve every state with both solvers."""
    env = gym.make("SwingingGate-v0", predictor="oracle")
    base = env.unwrapped
    start = time.perf_counter()
    ipopt = MPCSolver(base.cfg, "ipopt")
    ipopt_build_s = time.perf_counter() - start
    cpu_ours, cpu_ipopt = CpuTimed(base.mpc), CpuTimed(ipopt)
    ticks0 = cpu_ticks()
    action = base.decision_to_action(LAMBDA, PASSING_TIME_S)
    ours_ms, ipopt_ms, du, ok_ours, ok_ipopt, iters_ours, iters_ipopt = [], [], [], [], [], [], []
    for episode in range(episodes):
        env.reset(seed=seed + episode)
        plan = None
        for _ in range(max_steps):
            terms = base.cost_terms(np.array([LAMBDA]), np.array([PASSING_TIME_S]))
            guess = None if plan is None else MPCSolver.shift(*plan)
            ref = ipopt.solve(
                base._drone,
                terms.reference[0],
                terms.weight[0],
                base.target_state(),
                terms.terminal_weight[0],
                guess=guess,
            )
            plan = (ref.states, ref.inputs) if ref.ok else guess
            _, _, terminated, truncated, info = env.step(action)
            ours = base._last_solution
            ours_ms.append(1e3 * info["mpc_solve_time_s"])
            ipopt_ms.append(1e3 * ref.solve_time_s)
            du.append(np.abs(ours.inputs[0] - ref.inputs[0]))
            ok_ours.append(ours.ok)
            ok_ipopt.append(ref.ok)
            iters_ours.append(ours.iterations)
            iters_ipopt.append(ref.iterations)
            if terminated or truncated:
                break
    ticks1 = cpu_ticks()
    env.close()
    steal = np.nan
    if ticks0 is not None and ticks1 is not None and ticks1[1] > ticks0[1]:
        steal = (ticks1[0] - ticks0[0]) / (ticks1[1] - ticks0[1])
    return {
        "steal": steal,
        "ours_cpu_ms": np.array(cpu_ours.cpu_ms),
        "ipopt_cpu_ms": np.array(cpu_ipopt.cpu_ms),
        "ours_ms": np.array(ours_ms),
        "ipopt_ms": np.array(ipopt_ms),
        "du": np.array(du),
        "ok_ours": np.array(ok_ours),
        "ok_ipopt": np.array(ok_ipopt),
        "iters_ours": np.array(iters_ours),
        "iters_ipopt": np.array(iters_ipopt),
        "u_range": base.mpc.u_high - base.mpc.u_low,
        "ipopt_build_s": ipopt_build_s,
    }


def steps_per_second(predictor: str, n_steps: int, seed: int) -> tuple[float, float, int]:
    """(env steps per second, construction time s, episodes) with a zero action."""
    start = time.perf_counter()
    env = gym.make("SwingingGate-v0", predictor=predictor)
    build_s = time.perf_counter() - start
    action = np.zeros(2, np.float32)
    env.reset(seed=seed)
    env.step(action)  # first call pays one-off costs
    episodes = 1
    start = time.perf_counter()
    for _ in range(n_steps):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            episodes += 1
            env.reset(seed=seed + episodes)
    elapsed = time.perf_counter() - start
    env.close()
    return n_steps / elapsed, build_s, episodes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--steps",
        type=int,
        default=250,
        help="max steps per closed-loop episode and env steps per predictor for the step-rate test",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    parser.add_argument("--episodes", type=int, default=3, help="closed-loop episodes")
    args = parser.parse_args()

    print(machine_info())
    print(
        f"closed loop: SwingingGate-v0, oracle predictor, lambda={LAMBDA}, t_p={PASSING_TIME_S} s, "
        f"{args.episodes} episode(s) from seed {args.seed}, <= {args.steps} steps each"
    )
    res = closed_loop(args.episodes, args.steps, args.seed)
    n = res["ours_ms"].size
    print(f"{n} closed-loop states (IPOPT solver built in {res['ipopt_build_s']:.2f} s)")
    print(
        f"CPU steal time during the run: {100 * res['steal']:.0f} % (wall-clock times are inflated by "
        "it and by other processes; 'cpu ms' is this process's CPU time per solve)\n"
    )

    rows = [("ours: MPCSolver(cfg, 'fatrop')", "ours"), ("plain IPOPT: MPCSolver(cfg, 'ipopt')", "ipopt")]
    print(
        f"{'solver':38s} {'median ms':>9s} {'p90 ms':>7s} {'max ms':>7s} "
        f"{'cpu med':>7s} {'cpu p90':>7s} {'iters':>5s} {'ok':>8s}"
    )
    for label, key in rows:
        t, c = res[f"{key}_ms"], res[f"{key}_cpu_ms"]
        ok = res[f"ok_{key}"]
        print(
            f"{label:38s} {np.median(t):9.2f} {np.percentile(t, 90):7.2f} {t.max():7.2f} "
            f"{np.median(c):7.2f} {np.percentile(c, 90):7.2f} "
            f"{np.median(res[f'iters_{key}']):5.0f} {f'{ok.sum()}/{ok.size}':>8s}"
        )

    def ratio(key: str, q: float) -> float:
        return np.percentile(res[f"ipopt{key}"], q) / np.percentile(res[f"ours{key}"], q)

    print(
        f"{'ratio IPOPT / ours':38s} {ratio('_ms', 50):9.2f} {ratio('_ms', 90):7.2f} {'':7s} "
        f"{ratio('_cpu_ms', 50):7.2f} {ratio('_cpu_ms', 90):7.2f}\n(iters = median iterations)"
    )

    du = res["du"]
    rel = du / res["u_range"]
    print(
        "\nfirst control |u_ours - u_ipopt|: max per input [c, wx, wy, wz] = "
        + "["
        + ", ".join(f"{d:.1e}" for d in du.max(axis=0))
        + "]"
        + f"; max overall {du.max():.2e} = {rel.max():.2e} of the input range"
    )

    median = float(np.median(res["ours_ms"]))
    verdict = "MET" if median <= TARGET_MEDIAN_MS else "NOT met"
    cpu_median = float(np.median(res["ours_cpu_ms"]))
    print(
        f"target: <= {TARGET_MEDIAN_MS:.0f} ms median per solve -> ours {median:.2f} ms wall "
        f"({cpu_median:.2f} ms CPU): {verdict}"
    )

    print(f"\nenv steps per second, action zeros, {args.steps} steps (reset when done):")
    print(f"{'predictor':12s} {'steps/s':>8s} {'ms/step':>8s} {'make s':>7s} {'episodes':>8s}")
    for predictor in ("oracle", "mlp"):
        sps, build_s, episodes = steps_per_second(predictor, args.steps, args.seed)
        print(f"{predictor:12s} {sps:8.1f} {1e3 / sps:8.2f} {build_s:7.2f} {episodes:8d}")


if __name__ == "__main__":
    main()
