"""Every RL library drives the env: its own grad mode, fork, TypeError for unknown keywords,
typed infos, and the real clients (torchrl, skrl, tianshou) where they are installed
(``pip install -e ".[rl]"``; each test is skipped without its library)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest
import torch

import hympc_env  # noqa: F401  (registers the ids)
from hympc_env import ConfigError

ENV_ID = "SwingingGate-v1"


# --- the env's own grad mode ------------------------------------------------------------------------
@pytest.mark.parametrize("mode", [torch.no_grad, torch.inference_mode])
def test_single_and_vector_envs_step_under_a_callers_grad_mode(mode):
    with mode():
        env = gym.make(ENV_ID)  # the mlp predictor, learning at every step
        env.reset(seed=0)
        predictor = env.unwrapped.predictors[0]
        updates = predictor.updates
        for _ in range(3):
            env.step(np.zeros(2, np.float32))
        assert predictor.updates > updates
        envs = gym.make_vec(ENV_ID, 3)
        envs.reset(seed=0)
        learned = envs.shared[0].predictor.updates
        for _ in range(3):
            envs.step(np.zeros((3, 2), np.float32))
        assert envs.shared[0].predictor.updates > learned
        # the caller's modes are as they were
        assert not torch.is_grad_enabled()
        assert torch.is_inference_mode_enabled() == (mode is torch.inference_mode)
    assert torch.is_grad_enabled() and not torch.is_inference_mode_enabled()


def test_a_copy_made_under_inference_mode_still_learns():
    import copy

    env = gym.make(ENV_ID)
    env.reset(seed=0)
    with torch.inference_mode():
        twin = copy.deepcopy(env)
    twin.step(np.zeros(2, np.float32))
    assert not any(p.is_inference() for p in twin.unwrapped.predictors[0].net.parameters())


# --- fork -------------------------------------------------------------------------------------------
_ASYNC = """
import sys
import gymnasium as gym
import numpy as np
import hympc_env

if __name__ == "__main__":
    env = gym.make("{env_id}")  # the parent builds and steps an env (torch and numba start here)
    env.reset(seed=0)
    env.step(np.zeros(2, np.float32))
    envs = gym.make_vec(
        "hympc_env:{env_id}", 2, vectorization_mode="async", vector_kwargs={{"context": "{method}"}}
    )
    envs.reset(seed=0)
    for _ in range(3):
        envs.step(np.zeros((2, 2), np.float32))
    envs.close()
    print("stepped")
