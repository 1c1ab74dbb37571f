"""The registries of policies, SB3 algorithms and experiments, and a policy added in this one file."""

from __future__ import annotations

import dataclasses
import importlib.util
import json

import pytest
from conftest import SMOKE, STUB
from typer.testing import CliRunner

from hympc_train.cli import app
from hympc_train.config import EXPERIMENT_OPTIONS, PAPER_POLICY_NAMES, ExperimentConfig, load_config
from hympc_train.policies import Policy, PolicySpec, make_policy, policy_env_overrides
from hympc_train.registry import (
    ALGOS,
    EXPERIMENTS,
    POLICIES,
    PolicyEntry,
    Registry,
    missing_requirement,
    resolve,
)

runner = CliRunner()


def test_every_entry_resolves_to_its_implementation():
    for entry in POLICIES:
        cls = entry.load()
        assert issubclass(cls, Policy) and callable(cls.decide)
    for entry in EXPERIMENTS:
        assert callable(entry.load())
        if entry.methods_key is not None:
            assert hasattr(load_config(None, []).experiments, entry.methods_key)
        if entry.options is None:
            continue
        options = resolve(entry.options)  # its part of the experiments section holds its keys
        assert options in EXPERIMENT_OPTIONS and issubclass(ExperimentConfig, options)
        keys = {f.name for f in dataclasses.fields(options)}
        assert entry.methods_key is None or entry.methods_key in keys
        assert all(k.startswith(entry.name) for k in keys)
    if importlib.util.find_spec("stable_baselines3") is not None:
        for entry in ALGOS:
            assert entry.load().__name__.lower() == entry.name


def test_the_paper_policies_and_what_each_policy_needs():
    assert PAPER_POLICY_NAMES == ("hympc-gaussian", "hympc-nn", "high-mpc", "manual-mpc", "standard-mpc")
    assert POLICIES.names(needs="checkpoint") == ("hympc-nn", "hympc-ens", "hympc-ts")
    assert "agent" in POLICIES and "agent" not in POLICIES.names(nameable=True)
    assert "--checkpoint" in missing_requirement("hympc-nn", set())
    assert missing_requirement("hympc-nn", {"checkpoint"}) is None
    assert missing_requirement("high-mpc", set()) is None
    with pytest.raises(ValueError, match="--checkpoint"):
        make_policy(PolicySpec("hympc-nn"))
    assert policy_env_overrides("privileged") == {"predictor": "oracle", "privileged": True}


def test_unknown_and_duplicate_names_are_clear_errors():
    with pytest.raises(ValueError, match="unknown policy 'nope'; choose one of hympc-gaussian"):
        POLICIES.get("nope")
    with pytest.raises(ValueError, match="already registered"):
        POLICIES.add(PolicyEntry("random", "again", object))
    reg: Registry[PolicyEntry] = Registry("thing")
    reg.add(PolicyEntry("a", "first", object, paper=True))
    reg.add(PolicyEntry("b", "second", object))
    assert reg.names() == ("a", "b") and reg.names(paper=True) == ("a",) and reg.choices() == "a, b"


def test_the_cli_help_lists_the_registered_names():
    text = runner.invoke(app, ["eval", "--help"], env={"COLUMNS": "400"}).output
    for name in (*POLICIES.names(nameable=True), *EXPERIMENTS.names()):
        assert name in text
    text = runner.invoke(app, ["bench", "--help"], env={"COLUMNS": "400"}).output
    assert all(name in text for name in ALGOS.names())


# --- a new policy, added in this file only ------------------------------------------------------------


class AlwaysPass(Policy):
    """lambda = 0 (pass the gate), t_p = 0.6 s, whatever happens; the oracle gate predictor."""

    name = "always-pass"
    env_overrides = {"predictor": "oracle"}

    def decide(self, core, obs):
        return 0.0, 0.6, {}


@pytest.fixture
def always_pass():
    POLICIES.add(PolicyEntry("always-pass", "lambda 0, t_p 0.6 s", AlwaysPass))
    yield
    POLICIES.remove("always-pass")


def test_a_policy_added_in_one_file_flies_through_eval_and_the_config(always_pass, tmp_path):
    cfg = load_config(None, ["experiments.policies_methods=[always-pass, high-mpc]"])
    assert cfg.experiments.policies_methods == ("always-pass", "high-mpc")
    result = runner.invoke(
        app,
        ["eval", "--policy", "always-pass", "--config", str(SMOKE), "--episodes", "2"]
        + ["--workers", "1", "--set", f"run.root={tmp_path}", *STUB],
    )
    assert result.exit_code == 0, result.output
    (summary_file,) = (tmp_path / "eval").glob("*/eval_summary_always-pass.json")
    summary = json.loads(summary_file.read_text())
    assert summary["episodes"] == 2 and summary["policy"] == "always-pass"


def test_without_its_entry_the_policy_is_unknown(tmp_path):
    result = runner.invoke(
        app, ["eval", "--policy", "always-pass", "--config", str(SMOKE), "--set", f"run.root={tmp_path}"]
    )
    assert result.exit_code == 2 and "neither a policy name" in result.output
    assert not (tmp_path / "eval").exists()


def test_an_experiment_added_as_one_entry_flies_through_eval(tmp_path):
    from hympc_train.experiments import Cell
    from hympc_train.registry import ExperimentEntry

    def weak_motor_cells(ex, methods):
        return [Cell(m, env_overrides={"thrust_factor": 0.8}) for m in methods]

    EXPERIMENTS.add(
        ExperimentEntry(
            "weak-motor", "thrust 0.8", "hympc_train.experiments:flight", "policies_methods", weak_motor_cells
        )
    )
    try:
        result = runner.invoke(
            app,
            ["eval", "--experiment", "weak-motor", "--methods", "high-mpc,random", "--episodes", "1"]
            + ["--config", str(SMOKE), "--set", f"run.root={tmp_path}", *STUB],
        )
    finally:
        EXPERIMENTS.remove("weak-motor")
    assert result.exit_code == 0, result.output
    (table,) = (tmp_path / "eval").glob("*/weak-motor.csv")
    import csv

    assert [r["method"] for r in csv.DictReader(table.open())] == ["high-mpc", "random"]


def test_every_distilled_method_of_the_board_is_a_policy_and_a_shipped_kind():
    from hympc_env.pretrained import KINDS
    from hympc_train.config import load_config
    from hympc_train.registry import DISTILLED, POLICIES

    for entry in DISTILLED:
        assert entry.name in POLICIES.names(needs="checkpoint") and entry.name in KINDS
        load_config("configs/levels/level1.yaml", list(entry.overrides))  # valid settings
