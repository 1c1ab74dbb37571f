"""Import hygiene, checked in a fresh interpreter: loading a config needs neither torch nor the
trainer, inference (``hympc_train.nn_policy``) does not import the trainer, and the env loads
CasADi only when a CasADi solver is chosen."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "configs" / "smoke.yaml"
WATCHED = ("torch", "hympc_train.distill", "hympc_train.collect", "casadi")


def imported_after(code: str) -> list[str]:
    """Which of :data:`WATCHED` are in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps([m for m in {WATCHED!r} if m in sys.modules]))"
    done = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, env=dict(os.environ), check=False
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_loading_a_config_imports_neither_torch_nor_the_trainer():
    code = (
        "from hympc_train.config import load_config\n"
        "load_config(None, [])\n"
        f"load_config({str(SMOKE)!r}, [])\n"
    )
    assert imported_after(code) == []


def test_casadi_is_imported_only_when_a_casadi_solver_is_chosen():
    assert "casadi" not in imported_after("import hympc_env")
    step = (
        "import gymnasium as gym, numpy as np, hympc_env\n"
        "env = gym.make('SwingingGate-v1', predictor='oracle')\n"
        "env.reset(seed=0)\n"
        "env.step(np.zeros(2, dtype=np.float32))\n"
    )
    assert "casadi" not in imported_after(step)  # the default iLQR flies without it
    assert "casadi" in imported_after(
        step.replace("predictor='oracle'", "predictor='oracle', mpc_solver='ipopt'")
    )


def test_nn_policy_does_not_import_the_trainer():
    loaded = imported_after("import hympc_train.nn_policy")
    assert "hympc_train.distill" not in loaded and "hympc_train.collect" not in loaded


def test_eval_bench_and_experiments_do_not_import_the_search():
    code = "import hympc_train.evaluate, hympc_train.bench, hympc_train.experiments, "
    code += "hympc_train.levels_experiment"
    assert "hympc_train.collect" not in imported_after(code)
