"""Record the reference episodes of levels 1-4 that ``tests/test_levels_reference.py`` replays.

Written before the batched step of issue 21 restructured the env and the vector env, so that
the refactor can be checked to change no float of any level: single envs flown with random
actions (oracle, mlp, privileged, standard MPC) and with the planning API, and native vector
envs of 4 (shared mlp predictor and oracle) flown with random actions across autoresets.
numpy's transcendental functions round differently with and without AVX-512, so the file is
per kind of machine (``record_level0.reference_file``'s kinds): ``levels_episodes_<kind>.npz``.
``levels_episodes_x86_v3.npz`` was recorded on an AMD EPYC with AVX2 before issue 21's
refactor (it certifies that the refactor changed no float there);
``levels_episodes_avx512_skx.npz`` on an Intel Xeon with AVX-512 at commit 5a5866c (no flight
has changed since be0a653; it guards later changes on such machines, where the test was
skipped before). Rerun only when a change is *meant* to alter a level (which bumps its id):

    python tests/reference/record_levels.py
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import gymnasium as gym
import numpy as np

import hympc_env  # noqa: F401  (registers the ids)

HERE = Path(__file__).parent
_spec = importlib.util.spec_from_file_location("record_level0", HERE / "record_level0.py")
level0 = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(level0)

LEVEL_IDS = (
    "SwingingGateAgile-v0",
    "SwingingGateUnknown-v0",
    "SwingingGateCourse-v0",
    "SwingingGateWindy-v0",
)
SMALL_MLP = {"predictor_hidden": 32, "predictor_replay": 4, "mpc_threads": 1}
PRIVILEGED = {"predictor": "oracle", "privileged": True, "mpc_threads": 1}

CASES: list[tuple[str, str, dict, int, dict | None, str]] = []
for _i, _id in enumerate(LEVEL_IDS):
    _short = _id.removeprefix("SwingingGate").removesuffix("-v0").lower()
    CASES += [
        (f"{_short}_oracle_s{_i}", _id, {"predictor": "oracle"}, 20 + _i, None, "random"),
        (f"{_short}_mlp_s{_i}", _id, SMALL_MLP, 30 + _i, None, "random"),
        (f"{_short}_privileged_plan_s{_i}", _id, PRIVILEGED, 40 + _i, None, "plan"),
        (
            f"{_short}_standard_s{_i}",
            _id,
            {"predictor": "oracle", "cost_mode": "standard"},
            50 + _i,
            None,
            "random",
        ),
    ]
VECTOR_CASES: list[tuple[str, str, dict, int]] = []
for _i, _id in enumerate(LEVEL_IDS):
    _short = _id.removeprefix("SwingingGate").removesuffix("-v0").lower()
    VECTOR_CASES += [
        (f"vec_{_short}_oracle", _id, {"predictor": "oracle"}, 60 + _i),
        (f"vec_{_short}_mlp", _id, {"predictor_hidden": 32, "predictor_replay": 4}, 70 + _i),
    ]
VECTOR_ENVS = 4
VECTOR_STEPS = 120
"""Enough vector steps for every env to end an episode and autoreset at least once."""


def fly_vector(env_id: str, kwargs: dict, seed: int) -> dict[str, np.ndarray]:
    """``VECTOR_STEPS`` steps of a native vector env of ``VECTOR_ENVS`` with random actions."""
    envs = gym.make_vec(env_id, num_envs=VECTOR_ENVS, **kwargs)
    obs, _ = envs.reset(seed=seed)
    rng = np.random.default_rng(seed + 1000)
    observations, rewards, ends, errors, iterations = [obs], [], [], [], []
    for _ in range(VECTOR_STEPS):
        obs, reward, terminated, truncated, info = envs.step(rng.uniform(-1.2, 1.2, (VECTOR_ENVS, 2)))
        observations.append(obs)
        rewards.append(reward)
        ends.append(np.stack([terminated, truncated]))
        errors.append(np.where(info["_gate_errors_m"][:, None], np.stack(info["gate_errors_m"]), np.nan))
        iterations.append(
            np.where(
                info.get("_mpc_iterations", np.zeros(VECTOR_ENVS, bool)), info.get("mpc_iterations", 0), -1
            )
        )
    envs.close()
    return {
        "obs": np.asarray(observations),
        "reward": np.asarray(rewards),
        "ends": np.asarray(ends),
        "gate_errors_m": np.asarray(errors, dtype=np.float64),
        "mpc_iterations": np.asarray(iterations),
    }


def reference_file() -> Path | None:
    kind = level0.simd_level()
    return None if kind is None else HERE / f"levels_episodes_{kind}.npz"


def main() -> None:
    arrays = {}
    for name, env_id, kwargs, seed, options, mode in CASES:
        episode = level0.fly(env_id, kwargs, seed, options, mode)
        arrays.update({f"{name}/{k}": v for k, v in episode.items()})
        print(f"{name}: {episode['reward'].size} steps, return {episode['reward'].sum():.3f}")
    for name, env_id, kwargs, seed in VECTOR_CASES:
        run = fly_vector(env_id, kwargs, seed)
        arrays.update({f"{name}/{k}": v for k, v in run.items()})
        print(f"{name}: {int(run['ends'].any(axis=1).sum())} episode ends, return {run['reward'].sum():.3f}")
    level0.write(reference_file(), arrays)


if __name__ == "__main__":
    main()
