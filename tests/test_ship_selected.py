"""scripts/ship_pretrained.py --selected: the runs the leaderboard chose on validation seeds,
shipped with their board rows, budgets and how they were chosen."""

import csv
import importlib.util
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _script():
    spec = importlib.util.spec_from_file_location(
        "ship_pretrained", HERE.parent / "scripts" / "ship_pretrained.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _run(folder: Path, argv: list[str], files: dict[str, str]) -> Path:
    folder.mkdir(parents=True)
    (folder / "config.yaml").write_text("level: SwingingGateAgile-v1\nsearch:\n  budget_samples: 3000\n")
    (folder / "meta.json").write_text(json.dumps({"argv": ["hympc-train", *argv], "git_commit": "abc123"}))
    for name, text in files.items():
        (folder / name).write_text(text)
    return folder


def test_the_chosen_runs_ship_with_their_board_rows_budgets_and_choice(tmp_path, monkeypatch):
    search = _run(tmp_path / "runs/search/s1", ["search", "--budget", "3000"], {})
    distill = _run(tmp_path / "runs/distill/d1", ["distill", "--data", str(search)], {"policy.pt": "net"})
    bench = _run(
        tmp_path / "runs/bench/b2", ["bench", "--agent", "ppo"],
        {"model.zip": "zip", "bench_request.json": json.dumps({"timesteps": 1000000, "n_envs": 64})},
    )  # fmt: skip
    board = tmp_path / "board"
    board.mkdir()
    with (board / "levels.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, ["level", "env_id", "method", "success_rate"])
        writer.writeheader()
        for method, s in [("hympc-nn@1", 0.7), ("ppo@2", 0.4), ("ppo@0", 0.9)]:
            writer.writerow(
                {"level": 1, "env_id": "SwingingGateAgile-v1", "method": method, "success_rate": s}
            )
    selected = tmp_path / "selected.json"
    common = {"env_id": "SwingingGateAgile-v1", "episodes": 20, "validation_run": "runs/eval/v"}
    choices = [
        {**common, "method": "hympc-nn", "key": "hympc-nn@1", "artefact": str(distill / "policy.pt"),
         "success": 0.8, "candidates": {"hympc-nn@0": 0.5, "hympc-nn@1": 0.8}},
        {**common, "method": "ppo", "key": "ppo@2", "artefact": str(bench / "model.zip"),
         "success": 0.6, "candidates": {"ppo@0": 0.3, "ppo@2": 0.6}},
    ]  # fmt: skip
    selected.write_text(json.dumps(choices))
    into = tmp_path / "pretrained"
    monkeypatch.setattr(
        sys, "argv", ["ship", "--selected", str(selected), "--board", str(board), "--into", str(into)]
    )
    _script().main()
    policy = json.loads((into / "SwingingGateAgile-v1" / "policy.pt.json").read_text())
    ppo = json.loads((into / "SwingingGateAgile-v1" / "ppo.zip.json").read_text())
    assert (into / "SwingingGateAgile-v1" / "ppo.zip").read_text() == "zip"
    # the board's row of the chosen run, not of the run best on the evaluation seeds (ppo@0)
    assert ppo["evaluation"]["method"] == "ppo@2" and ppo["evaluation"]["success_rate"] == 0.4
    assert ppo["budget"] == {"env_steps": 1000000, "n_envs": 64} and ppo["source_run"] == str(bench)
    assert (
        ppo["chosen"]["candidates"] == {"ppo@0": 0.3, "ppo@2": 0.6}
        and ppo["chosen"]["validation_success"] == 0.6
    )
    assert (
        policy["budget"] == {"search_run": str(search), "search_samples": 3000} and policy["kind"] == "policy"
    )
