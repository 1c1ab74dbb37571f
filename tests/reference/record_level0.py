"""Record the level-0 reference episodes that ``tests/test_level0_reference.py`` replays.

Level 0 (``SwingingGate-v0``, ``SwingingGates-v0``) must stay exactly as it was before the
levels of SPEC section 10 were added. This script was run once, at commit 89490ae (before the
gate-model refactor), and wrote ``tests/reference/level0_episodes.npz``; the test replays the
same cases and compares every observation, reward and traversal figure bit for bit. Rerun it
only when a change is *meant* to alter level 0 (which also bumps the ids to -v1):

    python tests/reference/record_level0.py

The floats of numpy's transcendental functions (``sin``, ``cos``, ``expm1``, ...) depend on
the CPU: where it has AVX-512 (numpy's ``AVX512_SKX`` dispatch), numpy computes them with
Intel's SVML, elsewhere with the C library, and they differ in the last bit. So there is one
reference per kind of machine (:func:`reference_file`): ``level0_episodes.npz`` was recorded
on an Intel Xeon with AVX-512 (at commit 89490ae), ``level0_episodes_x86_v3.npz`` on an AMD
EPYC with AVX2 and no AVX-512 (at commit b3753c3, before the thread and predictor changes of
issue 20, with that commit's code). The script writes the file of the machine it runs on.

Each case is (env id, env kwargs, seed, reset options, how actions are chosen):
``random`` actions come from ``np.random.default_rng(seed + 1000)`` in [-1.2, 1.2] (so some
are clipped); ``watch`` first lets the predictors watch the gates for 2 s
(``watch_gates(2.0, seed=3)``), then acts at random; ``plan`` chooses lambda = 0.3 and the
best t_p of the planning API on a coarse grid (so ``plan()``, the iLQR warm starts and
``R(Gamma)`` are covered) and records the planned rewards of every step.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

import hympc_env  # noqa: F401  (registers the ids)
from hympc_env.machine import simd_level

HERE = Path(__file__).parent
REFERENCES = {"avx512_skx": "level0_episodes.npz", "x86_v3": "level0_episodes_x86_v3.npz"}
"""numpy's SIMD level -> the reference recorded on such a machine."""


def reference_file() -> Path | None:
    """The reference for this machine's kind (None where none was recorded)."""
    level = simd_level()
    return None if level is None else HERE / REFERENCES[level]


SMALL_MLP = {"predictor_hidden": 32, "predictor_replay": 4, "mpc_threads": 1}

CASES: list[tuple[str, str, dict, int, dict | None, str]] = [
    ("gate_mlp_s0", "SwingingGate-v0", {}, 0, None, "random"),
    ("gate_mlp_small_s1", "SwingingGate-v0", SMALL_MLP, 1, None, "random"),
    ("gate_oracle_s2", "SwingingGate-v0", {"predictor": "oracle"}, 2, None, "random"),
    (
        "gate_cv_standard_s3",
        "SwingingGate-v0",
        {"predictor": "constant_velocity", "cost_mode": "standard"},
        3,
        None,
        "random",
    ),
    (
        "gate_oracle_thrust_s4",
        "SwingingGate-v0",
        {"predictor": "oracle", "thrust_factor": 0.7},
        4,
        {"axial_distance_m": 2.0},
        "random",
    ),
    ("gate_oracle_plan_s5", "SwingingGate-v0", {"predictor": "oracle", "mpc_threads": 1}, 5, None, "plan"),
    ("gate_mlp_plan_s6", "SwingingGate-v0", SMALL_MLP, 6, None, "plan"),
    ("gate_mlp_warmup_s9", "SwingingGate-v0", {**SMALL_MLP, "predictor_warmup_s": 0.5}, 9, None, "random"),
    ("gate_mlp_watched_s10", "SwingingGate-v0", SMALL_MLP, 10, None, "watch"),
    ("gates_mlp_s0", "SwingingGates-v0", SMALL_MLP, 0, None, "random"),
    ("gates_mlp_watched_s11", "SwingingGates-v0", SMALL_MLP, 11, None, "watch"),
    ("gates_oracle_s7", "SwingingGates-v0", {"predictor": "oracle"}, 7, None, "random"),
    ("gates_oracle_plan_s8", "SwingingGates-v0", {"predictor": "oracle", "mpc_threads": 1}, 8, None, "plan"),
]
PLAN_GRID_S = 0.1
PLAN_LAMBDA = 0.3


