"""The native vector env (SwingingGateVectorEnv): equality with the single env, Gymnasium's
vector-env contract (spaces, dtypes, autoreset, seeding, truncation), errors, the shared
mlp predictor. Gymnasium has no checker for vector envs, so these tests are it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import hympc_env
from hympc_env.envs.vector import SwingingGatesVectorEnv, SwingingGateVectorEnv
from hympc_env.predictors import SharedMLP

SMALL_MLP = {"predictor_hidden": 32, "predictor_replay": 4}


def _actions(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(-1, 1, (n, 2)).astype(np.float32)


@pytest.mark.parametrize(
    "env_id", ["SwingingGate-v0", "SwingingGates-v0", *[lv.env_id for lv in hympc_env.LEVELS[1:]]]
)
def test_every_id_makes_the_native_vector_env(env_id):
    envs = gym.make_vec(env_id, num_envs=2, predictor="oracle")
    expected = SwingingGatesVectorEnv if env_id == "SwingingGates-v0" else SwingingGateVectorEnv
    assert type(envs) is expected
    assert envs.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert envs.max_episode_steps == gym.spec(env_id).max_episode_steps
    single = gym.make(env_id, predictor="oracle").unwrapped
    assert envs.cfg == single.cfg  # the level's preset reaches every env
    assert envs.single_observation_space == single.observation_space
    assert envs.single_action_space == single.action_space
    envs.close()


@pytest.mark.parametrize("predictor", ["oracle", "constant_velocity"])
def test_env_i_reproduces_the_single_env_with_its_seed_across_autoresets(predictor):
    """N = 4: env i equals a single env reset with seed + i, step for step, over at least two
    episodes each (the NextStep autoreset resets with no seed, as the single env continued by
    reset() does). The constant-velocity predictions are made for all envs at once."""
    n, seed = 4, 20
    envs = gym.make_vec("SwingingGate-v0", num_envs=n, predictor=predictor)
    singles = [gym.make("SwingingGate-v0", predictor=predictor) for _ in range(n)]
    obs, _ = envs.reset(seed=seed)
    for i, single in enumerate(singles):
        np.testing.assert_array_equal(single.reset(seed=seed + i)[0], obs[i])
    rng = np.random.default_rng(0)
    ended = np.zeros(n, dtype=bool)
    episodes = np.zeros(n, dtype=int)
    steps = 0
    while episodes.min() < 2:
        actions = _actions(rng, n)
        obs, rewards, terminated, truncated, _ = envs.step(actions)
        for i, single in enumerate(singles):
            if ended[i]:
                expected = (single.reset()[0], 0.0, False, False)
                episodes[i] += 1
            else:
                expected = single.step(actions[i])[:4]
            np.testing.assert_array_equal(obs[i], expected[0], err_msg=f"env {i}, step {steps}")
            assert (rewards[i], terminated[i], truncated[i]) == expected[1:], f"env {i}, step {steps}"
        ended = terminated | truncated
        steps += 1
        assert steps < 1000
    envs.close()


def test_spaces_dtypes_and_infos_as_arrays():
    n = 3
    envs = gym.make_vec("SwingingGate-v0", num_envs=n, predictor="oracle")
    obs, info = envs.reset(seed=0)
    assert obs.shape == (n, 20) and obs.dtype == np.float32 and envs.observation_space.contains(obs)
    assert envs.action_space.shape == (n, 2)
    assert info["time_s"].shape == (n,) and info["_time_s"].all()
    envs.action_space.seed(0)
    obs, rewards, terminated, truncated, info = envs.step(envs.action_space.sample())
    assert obs.dtype == np.float32 and envs.observation_space.contains(obs)
    assert rewards.shape == (n,) and rewards.dtype == np.float64
    assert terminated.dtype == bool and truncated.dtype == bool and terminated.shape == (n,)
    for key in ("lambda", "t_p_s", "mpc_ok", "mpc_iterations", "crossed_gate", "gates_passed"):
        assert info[key].shape == (n,) and info[f"_{key}"].all(), key
    assert info["gate_errors_m"].shape == (n, 1)  # per env, per gate
    assert info["reward_terms/time"].shape == (n,) and info["_reward_terms/time"].all()
    assert all(v.dtype != object for k, v in info.items() if k != "final_obs")  # flat: numbers only
    np.testing.assert_allclose(rewards, -0.01)  # nothing crossed on the first step
    envs.close()


def _fly_until_an_end(envs, rng):
    for _ in range(400):
        obs, rewards, terminated, truncated, info = envs.step(_actions(rng, envs.num_envs))
        if (terminated | truncated).any():
            return obs, rewards, terminated, truncated, info
    raise AssertionError("no episode ended in 400 steps")


def test_next_step_autoreset_resets_on_the_following_step():
    envs = gym.make_vec("SwingingGate-v0", num_envs=2, predictor="oracle")
    envs.reset(seed=1)
    rng = np.random.default_rng(1)
    _, _, terminated, truncated, _ = _fly_until_an_end(envs, rng)
    done = np.flatnonzero(terminated | truncated)
    obs, rewards, terminated, truncated, info = envs.step(_actions(rng, 2))
    for i in done:
        assert rewards[i] == 0.0 and not terminated[i] and not truncated[i]
        assert info["time_s"][i] == 0.0
        np.testing.assert_array_equal(obs[i, 10:13], np.asarray(envs.cfg.drone_start_m, np.float32))
    envs.close()


def test_same_step_autoreset_returns_the_final_observation_in_info():
    envs = gym.make_vec("SwingingGate-v0", num_envs=2, predictor="oracle", autoreset_mode="SameStep")
    assert envs.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    envs.reset(seed=1)
    rng = np.random.default_rng(1)
    obs, _, terminated, truncated, info = _fly_until_an_end(envs, rng)
    for i in np.flatnonzero(terminated | truncated):
        assert info["_final_obs"][i] and info["final_obs"][i].shape == (20,)
        assert not np.array_equal(info["final_obs"][i], obs[i])
        assert info["time_s"][i] == 0.0  # the reset's info; the last step's is final_info
        assert info["final_info"]["time_s"][i] > 0.0
    envs.close()


def test_time_limit_truncates():
    envs = gym.make_vec("SwingingGate-v0", num_envs=2, predictor="oracle", max_episode_steps=3)
    envs.reset(seed=0)
    for _ in range(3):
        _, _, terminated, truncated, _ = envs.step(np.zeros((2, 2), np.float32))
    assert truncated.all() and not terminated.any()
    envs.close()


def _trajectory(envs, seed: int, steps: int) -> list[np.ndarray]:
    obs, _ = envs.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    for _ in range(steps):
        obs, rewards, *_ = envs.step(_actions(rng, envs.num_envs))
        out += [obs, rewards]
    return out


def test_same_seed_same_episodes_with_the_shared_mlp_predictor():
    envs = gym.make_vec("SwingingGate-v0", num_envs=3, **SMALL_MLP)
    assert len(envs.shared) == 1 and isinstance(envs.shared[0], SharedMLP)
    first = _trajectory(envs, 5, 8)
    second = _trajectory(envs, 5, 8)  # reset(seed) returns the shared predictor to its start
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a, b)
    other = gym.make_vec("SwingingGate-v0", num_envs=3, **SMALL_MLP)
    for a, b in zip(first, _trajectory(other, 5, 8), strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(first[-2], _trajectory(other, 6, 8)[-2])
    envs.close()
    other.close()


def test_the_shared_predictor_learns_the_envs_newest_transitions_in_one_step():
    n = 4
    envs = gym.make_vec("SwingingGate-v0", num_envs=n, **SMALL_MLP)
    learner = envs.shared[0].predictor
    envs.reset(seed=0)
    envs.step(np.zeros((n, 2), np.float32))  # first observation: no transition yet
    memory, updates = len(learner._memory), learner.updates
    envs.step(np.zeros((n, 2), np.float32))
    assert len(learner._memory) == memory + n  # one transition per env
    assert learner.updates == updates + envs.cfg.predictor_updates_per_step  # one batched step
    envs.close()


def test_cold_predictor_levels_keep_one_predictor_per_env():
    envs = gym.make_vec("SwingingGateUnknown-v0", num_envs=2, **SMALL_MLP)
    assert envs.shared == []
    assert envs.envs[0].predictors[0] is not envs.envs[1].predictors[0]
    envs.close()


def test_bad_actions_and_arguments_raise_clear_errors():
    envs = gym.make_vec("SwingingGate-v0", num_envs=2, predictor="oracle")
    with pytest.raises(RuntimeError, match="reset"):
        envs.step(np.zeros((2, 2)))
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"env\(s\) \[1\]"):
        envs.step(np.array([[0.0, 0.0], [np.nan, 0.0]]))
    with pytest.raises(ValueError, match="shape"):
        envs.step(np.zeros(2))
    with pytest.raises(ValueError, match="seeds"):
        envs.reset(seed=[1, 2, 3])
    envs.close()
    with pytest.raises(ValueError, match="autoreset_mode"):
        SwingingGateVectorEnv(num_envs=2, autoreset_mode="Sometimes")
    with pytest.raises(ValueError, match="num_envs"):
        SwingingGateVectorEnv(num_envs=0)
    with pytest.raises(hympc_env.ConfigError, match="thrust_factr"):
        gym.make_vec("SwingingGate-v0", num_envs=2, thrust_factr=0.8)


def test_render_draws_every_env():
    envs = gym.make_vec("SwingingGate-v0", num_envs=2, predictor="oracle", render_mode="rgb_array")
    envs.reset(seed=0)
    envs.step(np.zeros((2, 2), np.float32))
    frames = envs.render()
    assert len(frames) == 2
    for frame in frames:
        assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    envs.close()


def test_three_gates_vector_env_equals_its_single_env():
    envs = gym.make_vec("SwingingGates-v0", num_envs=2, predictor="oracle")
    single = gym.make("SwingingGates-v0", predictor="oracle")
    obs, _ = envs.reset(seed=3)
    np.testing.assert_array_equal(single.reset(seed=4)[0], obs[1])
    rng = np.random.default_rng(3)
    for _ in range(15):
        actions = _actions(rng, 2)
        obs, rewards, terminated, *_ = envs.step(actions)
        expected = single.step(actions[1])
        np.testing.assert_array_equal(obs[1], expected[0])
        assert rewards[1] == expected[1]
        if terminated[1]:
            break
    envs.close()


@pytest.mark.parametrize("env_id", ["SwingingGateWindy-v0", "SwingingGateCourse-v0"])
def test_levels_vector_env_equals_the_single_env(env_id):
    """Wind, thrust factor, sensing noise, a course's layout: drawn per env from its seed,
    the drones simulated at once (QuadrotorSimulator.step_many) as one by one."""
    n, seed = 2, 7
    envs = gym.make_vec(env_id, num_envs=n, predictor="oracle")
    singles = [gym.make(env_id, predictor="oracle") for _ in range(n)]
    obs, _ = envs.reset(seed=seed)
    for i, single in enumerate(singles):
        np.testing.assert_array_equal(single.reset(seed=seed + i)[0], obs[i])
    rng = np.random.default_rng(seed)
    ended = np.zeros(n, dtype=bool)
    for step in range(40):
        actions = _actions(rng, n)
        obs, rewards, terminated, truncated, _ = envs.step(actions)
        for i, single in enumerate(singles):
            expected = (single.reset()[0], 0.0, False, False) if ended[i] else single.step(actions[i])[:4]
            np.testing.assert_array_equal(obs[i], expected[0], err_msg=f"env {i}, step {step}")
            assert (rewards[i], terminated[i], truncated[i]) == expected[1:]
        ended = terminated | truncated
    envs.close()


def test_casadi_vector_env_equals_its_single_env():
    """The CasADi solver solves the problems in turn; each keeps its own warm start."""
    envs = gym.make_vec("SwingingGate-v0", num_envs=2, predictor="oracle", mpc_solver="fatrop")
    single = gym.make("SwingingGate-v0", predictor="oracle", mpc_solver="fatrop")
    obs, _ = envs.reset(seed=2)
    np.testing.assert_array_equal(single.reset(seed=3)[0], obs[1])
    rng = np.random.default_rng(2)
    for _ in range(4):
        actions = _actions(rng, 2)
        obs, rewards, *_ = envs.step(actions)
        expected = single.step(actions[1])
        np.testing.assert_array_equal(obs[1], expected[0])
        assert rewards[1] == expected[1]
    envs.close()


def test_step_envs_steps_only_the_given_envs_and_needs_their_reset():
    envs = gym.make_vec("SwingingGate-v0", num_envs=3, predictor="oracle", max_episode_steps=2)
    with pytest.raises(RuntimeError, match="never reset"):
        envs.step_envs([0], np.zeros((1, 2)))
    envs.reset_env(0, seed=4)
    envs.reset_env(2, seed=6)
    (first,) = envs.step_envs([2], np.zeros((1, 2)))
    assert envs.envs[0].steps == 0 and envs.envs[2].steps == 1
    single = gym.make("SwingingGate-v0", predictor="oracle")
    single.reset(seed=6)
    np.testing.assert_array_equal(first[0], single.step(np.zeros(2))[0])
    (second,) = envs.step_envs([2], np.zeros((1, 2)))
    assert second[3]  # truncated at max_episode_steps
    with pytest.raises(RuntimeError, match="reset_env"):
        envs.step_envs([2], np.zeros((1, 2)))
    envs.close()


def _assert_same_infos(mine, theirs, path=""):
    assert list(mine) == list(theirs), path
    for key, value in theirs.items():
        if isinstance(value, dict):
            _assert_same_infos(mine[key], value, f"{path}{key}.")
            continue
        assert type(mine[key]) is type(value), f"{path}{key}"
        if value.dtype == object and mine[key].dtype != object:  # numpy scalars: typed, not objects
            assert all(v is None or isinstance(v, np.generic) for v in value), f"{path}{key}"
            value = np.array([0 if v is None else v for v in value], dtype=mine[key].dtype)
        assert mine[key].dtype == value.dtype and mine[key].shape == value.shape, f"{path}{key}"
        if value.dtype == object:
            for a, b in zip(mine[key], value, strict=True):
                assert type(a) is type(b) and (
                    np.array_equal(a, b) if isinstance(b, np.ndarray) else (a == b or (a != a and b != b))
                ), f"{path}{key}"
        else:
            np.testing.assert_array_equal(mine[key], value, err_msg=f"{path}{key}")


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_infos_are_gymnasiums_add_info_arrays(mode, monkeypatch):
    """merge_infos builds what Gymnasium's _add_info builds, env by env and key by key, on steps
    with crossings, ends and autoresets (final_obs / final_info in the same-step mode)."""
    from hympc_env.envs import infos as infos_module

    merged: list = []

    def both(num_envs, items):
        mine = infos_module.merge_infos(num_envs, items)
        theirs: dict = {}
        for index, info in items:
            theirs = envs.unwrapped._add_info(theirs, info, index)
        merged.append(bool(items))
        _assert_same_infos(mine, theirs)
        return mine

    monkeypatch.setattr("hympc_env.envs.vector.merge_infos", both)
    envs = gym.make_vec(
        "SwingingGate-v0", num_envs=3, predictor="oracle", autoreset_mode=mode, flat_infos=False
    )
    envs.reset(seed=5)
    rng = np.random.default_rng(5)
    ended = 0
    for _ in range(200):
        _, _, terminated, truncated, info = envs.step(_actions(rng, 3))
        ended += int((terminated | truncated).sum())
        if ended >= 2 and "traversal_error_m" in info:
            break
    assert ended >= 2 and len(merged) > 50
    envs.close()
