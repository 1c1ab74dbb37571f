"""The mlp predictor's two roll-outs, ``predictor_rollout="exact"`` (float64, the default) and
``"float32"``: how well they agree and what each costs, in one run.

**Agreement.** Two copies of a trained predictor (the gate predictor shipped for the id,
watched 60 s; or a fresh one after ``--watch`` seconds of watching with ``--seed``), one per
roll-out, watch the same held-out swings (initial states drawn with ``--swing-seed``, which
training never used) and learn from them identically (learning is float64 either way); every
``--every`` steps both predict 1 s ahead. Printed: the position RMSE of each against the true
gate at 0.5 s and 1 s, and the RMSE of float32's predicted position against exact's (the
agreement), with the largest deviation.

**Cost.** One roll-out of 50 steps for N gates at once (``predict_batch``, as the native vector
env's shared predictor calls it, BLAS on one thread as inside a step; N = 1 is the single
env's ``predict``), ms per call, both roll-outs measured in turn, best of ``--repeats``. ::

    python benchmarks/predictor_rollout.py          # about 1 minute
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import time

import numpy as np


def agreement(env_id: str, swings: int, swing_seed: int, swing_s: float, every: int, watch: float, seed: int):
    import gymnasium as gym

    from hympc_env.prediction_accuracy import draw_swings
    from hympc_env.predictors import MLPPredictor
    from hympc_env.threads import limited

    kwargs = {"predictor_path": "pretrained"} if watch <= 0 else {}
    env = gym.make(env_id, **kwargs).unwrapped
    if watch > 0:
        env.watch_gates(watch, seed=seed)
    cfg, model = env.cfg, env.gates[0].model
    exact = env.predictors[0]
    fast = MLPPredictor.from_config(dataclasses.replace(cfg, predictor_rollout="float32"))
    fast.load_state_dict(copy.deepcopy(exact.state_dict()))
    horizons = {0.5: int(round(0.5 / cfg.dt_s)), 1.0: int(round(1.0 / cfg.dt_s))}
    n_max = max(horizons.values())
    n_swing = int(round(swing_s / cfg.dt_s))
    sq = {("exact", h): [] for h in horizons} | {("float32", h): [] for h in horizons}
    between, worst = [], 0.0
    with limited(1):
        for initial in draw_swings(model, swings, swing_seed):
            states = model.rollout_states(initial, cfg.dt_s, n_swing, cfg.sim_substeps)
            truth = model.pose(states)
            for p in (exact, fast):
                p.reset(truth[0])
            for i in range(1, n_swing - n_max + 1):
                for p in (exact, fast):
                    p.observe(truth[i])
                if i % every:
                    continue
                a, b = exact.predict(n_max), fast.predict(n_max)
                for h, k in horizons.items():
                    sq["exact", h].append(float(np.sum((a[k, :3] - truth[i + k, :3]) ** 2)))
                    sq["float32", h].append(float(np.sum((b[k, :3] - truth[i + k, :3]) ** 2)))
                d = np.linalg.norm(a[1:, :3] - b[1:, :3], axis=1)
                between.append(float(d[-1] ** 2))
                worst = max(worst, float(d.max()))
    assert all(np.array_equal(wa, wb) for (wa, _), (wb, _) in zip(exact._weights, fast._weights, strict=True))
    rmse = {key: float(np.sqrt(np.mean(v))) for key, v in sq.items()}
    return rmse, float(np.sqrt(np.mean(between))), worst, len(between)


def cost(n: int, repeats: int) -> dict[str, float]:
    from hympc_env.predictors import MLPPredictor
    from hympc_env.threads import limited

    rng = np.random.default_rng(0)
    predictors = {name: MLPPredictor(0.02, rollout=name) for name in ("exact", "float32")}
    for p in predictors.values():
        for _ in range(20):
            p.learn_batch(rng.normal(size=(64, 20)), 0.1 * rng.normal(size=(64, 10)))
    previous, current = rng.normal(size=(n, 10)), rng.normal(size=(n, 10))
    for p in predictors.values():
        p.reset(previous[0])
        p.observe(current[0])
    best = {name: np.inf for name in predictors}
    with limited(1):
        for _ in range(repeats):
            for name, p in predictors.items():
                start = time.perf_counter()
                if n == 1:
                    p.predict(50)  # the single env's call
                else:
                    p.predict_batch(previous, current, 50, None)
                best[name] = min(best[name], time.perf_counter() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-id", default="SwingingGate-v0")
    parser.add_argument("--swings", type=int, default=20, help="held-out swings")
    parser.add_argument("--swing-seed", type=int, default=12345, help="seed of the held-out swings")
    parser.add_argument("--swing-s", type=float, default=3.0, help="length of a swing (s)")
    parser.add_argument("--every", type=int, default=5, help="predict every this many steps")
    parser.add_argument(
        "--watch", type=float, default=0.0, help="watch this long instead of the shipped file"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the watching (with --watch)")
    parser.add_argument("--n", default="1,64,256", help="comma-separated N of the cost table")
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    rmse, between, worst, queries = agreement(
        args.env_id, args.swings, args.swing_seed, args.swing_s, args.every, args.watch, args.seed
    )
    source = "the shipped predictor" if args.watch <= 0 else f"{args.watch:g} s of watching, seed {args.seed}"
    print(
        f"{args.env_id}, {source}; {args.swings} held-out swings (seed {args.swing_seed}), {queries} queries"
    )
    print(f"{'roll-out':<9} {'RMSE 0.5 s (m)':>15} {'RMSE 1 s (m)':>13}")
    for name in ("exact", "float32"):
        print(f"{name:<9} {rmse[name, 0.5]:15.5f} {rmse[name, 1.0]:13.5f}")
    print(f"float32 against exact: position RMSE at 1 s {between:.2e} m, largest deviation {worst:.2e} m")
    print(f"{'N':>5} {'exact ms':>9} {'float32 ms':>11} {'ratio':>6}")
    for n in [int(x) for x in args.n.split(",") if x]:
        best = cost(n, args.repeats)
        ratio = best["exact"] / best["float32"]
        print(f"{n:>5} {1e3 * best['exact']:9.2f} {1e3 * best['float32']:11.2f} {ratio:6.2f}")


if __name__ == "__main__":
    main()
