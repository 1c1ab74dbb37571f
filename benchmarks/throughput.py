"""Env throughput for RL training, in one run on this machine: steps per second of the single
env, of Gymnasium's vector envs over it and of the native vector env, with the mlp and the
oracle gate predictor, each in the default environment and with the thread pools pinned.

Every configuration steps ``SwingingGate-v0`` with random actions (seeded) and autoreset for
``--steps`` steps per env after a warm-up, and prints steps/s (summed over the envs) and the
ratio to the single env of the same predictor, measured in the same run:

* ``single``: one env, ``gym.make``;
* ``sync N``: ``gym.make_vec(..., vectorization_mode="sync")`` (one process, envs in turn);
* ``async N``: ``gym.make_vec(..., vectorization_mode="async")`` (a spawned process per env);
* ``native N``: ``gym.make_vec(..., vectorization_mode="vector_entry_point")``, the native
  vector env (one process, one batched iLQR solve per step over all cores, a shared mlp
  predictor), measured over ``--native-steps`` vector steps (each is N env steps);
  ``native N f32`` the same with ``predictor_rollout="float32"``.

Each configuration runs in a fresh process, twice, one right after the other: in the
**default** environment (no thread variables: what a user gets) and **pinned**
(``OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1``, the best setting by hand
before the env decided its threads, :mod:`hympc_env.threads`). The env's own defaults are
used (``step_threads=1``; the native env's MPC on every core), except that the single env and
Gymnasium's vector envs get ``mpc_threads=1`` (one MPC thread per env, so that the async envs
use the cores). For the native rows the last columns are the shares of the wall time spent in
the batched MPC solve and in the shared mlp predictor (its roll-outs and its learning).

    python benchmarks/throughput.py                       # about 10 minutes on 2 cores
    python benchmarks/throughput.py --n 2,4 --native 16,64 --steps 200 --predictors oracle

**Under load** (``--neighbours K``, a comma-separated list): K busy processes run beside the
measurement (``--neighbour-kind python``: ``while True: pass``, one core each; ``torch``: a
learner-like loop of 256 x 256 matrix products on two torch threads), and each native size
is measured with the env's defaults and with ``mpc_threads=1`` in turn, in fresh processes,
``--repeats`` times each, alternating; the table prints both medians and their ratio:

    python benchmarks/throughput.py --neighbours 0,1,2 --native 64 --predictors mlp
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time

import numpy as np

ENV_ID = "hympc_env:SwingingGate-v0"
PINNED = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
THREAD_VARIABLES = (*PINNED, "NUMBA_NUM_THREADS", "OMP_WAIT_POLICY", "GOMP_SPINCOUNT")


def _seconds(step, steps: int, warmup: int) -> float:
    """Wall time of ``steps`` calls of ``step(k)`` after ``warmup`` untimed ones."""
    for k in range(warmup):
        step(k)
    start = time.perf_counter()
    for k in range(warmup, warmup + steps):
        step(k)
    return time.perf_counter() - start


def single_rate(predictor: str, steps: int, warmup: int, seed: int) -> dict:
    """Steps/s of one env with random actions and resets at episode ends."""
    import gymnasium as gym

    env = gym.make(ENV_ID, predictor=predictor, mpc_threads=1)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)

    def step(_: int) -> None:
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        if terminated or truncated:
            env.reset()

    rate = steps / _seconds(step, steps, warmup)
    env.close()
    return {"rate": rate}


def vector_rate(mode: str, n: int, predictor: str, steps: int, warmup: int, seed: int) -> dict:
    """Steps/s (summed over the ``n`` envs) of a Gymnasium vector env (autoreset)."""
    import gymnasium as gym

    vector_kwargs = {"context": "spawn"} if mode == "async" else {}
    envs = gym.make_vec(
        ENV_ID,
        num_envs=n,
        vectorization_mode=mode,
        vector_kwargs=vector_kwargs,
        predictor=predictor,
        mpc_threads=1,
    )
    rng = np.random.default_rng(seed)
    envs.reset(seed=seed)
    wall = _seconds(lambda _: envs.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32)), steps, warmup)
    envs.close()
    return {"rate": n * steps / wall}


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


def native_rate(
    n: int, predictor: str, rollout: str, steps: int, warmup: int, seed: int, mpc_threads: int | None = None
) -> dict:
    """Steps/s (summed over the ``n`` envs) of the native vector env over ``steps`` vector
    steps, and the shares of its wall time in the batched MPC solve and in the shared mlp
    predictor (roll-outs and learning; the rest: per-env Python, simulation, infos)."""
    import gymnasium as gym

    envs = gym.make_vec(
        ENV_ID,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        predictor=predictor,
        predictor_rollout=rollout,
        **({} if mpc_threads is None else {"mpc_threads": mpc_threads}),
    )
    totals = {"mpc": 0.0, "rollout": 0.0, "learning": 0.0}
    _timed(envs.mpc, "_solve_problems", totals, "mpc")
    for shared in envs.shared:
        _timed(shared.predictor, "predict_batch", totals, "rollout")
        _timed(shared.predictor, "learn_batch", totals, "learning")
    rng = np.random.default_rng(seed)
    envs.reset(seed=seed)

    def step(k: int) -> None:
        if k == warmup:
            totals.update(mpc=0.0, rollout=0.0, learning=0.0)
        envs.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))

    wall = _seconds(step, steps, warmup)
    envs.close()
    return {"rate": n * steps / wall, **{key: value / wall for key, value in totals.items()}}


def measure(spec: dict) -> dict:
    """One configuration (``spec``: kind, n, predictor, rollout, steps, warmup, seed)."""
    import hympc_env  # noqa: F401  (registers the envs)

    kind, predictor = spec["kind"], spec["predictor"]
    if kind == "single":
        return single_rate(predictor, spec["steps"], spec["warmup"], spec["seed"])
    if kind == "native":
        return native_rate(
            spec["n"],
            predictor,
            spec["rollout"],
            spec["native_steps"],
            spec["native_warmup"],
            spec["seed"],
            spec.get("mpc_threads"),
        )
    return vector_rate(kind, spec["n"], predictor, spec["steps"], spec["warmup"], spec["seed"])


def run_in_process(spec: dict, pinned: bool) -> dict:
    """:func:`measure` in a fresh Python process, in the default or the pinned environment."""
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    if pinned:
        env.update(PINNED)
    out = subprocess.run(
        [sys.executable, __file__, "--measure", json.dumps(spec)],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if out.returncode != 0:
        raise RuntimeError(f"measuring {spec} failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


NEIGHBOURS = {
    "python": "while True: pass",
    "torch": (
        "import torch\ntorch.set_num_threads(2)\na = torch.randn(256, 256)\n"
        "while True:\n    for _ in range(50):\n        a @ a"
    ),
}
"""The busy processes of ``--neighbours``: a spinning interpreter, or a learner-like torch loop."""


def under_load(args: argparse.Namespace, common: dict) -> None:
    """The ``--neighbours`` table: native sizes with the defaults and with ``mpc_threads=1``,
    each K busy neighbours beside them (see the module's docstring)."""
    counts = [int(k) for k in args.neighbours.split(",") if k]
    natives = [int(x) for x in args.native.split(",") if x]
    print(
        f"{args.native_steps} vector steps after {args.native_warmup}, {args.repeats} fresh processes per "
        f"cell (median), alternating; neighbours: {args.neighbour_kind} ({NEIGHBOURS[args.neighbour_kind]!r})"
    )
    columns = ("neighbours", "predictor", "native", "default", "mpc_threads=1", "ratio")
    print(" ".join(f"{c:>{w}}" for c, w in zip(columns, (10, 10, 6, 9, 14, 6), strict=True)))
    for k in counts:
        busy = [subprocess.Popen([sys.executable, "-c", NEIGHBOURS[args.neighbour_kind]]) for _ in range(k)]
        try:
            time.sleep(1.0 if k else 0.0)
            for predictor in args.predictors.split(","):
                for n in natives:
                    spec = {**common, "kind": "native", "n": n, "predictor": predictor}
                    rates: dict[str, list[float]] = {"default": [], "one": []}
                    for _ in range(args.repeats):
                        rates["default"].append(run_in_process(spec, False)["rate"])
                        rates["one"].append(run_in_process({**spec, "mpc_threads": 1}, False)["rate"])
                    default, one = (float(np.median(rates[key])) for key in ("default", "one"))
                    print(
                        f"{k:>10} {predictor:<10} {n:>6} {default:9.0f} {one:14.0f} {default / one:6.2f}",
                        flush=True,
                    )
        finally:
            for process in busy:
                process.kill()
                process.wait()


def _label(spec: dict) -> str:
    if spec["kind"] == "single":
        return "single"
    suffix = " f32" if spec.get("rollout") == "float32" else ""
    return f"{spec['kind']} {spec['n']}{suffix}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", default="2,4", help="comma-separated numbers of envs (sync, async)")
    parser.add_argument("--steps", type=int, default=300, help="measured steps per env")
    parser.add_argument("--warmup", type=int, default=30, help="steps per env before timing")
    parser.add_argument("--predictors", default="mlp,oracle")
    parser.add_argument("--modes", default="sync,async")
    parser.add_argument("--native", default="16,64,256", help="comma-separated sizes of the native env")
    parser.add_argument("--native-steps", type=int, default=40, help="measured vector steps (native)")
    parser.add_argument("--native-warmup", type=int, default=5, help="vector steps before timing")
    parser.add_argument(
        "--float32", default="64", help="native sizes also measured with predictor_rollout=float32 (mlp)"
    )
    parser.add_argument("--environments", default="default,pinned", help="default, pinned or both")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--neighbours", default="", help="comma-separated numbers of busy processes beside")
    parser.add_argument("--neighbour-kind", default="python", choices=sorted(NEIGHBOURS))
    parser.add_argument("--repeats", type=int, default=3, help="fresh processes per cell (--neighbours)")
    parser.add_argument("--measure", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.measure:
        print(json.dumps(measure(json.loads(args.measure))))
        return
    import gymnasium as gym

    environments = [e for e in args.environments.split(",") if e]
    bad = set(environments) - {"default", "pinned"}
    if bad:
        parser.error(f"--environments: unknown {sorted(bad)}; use default and/or pinned")
    sizes = [int(x) for x in args.n.split(",") if x]
    natives = [int(x) for x in args.native.split(",") if x]
    f32 = [int(x) for x in args.float32.split(",") if x]
    common = {
        "steps": args.steps,
        "warmup": args.warmup,
        "native_steps": args.native_steps,
        "native_warmup": args.native_warmup,
        "seed": args.seed,
        "rollout": "exact",
    }
    print(
        f"machine: {platform.machine()}, cpu_count={os.cpu_count()}, python {platform.python_version()}, "
        f"numpy {np.__version__}, gymnasium {gym.__version__}"
    )
    if args.neighbours:
        under_load(args, common)
        return
    print(
        f"{args.steps} measured steps per env after {args.warmup} ({args.native_steps} vector steps "
        f"after {args.native_warmup} for native); random actions, autoreset; each row's environments "
        "measured one after the other in fresh processes"
    )
    header = f"{'predictor':<10} {'configuration':<15}"
    for name in environments:
        header += f" {name + ' steps/s':>17} {'x single':>8}"
    if len(environments) == 2:
        header += f" {'default/pinned':>14}"
    print(header + "  native (default): time in MPC / predictor (roll-out + learning)")
    for predictor in args.predictors.split(","):
        specs = [{"kind": "single", "predictor": predictor}]
        specs += [
            {"kind": m, "n": n, "predictor": predictor} for m in args.modes.split(",") if m for n in sizes
        ]
        specs += [{"kind": "native", "n": n, "predictor": predictor} for n in natives]
        if predictor == "mlp":
            specs += [{"kind": "native", "n": n, "predictor": predictor, "rollout": "float32"} for n in f32]
        base: dict[str, float] = {}
        for spec in specs:
            spec = {**common, **spec}
            results = {name: run_in_process(spec, name == "pinned") for name in environments}
            if spec["kind"] == "single":
                base = {name: r["rate"] for name, r in results.items()}
            line = f"{predictor:<10} {_label(spec):<15}"
            for name in environments:
                line += f" {results[name]['rate']:17.0f} {results[name]['rate'] / base[name]:8.2f}"
            if len(environments) == 2:
                line += f" {results['default']['rate'] / results['pinned']['rate']:14.2f}"
            first = results[environments[0]]
            if spec["kind"] == "native":
                line += (
                    f"  {first['mpc']:4.0%} / {first['rollout'] + first['learning']:4.0%}"
                    f" ({first['rollout']:.0%} + {first['learning']:.0%})"
                )
            print(line, flush=True)


if __name__ == "__main__":
    main()
