"""What bounds the native vector env's steps/s: the cost of one step's MPC solve and of the mlp
gate predictor's roll-out, per env, measured on problems of a running vector env.

It steps ``SwingingGate-v0``'s native vector env (N = 64, oracle predictor, seeded random
actions) for a few steps, captures the N step problems that the batched iLQR is given, and
times, in this run:

* the batched solve of those N problems with the iteration limit capped at 1, 2, 4, 8 and at
  the env's own (``mpc_max_iter``), one thread, with the kernel laid out over problems (the
  env's, ``hympc_env/ilqr_lanes.py``) and the scalar one: ms per problem and mean iterations,
  hence the cost of one iLQR iteration (H = 50 stages) and of a whole step solve;
* the exact RK4 Jacobians of one horizon (a third of an iteration);
* the mlp predictor's batched roll-out for N gates (``SharedMLP``: 50 steps of the
  20-256-256-10 network; ``predictor_rollout`` exact and float32), ms per env and the
  multiply-add rate it reaches, and its learning step on N transitions.

From these: the steps/s that the MPC alone, and the predictor alone, would allow on this
machine's cores. ::

    python benchmarks/step_cost.py     # about 30 s
"""

from __future__ import annotations

import os
import time

import gymnasium as gym
import numba as nb
import numpy as np

import hympc_env  # noqa: F401  (registers the envs)
from hympc_env import fast_mpc
from hympc_env.predictors import MLPPredictor
from hympc_env.threads import limited

N = 64


def capture_problems(seed: int = 0, warmup: int = 10):
    """The arguments of the batched solve at step ``warmup + 1`` of a vector env of N."""
    envs = gym.make_vec("SwingingGate-v0", num_envs=N, predictor="oracle", mpc_threads=1)
    rng = np.random.default_rng(seed)
    envs.reset(seed=seed)
    for _ in range(warmup):
        envs.step(rng.uniform(-1, 1, (N, 2)).astype(np.float32))
    captured = {}
    inner = fast_mpc.solve_problems

    def spy(*args, **kwargs):
        captured["args"], captured["kwargs"] = args, dict(kwargs)
        return inner(*args, **kwargs)

    fast_mpc.solve_problems = spy
    try:
        envs.step(rng.uniform(-1, 1, (N, 2)).astype(np.float32))
    finally:
        fast_mpc.solve_problems = inner
        envs.close()
    return captured["args"], captured["kwargs"]


def time_solves(args, kwargs, max_iter: int, kernel: str, repeats: int = 5) -> tuple[float, float]:
    """(s per problem, mean iterations) of the captured batch with ``max_iter``, one thread,
    with the scalar kernel or the one laid out over problems (``fast_mpc.solve_problems``'s
    ``kernel``: the same results bit for bit)."""
    kwargs = {**kwargs, "max_iter": max_iter, "threads": 1, "kernel": kernel}
    fast_mpc.solve_problems(*args, **kwargs)
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        out = fast_mpc.solve_problems(*args, **kwargs)
        best = min(best, time.perf_counter() - start)
    return best / N, float(out[3].mean())


@nb.njit(cache=True)
def _jacobians(X, U, a_ext, dt, A, B, repeats):
    fx, fu, kk, zs, dz, kd, acc = fast_mpc._jac_workspace()
    for _ in range(repeats):
        for k in range(U.shape[0]):
            fast_mpc._rk4_jac_ws(X[k], U[k], a_ext, dt, A[k], B[k], fx, fu, kk, zs, dz, kd, acc)


def time_jacobians(horizon: int = 50, dt: float = 0.02, repeats: int = 2000) -> float:
    """Seconds for the RK4 Jacobians of one horizon (H stages)."""
    x0 = np.zeros(10)
    x0[6], x0[2] = 1.0, 1.5
    U = np.tile(np.array([9.81, 0.1, 0.2, 0.0]), (horizon, 1))
    X = np.empty((horizon + 1, 10))
    a_ext = np.array([0.0, 0.0, -9.81])
    for k in range(horizon):
        X[k + 1] = fast_mpc.rk4_step(X[k] if k else x0, U[k], 9.81, dt)
    X[0] = x0
    A, B = np.empty((horizon, 10, 10)), np.empty((horizon, 10, 4))
    _jacobians(X, U, a_ext, dt, A, B, 1)
    start = time.perf_counter()
    _jacobians(X, U, a_ext, dt, A, B, repeats)
    return (time.perf_counter() - start) / repeats


