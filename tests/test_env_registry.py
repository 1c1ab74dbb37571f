"""The env's registries of gate predictors and MPC solvers, and a predictor added in this one file."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import hympc_env  # noqa: F401
from hympc_env.config import ConfigError, make_config
from hympc_env.flight_check import PREDICTORS as CHECK_PREDICTORS
from hympc_env.flight_check import SOLVERS as CHECK_SOLVERS
from hympc_env.registry import PREDICTORS, SOLVERS, PredictorEntry, learns
from hympc_train.config import load_config


class StillPredictor:
    """The gate stays where it was last seen (not told the gate's model)."""

    knows_truth = False

    def __init__(self, cfg, model, index) -> None:
        self.index = index
        self.current: np.ndarray | None = None
        self.seen = 0

    def reset(self, gate_state, model_state=None) -> None:
        self.current = np.array(gate_state, dtype=np.float64)
        self.seen = 1

    def observe(self, gate_state, model_state=None) -> None:
        self.current = np.array(gate_state, dtype=np.float64)
        self.seen += 1

    def predict(self, n_steps: int) -> np.ndarray:
        out = np.repeat(self.current[None, :], n_steps + 1, axis=0)
        out[:, 3:6] = 0.0  # at rest
        return out


@pytest.fixture
def still():
    PREDICTORS.add(PredictorEntry("still", "the gate stays where it was last seen", StillPredictor))
    yield
    PREDICTORS.remove("still")


def test_every_entry_resolves_and_the_choices_come_from_the_registries():
    assert PREDICTORS.names() == ("mlp", "oracle", "constant_velocity")
    assert SOLVERS.names() == ("ilqr", "fatrop", "ipopt")
    assert PREDICTORS.names(learns=True) == ("mlp",) and learns("mlp") and not learns("oracle")
    cfg = make_config()
    for entry in PREDICTORS:
        assert callable(entry.load())
    assert SOLVERS.get("ilqr").load().__name__ == "ILQRSolver"
    assert CHECK_PREDICTORS == PREDICTORS.names() and CHECK_SOLVERS == SOLVERS.names()
    assert load_config(None, []).experiments.predictor_names == PREDICTORS.names()
    assert cfg.predictor == "mlp" and cfg.mpc_solver == "ilqr"


def test_unknown_names_are_one_line_errors_that_list_the_choices():
    with pytest.raises(
        ConfigError, match=r"'predictor' must be one of 'mlp', 'oracle', 'constant_velocity', got 'kalman'"
    ):
        make_config(predictor="kalman")
    with pytest.raises(
        ConfigError, match=r"'mpc_solver' must be one of 'ilqr', 'fatrop', 'ipopt', got 'osqp'"
    ):
        make_config(mpc_solver="osqp")
    with pytest.raises(ValueError, match="already registered"):
        PREDICTORS.add(PredictorEntry("mlp", "again", StillPredictor))


def test_a_predictor_added_in_one_file_flies_through_gym_make(still):
    env = gym.make("SwingingGate-v1", predictor="still", predictor_path=None)
    core = env.unwrapped
    assert all(isinstance(p, StillPredictor) for p in core.predictors)
    env.reset(seed=3)
    for _ in range(5):
        _, _, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
    assert core.predictors[0].seen == 6  # reset and one observation per step
    prediction = core.bank.prediction(core)
    np.testing.assert_array_equal(prediction[-1, :3], prediction[0, :3])  # it stays put
    assert np.isfinite(info["gate_errors_m"]).sum() <= 1 and not (terminated and truncated)
    # the default "pretrained" of the id only applies to a predictor that learns
    assert gym.make("SwingingGate-v1", predictor="still").unwrapped.cfg.predictor_path is None
    with pytest.raises(ValueError, match="nothing to save; use one that learns \\(mlp\\)"):
        core.save_predictor("/tmp/never.pt")
    venv = gym.make_vec(
        "SwingingGate-v1", num_envs=2, vectorization_mode="vector_entry_point", predictor="still"
    )
    venv.reset(seed=[1, 2])
    venv.step(np.zeros((2, 2), dtype=np.float32))
    assert all(isinstance(e.predictors[0], StillPredictor) for e in venv.unwrapped.envs)
    assert venv.unwrapped.shared == []  # only mlp networks are shared across envs


def test_without_its_entry_the_predictor_is_unknown():
    with pytest.raises(ConfigError, match="'predictor' must be one of"):
        gym.make("SwingingGate-v1", predictor="still")
