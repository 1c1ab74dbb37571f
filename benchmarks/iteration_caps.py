"""Is a cap on the step's iLQR iterations a fair fast mode for RL training?

For each cap (``mpc_max_iter`` = 1, 2, 3, 5, and the converged solve, the registered ids'
100), in one run:

1. **speed**: steps/s of the native vector env of ``--n`` envs (mlp predictor, seeded random
   actions, autoreset, the default thread settings) and the mean iLQR iterations per step
   (``info["mpc_iterations"]``); the caps are measured in turn, ``--repeats`` rounds, and the
   best round of each is kept;
2. **success**: the levels experiment (``hympc-train eval --experiment levels``' machinery:
   :func:`hympc_train.levels_experiment.run_levels`) on ``--levels`` with the privileged
   reference, standard MPC and the best constant (chosen among the 25 decisions on training
   seeds with that cap), ``--episodes`` evaluation seeds, 95 % Wilson intervals. Each cap's
   run lives in ``OUT/cap<k>/`` and resumes after a kill: rerun the same command and it flies
   only the episodes its ``levels_episodes.jsonl`` does not hold.

It prints both tables (Markdown) and writes them to ``OUT/iteration_caps.md``. ::

    python benchmarks/iteration_caps.py --workers 2            # about 1 hour on 2 cores
    python benchmarks/iteration_caps.py --speed-only --repeats 3
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

CONVERGED = 100
"""The registered ids' ``mpc_max_iter`` (a converged solve: a step takes about 9)."""
METHODS = ("privileged", "standard-mpc", "best-constant")


def speed(cap: int, n: int, steps: int, warmup: int, seed: int) -> tuple[float, float]:
    """(steps/s, mean iLQR iterations per env step) of the native vector env with ``cap``."""
    import gymnasium as gym

    import hympc_env  # noqa: F401

    envs = gym.make_vec("SwingingGate-v0", num_envs=n, mpc_max_iter=cap)
    rng = np.random.default_rng(seed)
    envs.reset(seed=seed)
    iterations = []
    for k in range(warmup + steps):
        if k == warmup:
            start = time.perf_counter()
        _, _, _, _, info = envs.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
        if k >= warmup:
            mask = info.get("_mpc_iterations", np.ones(n, bool))
            iterations.extend(np.asarray(info["mpc_iterations"])[mask].tolist())
    wall = time.perf_counter() - start
    envs.close()
    return n * steps / wall, float(np.mean(iterations))


def success(cap: int, args: argparse.Namespace) -> list[dict]:
    """The levels experiment's rows with ``mpc_max_iter = cap`` (resumed if begun)."""
    from hympc_train.config import load_config, save_config
    from hympc_train.levels_experiment import run_levels
    from hympc_train.runs import write_meta

    run_dir = Path(args.out) / f"cap{cap}"
    resume = (run_dir / "config.yaml").is_file()
    if resume:
        cfg = load_config(run_dir / "config.yaml")
    else:
        cfg = load_config(
            args.config,
            [
                f"env.mpc_max_iter={cap}",
                f"experiments.levels={json.dumps(args.levels)}",
                f"experiments.levels_methods={json.dumps(list(METHODS))}",
                f"eval.episodes={args.episodes}",
                f"run.name=cap{cap}",
            ],
        )
        run_dir.mkdir(parents=True, exist_ok=True)
        save_config(cfg, run_dir / "config.yaml")
    write_meta(run_dir, f"benchmarks/iteration_caps.py cap {cap}" + (" (resumed)" if resume else ""))
    rows, _ = run_levels(cfg, run_dir, workers=args.workers, resume=resume)
    return rows


def _pct(row: dict) -> str:
    return f"{100 * row['success_rate']:.0f} [{100 * row['success_lo']:.0f}, {100 * row['success_hi']:.0f}]"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--caps", default="1,2,3,5", help="iteration caps besides the converged solve")
    parser.add_argument("--n", type=int, default=64, help="envs of the native vector env (speed)")
    parser.add_argument("--steps", type=int, default=30, help="measured vector steps (speed)")
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=2, help="rounds over the caps (speed); best kept")
    parser.add_argument("--levels", default="0,1,4", help="levels of the success table")
    parser.add_argument("--episodes", type=int, default=50, help="evaluation episodes per cell")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--config", default="paper", help="base config of the levels experiment")
    parser.add_argument("--out", default="runs/iteration_caps", help="run folders (resumable)")
    parser.add_argument("--speed-only", action="store_true")
    parser.add_argument("--success-only", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    args.levels = [int(x) for x in args.levels.split(",") if x]
    caps = [int(x) for x in args.caps.split(",") if x] + [CONVERGED]
    lines = []
    if not args.success_only:
        best: dict[int, tuple[float, float]] = {}
        for _ in range(args.repeats):
            for cap in caps:
                rate, iters = speed(cap, args.n, args.steps, args.warmup, args.seed)
                if cap not in best or rate > best[cap][0]:
                    best[cap] = (rate, iters)
        base = best[CONVERGED][0]
        lines += [
            f"Native vector env of {args.n}, mlp predictor, random actions ({args.steps} vector steps, "
            f"best of {args.repeats} rounds):",
            "",
            "| mpc_max_iter | steps/s | x converged | iLQR iterations per step |",
            "| --- | --- | --- | --- |",
        ]
        for cap in caps:
            rate, iters = best[cap]
            name = f"{cap} (converged)" if cap == CONVERGED else str(cap)
            lines.append(f"| {name} | {rate:.0f} | {rate / base:.2f} | {iters:.2f} |")
        lines.append("")
        print("\n".join(lines), flush=True)
    if not args.speed_only:
        table = {cap: success(cap, args) for cap in caps}
        head = "| level | method | " + " | ".join(f"cap {c}" if c != CONVERGED else "converged" for c in caps)
        block = [
            f"Success in % [95 % Wilson interval], {args.episodes} evaluation episodes per cell:",
            "",
            head + " |",
            "| --- | --- | " + " | ".join("---" for _ in caps) + " |",
        ]
        for level in args.levels:
            for method in METHODS:
                cells = []
                for cap in caps:
                    row = next(r for r in table[cap] if r["level"] == level and r["method"] == method)
                    label = row["label"].removeprefix("best constant ") if method == "best-constant" else ""
                    cells.append(_pct(row) + (f" {label}" if label else ""))
                block.append(f"| {level} | {method} | " + " | ".join(cells) + " |")
        print("\n".join(block), flush=True)
        lines += block
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "iteration_caps.md").write_text("\n".join(lines) + "\n")
    print(f"-> {out / 'iteration_caps.md'}")


if __name__ == "__main__":
    main()
