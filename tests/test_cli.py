"""CLI smoke tests on configs/smoke.yaml: search -> distill -> eval, resume, workers, errors."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import SMOKE, STUB
from conftest import run_dir_of as _run_dir
from typer.testing import CliRunner

from hympc_train.cli import app
from hympc_train.collect import collect
from hympc_train.config import load_config
from hympc_train.dataset import ChunkedDataset, load_dataset

runner = CliRunner()


def test_search_writes_exact_budget_with_metadata(search_run):
    data = load_dataset(search_run)
    budget = load_config(SMOKE).search.budget_samples
    assert data["lam"].shape == (budget,) and data["obs"].shape == (budget, 20)
    assert np.all((data["lam"] >= 0) & (data["lam"] <= 1))
    assert np.all((data["t_p"] >= 0) & (data["t_p"] <= 1))
    assert len(set(zip(data["episode"], data["t"], strict=True))) == budget  # no duplicates
    for name in ("config.yaml", "meta.json", "episodes.jsonl", "gate_predictor.pt"):
        assert (search_run / name).is_file(), name
    assert list((search_run / "tb" / "search").glob("events.out.tfevents.*"))  # per-episode outcomes
    meta = json.loads((search_run / "meta.json").read_text())
    assert "numpy" in meta["versions"] and "git_commit" in meta
    assert load_config(search_run / "config.yaml").search.budget_samples == budget


def test_distill_then_eval_with_the_checkpoint(search_run, tmp_path):
    result = runner.invoke(
        app, ["distill", "--data", str(search_run), "--config", str(SMOKE), "--set", f"run.root={tmp_path}"]
    )  # the stub's search data
    assert result.exit_code == 0, result.output
    distill_dir = _run_dir(result.output)
    checkpoint = distill_dir / "policy.pt"
    assert checkpoint.is_file() and (distill_dir / "loss_curve.png").is_file()
    assert (distill_dir / "distill_metrics.csv").read_text().count("\n") >= 2
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(distill_dir / "tb" / "distill"))
    events.Reload()
    assert "distill/val_loss_lambda" in events.Tags()["scalars"]  # the CSV's losses, per epoch

    from hympc_train.nn_policy import load

    lam, t_p = load(checkpoint).predict(load_dataset(search_run)["obs"][0])
    assert 0 <= lam <= 1 and 0 <= t_p <= 1

    result = runner.invoke(
        app,
        [
            "eval",
            "--policy",
            str(checkpoint),
            "--config",
            str(SMOKE),
            "--set",
            f"run.root={tmp_path}",
            "--gate-predictor",
            str(search_run / "gate_predictor.pt"),
            *STUB,
        ],
    )
    assert result.exit_code == 0, result.output
    eval_dir = _run_dir(result.output)
    summary = json.loads((eval_dir / "eval_summary_hympc-nn.json").read_text())
    assert summary["episodes"] == 2
    # seeded expected values (the stub's smoke search, distilled, 2 evaluation episodes)
    assert summary["success_rate"] == 1.0 and summary["time_mean_s"] == pytest.approx(0.6)
    assert summary["error_mean_m"] == pytest.approx(0.16261, abs=1e-4)
    assert np.isfinite(summary["decision_wall_s"]) and summary["mpc_failures"] >= 0
    # a distilled method of the board flies any policy.pt under its own name: the same episodes
    args = ["--config", str(SMOKE), "--set", f"run.root={tmp_path}", *STUB]
    args += ["--gate-predictor", str(search_run / "gate_predictor.pt")]
    result = runner.invoke(app, ["eval", "--policy", "hympc-ens", "--checkpoint", str(checkpoint), *args])
    assert result.exit_code == 0, result.output
    ens = json.loads((_run_dir(result.output) / "eval_summary_hympc-ens.json").read_text())
    assert ens["policy"] == "hympc-ens" and ens["error_mean_m"] == summary["error_mean_m"]


@pytest.mark.parametrize("policy", ["high-mpc", "standard-mpc"])
def test_eval_baselines(policy, tmp_path):
    result = runner.invoke(
        app,
        [
            "eval",
            "--policy",
            policy,
            "--config",
            str(SMOKE),
            "--set",
            f"run.root={tmp_path}",
            "--episodes",
            "1",
        ],
    )
    assert result.exit_code == 0, result.output
    summary = json.loads((_run_dir(result.output) / f"eval_summary_{policy}.json").read_text())
    assert summary["episodes"] == 1 and summary["policy"] == policy
    # seeded expected values on the smoke config (episode 0): a change that moves them is a
    # change of behaviour, to be explained and the values updated
    expected = {"high-mpc": (0.2034, 1.2336), "standard-mpc": (0.0948, 1.3538)}[policy]
    gate = summary["per_gate"][0]
    assert gate["success_rate"] == 1.0
    assert (gate["error_mean_m"], gate["time_mean_s"]) == pytest.approx(expected, abs=1e-3)


def test_config_errors_name_the_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("search:\n  budget_sampels: 10\n")
    result = runner.invoke(app, ["search", "--config", str(bad)])
    assert result.exit_code == 2
    assert "budget_sampels" in result.output and "bad.yaml" in result.output
    result = runner.invoke(app, ["search", "--config", str(SMOKE), "--set", "env.thrust_factor=fast"])
    assert result.exit_code == 2 and "thrust_factor" in result.output
    result = runner.invoke(app, ["eval", "--policy", "no-such-policy", "--config", str(SMOKE)])
    assert result.exit_code == 2 and "no-such-policy" in result.output
    result = runner.invoke(app, ["eval", "--policy", "hympc-nn", "--checkpoint", str(tmp_path / "x.pt")])
    assert result.exit_code == 2 and "x.pt" in result.output
    result = runner.invoke(app, ["distill", "--data", str(tmp_path / "nothing")])
    assert result.exit_code == 2 and "nothing" in result.output


def test_workers_give_identical_dataset(tmp_path):
    sets = ["search.budget_samples=70", f"run.root={tmp_path}", "run.progress=false", STUB[1]]
    cfg = load_config(SMOKE, sets)
    one, two = tmp_path / "one", tmp_path / "two"
    one.mkdir()
    two.mkdir()
    collect(cfg, one, workers=1)
    collect(cfg, two, workers=2)
    a, b = load_dataset(one), load_dataset(two)
    assert a["lam"].shape == (70,)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_resume_after_kill_gives_exact_budget(tmp_path):
    """Kill a search after its first chunk, resume it, and check nothing is lost or doubled."""
    # The stub's steps sleep 30 ms in the killed process (an episode takes about 1 s), so that
    # the kill lands mid-run.
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "HYMPC_STUB_STEP_DELAY_S": "0.03"}
    cmd = [
        sys.executable,
        "-m",
        "hympc_train",
        "search",
        "--config",
        str(SMOKE),
        "--set",
        "search.budget_samples=70",
        "--set",
        f"run.root={tmp_path}",
        "--set",
        "run.progress=false",
        *STUB,
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    run_dir = None
    deadline = time.time() + 240
    while time.time() < deadline:
        line = proc.stdout.readline()
        if line.startswith("run folder:"):
            run_dir = Path(line.split(":", 1)[1].strip())
            break
    assert run_dir is not None
    while time.time() < deadline and not ChunkedDataset(run_dir / "data").chunks():
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    first = ChunkedDataset(run_dir / "data").chunks()
    assert len(first) == 1, "killed after exactly one chunk"
    first_bytes = first[0][1].read_bytes()

    result = runner.invoke(app, ["search", "--resume", str(run_dir)])
    assert result.exit_code == 0, result.output
    data = load_dataset(run_dir)
    assert data["lam"].shape == (70,)
    assert len(set(zip(data["episode"], data["t"], strict=True))) == 70
    assert first[0][1].read_bytes() == first_bytes  # the finished chunk was not recomputed
    # ... and the data are those of the same search run without a kill.
    again = ["search", *cmd[cmd.index("--config") :], "--set", f"run.root={tmp_path}/b"]
    straight = runner.invoke(app, again)
    assert straight.exit_code == 0, straight.output
    expected = load_dataset(_run_dir(straight.output))
    assert sorted(expected) == sorted(data)
    for key in expected:
        np.testing.assert_array_equal(data[key], expected[key], err_msg=key)


def test_fly_is_the_flight_check_of_python_m_hympc_env(monkeypatch):
    import hympc_env.flight_check as fc

    args = ["--episodes", "2", "--seed", "3", "--predictor", "mlp", "--env-id", "SwingingGates-v0"]
    args += ["--mpc-solver", "fatrop", "--lam", "0.5", "--grid-step", "0.1", "--min-success", "1"]
    args += ["--video", "flight.gif"]
    calls = []
    monkeypatch.setattr(fc, "run_flight_check", lambda *a, **k: calls.append((a, k)) or 0)
    assert runner.invoke(app, ["fly", *args]).exit_code == 0 and fc.main(args) == 0
    (cli_args, _), (_, main_kwargs) = calls
    assert cli_args == tuple(main_kwargs.values())  # the same options reach the same function
    monkeypatch.undo()
    result = runner.invoke(app, ["fly", "--episodes", "1", "--seed", "3", "--min-success", "1"])
    assert result.exit_code == 0 and "passed 1/1" in result.output  # one real flight
    bad = runner.invoke(app, ["fly", "--predictor", "nope"])
    assert bad.exit_code == 2 and "choose one of mlp, oracle, constant_velocity" in bad.output
