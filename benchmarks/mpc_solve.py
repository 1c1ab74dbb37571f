"""MPC solve time of the env's solver against CasADi (fatrop, plain IPOPT), and env step rate.

On the same closed-loop states (the env flown with its default solver, the oracle predictor
and the fixed decision ``lambda = 0, t_p = 0.5 s``), every state is solved by

* ours: the env's default ``mpc_solver='ilqr'`` (numba box-iLQR, one thread),
* CasADi fatrop: ``MPCSolver(cfg, "fatrop")`` (the project's CasADi reference), and
* plain IPOPT: ``MPCSolver(cfg, "ipopt")`` (CasADi's default interior-point set-up),

each warm-started from its own shifted previous solution. It prints median/p90 wall and CPU
ms per solve, ratios against ours, the first-control differences, and env steps per second
with a fixed action for each predictor.

    python benchmarks/mpc_solve.py                 # about a minute
    python benchmarks/mpc_solve.py --episodes 5 --seed 3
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
from hympc_env.fast_mpc import ILQRSolver
from hympc_env.mpc import MPCSolver

TARGET_MEDIAN_MS = 3.0
LAMBDA, PASSING_TIME_S = 0.0, 0.5


def machine_info() -> str:
    return (
        f"machine: {platform.machine()}, cpu_count={os.cpu_count()}, python "
        f"{platform.python_version()}, casadi {ca.__version__}, numpy {np.__version__}"
    )


def closed_loop(episodes: int, max_steps: int, seed: int) -> dict[str, dict[str, np.ndarray]]:
    env = gym.make("SwingingGate-v0", predictor="oracle")
    core = env.unwrapped
    cfg = core.cfg
    solvers = {
        "ours: iLQR (numba, 1 thread)": ILQRSolver(cfg, threads=1),
        "CasADi fatrop": MPCSolver(cfg, "fatrop"),
        "plain IPOPT (CasADi)": MPCSolver(cfg, "ipopt"),
    }
    names = list(solvers)
    stats = {n: {"wall": [], "cpu": [], "u0": [], "ok": [], "iters": []} for n in names}
    action = core.decision_to_action(LAMBDA, PASSING_TIME_S)
    for episode in range(episodes):
        env.reset(seed=seed + episode)
        plans = dict.fromkeys(names)
        for _ in range(max_steps):
            terms = core.cost_terms(np.array([LAMBDA]), np.array([PASSING_TIME_S]))
            args = (
                core.drone_state,
                terms.reference[0],
                terms.weight[0],
                core.target_state(),
                terms.terminal_weight[0],
            )
            for name, solver in solvers.items():
                guess = None if plans[name] is None else solver.shift(*plans[name])
                cpu0, wall0 = time.process_time(), time.perf_counter()
                sol = solver.solve(*args, guess=guess)
                stats[name]["wall"].append(1e3 * (time.perf_counter() - wall0))
                stats[name]["cpu"].append(1e3 * (time.process_time() - cpu0))
                stats[name]["u0"].append(sol.inputs[0])
                stats[name]["ok"].append(sol.ok)
                stats[name]["iters"].append(sol.iterations)
                plans[name] = (sol.states, sol.inputs) if sol.ok else guess
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    env.close()
    out = {n: {k: np.asarray(v) for k, v in s.items()} for n, s in stats.items()}
    out["_range"] = {"u": solvers[names[0]].u_high - solvers[names[0]].u_low}
    return out


def steps_per_second(predictor: str, n_steps: int, seed: int) -> tuple[float, float]:
    """(env steps per second with a zero action, construction time s)."""
    start = time.perf_counter()
    env = gym.make("SwingingGate-v0", predictor=predictor)
    build_s = time.perf_counter() - start
    action = np.zeros(2, np.float32)
    env.reset(seed=seed)
    env.step(action)  # first call pays one-off costs
    episodes = 0
    start = time.perf_counter()
    for _ in range(n_steps):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            episodes += 1
            env.reset(seed=seed + episodes)
    elapsed = time.perf_counter() - start
    env.close()
    return n_steps / elapsed, build_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=250, help="max steps per episode")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    parser.add_argument("--episodes", type=int, default=3, help="closed-loop episodes")
    args = parser.parse_args()

    print(machine_info())
    print(
        f"closed loop: SwingingGate-v0, oracle predictor, lambda={LAMBDA}, t_p={PASSING_TIME_S} s, "
        f"{args.episodes} episode(s) from seed {args.seed}"
    )
    res = closed_loop(args.episodes, args.steps, args.seed)
    u_range = res.pop("_range")["u"]
    names = list(res)
    ours = names[0]
    n = res[ours]["wall"].size
    print(f"{n} closed-loop states, each solved by every solver\n")
    header = (
        f"{'solver':<30} {'median ms':>9} {'p90 ms':>7} {'cpu med':>8} {'iters':>5} {'ok':>9} {'x ours':>7}"
    )
    print(header)
    ours_median = np.median(res[ours]["wall"])
    for name in names:
        s = res[name]
        med = np.median(s["wall"])
        print(
            f"{name:<30} {med:>9.2f} {np.percentile(s['wall'], 90):>7.2f} {np.median(s['cpu']):>8.2f} "
            f"{np.median(s['iters']):>5.0f} {int(s['ok'].sum()):>4}/{s['ok'].size:<4} "
            f"{med / ours_median:>7.1f}"
        )
    print("\nfirst control vs plain IPOPT, as a fraction of the input range [c, wx, wy, wz]:")
    ref = res[names[-1]]["u0"]
    for name in names[:-1]:
        frac = np.abs(res[name]["u0"] - ref) / u_range
        print(
            f"  {name:<30} max {np.array2string(frac.max(axis=0), precision=4)}, "
            f"median over states of the max {np.median(frac.max(axis=1)):.2e}"
        )
    met = "met" if ours_median <= TARGET_MEDIAN_MS else "NOT met"
    print(f"\ntarget: <= {TARGET_MEDIAN_MS} ms median per solve -> ours {ours_median:.2f} ms: {met}")

    print(f"\nenv steps per second, action zeros, {args.steps} steps (reset when done):")
    print(f"{'predictor':<18} {'steps/s':>8} {'ms/step':>8} {'make s':>7}")
    for predictor in ("oracle", "constant_velocity", "mlp"):
        rate, build_s = steps_per_second(predictor, args.steps, args.seed)
        print(f"{predictor:<18} {rate:>8.1f} {1e3 / rate:>8.2f} {build_s:>7.2f}")


if __name__ == "__main__":
    main()