"""


@pytest.mark.parametrize("method", ["fork", "forkserver", "spawn"])
def test_async_vector_env_comes_up_with_every_start_method(method, tmp_path):
    script = tmp_path / "async_env.py"
    script.write_text(textwrap.dedent(_ASYNC.format(env_id=ENV_ID, method=method)))
    out = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=240, check=False
    )
    assert out.returncode == 0 and "stepped" in out.stdout, out.stderr[-3000:]


# --- keywords and infos -----------------------------------------------------------------------------
def test_an_unknown_keyword_is_a_type_error_in_pythons_words():
    with pytest.raises(TypeError, match="unexpected keyword argument 'frameskip'") as caught:
        gym.make(ENV_ID, frameskip=4)
    assert isinstance(caught.value, ConfigError)
    assert len(str(caught.value).splitlines()) == 1 and "thrust_factor" in str(caught.value)
    with pytest.raises(TypeError, match="did you mean 'thrust_factor'"):
        gym.make(ENV_ID, thrust_factr=0.9)


def _has_dtype(value) -> bool:
    if isinstance(value, dict):
        return all(_has_dtype(v) for v in value.values())
    return isinstance(value, np.generic | np.ndarray)


def test_single_env_infos_are_numpy_scalars_and_arrays():
    env = gym.make(ENV_ID)
    _, info = env.reset(seed=0)
    infos = [info]
    for _ in range(250):
        _, _, terminated, truncated, info = env.step(np.array([-1.0, 0.2], np.float32))
        infos.append(info)
        if terminated or truncated:
            break
    assert any("traversal_error_m" in i for i in infos)  # a crossing's keys are among them
    for info in infos:
        bad = [k for k, v in info.items() if not _has_dtype(v)]
        assert not bad, bad


def test_vector_env_infos_are_numeric_and_boolean_arrays():
    envs = gym.make_vec(ENV_ID, 3, autoreset_mode="SameStep")
    _, info = envs.reset(seed=0)
    seen_final = False
    for _ in range(250):
        _, _, terminated, truncated, info = envs.step(np.tile([-1.0, 0.2], (3, 1)).astype(np.float32))
        for key, value in info.items():
            if key == "final_info":
                seen_final = True
                assert all(v.dtype != object for v in value.values())
            elif key != "final_obs":
                assert isinstance(value, np.ndarray) and value.dtype.kind in "biuf", key
        if seen_final:
            break
    assert seen_final and "reward_terms/pass" in info["final_info"] and "mpc_status" not in info
    nested = gym.make_vec(ENV_ID, 2, flat_infos=False)
    nested.reset(seed=0)
    info = nested.step(np.zeros((2, 2), np.float32))[-1]
    assert isinstance(info["reward_terms"], dict) and info["mpc_status"].dtype == object


# --- the clients ------------------------------------------------------------------------------------
def test_torchrl_gym_env_and_wrapper_of_the_vector_env():
    pytest.importorskip("torchrl")
    from torchrl.collectors import Collector
    from torchrl.envs import GymEnv, GymWrapper
    from torchrl.envs.gym_like import default_info_dict_reader
    from torchrl.envs.utils import check_env_specs

    env = GymEnv(ENV_ID)  # passes frameskip, and drops it on the TypeError
    check_env_specs(env)
    frames = sum(batch.numel() for batch in Collector(env, None, frames_per_batch=100, total_frames=200))
    assert frames == 200
    env.set_info_dict_reader(default_info_dict_reader(["is_success", "gates_passed"]))
    assert env.rollout(5)["next", "is_success"].dtype == torch.bool

    vector = GymWrapper(gym.make_vec(ENV_ID, 4, autoreset_mode="SameStep"))
    check_env_specs(vector)
    rollout = vector.rollout(5)
    assert (
        rollout["next", "is_success"].shape[:2] == (4, 5)
        and rollout["next", "is_success"].dtype == torch.bool
    )
    frames = sum(batch.numel() for batch in Collector(vector, None, frames_per_batch=100, total_frames=300))
    assert frames == 300


def test_skrl_ppo_trains_on_the_single_and_the_vector_env():
    pytest.importorskip("skrl")
    from skrl.agents.torch.ppo import PPO, PPO_CFG
    from skrl.envs.wrappers.torch import wrap_env
    from skrl.memories.torch import RandomMemory
    from skrl.models.torch import DeterministicMixin, GaussianMixin, Model
    from skrl.trainers.torch import SequentialTrainer
    from torch import nn

    class Policy(GaussianMixin, Model):
        def __init__(self, observation_space, action_space, device):
            Model.__init__(
                self, observation_space=observation_space, action_space=action_space, device=device
            )
            GaussianMixin.__init__(self, clip_actions=True)
            self.net = nn.Sequential(nn.Linear(self.num_observations, 16), nn.Tanh(), nn.Linear(16, 2))
            self.log_std = nn.Parameter(torch.zeros(self.num_actions))

        def compute(self, inputs, role=""):
            return self.net(inputs["observations"]), {"log_std": self.log_std}

    class Value(DeterministicMixin, Model):
        def __init__(self, observation_space, action_space, device):
            Model.__init__(
                self, observation_space=observation_space, action_space=action_space, device=device
            )
            DeterministicMixin.__init__(self)
            self.net = nn.Sequential(nn.Linear(self.num_observations, 16), nn.Tanh(), nn.Linear(16, 1))

        def compute(self, inputs, role=""):
            return self.net(inputs["observations"]), {}

    for raw in (gym.make(ENV_ID), gym.make_vec(ENV_ID, 4)):
        env = wrap_env(raw)
        spaces = (env.observation_space, env.action_space, env.device)
        agent = PPO(
            models={"policy": Policy(*spaces), "value": Value(*spaces)},
            memory=RandomMemory(memory_size=16, num_envs=env.num_envs, device=env.device),
            observation_space=env.observation_space,
            action_space=env.action_space,
            device=env.device,
            cfg=PPO_CFG(rollouts=16, learning_epochs=1, mini_batches=1),
        )
        before = [p.detach().clone() for p in agent.models["policy"].parameters()]
        cfg = {
            "timesteps": 40,
            "headless": True,
            "disable_progressbar": True,
            "close_environment_at_exit": False,
        }
        SequentialTrainer(env=env, agents=agent, cfg=cfg).train()
        env.close()
        after = list(agent.models["policy"].parameters())
        assert any(not torch.equal(a, b) for a, b in zip(after, before, strict=True))  # PPO updated


@pytest.mark.parametrize("kind", ["dummy", "subproc"])
def test_tianshou_collector(kind):
    pytest.importorskip("tianshou")
    from tianshou.algorithm.algorithm_base import RandomActionPolicy
    from tianshou.data import Collector, VectorReplayBuffer
    from tianshou.env import DummyVectorEnv, SubprocVectorEnv

    vector = DummyVectorEnv if kind == "dummy" else SubprocVectorEnv
    envs = vector([lambda: gym.make(f"hympc_env:{ENV_ID}") for _ in range(2)])
    collector = Collector(RandomActionPolicy(envs.action_space[0]), envs, VectorReplayBuffer(400, 2))
    collector.reset()
    stats = collector.collect(n_step=200)
    assert stats.n_collected_steps == 200
    assert collector.buffer.info.is_success.dtype == bool
    envs.close()
