"""``hympc-train curve`` (hympc_train/distill_curve.py): hyMPC-NN's validation curve against
search samples, written into the distillation's folder, restartable (stub env)."""

import csv

import pytest
from conftest import SMOKE, STUB, run_dir_of
from typer.testing import CliRunner

from hympc_train.cli import app
from hympc_train.distill_curve import SUMMARY, TABLE, curve_points, read_table


def test_the_points_split_the_samples_evenly_and_end_at_all_of_them():
    assert curve_points(3000, 6) == [500, 1000, 1500, 2000, 2500, 3000]
    assert curve_points(3, 6) == [1, 2, 3]  # fewer samples than points: no repeats
    assert curve_points(40, 1) == [40]
    with pytest.raises(ValueError, match="at least 1"):
        curve_points(40, 0)
    with pytest.raises(ValueError, match="no samples"):
        curve_points(0, 3)


@pytest.fixture
def distilled(search_run, tmp_path):
    result = CliRunner().invoke(
        app,
        [
            "distill",
            "--data",
            str(search_run),
            "--config",
            str(SMOKE),
            "--set",
            f"run.root={tmp_path}",
            *STUB,
        ],
    )
    assert result.exit_code == 0, result.output
    return run_dir_of(result.output)


def _rows(path):
    with path.open() as f:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]


def test_the_curve_distils_from_the_first_samples_and_flies_validation_seeds(distilled):
    runner = CliRunner()
    result = runner.invoke(app, ["curve", "--distill", str(distilled), "--points", "3", "--episodes", "2"])
    assert result.exit_code == 0, result.output
    assert run_dir_of(result.output) == distilled  # it writes into the distillation's folder
    table = read_table(distilled / TABLE)
    from hympc_train.dataset import load_dataset

    n = int(load_dataset((distilled / "data_source.txt").read_text().strip())["lam"].shape[0])
    assert sorted(table) == curve_points(n, 3) and max(table) == n
    assert all(row["episodes"] == 2 and 0 <= row["success_rate"] <= 1 for row in table.values())
    for k in table:  # the last point is the run's own network; the others are distilled again
        assert (distilled / "curve" / f"k{k:05d}" / "policy.pt").is_file() == (k < n)
        assert (distilled / "curve" / f"k{k:05d}" / "eval_summary_hympc-nn.json").is_file()
    import json

    first = json.loads((distilled / "curve" / f"k{min(table):05d}" / "distill_summary.json").read_text())
    assert first["n_train"] + first["n_val"] == min(table)  # distilled from that many samples only

    summary = json.loads((distilled / SUMMARY).read_text())
    assert summary["points"] == sorted(table) and summary["eval_seed"] == 300_000
    seeds = [
        json.loads(line)["seed"]
        for line in (distilled / "curve" / f"k{n:05d}" / "eval_episodes_hympc-nn.jsonl")
        .read_text()
        .splitlines()
    ]
    from hympc_train.config import load_config
    from hympc_train.rollout import episode_seed

    assert seeds == [episode_seed(load_config(SMOKE).bench.eval_seed, k) for k in range(2)]

    # killed after its first point: the restart flies the others, to the same table
    before = _rows(distilled / TABLE)
    lines = (distilled / TABLE).read_text().splitlines(keepends=True)
    (distilled / TABLE).write_text("".join(lines[:2]))
    (distilled / SUMMARY).unlink()
    result = runner.invoke(app, ["curve", "--distill", str(distilled), "--points", "3", "--episodes", "2"])
    assert result.exit_code == 0, result.output
    assert result.output.count("curve: ") == len(before) - 1  # the first point was not flown again
    assert _rows(distilled / TABLE) == before and (distilled / SUMMARY).is_file()

    # a restart with other settings would mix them in one table: an error naming them
    result = runner.invoke(app, ["curve", "--distill", str(distilled), "--points", "2", "--episodes", "2"])
    assert result.exit_code == 2 and "started with points = " in result.output and "delete" in result.output
    assert _rows(distilled / TABLE) == before


def test_a_folder_that_is_not_a_distillation_is_one_line(tmp_path):
    result = CliRunner().invoke(app, ["curve", "--distill", str(tmp_path)])
    assert result.exit_code == 2 and "not a hympc-train distill run folder" in result.output
    (tmp_path / "config.yaml").write_text((SMOKE).read_text())
    result = CliRunner().invoke(app, ["curve", "--distill", str(tmp_path)])
    assert result.exit_code == 2 and "not a complete distillation" in result.output
