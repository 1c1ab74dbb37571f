"""The dagger recipe: its flights record the expert's labels, its rounds resume after a kill
to the networks of an uninterrupted run, and the recipe is checked in the config."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import hympc_env  # noqa: F401
from hympc_env.config import ConfigError
from hympc_train.config import load_config
from hympc_train.policies import PolicySpec
from hympc_train.recipes.dagger import expert_search, round_beta
from hympc_train.recipes.dagger_policy import DaggerMixPolicy
from hympc_train.rollout import run_episode

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "configs" / "smoke.yaml"


def _spec(cfg, **changes) -> PolicySpec:
    return PolicySpec("dagger-mix", search=expert_search(cfg), expert="search", **changes)


def test_the_flights_record_the_experts_labels_not_the_applied_decisions(tmp_path):
    cfg = load_config(SMOKE, ["dagger.expert_n_samples=2", "dagger.expert_max_iters=2"])
    env = gym.make("SwingingGate-v1", predictor="oracle")
    # no networks yet: the expert flies every step, so the labels are what was applied
    expert = DaggerMixPolicy(_spec(cfg))
    result = run_episode(env, expert, 0, 11, record_samples=True, record_trace=True)
    np.testing.assert_array_equal(result.samples["lam"], result.trace["lam"])
    assert np.all(result.samples["expert_flew"] == 1.0)
    # the decider as expert: lambda 0 everywhere, t_p on the grid
    decider = DaggerMixPolicy(PolicySpec("dagger-mix", search=expert_search(cfg), expert="decider"))
    labels = run_episode(env, decider, 0, 11, record_samples=True).samples
    assert np.all(labels["lam"] == 0.0) and np.all(labels["label_sigma"] == 0.0)
    step = cfg.search.tp_grid_step_s
    np.testing.assert_allclose(labels["t_p"] / step, np.round(labels["t_p"] / step), atol=1e-9)
    # m searches: a label is their fitted means' mean, and more than one search ran per step
    averaged = DaggerMixPolicy(_spec(cfg, label_searches=3))
    averaged.reset(env.unwrapped, 11)
    env.reset(seed=11)
    lam, t_p, sigma = averaged.label(env.unwrapped)
    assert 0.0 <= lam <= 1.0 and 0.0 <= t_p <= 1.0 and sigma >= 0.0 and len(averaged._streams) == 3
    with pytest.raises(ValueError, match="expert must be one of"):
        DaggerMixPolicy(PolicySpec("dagger-mix", expert="oracle"))


def test_the_expert_flies_beta_to_the_k_of_the_steps():
    cfg = load_config(SMOKE, ["dagger.beta=0.5"])
    assert [round_beta(cfg, k) for k in (1, 2, 3)] == [0.5, 0.25, 0.125]
    assert expert_search(cfg).n_samples == cfg.dagger.expert_n_samples


def test_an_unknown_recipe_or_expert_is_a_config_error():
    with pytest.raises(ConfigError, match="distill.recipe.*paper, dagger"):
        load_config(SMOKE, ["distill.recipe=daggr"])
    with pytest.raises(ConfigError, match="dagger.expert"):
        load_config(SMOKE, ["dagger.expert=oracle"])


_SETS = [
    "distill.recipe=dagger",
    "dagger.rounds=2",
    "dagger.labels_per_round=90",
    "dagger.expert_n_samples=2",
    "dagger.expert_max_iters=2",
    "run.progress=false",
]


def _distill(cwd: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "hympc_train", "distill", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )


def _run_dir(cwd: Path) -> Path:
    (folder,) = (cwd / "runs" / "distill").iterdir()
    return folder


def test_a_dagger_run_killed_mid_round_resumes_to_the_same_networks(tmp_path):
    command = [sys.executable, "-m", "hympc_train", "search", "--config", str(SMOKE)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    search = subprocess.run(
        [*command, "--set", "run.progress=false"], cwd=tmp_path, capture_output=True, text=True, env=env
    )
    assert search.returncode == 0, search.stdout + search.stderr
    (data,) = (tmp_path / "runs" / "search").iterdir()
    args = ["--data", str(data), "--config", str(SMOKE), *[a for s in _SETS for a in ("--set", s)]]

    whole = tmp_path / "whole"
    whole.mkdir()
    done = _distill(whole, *args)
    assert done.wait(timeout=600) == 0, done.stdout.read()

    killed = tmp_path / "killed"
    killed.mkdir()
    proc = _distill(killed, *args)
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline:
        runs = killed / "runs" / "distill"
        chunks = list(runs.glob("*/round_1/labels/chunk_*.npz")) if runs.is_dir() else []
        if chunks:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    run = _run_dir(killed)
    assert not (run / "round_1" / "policy.pt").exists(), "the kill came after round 1 ended"
    assert list((run / "round_1" / "labels").glob("chunk_*.npz"))  # the labelled episodes are kept

    resumed = _distill(killed, "--resume", str(run))
    assert resumed.wait(timeout=600) == 0, resumed.stdout.read()
    reference = _run_dir(whole)
    assert (run / "policy.pt").read_bytes() == (reference / "policy.pt").read_bytes()
    for k in (1, 2):
        mine = sorted(p.name for p in (run / f"round_{k}" / "labels").glob("chunk_*.npz"))
        theirs = sorted(p.name for p in (reference / f"round_{k}" / "labels").glob("chunk_*.npz"))
        assert mine == theirs
    summary = json.loads((run / "dagger_summary.json").read_text())
    assert [r["round"] for r in summary["rounds"]] == [0, 1, 2]
    assert all(r["labels"] == 90 for r in summary["rounds"][1:])


def test_the_teacher_student_recipe_clones_the_decider_from_round_0(tmp_path):
    from hympc_train.recipes.dagger import run

    cfg = load_config(
        SMOKE,
        ["distill.recipe=dagger", "dagger.expert=decider", "dagger.rounds=1", "dagger.labels_per_round=40"],
    )
    unused = {"lam": np.zeros(0)}  # the search's data: not used with the decider as expert
    summary = run(cfg, unused, tmp_path, progress=False)
    labels = [np.load(p) for p in sorted((tmp_path / "round_0" / "labels").glob("chunk_*.npz"))]
    assert labels and all(np.all(chunk["lam"] == 0.0) for chunk in labels)
    assert [r["source"] for r in summary["rounds"][:1]] == ["expert"]
    assert summary["rounds"][0]["labels"] == 40 and summary["rounds"][1]["samples"] == 80
    assert (tmp_path / "policy.pt").is_file()


def test_an_ensembles_last_round_is_the_run_s_policy_in_one_file(tmp_path):
    import shutil

    from hympc_train.nn_policy import NNEnsemble, load
    from hympc_train.recipes.dagger import run

    sets = ["distill.recipe=dagger", "dagger.expert=decider", "dagger.rounds=1", "dagger.labels_per_round=30"]
    cfg = load_config(SMOKE, [*sets, "distill.ensemble=2", "distill.max_epochs=3"])
    (tmp_path / "run").mkdir()
    run(cfg, {"lam": np.zeros(0)}, tmp_path / "run", progress=False)
    shutil.move(tmp_path / "run" / "policy.pt", tmp_path / "policy.pt")  # away from round_1/
    policy, last = load(tmp_path / "policy.pt"), load(tmp_path / "run" / "round_1" / "policy.pt")
    assert isinstance(policy, NNEnsemble) and len(policy.members) == 2
    obs = np.load(sorted((tmp_path / "run" / "round_1" / "labels").glob("chunk_*.npz"))[0])["obs"]
    np.testing.assert_array_equal(policy.predict_batch(obs)[1], last.predict_batch(obs)[1])


def test_the_teacher_student_recipe_needs_no_search_and_resumes(tmp_path):
    from typer.testing import CliRunner

    from hympc_train.cli import app

    runner = CliRunner()
    base = ["distill", "--config", str(SMOKE), "--set", f"run.root={tmp_path}"]
    result = runner.invoke(app, base)
    assert result.exit_code == 2 and "needs --data" in result.output
    sets = ["distill.recipe=dagger", "dagger.expert=decider", "dagger.rounds=0", "dagger.labels_per_round=20"]
    result = runner.invoke(app, [*base, *(a for s in sets for a in ("--set", s))])
    assert result.exit_code == 0, result.output
    assert "no search data" in result.output
    run_dir = Path(next(line for line in result.output.splitlines() if line.startswith("run folder: "))[12:])
    assert (run_dir / "data_source.txt").read_text().strip() == "-" and (run_dir / "policy.pt").is_file()
    first = (run_dir / "policy.pt").read_bytes()
    result = runner.invoke(app, ["distill", "--resume", str(run_dir)])
    assert result.exit_code == 0, result.output
    assert (run_dir / "policy.pt").read_bytes() == first
