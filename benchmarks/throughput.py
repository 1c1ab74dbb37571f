"""Env throughput for RL training, in one run on this machine: steps per second of the single
env and of Gymnasium's vector envs over it, with the mlp and the oracle gate predictor.

Every configuration steps ``SwingingGate-v0`` with random actions (seeded) and autoreset for
``--steps`` steps per env after a warm-up, and prints steps/s (summed over the envs) and the
ratio to the single env of the same predictor, measured in the same run:

* ``single``: one env, ``gym.make``;
* ``sync N``: ``gym.make_vec(..., vectorization_mode="sync")`` (one process, envs in turn);
* ``async N``: ``gym.make_vec(..., vectorization_mode="async")`` (a spawned process per env);
* ``native N``: ``gym.make_vec(..., vectorization_mode="vector_entry_point")``, the native
  vector env (one process, one batched iLQR solve per step over all cores, a shared mlp
  predictor), measured over ``--native-steps`` vector steps (each is N env steps).

The single env and Gymnasium's vector envs use one MPC thread and one torch thread per env
(so that the async envs use the cores); the native env uses every core for its batched solve.

    python benchmarks/throughput.py                       # about 6 minutes on 2 cores
    python benchmarks/throughput.py --n 2,4 --native 16,64 --steps 200 --predictors oracle
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import gymnasium as gym
import numpy as np

import hympc_env  # noqa: F401  (registers the envs)

ENV_ID = "hympc_env:SwingingGate-v0"


def _kwargs(predictor: str) -> dict:
    # One MPC thread and one torch thread per env: the vector envs then use the cores.
    return {"predictor": predictor, "mpc_threads": 1, "torch_threads": 1}


def _seconds(step, steps: int, warmup: int) -> float:
    """Wall time of ``steps`` calls of ``step(k)`` after ``warmup`` untimed ones."""
    for k in range(warmup):
        step(k)
    start = time.perf_counter()
    for k in range(warmup, warmup + steps):
        step(k)
    return time.perf_counter() - start


def single_rate(predictor: str, steps: int, warmup: int, seed: int) -> float:
    """Steps/s of one env with random actions and resets at episode ends."""
    env = gym.make(ENV_ID, **_kwargs(predictor))
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)

    def step(_: int) -> None:
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        if terminated or truncated:
            env.reset()

    rate = steps / _seconds(step, steps, warmup)
    env.close()
    return rate


def vector_rate(mode: str, n: int, predictor: str, steps: int, warmup: int, seed: int) -> float:
    """Steps/s (summed over the ``n`` envs) of a Gymnasium vector env (autoreset)."""
    vector_kwargs = {"context": "spawn"} if mode == "async" else {}
    envs = gym.make_vec(
        ENV_ID, num_envs=n, vectorization_mode=mode, vector_kwargs=vector_kwargs, **_kwargs(predictor)
    )
    rng = np.random.default_rng(seed)
    envs.reset(seed=seed)
    rate = (
        n
        * steps
        / _seconds(lambda _: envs.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32)), steps, warmup)
    )
    envs.close()
    return rate


def _timed(obj, name: str, totals: dict[str, float], key: str) -> None:
    """Wrap ``obj.name`` so that its wall time adds up in ``totals[key]``."""
    inner = getattr(obj, name)

    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            totals[key] += time.perf_counter() - start

    setattr(obj, name, wrapper)


def native_rate(n: int, predictor: str, steps: int, warmup: int, seed: int) -> tuple[float, dict[str, float]]:
    """Steps/s (summed over the ``n`` envs) of the native vector env over ``steps`` vector
    steps, and the shares of the wall time in the batched MPC solve and in the gate
    predictors' batched roll-outs and learning (the rest: per-env Python, simulation, infos)."""
    envs = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", predictor=predictor)
    totals = {"mpc": 0.0, "predictor": 0.0}
    _timed(envs.mpc, "_solve_problems", totals, "mpc")
    _timed(envs, "_predict_gates", totals, "predictor")
    for shared in envs.shared:
        _timed(shared, "flush", totals, "predictor")
    rng = np.random.default_rng(seed)
    envs.reset(seed=seed)

    def step(k: int) -> None:
        if k == warmup:
            totals.update(mpc=0.0, predictor=0.0)
        envs.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))

    wall = _seconds(step, steps, warmup)
    envs.close()
    return n * steps / wall, {key: value / wall for key, value in totals.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", default="2,4", help="comma-separated numbers of envs")
    parser.add_argument("--steps", type=int, default=300, help="measured steps per env")
    parser.add_argument("--warmup", type=int, default=30, help="steps per env before timing")
    parser.add_argument("--predictors", default="mlp,oracle")
    parser.add_argument("--modes", default="sync,async")
    parser.add_argument("--native", default="16,64,256", help="comma-separated sizes of the native env")
    parser.add_argument("--native-steps", type=int, default=40, help="measured vector steps (native)")
    parser.add_argument("--native-warmup", type=int, default=5, help="vector steps before timing")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    sizes = [int(x) for x in args.n.split(",") if x]
    print(
        f"machine: {platform.machine()}, cpu_count={os.cpu_count()}, python {platform.python_version()}, "
        f"numpy {np.__version__}, gymnasium {gym.__version__}"
    )
    print(f"{args.steps} measured steps per env after {args.warmup}; random actions, autoreset")
    print(
        f"{'predictor':<10} {'configuration':<14} {'steps/s':>9} {'x single':>9}"
        "  native: time in MPC / predictor"
    )
    for predictor in args.predictors.split(","):
        base = single_rate(predictor, args.steps, args.warmup, args.seed)
        print(f"{predictor:<10} {'single':<14} {base:9.0f} {1.0:9.2f}", flush=True)
        for mode in args.modes.split(","):
            for n in sizes:
                rate = vector_rate(mode, n, predictor, args.steps, args.warmup, args.seed)
                print(f"{predictor:<10} {f'{mode} {n}':<14} {rate:9.0f} {rate / base:9.2f}", flush=True)
        for n in [int(x) for x in args.native.split(",") if x]:
            rate, share = native_rate(n, predictor, args.native_steps, args.native_warmup, args.seed)
            print(
                f"{predictor:<10} {f'native {n}':<14} {rate:9.0f} {rate / base:9.2f}"
                f"  {share['mpc']:4.0%} / {share['predictor']:4.0%}",
                flush=True,
            )


if __name__ == "__main__":
    main()
