"""scripts/ship_pretrained.py --selected: the runs the leaderboard chose on validation seeds,
shipped with their board rows, budgets and how they were chosen."""

import csv
import json
import sys
from pathlib import Path

from conftest import load_script


def _script():
    return load_script("ship_pretrained")


def _run(folder: Path, argv: list[str], files: dict[str, str]) -> Path:
    folder.mkdir(parents=True)
    (folder / "config.yaml").write_text("level: SwingingGateAgile-v1\nsearch:\n  budget_samples: 3000\n")
    (folder / "meta.json").write_text(json.dumps({"argv": ["hympc-train", *argv], "git_commit": "abc123"}))
    for name, text in files.items():
        (folder / name).write_text(text)
    return folder


def _ship(tmp_path, monkeypatch) -> tuple[Path, Path, Path, Path]:
    """Ship a hyMPC-NN and a PPO run chosen on validation seeds into ``tmp_path/pretrained``."""
    search = _run(tmp_path / "runs/search/s1", ["search", "--budget", "3000"], {})
    distill = _run(tmp_path / "runs/distill/d1", ["distill", "--data", str(search)], {"policy.pt": "net"})
    bench = _run(
        tmp_path / "runs/bench/b2", ["bench", "--agent", "ppo"],
        {"model.zip": "zip", "bench_request.json": json.dumps({"timesteps": 1000000, "n_envs": 64})},
    )  # fmt: skip
    board = tmp_path / "board"
    board.mkdir()
    with (board / "levels.csv").open("w", newline="") as f:
        writer = csv.DictWriter(
            f, ["level", "env_id", "method", "success_rate", "success_lo", "success_hi", "episodes", "score"]
        )
        writer.writeheader()
        for method, s in [("hympc-nn@1", 0.7), ("ppo@2", 0.4), ("ppo@0", 0.9)]:
            writer.writerow(
                {"level": 1, "env_id": "SwingingGateAgile-v1", "method": method, "success_rate": s,
                 "success_lo": s - 0.1, "success_hi": s + 0.05, "episodes": 100, "score": s / 2}
            )  # fmt: skip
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
    return into, search, distill, bench


def test_the_chosen_runs_ship_with_their_board_rows_budgets_and_choice(tmp_path, monkeypatch):
    into, search, distill, bench = _ship(tmp_path, monkeypatch)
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


def _table_script():
    return load_script("shipped_table")


def test_the_shipped_table_reads_the_manifests(tmp_path, monkeypatch):
    into, search, distill, bench = _ship(tmp_path, monkeypatch)
    table = _table_script()
    rows = table.rows(root=into)
    assert [(r["id"], r["method"]) for r in rows] == [
        ("SwingingGateAgile-v1", "hyMPC-NN"),
        ("SwingingGateAgile-v1", "PPO"),
    ]
    nn, ppo = rows
    assert nn["run"] == str(distill) and nn["budget"] == "3000 search samples"
    assert ppo["budget"] == "1,000,000 steps x 64 envs"
    # the chosen run's board row (ppo@2 at 40 % [30, 45] on 100 episodes), not ppo@0's 90 %
    assert ppo["success"] == "40 % [30, 45] (100 ep.)" and ppo["score"] == "0.20"
    assert ppo["chosen"] == "ppo@2, of 2 runs (30, 60 % on 20 validation ep.)"
    text = table.markdown(rows)
    assert text.count("\n") == 3 and "`SwingingGateAgile-v1` | PPO" in text


def test_the_shipped_table_of_the_package():
    rows = _table_script().rows(["SwingingGate-v0"])
    assert rows == [
        {
            "id": "SwingingGate-v0",
            "method": "hyMPC-NN",
            "run": rows[0]["run"],
            "budget": "-",
            "chosen": "-",
            "success": "100 % (20 ep.)",
            "score": "-",
        }
    ]


def test_the_teacher_student_networks_ship_for_every_level_in_one_file():
    from hympc_env.pretrained import find, manifest
    from hympc_train.nn_policy import NNEnsemble, load

    for env_id in ("SwingingGate-v1", "SwingingGateAgile-v1", "SwingingGateUnknown-v1",
                   "SwingingGateCourse-v1", "SwingingGateWindy-v1"):  # fmt: skip
        path = find(env_id, "hympc-ts")
        assert path is not None and path.name == "hympc-ts.pt", env_id
        policy = load(path)
        assert isinstance(policy, NNEnsemble) and len(policy.members) == 5 and policy.inputs == "full"
        assert manifest(path)["kind"] == "hympc-ts"
