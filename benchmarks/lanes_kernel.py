"""The step's iLQR laid out over problems (``hympc_env/ilqr_lanes.py``) against the scalar
kernel, on the step problems of a native vector env, in one run: are the results the same bit
for bit, and what does a problem cost with each (one thread, best of ``--rounds`` interleaved
rounds)? ::

    python benchmarks/lanes_kernel.py --env-id SwingingGateAgile-v0
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import hympc_env  # noqa: F401
from hympc_env import fast_mpc, ilqr_lanes


def capture(env_id: str, n: int, seed: int = 0, warmup: int = 10) -> tuple:
    """The arguments of the scalar kernel at step ``warmup + 1`` of a vector env of ``n``."""
    envs = gym.make_vec(env_id, num_envs=n, predictor="oracle", mpc_threads=1)
    rng = np.random.default_rng(seed)
    envs.reset(seed=seed)
    for _ in range(warmup):
        envs.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
    captured = {}
    inner = fast_mpc._solve_problems_serial

    def spy(args):
        captured["args"] = tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)
        return inner(args)

    fast_mpc._solve_problems_serial, lanes_from = spy, fast_mpc.LANES_FROM
    fast_mpc.LANES_FROM = n + 1  # this step through the scalar kernel, whose arguments are spied
    try:
        envs.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
    finally:
        fast_mpc._solve_problems_serial, fast_mpc.LANES_FROM = inner, lanes_from
        envs.close()
    return captured["args"]


OUTPUTS = (11, 12, 15, 16, 17)  # inputs, states, costs, iterations, converged


def fresh(args: tuple) -> tuple:
    """A copy of ``args`` whose outputs are fresh (the inputs start from the captured guess)."""
    return tuple(a.copy() if i in OUTPUTS else a for i, a in enumerate(args))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-id", default="SwingingGateAgile-v0")
    parser.add_argument("--n", type=int, default=64)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    problems = capture(args.env_id, args.n)
    kernels = {
        "scalar": fast_mpc._solve_problems_serial,
        f"lanes {ilqr_lanes.LW}": ilqr_lanes._solve_blocks_serial,
    }
    reference = fresh(problems)
    kernels["scalar"](reference)
    best = {}
    for name, kernel in kernels.items():
        out = fresh(problems)
        kernel(out)
        same = all(np.array_equal(reference[i], out[i]) for i in OUTPUTS)
        print(f"{name:<9} the same results bit for bit: {same}")
        best[name] = np.inf
    for _ in range(args.rounds):
        for name, kernel in kernels.items():
            a = fresh(problems)
            start = time.perf_counter()
            kernel(a)
            best[name] = min(best[name], time.perf_counter() - start)
    iterations = reference[16].sum()
    for name, seconds in best.items():
        print(
            f"{name:<9} {seconds / args.n * 1e3:.3f} ms per problem, {seconds / iterations * 1e6:.1f} us per "
            f"iteration, x{best['scalar'] / seconds:.2f} the scalar kernel"
        )


if __name__ == "__main__":
    main()
