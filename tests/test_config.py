"""EnvConfig: SPEC defaults, unknown keys, type and range checks, coercion."""

from __future__ import annotations

import dataclasses
import math

import pytest

from hympc_env.config import ConfigError, EnvConfig, config_fields, make_config


def test_defaults_match_spec():
    cfg = EnvConfig()
    # section 2-3
    assert cfg.dt_s == 0.02
    assert cfg.gravity_mps2 == 9.81
    assert cfg.sim_substeps == 4
    assert (cfg.thrust_min_mps2, cfg.thrust_max_mps2, cfg.body_rate_max_radps) == (2.0, 20.0, 6.0)
    assert cfg.thrust_factor == 1.0
    assert cfg.arm_length_m == 0.3
    assert cfg.gate_pivot_m == (2.0, 0.0, 3.0)
    assert cfg.gate_spacing_m == 4.0
    assert cfg.gate_arm_length_m == 2.0
    assert cfg.gate_damping_per_s == 0.05
    assert (cfg.gate_width_m, cfg.gate_height_m) == (1.0, 0.8)
    assert cfg.gate_theta_max_rad == pytest.approx(math.pi / 4)
    assert cfg.gate_theta_dot_max_radps == pytest.approx(math.pi / 20)
    assert cfg.drone_start_m == (-5.0, 0.0, 1.5)
    assert cfg.target_behind_gate_m == 2.0
    assert cfg.success_radius_m == 0.4
    assert (cfg.box_z_min_m, cfg.box_z_max_m, cfg.box_y_abs_max_m) == (0.0, 8.0, 5.0)
    assert (cfg.box_behind_start_m, cfg.box_past_last_gate_m) == (10.0, 6.0)
    # section 4
    assert cfg.horizon_steps == 50
    assert cfg.q_input == (0.1,) * 4
    assert cfg.q_follow == (0.0, 100.0, 100.0, 0.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0)
    assert cfg.q_pass == cfg.q_follow
    assert cfg.q_target == (100.0,) * 3 + (10.0,) * 7
    assert cfg.temporal_spread_per_s2 == 10.0
    assert cfg.follow_time_s is None
    # section 5-6
    assert cfg.predictor == "mlp"
    assert cfg.prediction_horizon_s == 1.0
    assert cfg.prediction_steps == 50
    assert cfg.predictor_hidden == 256
    assert cfg.reward_spread_per_s2 == 10.0
    assert cfg.reward_success_radius_m == 0.3
    assert cfg.reward_failure_penalty == 99999.0


def test_paper_yaml_is_the_defaults():
    """configs/paper.yaml spells out the defaults (its header says so)."""
    from pathlib import Path

    import yaml

    from hympc_train.config import TrainConfig, load_config

    path = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"
    assert "env" in yaml.safe_load(path.read_text())
    paper = load_config(path)
    assert paper.env == EnvConfig()
    assert dataclasses.replace(paper, run=TrainConfig().run) == TrainConfig()


def test_gate_pivots_for_three_gates():
    cfg = make_config(n_gates=3)
    assert cfg.gate_pivots() == [(2.0, 0.0, 3.0), (6.0, 0.0, 3.0), (10.0, 0.0, 3.0)]
    assert EnvConfig().gate_pivots() == [(2.0, 0.0, 3.0)]


def test_unknown_key_raises_naming_it():
    with pytest.raises(ConfigError, match="foo"):
        make_config(foo=1)
    with pytest.raises(ConfigError, match="bar") as info:
        make_config(dt_s=0.02, bar=2)
    assert isinstance(info.value, ValueError)  # ConfigError is a ValueError
    with pytest.raises(ConfigError, match="foo"):
        EnvConfig().replace(foo=1)


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("predictor", "nn"),
        ("n_gates", 1.5),
        ("n_gates", True),
        ("q_follow", (1, 2)),
        ("q_follow", "abc"),
        ("gate_pivot_m", (1.0, 2.0)),
        ("gate_pivot_m", [1.0, "a", 3.0]),
        ("dt_s", "0.02"),
        ("dt_s", True),
        ("terminate_on_miss", 1),
        ("mpc_solver", "osqp"),
        ("cost_mode", "mixed"),
        ("follow_time_s", "soon"),
        ("predictor_path", 3),
        ("sim_substeps", 4.0),
    ],
)
def test_wrong_type_raises_naming_the_field(name, value):
    with pytest.raises(ConfigError, match=name):
        make_config(**{name: value})


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("dt_s", 0.0),
        ("dt_s", -0.02),
        ("dt_s", float("nan")),
        ("horizon_steps", 0),
        ("thrust_factor", 0.0),
        ("gate_arm_length_m", -1.0),
        ("predictor_replay", -1),
        ("q_target", (1.0,) * 9 + (-1.0,)),
        ("q_input", (0.1,) * 5),
    ],
)
def test_out_of_range_raises_naming_the_field(name, value):
    with pytest.raises(ConfigError, match=name):
        make_config(**{name: value})


