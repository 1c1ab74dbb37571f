"""``hympc-train leaderboard --pack/--unpack`` (hympc_train/leaderboard_carry.py): a leaderboard
packed on one machine, unpacked in an empty folder, continues there; with the fake
``hympc-train`` of tests/fake_hympc_train.py."""

import json
import os
import pickle
import sys
import time
from pathlib import Path

import pytest

from hympc_train import leaderboard as lb
from hympc_train.leaderboard_carry import MANIFEST, pack, unpack

FAKE = str(Path(__file__).with_name("fake_hympc_train.py"))


@pytest.fixture
def half_done(tmp_path, monkeypatch):
    """A leaderboard of level 1 (one hyMPC run, three PPO runs) whose ppo1_1 and ppo1_2 were
    killed: ppo1_1 after a resume point, ppo1_2 before any; with the bulky folders SB3 writes."""
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    monkeypatch.setenv(lb.PROGRAM_ENV, f"{sys.executable} {FAKE}")
    plan = lb.load_plan(Path("runs/s.state"), {"levels": (1,), "runs_hympc": 1, "runs_ppo": 3, "runs_sac": 0})
    board = lb.Leaderboard(plan, Path("runs/s.state"), workers=1, threads=1, echo=lambda _: None)
    monkeypatch.setenv("FAKE_STOP", "--agent ppo")  # every PPO run stops, as if killed
    with pytest.raises(RuntimeError, match="3 of 4 jobs failed"):
        board.train()
    monkeypatch.delenv("FAKE_STOP")
    state = lb.State(Path("runs/s.state"))
    done_ppo = Path(state.get("ppo1_0"))
    (done_ppo / "bench_summary.json").write_text("{}")  # ppo1_0 ended
    for key in ("ppo1_0", "ppo1_1", "ppo1_2"):
        folder = Path(state.get(key))
        for name in (
            "checkpoints/ppo_10000_steps.zip",
            "tb/ppo_1/events",
            "evaluations.csv",
            "monitor/vec.monitor.csv",
            "evals/00100000/model.zip",
            "evals/00100000/eval_summary_agent.json",
        ):
            (folder / name).parent.mkdir(parents=True, exist_ok=True)
            (folder / name).write_text(key)
    for key in ("ppo1_0", "ppo1_1"):
        (Path(state.get(key)) / "resume").mkdir()
        (Path(state.get(key)) / "resume" / "state.pkl").write_bytes(pickle.dumps({"num_timesteps": 40960}))
    (Path(state.get("ppo1_1")) / ".resume.tmp").mkdir()
    (Path(state.get("ppo1_1")) / ".resume.tmp" / "model.zip").write_text("half written")
    curve = Path(state.get("curve1_0"))  # the distillation's folder, with its curve's points
    for name in ("curve/k00020/policy.pt", "curve/k00020/distill_summary.json", "curve/gate_predictor.pt"):
        (curve / name).parent.mkdir(parents=True, exist_ok=True)
        (curve / name).write_text(name)
    return tmp_path, board


