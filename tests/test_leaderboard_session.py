"""``scripts/leaderboard_session.sh``: a leaderboard started in the background, stopped, packed
and committed, then started again from the pack in a checkout without ``runs/``, where it
ends; with the fake ``hympc-train`` of tests/fake_hympc_train.py in a scratch git repository."""

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hympc_train import leaderboard as lb

ROOT = Path(__file__).resolve().parents[1]
FAKE = Path(__file__).with_name("fake_hympc_train.py")

pytestmark = pytest.mark.skipif(shutil.which("git") is None or sys.platform != "linux", reason="git, Linux")


def _run(repo: Path, env: dict, *args: str) -> str:
    done = subprocess.run(
        ["bash", "scripts/leaderboard_session.sh", *args], cwd=repo, env=env, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def test_a_session_stops_packs_commits_and_the_next_one_continues(tmp_path):
    repo = tmp_path / "repo"
    (repo / "scripts").mkdir(parents=True)
    shutil.copy(ROOT / "scripts" / "leaderboard_session.sh", repo / "scripts")
    env = {
        **os.environ,
        lb.PROGRAM_ENV: f"{sys.executable} {FAKE}",
        "SNAPSHOT": str(tmp_path / "snapshot"),
        "PYTHONPATH": str(ROOT),  # the driver imports this hympc (the snapshot is of the scratch repo)
        "GIT_AUTHOR_NAME": "t",
        "GIT_AUTHOR_EMAIL": "t@t",
        "GIT_COMMITTER_NAME": "t",
        "GIT_COMMITTER_EMAIL": "t@t",
    }
    for argv in (["init", "-q"], ["add", "-A"], ["commit", "-qm", "init"]):
        subprocess.run(["git", *argv], cwd=repo, env=env, check=True)
    state = repo / "runs" / "levels_leaderboard.state"
    # a plan of level 1 with one run per method, saved before the first start
    lb.load_plan(state, {"levels": (1,), "runs_hympc": 1, "runs_ppo": 1, "runs_sac": 1, "curve_points": 0})

    assert "started at " in _run(repo, {**env, "FAKE_SLEEP": "60"}, "start")
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (repo / "pids.txt").is_file():
        time.sleep(0.1)  # the first commands are asleep
    assert (repo / "runs" / "levels_leaderboard.state.pid").is_file()
    stopped = _run(repo, env, "stop")
    assert "stopped pid" in stopped and "results/levels_leaderboard: the leaderboard's runs at" in stopped
    assert (
        subprocess.run(
            ["git", "status", "--porcelain", "results"], cwd=repo, capture_output=True, text=True
        ).stdout
        == ""
    )
    assert (repo / "results" / "levels_leaderboard" / "PACK.json").is_file()

    shutil.rmtree(repo / "runs")  # the next session's machine: no runs/
    _run(repo, env, "start")
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and lb.running_pid(state.with_name(state.name + ".pid")) is not None:
        time.sleep(0.2)
    out = (repo / "runs" / "levels_leaderboard.out").read_text()
    assert "leaderboard: " in out.splitlines()[-1], out  # it flew the board and ended
    assert "search1_0 continued runs/search/" in out  # the killed search went on from the pack
    assert "unpacked" not in out  # (the unpacking is start's, before the leaderboard)
    assert "validation" in lb.State(state).path.read_text()
