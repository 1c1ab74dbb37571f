"""The optional Ray backend: identical results to serial flights, from the API and the CLI, on a
local instance and on a two-node cluster; actors importing other hympc code are an error."""

from __future__ import annotations

import dataclasses
import inspect
import json
import logging
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import SMOKE, STUB
from conftest import run_dir_of as _run_dir
from typer.testing import CliRunner

from hympc_train.cli import app
from hympc_train.config import load_config
from hympc_train.dataset import load_dataset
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
        "stub_env:StubGate-v0",  # the real env's planning API, stepping in microseconds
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
    args = ["eval", "--policy", "high-mpc", "--config", str(SMOKE), "--episodes", "2", *STUB]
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


def test_actors_importing_other_hympc_code_are_an_error(tmp_path):
    """A copy of hympc with one changed line in the driver's current folder (which Ray puts
    first on the actors' sys.path): the actors' code differs from the driver's, an error."""
    root = Path(__file__).resolve().parents[1]
    for package in ("hympc_env", "hympc_train"):
        shutil.copytree(root / package, tmp_path / package, ignore=shutil.ignore_patterns("__pycache__"))
    with (tmp_path / "hympc_env" / "__init__.py").open("a") as f:
        f.write("# another checkout\n")
    script = tmp_path / "driver" / "fly.py"  # not in the copy's folder, so the driver imports `root`
    script.parent.mkdir()
    script.write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(root / 'tests')!r})\n"
        "from test_ray_backend import _job\n"
        "from hympc_train.parallel import run_episodes\n"
        "list(run_episodes(_job(), [(0, 0)], workers=1, backend='ray'))\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")])}
    env.pop("RAY_ADDRESS", None)
    proc = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode != 0
    assert "import other hympc code" in proc.stderr, proc.stderr[-3000:]


@pytest.fixture
def two_node_cluster():
    """A Ray cluster of two nodes with one CPU each, on this machine (no Ray instance before)."""
    from ray.cluster_utils import Cluster

    ray.shutdown()  # the local instance of the tests above
    kwargs = {"initialize_head": True, "head_node_args": {"num_cpus": 1, "include_dashboard": False}}
    if "enable_token_auth" in inspect.signature(Cluster).parameters:
        kwargs["enable_token_auth"] = False  # no token file in the home folder
    cluster = Cluster(**kwargs)
    try:
        cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        yield cluster
    finally:
        ray.shutdown()
        cluster.shutdown()


def _ray_nodes(caplog) -> list[str]:
    """The node ids the Ray backend logged for the results consumed, then clear the log."""
    nodes = [r.ray_node_id for r in caplog.records if hasattr(r, "ray_node_id")]
    caplog.clear()
    return nodes


def test_two_node_cluster_search_and_eval_equal_local(tmp_path, two_node_cluster, caplog):
    """search and eval through --backend ray --address <2-node cluster> equal the local backend,
    and the episodes are flown on both nodes (2 actors of 1 CPU each: one per node)."""
    caplog.set_level(logging.DEBUG, logger="hympc_train.parallel")
    ray_args = ["--backend", "ray", "--workers", "2", "--address", two_node_cluster.address]
    local_args = ["--backend", "local", "--workers", "1"]
    common = ["--config", str(SMOKE), "--set", "run.progress=false", "--set", "search.budget_samples=70"]
    common += STUB
    runs, nodes = {}, {}
    for name, args in (("local", local_args), ("ray", ray_args)):
        for cmd in (["search"], ["eval", "--policy", "high-mpc", "--episodes", "2"]):
            root = tmp_path / name / cmd[0]
            result = runner.invoke(app, [*cmd, *common, *args, "--set", f"run.root={root}"])
            assert result.exit_code == 0, result.output
            runs[name, cmd[0]] = _run_dir(result.output)
            nodes[name, cmd[0]] = found = _ray_nodes(caplog)
            assert (name == "ray") == bool(found)
    cluster_nodes = {node["NodeID"] for node in ray.nodes() if node["Alive"]}
    assert len(cluster_nodes) == 2
    a, b = load_dataset(runs["local", "search"]), load_dataset(runs["ray", "search"])
    assert a["lam"].shape == (70,) and len(set(a["episode"].tolist())) >= 2  # 2 episodes at least
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    summary = {name: _metrics(runs[name, "eval"] / "eval_summary_high-mpc.json") for name in ("local", "ray")}
    assert summary["ray"] == summary["local"]
    for cmd in ("search", "eval"):
        assert set(nodes["ray", cmd]) == cluster_nodes, (cmd, nodes["ray", cmd])
