"""The optional Ray backend: identical results to serial flights, from the API and the CLI."""

from __future__ import annotations

import dataclasses
import json
import sys

import numpy as np
import pytest
from conftest import SMOKE
from conftest import run_dir_of as _run_dir
from typer.testing import CliRunner

from hympc_train.cli import app
from hympc_train.config import load_config
from hympc_train.parallel import EpisodeJob, check_backend, run_episodes
from hympc_train.policies import PolicySpec
from hympc_train.rollout import episode_seed

ray = pytest.importorskip("ray")
runner = CliRunner()
TIMING = ("wall_s", "decision_wall_s", "episode_wall_s", "workers", "backend")


@pytest.fixture(scope="module", autouse=True)
def _ray_shutdown():
    """The first Ray flight starts a local instance (2 CPUs); shut it down after the module."""
    yield
    ray.shutdown()


def _job() -> EpisodeJob:
    cfg = load_config(SMOKE)
    env_kwargs = {**dataclasses.asdict(cfg.env), "predictor": "oracle", "predictor_path": None}
    return EpisodeJob(
        "hympc_env:SwingingGate-v0",
        env_kwargs,
        PolicySpec("high-mpc", tp_grid_step_s=0.2),
        record_samples=True,
        reset_options={"axial_distance_m": 2.0},  # short episodes
    )


def test_ray_actors_match_serial():
    """2 actors, 5 episodes (more than the 2 x 2 in flight): same results in the same order."""
    job = _job()
    seeds = [(k, episode_seed(3, k)) for k in range(5)]
    serial = list(run_episodes(job, seeds, workers=1))
    remote = list(run_episodes(job, seeds, workers=2, backend="ray"))
    assert ray.is_initialized()
    assert [r.episode for r in remote] == [k for k, _ in seeds]
    for a, b in zip(serial, remote, strict=True):
        assert (a.seed, a.success, a.steps, a.mpc_failures) == (b.seed, b.success, b.steps, b.mpc_failures)
        np.testing.assert_array_equal(a.gate_errors_m, b.gate_errors_m)
        np.testing.assert_array_equal(a.gate_times_s, b.gate_times_s)
        assert a.samples.keys() == b.samples.keys() and a.samples["lam"].shape[0] == a.steps
        for key in a.samples:
            np.testing.assert_array_equal(a.samples[key], b.samples[key], err_msg=key)


def _metrics(path) -> str:
    """The summary without wall times and worker settings, as JSON (NaN compares equal)."""
    summary = json.loads(path.read_text())
    return json.dumps({k: v for k, v in summary.items() if k not in TIMING}, sort_keys=True)


def test_cli_eval_ray_equals_local(tmp_path):
    args = ["eval", "--policy", "high-mpc", "--config", str(SMOKE), "--episodes", "2"]
    summaries = {}
    for backend, workers in (("local", "1"), ("ray", "2")):
        root = tmp_path / backend
        result = runner.invoke(
            app, [*args, "--backend", backend, "--workers", workers, "--set", f"run.root={root}"]
        )
        assert result.exit_code == 0, result.output
        path = _run_dir(result.output) / "eval_summary_high-mpc.json"
        assert json.loads(path.read_text())["backend"] == backend
        summaries[backend] = _metrics(path)
    assert summaries["ray"] == summaries["local"]
    assert json.loads(summaries["ray"])["episodes"] == 2


def test_unknown_backend_exits_2(tmp_path):
    for cmd in (["eval", "--policy", "high-mpc"], ["search"], ["eval", "--experiment", "distance"]):
        result = runner.invoke(
            app, [*cmd, "--config", str(SMOKE), "--backend", "nonsense", "--set", f"run.root={tmp_path}"]
        )
        assert result.exit_code == 2, result.output
        assert "unknown backend 'nonsense'" in result.output
    assert not any(tmp_path.iterdir())  # no run folder
    with pytest.raises(ValueError, match="nonsense"):
        run_episodes(_job(), [(0, 0)], backend="nonsense")


def test_missing_ray_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(ImportError, match=r"pip install 'hympc\[ray\]'"):
        check_backend("ray")
    result = runner.invoke(app, ["eval", "--policy", "high-mpc", "--config", str(SMOKE), "--backend", "ray"])
    assert result.exit_code == 2 and "hympc[ray]" in result.output