def _files(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*") if p.is_file()}


def test_a_packed_leaderboard_continues_in_an_empty_folder(half_done, monkeypatch):
    tmp_path, board = half_done
    state = lb.State(Path("runs/s.state"))
    ppo = {k: state.get(k) for k in ("ppo1_0", "ppo1_1", "ppo1_2")}
    out = pack(board, tmp_path / "pack")
    assert out.again == {"ppo1_2": "no resume point yet"}
    assert sorted(out.steps) == ["curve1_0", "distill1_0", "ppo1_0", "ppo1_1", "search1_0"]
    packed = _files(tmp_path / "pack")
    assert not any("/checkpoints/" in f or "/tb/" in f or ".resume.tmp" in f for f in packed)
    assert f"{ppo['ppo1_1']}/resume/state.pkl" in packed  # the unfinished run keeps its resume point
    assert f"{ppo['ppo1_0']}/evaluations.csv" in packed
    assert not any(f.startswith(ppo["ppo1_0"] + "/resume") for f in packed)  # a complete run's is dropped
    assert not any(f.startswith(ppo["ppo1_2"]) for f in packed)
    assert f"{ppo['ppo1_0']}/evals/00100000/eval_summary_agent.json" in packed
    assert f"{ppo['ppo1_0']}/evals/00100000/model.zip" not in packed  # a complete run's eval models
    assert f"{ppo['ppo1_1']}/evals/00100000/model.zip" in packed  # an unfinished run keeps all
    curve = state.get("curve1_0")
    assert f"{curve}/curve/k00020/distill_summary.json" in packed and f"{curve}/policy.pt" in packed
    assert (
        f"{curve}/curve/k00020/policy.pt" not in packed and f"{curve}/curve/gate_predictor.pt" not in packed
    )
    assert {"runs/s.state.plan.json", "runs/s.state.logs/ppo1_1.log", MANIFEST} <= packed
    assert "ppo1_2" not in (tmp_path / "pack/runs/s.state").read_text()  # it trains again
    manifest = json.loads((tmp_path / "pack" / MANIFEST).read_text())
    assert set(manifest["files"]) == packed - {MANIFEST}
    assert ", numpy SIMD " in manifest["machine"]

    there = tmp_path / "there"
    there.mkdir()
    monkeypatch.chdir(there)
    assert unpack(tmp_path / "pack") == len(packed) - 1
    assert unpack(tmp_path / "pack") == 0  # again: nothing to write
    moved = lb.Leaderboard(lb.load_plan(Path("runs/s.state")), Path("runs/s.state"), workers=1, threads=1)
    moved.echo = lambda _: None
    progress = {row["step"]: row["progress"] for row in moved.status()}
    assert progress["ppo1_1"] == "40960 steps (checkpoint)"  # from its resume point: no checkpoints/
    moved.train()
    calls = (there / "calls.txt").read_text().splitlines()
    assert calls[0] == f"bench --resume {ppo['ppo1_1']}"  # continued from its resume point
    assert len(calls) == 2 and "seed=2" in calls[1] and "--resume" not in calls[1]  # trained again
    again = Path(lb.State(Path("runs/s.state")).get("ppo1_2"))
    assert (again / "bench_summary.json").is_file() and not (again / "evaluations.csv").exists()


def test_an_unfinished_step_over_the_size_limit_is_trained_again(half_done):
    tmp_path, board = half_done
    state = lb.State(Path("runs/s.state"))
    (Path(state.get("ppo1_1")) / "resume" / "replay_buffer.pkl").write_bytes(b"0" * 30_000)
    out = pack(board, tmp_path / "pack", max_partial_mb=0.02)
    assert out.again["ppo1_1"].startswith("unfinished, 0 MB > 0.02 MB") and "ppo1_1" not in out.steps
    assert out.summary().startswith("packed 4 steps") and "ppo1_1 (unfinished" in out.summary()
    assert pack(board, tmp_path / "pack").again == {"ppo1_2": "no resume point yet"}  # a pack is replaced
    assert not (tmp_path / "pack" / "stale").exists()


def test_pack_and_unpack_refuse_what_is_not_theirs(half_done, monkeypatch):
    tmp_path, board = half_done
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="is not a pack"):
        pack(board, tmp_path / "other")
    assert (tmp_path / "other" / "notes.txt").read_text() == "mine"
    with pytest.raises(FileNotFoundError, match="is not a pack"):
        unpack(tmp_path / "other")
    pack(board, tmp_path / "pack")
    lb.State(Path("runs/s.state")).put("ppo1_2", "runs/bench/elsewhere")  # the leaderboard went on
    with pytest.raises(FileExistsError, match=r"1 files here differ .*runs/s.state"):
        unpack(tmp_path / "pack")
    assert unpack(tmp_path / "pack", force=True) == 1
    assert "elsewhere" not in Path("runs/s.state").read_text()
    os.remove(tmp_path / "pack" / "runs" / "s.state.plan.json")
    with pytest.raises(FileNotFoundError, match="lacks 1 of its files"):
        unpack(tmp_path / "pack")


def test_the_command_packs_and_unpacks(half_done, monkeypatch):
    from typer.testing import CliRunner

    from hympc_train.cli import app

    tmp_path, _ = half_done
    runner = CliRunner()
    result = runner.invoke(app, ["leaderboard", "--state", "runs/s.state", "--pack", str(tmp_path / "p")])
    assert result.exit_code == 0, result.output
    assert "packed 5 steps" in result.output and "ppo1_2 (no resume point yet)" in result.output
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["leaderboard", "--unpack", str(tmp_path / "p")])
    assert result.exit_code == 0 and "continue with: hympc-train leaderboard" in result.output
    assert (tmp_path / "runs" / "s.state").is_file()
    result = runner.invoke(app, ["leaderboard", "--state", "runs/none.state", "--pack", "p2"])
    assert result.exit_code != 0 and "no leaderboard state runs/none.state" in result.output


def test_a_running_leaderboard_is_neither_packed_nor_started_twice(half_done):
    import subprocess

    tmp_path, board = half_done
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)", "hympc-train"])
    try:
        board.pid_file.write_text(f"{other.pid}\n")
        deadline = time.monotonic() + 20
        while board.running() is None and time.monotonic() < deadline:
            time.sleep(0.05)  # until the child has exec'ed (its command line is hympc's)
        assert board.running() == other.pid
        with pytest.raises(RuntimeError, match=rf"is running \(pid {other.pid}\); stop it first"):
            pack(board, tmp_path / "pack")
        with pytest.raises(RuntimeError, match=rf"already running \(pid {other.pid}\)"):
            board.run()
    finally:
        other.kill()
        other.wait()
    assert board.running() is None  # a stale file after a kill
    pack(board, tmp_path / "pack")
    assert not (tmp_path / "pack" / "runs" / "s.state.pid").exists()
    board.pid_file.write_text("12 not a pid of hympc\n")
    assert board.running() is None
