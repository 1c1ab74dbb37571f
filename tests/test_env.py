"""The registered environments: Gymnasium/SB3 contracts, errors, planning API, determinism."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hympc_env
from hympc_env import ConfigError, action_to_decision, decision_to_action
from hympc_env.flight_check import fly_best_passing_time
from hympc_env.mpc_problem import MPCSolution
from hympc_env.timing import WallTime

ENV_IDS = ["SwingingGate-v0", "SwingingGates-v0"]
SMALL_MLP = {"predictor_hidden": 32, "predictor_replay": 4}


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env_zero_warnings(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    assert [str(w.message) for w in caught] == []
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_check_env_zero_warnings(env_id):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_checker.check_env(env, warn=True)
    assert [str(w.message) for w in caught] == []
    env.close()


def test_module_prefixed_id_and_registration():
    assert "SwingingGate-v0" in gym.registry and "SwingingGates-v0" in gym.registry
    env = gym.make("hympc_env:SwingingGate-v0", predictor="oracle")
    assert env.spec.max_episode_steps == hympc_env.MAX_EPISODE_STEPS == 250
    assert env.unwrapped.cfg.n_gates == 1
    assert gym.make("SwingingGates-v0", predictor="oracle").unwrapped.cfg.n_gates == 3


def _rollout(env, seed, n_steps, action=(0.0, 0.0)):
    obs, _ = env.reset(seed=seed)
    trace = [obs]
    rewards = []
    for _ in range(n_steps):
        obs, reward, terminated, truncated, _ = env.step(np.asarray(action, np.float32))
        trace.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            break
    return np.array(trace), np.array(rewards)


def test_async_vector_env_with_spawn():
    envs = gym.make_vec(
        "hympc_env:SwingingGate-v0",
        num_envs=2,
        vectorization_mode="async",
        vector_kwargs={"context": "spawn"},
        predictor="oracle",
    )
    obs, _ = envs.reset(seed=[3, 4])
    assert obs.shape == (2, 20)
    for _ in range(3):
        obs, rewards, terminated, truncated, infos = envs.step(np.zeros((2, 2), np.float32))
    assert obs.shape == (2, 20) and rewards.shape == (2,)
    assert np.all(np.isfinite(obs))
    assert "mpc_ok" in infos
    assert [type(p).__name__ for p in envs.processes] == ["SpawnProcess"] * 2
    envs.close()
    # The same seeds in this process give the same observations as the spawned workers.
    local = gym.make("SwingingGate-v0", predictor="oracle")
    trace, _ = _rollout(local, 3, 3)
    np.testing.assert_allclose(trace[-1], obs[0], rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("predictor", ["mlp", "oracle", "constant_velocity"])
def test_same_seed_same_episode(predictor):
    kwargs = {"predictor": predictor, **(SMALL_MLP if predictor == "mlp" else {})}
    env_a = gym.make("SwingingGate-v0", **kwargs)
    env_b = gym.make("SwingingGate-v0", **kwargs)
    trace_a, rew_a = _rollout(env_a, 7, 12, action=(-0.5, 0.2))
    trace_b, rew_b = _rollout(env_b, 7, 12, action=(-0.5, 0.2))
    np.testing.assert_array_equal(trace_a, trace_b)
    np.testing.assert_array_equal(rew_a, rew_b)
    # Re-seeding the same env (after it learned) reproduces the episode too.
    trace_c, _ = _rollout(env_a, 7, 12, action=(-0.5, 0.2))
    np.testing.assert_array_equal(trace_a, trace_c)
    # A different seed gives a different gate.
    trace_d, _ = _rollout(env_b, 8, 1)
    assert not np.array_equal(trace_a[0], trace_d[0])


def test_mlp_predictor_keeps_learning_without_seed():
    env = gym.make("SwingingGate-v0", **SMALL_MLP)
    core = env.unwrapped
    _rollout(env, 1, 5)
    updates = core.predictors[0].updates
    assert updates > 0
    env.reset()  # no seed: keeps what it learned
    assert core.predictors[0].updates == updates
    env.reset(seed=2, options={"keep_predictor": True})
    assert core.predictors[0].updates == updates
    env.reset(seed=2)
    assert core.predictors[0].updates == 0


def test_bad_actions_and_kwargs():
    env = gym.make("SwingingGate-v0", predictor="oracle")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([np.nan, 0.0], np.float32))
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([0.0, np.inf], np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, np.float32))
    _, _, _, _, info = env.step(np.array([3.0, -2.0], np.float32))
    assert info["action_clipped"] == np.True_
    assert info["lambda"] == 1.0 and info["t_p_s"] == 0.0
    _, _, _, _, info = env.step(np.array([0.5, 0.5], np.float32))
    assert info["action_clipped"] == np.False_
    with pytest.raises(ConfigError, match="thrust_factr"):
        gym.make("SwingingGate-v0", thrust_factr=0.8)
    with pytest.raises(ConfigError, match="predictor"):
        gym.make("SwingingGate-v0", predictor="nn")
    with pytest.raises(ValueError, match="axial_distnce_m"):
        env.reset(options={"axial_distnce_m": 3.0})


def test_action_mapping_round_trip():
    for lam, t_p in [(0.0, 0.0), (1.0, 1.0), (0.25, 0.62)]:
        action = decision_to_action(lam, t_p, 1.0)
        assert action.dtype == np.float32
        back = action_to_decision(action, 1.0)
        assert back == pytest.approx((lam, t_p), abs=1e-6)
    assert action_to_decision(np.array([-1.0, 1.0]), 1.0) == (0.0, 1.0)


def test_reset_options_and_info_fields():
    env = gym.make("SwingingGate-v0", predictor="oracle")
    obs, info = env.reset(
        seed=0, options={"axial_distance_m": 3.0, "gate_theta_rad": 0.2, "gate_theta_dot_radps": 0.0}
    )
    core = env.unwrapped
    assert core._drone[0] == pytest.approx(2.0 - 3.0)
    gate = core.gate_states()[0]
    assert gate[1] == pytest.approx(2.0 * np.sin(0.2))
    np.testing.assert_allclose(obs[:10], (gate - core._drone).astype(np.float32))
    assert info["gate_index"] == 0 and np.all(np.isinf(info["gate_errors_m"]))
    _, reward, _, _, info = env.step(np.zeros(2, np.float32))
    for key in ("mpc_ok", "mpc_status", "mpc_solve_time_s", "lambda", "t_p_s", "reward_terms"):
        assert key in info
    assert isinstance(info["mpc_solve_time_s"], WallTime) and float(info["mpc_solve_time_s"]) > 0
    assert reward == pytest.approx(sum(info["reward_terms"].values()))
    assert "traversal_error_m" not in info  # only on the step a gate is crossed


def test_planning_api_does_not_advance_time():
    env = gym.make("SwingingGate-v0", predictor="oracle")
    env.reset(seed=1)
    core = env.unwrapped
    drone, gates, steps = core._drone.copy(), core.gate_states().copy(), core.steps
    grid = core.passing_time_grid(0.1)
    result = core.plan([0.0, 0.5], grid[:, None])  # broadcast: 11 x 2 candidates
    assert result.states.shape == (22, 51, 10) and result.inputs.shape == (22, 50, 4)
    assert result.reward.shape == (22,) and np.all(np.isfinite(result.reward))
    assert np.all(result.ok)
    np.testing.assert_array_equal(core._drone, drone)
    np.testing.assert_array_equal(core.gate_states(), gates)
    assert core.steps == steps
    # Predicted trajectories start at the current state and respect the input bounds.
    np.testing.assert_allclose(result.states[:, 0], np.broadcast_to(drone, (22, 10)), atol=1e-9)
    assert np.all(result.inputs[..., 0] <= core.cfg.thrust_max_mps2 + 1e-6)
    # Stepping with a planned decision applies (nearly) its first control.
    best = result.best()
    _, _, _, _, info = env.step(core.decision_to_action(result.lambdas[best], result.passing_times_s[best]))
    assert info["mpc_ok"]
    np.testing.assert_allclose(core._plan[1][0], result.inputs[best][0], atol=0.05 * 18.0)


def test_mpc_failure_falls_back_and_is_reported(monkeypatch):
    env = gym.make("SwingingGate-v0", predictor="oracle")
    env.reset(seed=0)
    core = env.unwrapped
    env.step(np.zeros(2, np.float32))  # one good plan to fall back on
    planned = core._plan[1].copy()

    def failing_solve(batch, guesses, pools):
        return [
            MPCSolution(
                *(a * np.nan for a in core.mpc.initial_guess(batch.x0[i])), False, "forced failure", 0.001, 0
            )
            for i in range(batch.size)
        ]

    monkeypatch.setattr(core.mpc, "_solve_problems", failing_solve)
    _, _, terminated, _, info = env.step(np.zeros(2, np.float32))
    assert info["mpc_ok"] == np.False_ and info["mpc_failures"] == 1
    assert np.all(np.isfinite(core._drone))
    np.testing.assert_allclose(core._plan[1][0], planned[1])  # the shifted previous plan
    assert not terminated


def test_standard_cost_mode_runs():
    env = gym.make("SwingingGate-v0", predictor="oracle", cost_mode="standard")
    trace, _ = _rollout(env, 0, 5)
    assert np.all(np.isfinite(trace))


def test_flight_sanity_one_episode_oracle():
    env = gym.make("SwingingGate-v0", predictor="oracle")
    result = fly_best_passing_time(env, seed=0, grid_step_s=0.1)
    assert result.success, result
    assert result.gate_errors_m[0] < 0.4
    assert 0.8 < result.gate_times_s[0] < 2.5
    assert result.mpc_failures == 0


def test_multigate_scores_every_gate():
    env = gym.make("SwingingGates-v0", predictor="oracle")
    result = fly_best_passing_time(env, seed=0, grid_step_s=0.25)
    assert result.gate_errors_m.shape == (3,)
    assert np.all(np.isfinite(result.gate_errors_m)), result  # every gate plane was crossed
    assert np.all(np.diff(result.gate_times_s) > 0)


def test_predictor_save_and_load(tmp_path):
    env = gym.make("SwingingGate-v0", **SMALL_MLP)
    _rollout(env, 0, 10)
    core = env.unwrapped
    path = tmp_path / "gate_predictor.pt"
    core.save_predictor(str(path))
    clone = gym.make("SwingingGate-v0", predictor_path=str(path), **SMALL_MLP).unwrapped
    clone.reset(seed=5)
    core.reset(seed=5, options={"keep_predictor": True})
    np.testing.assert_allclose(clone.gate_prediction(), core.gate_prediction(), atol=1e-12)
    with pytest.raises(FileNotFoundError, match="missing.pt"):
        gym.make("SwingingGate-v0", predictor_path=str(tmp_path / "missing.pt"))
    with pytest.raises(ValueError, match="oracle"):
        gym.make("SwingingGate-v0", predictor="oracle").unwrapped.save_predictor(str(path))


def test_thrust_factor_limits_simulated_thrust():
    env = gym.make("SwingingGate-v0", predictor="oracle", thrust_factor=0.6)
    core = env.unwrapped
    assert core.sim.u_high[0] == pytest.approx(12.0)
    assert core.mpc.u_high[0] == pytest.approx(20.0)  # the MPC still plans with full thrust
