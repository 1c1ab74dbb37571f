"""``hympc-train eval --experiment NAME`` on the smoke config: files, ranges, workers, errors."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from conftest import SMOKE, STUB, run_dir_of
from typer.testing import CliRunner

from hympc_env.prediction_accuracy import draw_swings, prediction_rmse
from hympc_train.cli import app

runner = CliRunner()


def _experiment(name: str, root: Path, *args: str) -> Path:
    """Run an experiment on the smoke config; the flight experiments fly the stub env."""
    stub = [] if name == "predictor" else STUB
    result = runner.invoke(
        app,
        ["eval", "--experiment", name, "--config", str(SMOKE), "--set", f"run.root={root}", *args, *stub],
    )
    assert result.exit_code == 0, result.output
    return run_dir_of(result.output)


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(f))


def _check_flight_rows(rows: list[dict[str, str]], episodes: int) -> None:
    assert rows
    for r in rows:
        assert int(r["episodes"]) == episodes
        success = float(r["success_rate"])
        assert 0.0 <= success <= 1.0
        if r["error_mean_m"]:  # empty when no gate was crossed
            assert 0.0 <= float(r["error_mean_m"]) < 20.0
        if success > 0:
            assert 0.0 < float(r["time_mean_s"]) <= 5.0
        assert int(r["mpc_failures"]) >= 0
        assert math.isfinite(float(r["decision_ms"])) and float(r["decision_ms"]) >= 0


@pytest.fixture(scope="module")
def gate_predictor(search_run) -> str:
    return str(search_run / "gate_predictor.pt")


def test_policies_experiment_every_method(tmp_path, smoke_checkpoint, gate_predictor):
    run = _experiment(
        "policies", tmp_path, "--checkpoint", str(smoke_checkpoint), "--gate-predictor", gate_predictor,
        "--episodes", "1",
    )  # fmt: skip
    rows = _rows(run / "policies.csv")
    assert [r["method"] for r in rows] == [
        "hympc-gaussian", "hympc-nn", "high-mpc", "manual-mpc", "standard-mpc",
    ]  # fmt: skip
    _check_flight_rows(rows, 1)
    # seeded expected values on the stub (episode 0): planning the passing time (the first four)
    # is more accurate than following the gate (standard-mpc)
    errors = {"hympc-gaussian": 0.000407, "hympc-nn": 0.0837, "high-mpc": 0.00511, "manual-mpc": 0.00295,
              "standard-mpc": 0.08275}  # fmt: skip
    for r in rows:
        assert float(r["success_rate"]) == 1.0 and float(r["time_mean_s"]) == pytest.approx(0.6)
        assert float(r["error_mean_m"]) == pytest.approx(errors[r["method"]], abs=2e-5), r["method"]
    table = (run / "policies.md").read_text()
    assert "paper error (m)" in table and table.count("\n") == 2 + len(rows)
    for name in (
        "policies_paths.png",
        "policies_decisions.png",
        "policies_episodes.jsonl",
        "policies_summary.json",
    ):
        assert (run / name).stat().st_size > 0, name
    traces = np.load(run / "policies_traces.npz")
    assert list(traces["labels"]) == [r["method"] for r in rows]
    assert traces["cell0_drone"].shape[1] == 10 and np.all(np.isfinite(traces["cell0_drone"]))
    lam = traces["cell0_lam"]
    assert np.all((lam >= 0) & (lam <= 1))


def test_distance_sweep_starts_at_the_distance(tmp_path, smoke_checkpoint, gate_predictor):
    run = _experiment(
        "distance", tmp_path, "--checkpoint", str(smoke_checkpoint), "--gate-predictor", gate_predictor,
        "--episodes", "1", "--methods", "hympc-nn",
    )  # fmt: skip
    rows = _rows(run / "distance.csv")
    assert [float(r["distance_m"]) for r in rows] == [2.0, 4.0]
    # the stub flies at the default start's speed: 2 m and 4 m take 2/7 and 4/7 of its 0.6 s
    assert [float(r["time_mean_s"]) for r in rows] == pytest.approx([0.6 * 2 / 7, 0.6 * 4 / 7], abs=1e-5)
    assert [float(r["error_mean_m"]) for r in rows] == pytest.approx([0.1075, 0.0302], abs=2e-4)
    _check_flight_rows(rows, 1)
    assert (run / "distance_curve.png").stat().st_size > 0
    traces = np.load(run / "distance_traces.npz")
    gate_x = 2.0  # the first pivot's x (configs/smoke.yaml keeps the paper's scene)
    for i, d in enumerate((2.0, 4.0)):
        assert traces[f"cell{i}_drone"][0, 0] == pytest.approx(gate_x - d)


def test_thrust_sweep_identical_with_two_workers_and_video(tmp_path, smoke_checkpoint, gate_predictor):
    args = ["--checkpoint", str(smoke_checkpoint), "--gate-predictor", gate_predictor, "--episodes", "1"]
    serial = _experiment("thrust", tmp_path / "a", *args, "--video")
    parallel = _experiment("thrust", tmp_path / "b", *args, "--workers", "2")  # a cell per worker
    rows_a, rows_b = _rows(serial / "thrust.csv"), _rows(parallel / "thrust.csv")
    _check_flight_rows(rows_a, 1)
    for a, b in zip(rows_a, rows_b, strict=True):
        a.pop("decision_ms"), b.pop("decision_ms")  # wall time
        assert a == b
    assert [float(r["thrust_factor"]) for r in rows_a] == [0.7, 1.0]
    assert (serial / "thrust_curve.png").stat().st_size > 0
    from PIL import Image

    with Image.open(serial / "thrust_flight.gif") as gif:
        assert gif.n_frames > 5


def test_multigate_reports_every_gate(tmp_path, smoke_checkpoint):
    run = _experiment("multigate", tmp_path, "--checkpoint", str(smoke_checkpoint), "--episodes", "1")
    rows = _rows(run / "multigate.csv")
    assert [r["gate"] for r in rows] == ["all", "0", "1", "2"]
    _check_flight_rows(rows, 1)
    assert (run / "gate_predictor.g2.pt").is_file()  # watched its own three gates
    traces = np.load(run / "multigate_traces.npz")
    assert traces["cell0_gates"].shape[1:] == (3, 10)


def test_predictor_experiment_mlp_learns(tmp_path):
    run = _experiment("predictor", tmp_path)
    rows = _rows(run / "predictor.csv")
    by = {(r["predictor"], float(r["watched_s"]), float(r["horizon_s"])): float(r["rmse_m"]) for r in rows}
    assert by[("oracle", 0.0, 1.0)] < 1e-6
    assert by[("constant_velocity", 0.0, 1.0)] == by[("constant_velocity", 2.0, 1.0)] > 0.1
    assert by[("mlp", 2.0, 0.5)] < by[("mlp", 0.0, 0.5)]
    assert (run / "predictor_rmse.png").stat().st_size > 0
    assert "RMSE at 0.5 s" in (run / "predictor.md").read_text()
    summary = json.loads((run / "predictor_summary.json").read_text())
    assert summary["experiment"] == "predictor" and summary["wall_s"] > 0
    assert "predictor.csv" in summary["files"]


def test_a_paper_experiment_resumes_with_its_checkpoint_and_methods(
    tmp_path, smoke_checkpoint, gate_predictor
):
    args = ["--checkpoint", str(smoke_checkpoint), "--gate-predictor", gate_predictor, "--episodes", "2"]
    run = _experiment("distance", tmp_path, *args, "--methods", "hympc-nn,high-mpc")
    before = _rows(run / "distance.csv")
    log = run / "distance_episodes.jsonl"
    full = log.read_text().splitlines()
    assert len(full) == 8  # 2 methods x 2 distances x 2 episodes
    log.write_text("\n".join(full[:3]) + "\n" + full[3][:25])  # killed: a torn line, 4 lost
    (run / "traces" / "hympc-nn_distance_m_2.npz").unlink()  # and a trace of episode 0
    (run / "distance.csv").unlink()
    # no --checkpoint, --methods or --gate-predictor: the run's own are flown again
    again = runner.invoke(app, ["eval", "--experiment", "distance", "--resume", str(run)])
    assert again.exit_code == 0, again.output
    after = _rows(run / "distance.csv")
    for a, b in zip(before, after, strict=True):
        a.pop("decision_ms"), b.pop("decision_ms")
        assert a == b
    lines = log.read_text().splitlines()
    assert lines[:4] == [*full[:3], full[3][:25]] and len(lines) == 4 + 5  # 4 lost + 1 torn
    assert sorted(p.name for p in (run / "traces").iterdir()) == [
        "high-mpc_distance_m_2.npz", "high-mpc_distance_m_4.npz",
        "hympc-nn_distance_m_2.npz", "hympc-nn_distance_m_4.npz",
    ]  # fmt: skip
    assert len(json.loads((run / "distance_sessions.json").read_text())) == 2
    from hympc_env.pretrained import find

    shipped = str(find("SwingingGate-v0", "gate_predictor"))
    resume = ["eval", "--experiment", "distance", "--resume", str(run)]
    other = runner.invoke(app, [*resume, "--gate-predictor", shipped])
    assert other.exit_code == 2 and "the run flew --gate-predictor" in other.output
    bad = runner.invoke(
        app, ["eval", "--experiment", "distance", "--resume", str(run), "--set", "env.dt_s=0.01"]
    )
    assert bad.exit_code == 2 and "may not change" in bad.output


def test_the_predictor_experiment_resumes_per_predictor(tmp_path):
    run = _experiment("predictor", tmp_path)
    before = _rows(run / "predictor.csv")
    log = run / "predictor_curves.jsonl"
    first = log.read_text().splitlines()[0]
    log.write_text(first + "\n")  # killed after the first predictor
    again = runner.invoke(app, ["eval", "--experiment", "predictor", "--resume", str(run)])
    assert again.exit_code == 0, again.output
    after = _rows(run / "predictor.csv")
    assert [{k: v for k, v in r.items() if k != "wall_s"} for r in after] == [
        {k: v for k, v in r.items() if k != "wall_s"} for r in before
    ]
    assert after[0]["wall_s"] == before[0]["wall_s"]  # read back, not measured again
    assert log.read_text().splitlines()[0] == first and len(log.read_text().splitlines()) == 3


def test_prediction_rmse_leaves_the_predictor_unchanged():
    env = gym.make("SwingingGate-v0", predictor="mlp", predictor_hidden=16)
    core = env.unwrapped
    before = core.predictors[0].state_dict()
    swings = draw_swings(core.gates[0].model, 2, 0)
    rmse = prediction_rmse(core.predictors[0], core.gates[0].model, swings, 0.02, 4, (0.5, 1.0), 2.0)
    after = core.predictors[0].state_dict()
    assert set(rmse) == {0.5, 1.0} and all(np.isfinite(v) for v in rmse.values())
    assert after["updates"] == before["updates"]
    for key in before["net"]:
        assert np.array_equal(before["net"][key].numpy(), after["net"][key].numpy())
    with pytest.raises(ValueError, match="swing_s"):
        prediction_rmse(core.predictors[0], core.gates[0].model, swings, 0.02, 4, (0.5, 1.0), 0.5)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--experiment", "thrust", *STUB], "--checkpoint"),  # no shipped networks for the stub
        (["--experiment", "nonsense"], "unknown experiment"),
        (["--experiment", "thrust", "--policy", "high-mpc"], "exactly one"),
        (["--experiment", "thrust", "--methods", "high-mpc,ppo"], "unknown method"),
        (["--experiment", "thrust", "--checkpoint", "missing.pt"], "checkpoint not found"),
    ],
)
def test_experiment_errors_are_clear(tmp_path, args, message):
    result = runner.invoke(app, ["eval", *args, "--config", str(SMOKE), "--set", f"run.root={tmp_path}"])
    assert result.exit_code == 2
    assert message in result.output
    assert not (tmp_path / "eval").exists()  # nothing half-written
