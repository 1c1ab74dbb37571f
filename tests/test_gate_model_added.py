"""A gate model with a parameter of its own, added in this file alone (one class, one registry
line): flown through ``gym.make`` with that parameter as a keyword, and rejected with a one-line
error when the value is out of its range (``gym.make`` and ``hympc-train --set``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import gymnasium as gym
import numpy as np
import pytest
from conftest import SMOKE
from typer.testing import CliRunner

from hympc_env.config import ConfigError
from hympc_env.gate_models import GATE_MODELS
from hympc_env.gate_models.base import GateModel
from hympc_env.validation import ranged
from hympc_train.cli import app


@dataclass(frozen=True)
class BobbingParams:
    """The ``bobbing`` gate's own parameter (keyword ``gate_bobbing_rise_m``)."""

    rise_m: float = ranged(0.2, "[0, 1]")
    """How far the gate rises above its rest height and falls below it (m)."""


@dataclass(frozen=True)
class BobbingGate(GateModel):
    """A gate that bobs up and down at 0.5 Hz by ``rise_m`` (state ``[phase (rad)]``)."""

    anchor: tuple[float, float, float]
    rise_m: float

    name: ClassVar[str] = "bobbing"
    state_dim: ClassVar[int] = 1
    fixed_normal: ClassVar[bool] = True
    params: ClassVar[type] = BobbingParams

    @classmethod
    def from_config(cls, cfg, pivot_m):
        px, py, pz = pivot_m
        return cls((px, py, pz - cfg.gate_arm_length_m), cfg.gate_params_of(cls.name).rise_m)

    @property
    def anchor_m(self):
        return self.anchor

    def sample_initial(self, rng, count=1):
        return rng.uniform(0.0, 2.0 * math.pi, size=(count, 1))

    def step(self, state, dt, substeps):
        return np.asarray(state, dtype=np.float64) + math.pi * dt

    def pose(self, state):
        phase = np.asarray(state, dtype=np.float64)[..., 0]
        out = np.zeros(phase.shape + (10,))
        out[..., :3] = self.anchor
        out[..., 2] += self.rise_m * np.sin(phase)
        out[..., 5] = self.rise_m * math.pi * np.cos(phase)
        out[..., 6] = 1.0
        return out


@pytest.fixture
def bobbing():
    GATE_MODELS["bobbing"] = BobbingGate  # the registry line
    yield
    del GATE_MODELS["bobbing"]


def _heights(env, steps: int) -> np.ndarray:
    env.reset(seed=3)
    heights = []
    for _ in range(steps):
        heights.append(env.unwrapped.gates[0].pose()[2])
        env.step(np.array([0.0, 0.6], dtype=np.float32))
    return np.array(heights)


def test_a_gate_model_added_here_flies_with_its_parameter_as_a_keyword(bobbing):
    rest_z = 3.0 - 2.0  # the pivot's height minus the arm (the env's defaults)
    for rise in (0.1, 0.5):
        env = gym.make("hympc_env:SwingingGate-v0", gate_models=("bobbing",), gate_bobbing_rise_m=rise,
                       predictor="constant_velocity")  # fmt: skip
        try:
            assert env.unwrapped.cfg.gate_bobbing_rise_m == rise
            assert type(env.unwrapped.gates[0].model) is BobbingGate
            z = _heights(env, 60)  # 1.2 s: more than half a bob
        finally:
            env.close()
        assert np.all(np.abs(z - rest_z) <= rise + 1e-12) and np.ptp(z) > rise


def test_its_parameter_out_of_range_is_a_one_line_error(bobbing, tmp_path):
    with pytest.raises(ConfigError, match="'gate_bobbing_rise_m' must be \\[0, 1\\], got 2.0") as info:
        gym.make("hympc_env:SwingingGate-v0", gate_models=("bobbing",), gate_bobbing_rise_m=2.0)
    assert "\n" not in str(info.value)
    args = ["eval", "--policy", "random", "--config", str(SMOKE), "--set", f"run.root={tmp_path}"]
    result = CliRunner().invoke(app, [*args, "--set", "env.gate_bobbing_rise_m=-1"])
    assert result.exit_code == 2 and "env.gate_bobbing_rise_m" in result.output
    assert len([line for line in result.stderr.splitlines() if line.strip()]) == 1
    assert not (tmp_path / "eval").exists()


def test_without_its_registry_line_the_keyword_is_unknown():
    with pytest.raises(ConfigError, match="unexpected keyword argument.*gate_bobbing_rise_m"):
        gym.make("hympc_env:SwingingGate-v0", gate_bobbing_rise_m=0.3)