def time_predictor(rollout: str, repeats: int = 10) -> tuple[float, float, float]:
    """(s per env of the roll-out, multiply-adds per env, s per env of the learning step) of
    the mlp predictor for N gates: the 50-step roll-out as the shared predictor runs it, and
    one learning step on N new transitions; BLAS and torch on one thread, as inside a step."""
    predictor = MLPPredictor(0.02, hidden=256, rollout=rollout)
    rng = np.random.default_rng(0)
    previous, current = rng.normal(size=(N, 10)), rng.normal(size=(N, 10))
    inputs, targets = rng.normal(size=(N, 20)), 0.1 * rng.normal(size=(N, 10))
    with limited(1):
        predictor.predict_batch(previous, current, 50, None)
        predictor.learn_batch(inputs, targets)
        start = time.perf_counter()
        for _ in range(repeats):
            predictor.predict_batch(previous, current, 50, None)
        rollout_s = (time.perf_counter() - start) / repeats / N
        start = time.perf_counter()
        for _ in range(repeats):
            predictor.learn_batch(inputs, targets)
        learn_s = (time.perf_counter() - start) / repeats / N
    macs = 50 * (20 * 256 + 256 * 256 + 256 * 10)
    return rollout_s, macs, learn_s


def main() -> None:
    cores = os.cpu_count() or 1
    print(f"cpu_count={cores}; step problems of the native vector env (N={N}, oracle, random actions)")
    args, kwargs = capture_problems()
    caps = (1, 2, 4, 8, kwargs["max_iter"])
    rows = {
        kernel: [(m, *time_solves(args, kwargs, m, kernel)) for m in caps] for kernel in ("scalar", "lanes")
    }
    header = ("max_iter", "scalar ms/problem", "lanes ms/problem", "x scalar", "iterations")
    print(" ".join(f"{h:>{w}}" for h, w in zip(header, (8, 18, 17, 9, 11), strict=True)))
    for (max_iter, s_scalar, iterations), (_, s_lanes, _) in zip(rows["scalar"], rows["lanes"], strict=True):
        ratio = s_scalar / s_lanes
        print(f"{max_iter:>8} {s_scalar * 1e3:18.3f} {s_lanes * 1e3:17.3f} {ratio:9.2f} {iterations:11.2f}")
    per_iteration = {k: (r[3][1] - r[0][1]) / (r[3][2] - r[0][2]) for k, r in rows.items()}
    jac = time_jacobians()
    lanes_us, scalar_us = per_iteration["lanes"] * 1e6, per_iteration["scalar"] * 1e6
    print(
        f"one iLQR iteration (H = 50), per problem: {lanes_us:.0f} us laid out over problems (N={N}), "
        f"{scalar_us:.0f} us scalar ({scalar_us / lanes_us:.2f}x); scalar RK4 Jacobians {jac * 1e6:.0f} us"
    )
    for kernel in ("lanes", "scalar"):
        full_s, full_it = rows[kernel][-1][1], rows[kernel][-1][2]
        print(f"the step solve ({kernel}): {full_s * 1e3:.2f} ms per env ({full_it:.1f} iterations)")
        print(f"  -> the MPC alone allows at most {cores / full_s:.0f} steps/s on {cores} cores")
    for rollout in ("exact", "float32"):
        pred_s, macs, learn_s = time_predictor(rollout)
        print(
            f"mlp roll-out ({rollout}, 50 steps, N={N} at once): {pred_s * 1e3:.2f} ms per env, "
            f"{macs / 1e6:.1f} M multiply-adds, {macs / pred_s / 1e9:.1f} GMAC/s; "
            f"learning {learn_s * 1e3:.3f} ms per env"
        )
        print(f"  -> the mlp predictor alone allows at most {1 / (pred_s + learn_s):.0f} steps/s")


if __name__ == "__main__":
    main()
