"""Stable-Baselines3 over the native vector env: :class:`SB3VecEnv` and :func:`make_sb3_vec_env`.

SB3 has its own ``VecEnv`` API (same-step autoreset with ``info["terminal_observation"]``,
a list of per-env info dicts, seeds set by ``seed()`` and used at the next reset). The adapter
runs a :class:`~hympc_env.envs.vector.SwingingGateVectorEnv` in ``SameStep`` autoreset mode and
converts; :func:`make_sb3_vec_env` adds SB3's ``VecMonitor`` (episode returns and lengths,
optionally a CSV file). Needs ``pip install 'hympc[sb3]'``; importing this module imports SB3.

    from hympc_env.sb3 import make_sb3_vec_env
    from stable_baselines3 import PPO
    venv = make_sb3_vec_env("SwingingGate-v1", n_envs=16, seed=0)
    PPO("MlpPolicy", venv).learn(100_000)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env import VecEnv, VecMonitor

from hympc_env.envs.vector import SwingingGateVectorEnv


def unbatch_infos(infos: dict[str, Any], n: int) -> list[dict[str, Any]]:
    """Gymnasium's vector info dict (arrays with ``_key`` masks) as one dict per env."""
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        mask = infos.get(f"_{key}")
        if isinstance(value, dict):
            for i, sub in enumerate(unbatch_infos(value, n)):
                if mask is None or mask[i]:
                    out[i][key] = sub
            continue
        for i in range(n):
            if mask is None or mask[i]:
                item = value[i]
                out[i][key] = item.item() if isinstance(item, np.generic) else item
    return out


class SB3VecEnv(VecEnv):
    """SB3's ``VecEnv`` over a native vector env (made ``SameStep``; ``gym.make_vec`` kwargs
    or an existing env). Attribute calls (``get_attr``, ``env_method``) reach the single envs."""

    def __init__(self, venv: SwingingGateVectorEnv) -> None:
        if not isinstance(venv, SwingingGateVectorEnv):
            raise TypeError(f"SB3VecEnv needs a SwingingGateVectorEnv, got {type(venv).__name__}")
        if venv.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ValueError("SB3VecEnv needs the vector env in autoreset_mode='SameStep'")
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.render_mode = venv.render_mode
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        options = self._options[0] if self._options and self._options[0] else None
        obs, infos = self.venv.reset(seed=seeds, options=options)
        self.reset_infos = unbatch_infos(infos, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        final = infos.pop("final_obs", None)
        final_info = infos.pop("final_info", None)
        infos.pop("_final_obs", None)
        infos.pop("_final_info", None)
        per_env = unbatch_infos(infos, self.num_envs)
        last = unbatch_infos(final_info, self.num_envs) if final_info is not None else None
        for i in np.flatnonzero(dones):
            self.reset_infos[i] = per_env[i]
            per_env[i] = last[i] if last is not None else {}
            per_env[i]["terminal_observation"] = final[i]
        for i in range(self.num_envs):
            per_env[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, per_env

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        """One frame per env (SB3's ``render()`` tiles them)."""
        frames = self.venv.render()
        return list(frames) if frames is not None else [None] * self.num_envs

    def _envs(self, indices) -> list[gym.Env]:
        return [self.venv.envs[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(env, attr_name) for env in self._envs(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for env in self._envs(indices):
            setattr(env, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        return [getattr(env, method_name)(*method_args, **method_kwargs) for env in self._envs(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(self._get_indices(indices))


def make_sb3_vec_env(
    env_id: str,
    n_envs: int,
    seed: int | None = None,
    monitor_file: str | None = None,
    info_keywords: tuple[str, ...] = ("gates_passed",),
    **env_kwargs: Any,
) -> VecMonitor:
    """``gym.make_vec(env_id, n_envs)`` (the native vector env, ``SameStep``) as an SB3
    ``VecEnv`` in a ``VecMonitor`` (``monitor_file``: a CSV path, SB3's monitor format, with
    ``info_keywords`` of the last step). ``seed``: env i gets ``seed + i`` at the first reset."""
    venv = gym.make_vec(
        env_id,
        num_envs=n_envs,
        vectorization_mode="vector_entry_point",
        autoreset_mode="SameStep",
        **env_kwargs,
    )
    wrapped = SB3VecEnv(venv)
    if seed is not None:
        wrapped.seed(seed)
    return VecMonitor(wrapped, filename=monitor_file, info_keywords=info_keywords)


__all__ = ["SB3VecEnv", "make_sb3_vec_env", "unbatch_infos"]
