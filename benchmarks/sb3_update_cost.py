"""What SB3's PPO and SAC cost by themselves per env step, with the settings of the 1M-step run of
docs/PERFORMANCE.md (64 envs x 128 steps per rollout, 10 epochs, a 64 x 64 MLP, one torch
thread) and minibatches of 64 (the shipped hyperparameters) and 512, on a trivial vector env of
the same spaces (20-d observation, 2-d action) that costs nothing: the part of a training
run's wall time that no env speed-up removes. SAC: the leaderboard's settings (64 envs, 16
gradient steps per vector step) against SB3's default of 1, which set SAC's budget of a PPO
run's wall time (hympc_train/hyperparams/sac.yml). ::

    python benchmarks/sb3_update_cost.py      # 1 min
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.vec_env import VecEnv


class Trivial(VecEnv):
    """Random observations, 61-step episodes, no dynamics."""

    def __init__(self, n: int) -> None:
        obs = gym.spaces.Box(-np.inf, np.inf, (20,), np.float32)
        super().__init__(n, obs, gym.spaces.Box(-1, 1, (2,), np.float32))
        self.rng = np.random.default_rng(0)
        self.t = np.zeros(n, int)
        self.actions = np.zeros((n, 2), np.float32)

    def _obs(self) -> np.ndarray:
        return self.rng.normal(size=(self.num_envs, 20)).astype(np.float32)

    def reset(self) -> np.ndarray:
        self.t[:] = 0
        return self._obs()

    def step_async(self, actions: np.ndarray) -> None:
        self.actions = actions

    def step_wait(self):
        self.t += 1
        done = self.t >= 61
        self.t[done] = 0
        return self._obs(), -np.abs(self.actions).sum(1), done, [{} for _ in range(self.num_envs)]

    def close(self) -> None:
        pass

    def get_attr(self, name, indices=None):
        return [None] * self.num_envs

    def set_attr(self, name, value, indices=None) -> None:
        pass

    def env_method(self, name, *args, indices=None, **kwargs):
        return [None] * self.num_envs

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * self.num_envs


def main() -> None:
    torch.set_num_threads(1)
    steps = 8192 * 4
    for batch in (64, 512):
        model = PPO(
            "MlpPolicy", Trivial(64), n_steps=128, batch_size=batch, learning_rate=3e-4, gamma=0.99,
            policy_kwargs={"net_arch": [64, 64]}, seed=0, device="cpu",
        )  # fmt: skip
        start = time.perf_counter()
        model.learn(steps)
        per_step = (time.perf_counter() - start) / steps
        print(
            f"PPO, minibatches of {batch}: {per_step * 1e6:.0f} us of SB3's own work per env step "
            f"({per_step * 1e6:.0f} s per 1M steps)"
        )
        if batch == 64:
            ppo = per_step
    # SAC as the leaderboard trains it (hympc_train/hyperparams/sac.yml: 64 envs, 16 gradient
    # steps of 256 samples per vector step), and with SB3's default of 1
    for gradient_steps in (16, 1):
        model = SAC(
            "MlpPolicy", Trivial(64), learning_starts=1000, buffer_size=100_000, learning_rate=3e-4,
            gamma=0.99, gradient_steps=gradient_steps, policy_kwargs={"net_arch": [64, 64]}, seed=0,
            device="cpu",
        )  # fmt: skip
        model.learn(2048)  # past learning_starts
        sac_steps = 64 * 100
        start = time.perf_counter()
        model.learn(sac_steps, reset_num_timesteps=False)
        per_step = (time.perf_counter() - start) / sac_steps
        print(
            f"SAC, {gradient_steps} gradient steps per vector step of 64: {per_step * 1e6:.0f} us of SB3's "
            f"own work per env step, {per_step / ppo:.1f}x PPO's (minibatches of 64) in this run"
        )


if __name__ == "__main__":
    main()
