"""The planner and the privileged decider (SPEC section 11): the same candidates of the env's own
MPC, scored on the env's prediction (planner) or on the gate's true future (decider)."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest

import hympc_env  # noqa: F401
from hympc_env.predictors import OraclePredictor
from hympc_env.rewards import trajectory_reward
from hympc_train.policies import PolicySpec, make_policy, policy_env_overrides
from hympc_train.rollout import run_episode

GRID_S = 0.1  # a coarse t_p grid keeps the tests short; the policies take any grid
SMALL = {"predictor_hidden": 32, "predictor_replay": 4, "mpc_threads": 1}


def _policies():
    return [make_policy(PolicySpec(name, tp_grid_step_s=GRID_S)) for name in ("planner", "decider")]


def test_neither_reference_changes_the_env_it_is_given():
    # what is below the decision layer is the env's: its predictor, noise, wind and model
    assert policy_env_overrides("planner") == policy_env_overrides("decider") == {}


def _mid_flight(env_id: str, steps: int, **kwargs):
    env = gym.make(env_id, **{**SMALL, **kwargs})
    env.reset(seed=3)
    for _ in range(steps):
        env.step(np.array([0.0, 0.2], dtype=np.float32))
    return env.unwrapped


def test_the_true_future_is_the_oracles_roll_out_from_the_true_state():
    core = _mid_flight("SwingingGateUnknown-v0", 5)
    future = core.true_gate_future()
    gate = core.gates[0]
    oracle = OraclePredictor(gate.model, core.cfg.dt_s, core.cfg.sim_substeps)
    oracle.reset(core.gate_states()[0], gate.state)
    np.testing.assert_array_equal(future, oracle.predict(core.n_predict))
    np.testing.assert_array_equal(future[0], core.gate_states()[0])  # the truth, not the noisy view
    assert not np.array_equal(future[0], core.observed_gate_states()[0])
    # the true future one step later is the same trajectory, moved on by one step
    core.step(np.array([0.0, 0.2], dtype=np.float32))
    np.testing.assert_allclose(core.true_gate_future()[:-1], future[1:], atol=1e-9)


def test_the_decider_differs_from_the_planner_only_in_the_gate_trajectory_it_scores_on():
    """A cold, noisy predictor: the two plan the same candidates and score them differently."""
    core = _mid_flight("SwingingGateUnknown-v0", 8)
    # planning remembers its solutions as warm starts, so each call plans from a copy of this state
    twins = [copy.deepcopy(core) for _ in range(4)]
    grid = core.passing_time_grid(GRID_S)
    own = twins[0].plan(0.0, grid)
    truth = core.true_gate_future()
    judged = twins[1].plan(0.0, grid, score_on=truth)
    for field in ("lambdas", "passing_times_s", "states", "inputs", "ok"):  # the same candidates
        np.testing.assert_array_equal(getattr(own, field), getattr(judged, field), err_msg=field)
    horizon = core.cfg.horizon_steps
    np.testing.assert_array_equal(own.gate_prediction, core.gate_prediction()[: horizon + 1])
    np.testing.assert_array_equal(judged.gate_prediction, truth[: horizon + 1])
    # scored with the one reward function, on the true trajectory
    normals = core.gates[0].model.normals(truth[: horizon + 1])
    expected = trajectory_reward(
        judged.states, truth[: horizon + 1], grid, core.cfg.dt_s, core.reward_params, normals=normals
    )[0]
    np.testing.assert_array_equal(judged.reward, expected)
    assert not np.array_equal(own.reward, judged.reward)  # the cold predictor is not the truth
    planner, decider = _policies()
    for policy, plan, twin in ((planner, own, twins[2]), (decider, judged, twins[3])):
        lam, t_p, info = policy.decide(twin, None)
        assert (lam, t_p) == (0.0, float(plan.passing_times_s[plan.best()]))
        assert info["reward"] == float(plan.reward[plan.best()])


def test_with_the_oracle_predictor_planner_and_decider_choose_the_same_decisions():
    kwargs = {**SMALL, "predictor": "oracle"}
    env = gym.make("SwingingGateAgile-v1", **kwargs)
    core = env.unwrapped
    env.reset(seed=11)
    np.testing.assert_array_equal(core.true_gate_future(), core.gate_prediction())
    traces = []
    for policy in _policies():
        result = run_episode(env, policy, 0, 11, record_trace=True)
        traces.append(result)
    a, b = traces
    np.testing.assert_array_equal(a.trace["t_p"], b.trace["t_p"])
    np.testing.assert_array_equal(a.trace["drone"], b.trace["drone"])
    assert a.gate_errors_m == b.gate_errors_m


def test_score_on_must_be_a_gate_trajectory():
    core = _mid_flight("SwingingGate-v0", 1)
    with pytest.raises(ValueError, match="score_on"):
        core.plan(0.0, 0.5, score_on=np.zeros((3, 10)))
    with pytest.raises(RuntimeError, match="reset"):
        gym.make("SwingingGate-v0", **SMALL).unwrapped.true_gate_future()
