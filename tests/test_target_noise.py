"""scripts/target_noise.py: a distillation's targets against their step-to-step noise."""

import json

import pytest
from conftest import SMOKE, STUB, load_script, run_dir_of
from typer.testing import CliRunner

from hympc_train.cli import app
from hympc_train.dataset import load_dataset, target_spread


def _script():
    return load_script("target_noise")


def test_row_of_a_distillation_and_errors(search_run, tmp_path, capsys):
    args = ["distill", "--data", str(search_run), "--config", str(SMOKE), "--set", f"run.root={tmp_path}"]
    result = CliRunner().invoke(app, [*args, *STUB])
    assert result.exit_code == 0, result.output
    run = run_dir_of(result.output)
    script = _script()
    assert script.main([str(run)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 3 and lines[0].startswith("| distillation |")
    cells = [c.strip() for c in lines[2].strip("|").split("|")]
    data = load_dataset(search_run)
    spread = target_spread(data, 1.0)  # smoke: T_p = 1 s
    summary = json.loads((run / "distill_summary.json").read_text())
    for key in ("lambda", "tp"):
        assert summary["targets"][key] == pytest.approx(spread[key])
    assert cells[:3] == [run.name, str(len(data["lam"])), str(len(set(data["episode"].tolist())))]
    assert float(cells[5]) == pytest.approx(spread["lambda"]["step_noise"], abs=5e-4)
    assert float(cells[6]) == pytest.approx(summary["losses"]["lambda"]["best_val"], abs=5e-4)
    assert float(cells[8]) == pytest.approx(spread["tp"]["step_noise"], abs=5e-4)

    assert script.main([str(search_run)]) == 2
    assert "not a complete distillation (data_source.txt missing)" in capsys.readouterr().err
