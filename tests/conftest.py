"""Shared fixtures: one smoke search run and one distilled smoke checkpoint per test session,
both on the stub env (``stub_env.py``: the real env's planning API in a world that steps in
microseconds; the tests of the env itself and a few end-to-end ones fly the real env)."""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType

import pytest
from typer.testing import CliRunner

from hympc_train.cli import app

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "configs" / "smoke.yaml"
STUB = ["--set", "env_id=stub_env:StubGate-v0"]
"""``--set`` arguments that fly the stub env instead of the real one."""


def load_script(name: str) -> ModuleType:
    """The module of ``scripts/<name>.py`` (the scripts are not a package)."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # (a dataclass of the script looks its module up there)
    spec.loader.exec_module(module)
    return module


# Spawned workers get this process's sys.path (tests/ included); Ray actors and subprocesses
# get PYTHONPATH, so that they can import the stub too.
os.environ["PYTHONPATH"] = os.pathsep.join(
    [str(ROOT / "tests"), *[p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]]
)


def run_dir_of(output: str) -> Path:
    """The run folder a ``hympc-train`` command printed."""
    for line in output.splitlines():
        if line.startswith("run folder:"):
            return Path(line.split(":", 1)[1].strip().split(";")[0])
    raise AssertionError(f"no run folder in output:\n{output}")


@pytest.fixture(scope="session")
def search_run(tmp_path_factory) -> Path:
    """``hympc-train search`` on the smoke config (dataset and gate_predictor.pt)."""
    root = tmp_path_factory.mktemp("runs")
    result = CliRunner().invoke(app, ["search", "--config", str(SMOKE), "--set", f"run.root={root}", *STUB])
    assert result.exit_code == 0, result.output
    return run_dir_of(result.output)


@pytest.fixture(scope="session")
def smoke_checkpoint(search_run, tmp_path_factory) -> Path:
    """A policy.pt distilled (smoke settings) from the smoke search run."""
    from hympc_train.config import load_config
    from hympc_train.dataset import load_dataset
    from hympc_train.distill import train_policy_networks

    cfg = load_config(SMOKE)
    out = tmp_path_factory.mktemp("distill")
    result = train_policy_networks(load_dataset(search_run), cfg.distill, seed=0, out_dir=out, progress=False)
    return Path(result.checkpoint_path)
