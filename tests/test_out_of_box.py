"""What a new user gets without training anything: the shipped artefacts, named configs,
``--version``, the compile message."""

from __future__ import annotations

import dataclasses
import hashlib
import json

import gymnasium as gym
import numpy as np
import pytest
import torch
from conftest import run_dir_of
from typer.testing import CliRunner

import hympc_env
from hympc_env import pretrained
from hympc_env.config import ConfigError
from hympc_env.predictors import predictor_file
from hympc_train.cli import app
from hympc_train.config import CONFIG_DIR, load_config
from hympc_train.env_setup import env_id_for, prepare_gate_predictor

runner = CliRunner()
SHIPPED = sorted(p for p in pretrained.PRETRAINED_DIR.glob("*/*") if p.suffix in (".pt", ".zip"))


def test_levels_0_to_4_ship_what_they_have_been_trained_for():
    # the networks and PPO agents of the worlds before issue 23's recalibration stay with
    # their ids; every v1 level id ships the leaderboard's chosen hyMPC-NN, PPO and SAC runs
    trained = {lv.env_id for lv in hympc_env.LEVELS if not lv.previous_worlds}
    trained |= {old.env_id for lv in hympc_env.LEVELS for old in lv.previous_worlds}
    assert trained | {"SwingingGates-v1"} <= set(pretrained.available("policy"))
    leaderboard = {lv.env_id for lv in hympc_env.LEVELS[1:]}
    assert leaderboard == {
        "SwingingGateAgile-v1",
        "SwingingGateUnknown-v1",
        "SwingingGateCourse-v1",
        "SwingingGateWindy-v1",
    }
    for kind, file in (("policy", "policy.pt"), ("ppo", "ppo.zip"), ("sac", "sac.zip")):
        assert leaderboard <= set(pretrained.available(kind))
        for env_id in leaderboard:  # its own file, not its previous version's
            path = pretrained.find(env_id, kind)
            assert path == pretrained.PRETRAINED_DIR / env_id / file
            assert pretrained.manifest(path)["chosen"]["validation_episodes"] == 20
    watched = {lv.env_id for lv in hympc_env.LEVELS if lv.task_kwargs.get("predictor_path") == "pretrained"}
    assert watched == {
        "SwingingGate-v1",
        "SwingingGateAgile-v1",
        "SwingingGateUnknown-v1",
        "SwingingGateCourse-v1",
        "SwingingGateWindy-v1",
    }
    assert watched | {"SwingingGates-v1"} <= set(pretrained.available("gate_predictor"))
    assert {"SwingingGateAgile-v1", "SwingingGateUnknown-v0", "SwingingGateWindy-v0"} <= set(
        pretrained.available("ppo")
    )
    assert "SwingingGateCourse-v0" not in set(pretrained.available("ppo"))
    assert len(list(pretrained.PRETRAINED_DIR.glob("*/gate_predictor.pt"))) == 4  # levels 0, 1, 2, 4
    assert len(list(pretrained.PRETRAINED_DIR.glob("SwingingGates-v1/gate_predictor.g*.pt"))) == 3
    assert len(list(pretrained.PRETRAINED_DIR.glob("SwingingGateCourse-v1/gate_predictor.g*.pt"))) == 5


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_artefact_has_a_manifest_that_matches_it(path):
    manifest = pretrained.manifest(path)
    assert manifest["env_id"] == path.parent.name
    assert manifest["level"] == hympc_env.get_level(path.parent.name.replace("Gates-", "Gate-")).number
    assert manifest["file_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert manifest["command"].startswith("hympc-train ") and manifest["commit"]
    name = pretrained.KINDS[manifest["kind"]]
    if "gate" in manifest:  # one file of a predictor per gate
        assert path.name == predictor_file(name, manifest["gate"], manifest["gates"])
    else:
        assert path.name == name
    if manifest["kind"] != "gate_predictor":
        assert 0.0 <= float(manifest["evaluation"]["success_rate"]) <= 1.0


def test_make_with_the_pretrained_predictor_loads_the_shipped_file():
    env = gym.make("SwingingGateAgile-v0", predictor_path="pretrained")
    shipped = torch.load(pretrained.find("SwingingGateAgile-v0", "gate_predictor"), weights_only=True)
    net = env.unwrapped.predictors[0].net.state_dict()
    assert all(torch.equal(net[k], shipped["net"][k]) for k in net)
    env.close()


def test_three_gates_v1_load_the_predictor_watched_at_each_gate():
    env = gym.make("SwingingGates-v1").unwrapped
    path = pretrained.find("SwingingGates-v1", "gate_predictor")
    firsts = []
    for i, predictor in enumerate(env.predictors):
        shipped = torch.load(predictor_file(path, i, 3), weights_only=True)
        first = next(iter(shipped["net"]))
        assert torch.equal(predictor.net.state_dict()[first], shipped["net"][first])
        firsts.append(shipped["net"][first])
    assert not torch.equal(firsts[0], firsts[1])  # each gate's own
    env.close()


def test_three_gates_v0_load_level_0s_predictor_for_each_gate():
    env = gym.make("SwingingGates-v0", predictor_path="pretrained").unwrapped
    shipped = torch.load(pretrained.find("SwingingGate-v0", "gate_predictor"), weights_only=True)
    for predictor in env.predictors:
        first = next(iter(shipped["net"]))
        assert torch.equal(predictor.net.state_dict()[first], shipped["net"][first])
    env.close()


def test_pretrained_predictor_errors():
    with pytest.raises(ConfigError, match="cold_predictor"):
        gym.make("SwingingGateUnknown-v0", predictor_path="pretrained")
    with pytest.raises(ConfigError, match="gym.make"):
        hympc_env.SwingingGateEnv(predictor_path="pretrained")
    with pytest.raises(ConfigError, match="shipped for: SwingingGate-v0"):
        gym.make("SwingingGateCourse-v0", predictor_path="pretrained", cold_predictor=False)


def test_shipped_predictor_is_used_only_when_it_is_what_watching_would_train(tmp_path):
    cfg = load_config("levels/agile")
    (tmp_path / "a").mkdir()
    assert prepare_gate_predictor(cfg, tmp_path / "a") == "pretrained"  # what gym.make(id) loads
    shipped = pretrained.find("SwingingGateAgile-v1", "gate_predictor")
    assert (tmp_path / "a" / "gate_predictor.pt").read_bytes() == shipped.read_bytes()  # a copy, for later
    other = dataclasses.replace(cfg, seed=1)
    assert not pretrained.is_registered_task(env_id_for(other), other.env, 60.0, 1)
    (tmp_path / "b").mkdir()
    longer_arm = cfg.with_env(gate_arm_length_m=2.5)
    assert not pretrained.is_registered_task(env_id_for(cfg), longer_arm.env, 60.0, 0)
    assert (
        pretrained.matching_predictor(env_id_for(other), other.env, other.search.predictor_pretrain_s, 1)
        is None
    )
    longer = dataclasses.replace(cfg.env, gate_arm_length_m=2.5)
    assert pretrained.matching_predictor(env_id_for(cfg), longer, 60.0, 0) is None


def test_shipped_networks_still_fly_level_0(tmp_path):
    """A change to the env that invalidates the shipped weights fails here."""
    result = runner.invoke(
        app, ["eval", "--policy", "hympc-nn", "--episodes", "3", "--set", f"run.root={tmp_path}", "--set",
              "run.progress=false"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "the shipped networks for SwingingGate-v1" in result.output
    assert "gate predictor: the shipped one" in result.output
    summary = json.loads((run_dir_of(result.output) / "eval_summary_hympc-nn.json").read_text())
    assert summary["success_rate"] == 1.0 and summary["error_mean_m"] < 0.2


def test_configs_are_named_or_given_as_paths():
    assert load_config("paper") == load_config(CONFIG_DIR / "paper.yaml") == load_config("paper.yaml")
    assert load_config("levels/windy").level == "SwingingGateWindy-v1" == load_config("levels/level4").level
    with pytest.raises(ConfigError, match="did you mean 'levels/windy'"):
        load_config("levels/windi")


def test_version():
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0 and result.output.strip() == f"hympc {hympc_env.__version__}"


def test_video_of_a_flight(tmp_path):
    from PIL import Image

    result = runner.invoke(app, ["fly", "--video", str(tmp_path / "f.gif")])
    assert result.exit_code == 0, result.output
    with Image.open(tmp_path / "f.gif") as gif:
        assert gif.n_frames > 10
    assert runner.invoke(app, ["fly", "--video", str(tmp_path / "f.avi")]).exit_code == 2
    frames = [np.full((8, 8, 3), 40 * i, np.uint8) for i in range(5)]
    from hympc_env.rendering import write_video

    assert write_video(frames, tmp_path / "v.mp4", fps=25).stat().st_size > 0