def fly(env_id: str, kwargs: dict, seed: int, options: dict | None, mode: str) -> dict[str, np.ndarray]:
    """One episode; arrays of every observation, reward, action and per-step info figure."""
    env = gym.make(env_id, **kwargs)
    core = env.unwrapped
    if mode == "watch":
        core.watch_gates(2.0, seed=3)
    obs, _ = env.reset(seed=seed, options=options)
    rng = np.random.default_rng(seed + 1000)
    observations, rewards, actions, errors, times, planned = [obs], [], [], [], [], []
    while True:
        if mode in ("random", "watch"):
            action = rng.uniform(-1.2, 1.2, size=2).astype(np.float32)
        else:
            plan = core.plan(PLAN_LAMBDA, core.passing_time_grid(PLAN_GRID_S))
            best = plan.best()
            planned.append(plan.reward)
            action = core.decision_to_action(PLAN_LAMBDA, float(plan.passing_times_s[best]))
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        rewards.append(reward)
        actions.append(action)
        errors.append(info["gate_errors_m"])
        times.append(info["gate_times_s"])
        if terminated or truncated:
            break
    env.close()
    out = {
        "obs": np.asarray(observations),
        "reward": np.asarray(rewards),
        "action": np.asarray(actions),
        "gate_errors_m": np.asarray(errors),
        "gate_times_s": np.asarray(times),
        "terminated": np.asarray([terminated, truncated]),
    }
    if planned:
        out["plan_reward"] = np.asarray(planned)
    return out


def main() -> None:
    arrays = {}
    for name, env_id, kwargs, seed, options, mode in CASES:
        episode = fly(env_id, kwargs, seed, options, mode)
        for key, value in episode.items():
            arrays[f"{name}/{key}"] = value
        print(f"{name}: {episode['reward'].size} steps, return {episode['reward'].sum():.3f}")
    write(reference_file(), arrays)


def write(out: Path | None, arrays: dict[str, np.ndarray]) -> None:
    """Save a recording (``out`` None: this CPU has no reference kind)."""
    if out is None:
        raise SystemExit("no reference kind for this CPU (neither AVX-512 nor AVX2 with FMA)")
    np.savez_compressed(out, **arrays)
    print(f"wrote {out}")


def mismatches(stored, name: str, episode: dict[str, np.ndarray]) -> list[str]:
    """What differs between ``episode`` and case ``name`` of the recording ``stored`` (bit for
    bit): an empty list when they are the same."""
    stored_keys = sorted(k.split("/", 1)[1] for k in stored.files if k.startswith(f"{name}/"))
    if sorted(episode) != stored_keys:
        return [f"{name}: keys {sorted(episode)} != {stored_keys}"]
    out = []
    for key, value in episode.items():
        expected = stored[f"{name}/{key}"]
        if value.shape != expected.shape:
            out.append(f"{name}/{key}: shape {value.shape} != {expected.shape}")
        elif not np.array_equal(value, expected, equal_nan=True):
            out.append(f"{name}/{key} differs from the reference")
    return out


def check(stored, name: str, episode: dict[str, np.ndarray]) -> None:
    """Assert that ``episode`` is case ``name`` of the recording ``stored``, bit for bit."""
    problems = mismatches(stored, name, episode)
    assert not problems, problems


if __name__ == "__main__":
    main()