@pytest.mark.parametrize(
    "changes",
    [
        {"thrust_min_mps2": 25.0},
        {"thrust_factor": 0.05},  # 0.05 * 20 = 1 < c_min
        {"prediction_horizon_s": 1.5},  # longer than the horizon
        {"prediction_horizon_s": 0.51},  # not a whole number of steps
    ],
)
def test_inconsistent_values_raise(changes):
    with pytest.raises(ConfigError):
        make_config(**changes)


def test_lists_coerced_to_tuples_and_ints_accepted_for_floats():
    cfg = make_config(
        gate_pivot_m=[1, 0, 2],
        q_follow=[0, 1, 2, 3, 4, 5, 6, 7, 8, 9],
        drone_start_m=[-4.0, 0.5, 2.0],
        dt_s=1,
        prediction_horizon_s=1,
        horizon_steps=2,
        gravity_mps2=10,
        follow_time_s=0,
    )
    assert isinstance(cfg.gate_pivot_m, tuple) and cfg.gate_pivot_m == (1, 0, 2)
    assert isinstance(cfg.q_follow, tuple) and len(cfg.q_follow) == 10
    assert cfg.drone_start_m == (-4.0, 0.5, 2.0)
    assert isinstance(cfg.dt_s, float) and cfg.dt_s == 1.0
    assert isinstance(cfg.gravity_mps2, float) and cfg.gravity_mps2 == 10.0
    assert cfg.follow_time_s == 0
    assert cfg.prediction_steps == 1
    # the resulting config is hashable (frozen dataclass of tuples)
    hash(cfg)


def test_optional_and_literal_fields_accept_valid_values():
    cfg = make_config(
        predictor="oracle",
        cost_mode="standard",
        mpc_solver="ipopt",
        follow_time_s=0.3,
        predictor_path="weights.pt",
        terminate_on_miss=True,
    )
    assert (cfg.predictor, cfg.cost_mode, cfg.mpc_solver) == ("oracle", "standard", "ipopt")
    assert cfg.follow_time_s == 0.3 and cfg.predictor_path == "weights.pt"
    assert make_config(predictor="constant_velocity").predictor == "constant_velocity"
    assert make_config(follow_time_s=None).follow_time_s is None


def test_replace_and_base_keep_other_values():
    base = make_config(thrust_factor=0.7, n_gates=3)
    changed = base.replace(predictor="oracle")
    assert changed.thrust_factor == 0.7 and changed.n_gates == 3 and changed.predictor == "oracle"
    assert base.predictor == "mlp"  # frozen original untouched
    again = make_config(base, gate_spacing_m=5)
    assert again.n_gates == 3 and again.thrust_factor == 0.7
    assert again.gate_pivots()[2] == (12.0, 0.0, 3.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        base.n_gates = 2  # type: ignore[misc]


def test_direct_construction_is_validated_too():
    with pytest.raises(ConfigError, match="n_gates"):
        EnvConfig(n_gates=0)
    with pytest.raises(ConfigError, match="predictor"):
        EnvConfig(predictor="nn")  # type: ignore[arg-type]


def test_every_env_field_is_a_config_key_and_a_gym_keyword():
    """Each field, given its default as ``--set env.<field>=...`` (YAML), loads to the default
    config, and ``gym.make`` takes it as a keyword."""
    import json

    import gymnasium as gym

    from hympc_train.config import load_config

    default = EnvConfig()
    for name in config_fields():
        value = getattr(default, name)
        assert load_config(None, [f"env.{name}={json.dumps(value)}"]).env == default, name
    env = gym.make("SwingingGate-v0", **{n: getattr(default, n) for n in config_fields()})
    assert env.unwrapped.cfg == default


@pytest.mark.parametrize("threads", [0, -2])
def test_step_threads_must_be_positive(threads):
    with pytest.raises(ConfigError, match="step_threads"):
        make_config(step_threads=threads)


def test_step_threads_accepts_none_and_positive():
    assert make_config(step_threads=None).step_threads is None
    assert make_config(step_threads=2).step_threads == 2
    with pytest.raises(ConfigError, match="step_threads"):
        make_config(step_threads=1.5)


def test_exponent_floats_that_pyyaml_reads_as_strings_are_floats():
    from hympc_train.config import load_config

    assert load_config(None, ["env.mpc_tol=1e-5"]).env.mpc_tol == 1e-5
    assert make_config(mpc_tol="2.5E-4").mpc_tol == 2.5e-4
    with pytest.raises(ConfigError, match="mpc_tol"):
        make_config(mpc_tol="tiny")
