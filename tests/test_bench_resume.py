"""``hympc-train bench --resume``: a training run killed mid-way (SIGKILL of its process) and
resumed ends with the model of the uninterrupted run, bit for bit (stub env, PPO and SAC)."""

from __future__ import annotations

import csv
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import SMOKE, STUB, run_dir_of
from typer.testing import CliRunner

from hympc_train.cli import app

pytest.importorskip("stable_baselines3")
ROOT = Path(__file__).resolve().parents[1]
STEPS, EVERY = 768, 128


def _args(algo: str, root: Path, native: bool = False, evals: bool = False) -> list[str]:
    """One stub env in this process; or (``native``) the real env, 4 in the native vector env;
    ``evals``: validation evaluations every 256 steps (``--eval-freq``)."""
    envs = (
        ["--n-envs", "4", "--set", "env.predictor=oracle", "--set", "bench.vec_env=native"]
        if native
        else ["--n-envs", "1", *STUB, "--set", "bench.vec_env=subproc"]
    )
    return [
        "bench", "--agent", algo, "--timesteps", str(2 * STEPS if native else STEPS), "--config", str(SMOKE),
        *envs, "--set", f"run.root={root}", "--set", f"bench.checkpoint_every={EVERY}",
        "--set", f"bench.eval_freq={256 if evals else 0}", "--set", "bench.eval_episodes=1",
        "--set", "eval.episodes=1", "--set", "run.progress=false",
    ]  # fmt: skip


def _parameters(path: Path, algo: str) -> dict:
    from hympc_train.registry import ALGOS

    model = ALGOS.get(algo).load().load(str(path), device="cpu")
    return {k: v.clone() for k, v in model.policy.state_dict().items()}


def _episodes(run: Path) -> list[tuple[str, str]]:
    """(return, length) of every logged training episode (the wall-time column differs)."""
    (log,) = (run / "monitor").glob("*.monitor.csv")
    rows = list(csv.DictReader(line for line in log.read_text().splitlines() if not line.startswith("#")))
    return [(r["r"], r["l"]) for r in rows]


@pytest.mark.parametrize(
    ("algo", "native", "evals"),
    [("ppo", False, True), ("sac", False, False), ("ppo", True, False)],
    ids=["ppo-stub-evals", "sac-stub", "ppo-native"],
)
def test_a_killed_training_run_resumes_to_the_uninterrupted_model(algo, native, evals, tmp_path):
    """The native case pickles the vector env mid-episode: drones, gates, predictors and the
    MPC's warm starts, restored into the rebuilt env; it resumes from a copy of the run folder
    elsewhere, with only the files ``leaderboard --pack`` keeps (another machine). With
    validation evaluations, their table and best model end as the uninterrupted run's too."""
    import torch

    whole = CliRunner().invoke(app, _args(algo, tmp_path / "whole", native, evals))
    assert whole.exit_code == 0, whole.output
    reference = run_dir_of(whole.output)

    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT / "tests"), str(ROOT)]),
        "HYMPC_STUB_STEP_DELAY_S": "0.004",  # about 3 s of training: time to kill it mid-way
    }
    code = "import stub_env; from hympc_train.cli import main; main()"
    proc = subprocess.Popen(
        [sys.executable, "-c", code, *_args(algo, tmp_path / "killed", native, evals)],
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 300
    points: list[Path] = []
    while time.monotonic() < deadline and proc.poll() is None:
        points = list((tmp_path / "killed").glob("bench/*/checkpoints/*_steps.zip"))
        if len(points) >= 3 and (points[0].parents[1] / "resume" / "state.pkl").is_file():
            break  # past a resume point, with steps after it to lose
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    assert proc.wait() == -signal.SIGKILL, "the run ended before it was killed"
    run = points[0].parents[1]
    assert (run / "resume" / "state.pkl").is_file() and not (run / "model.zip").exists()
    if native:  # carried elsewhere as a pack carries it: no checkpoints/, tb/
        from hympc_train.leaderboard_carry import packed_files

        moved = tmp_path / "elsewhere" / run.name
        for path in packed_files(run, keep_resume=True):
            (moved / path.relative_to(run)).parent.mkdir(parents=True, exist_ok=True)
            (moved / path.relative_to(run)).write_bytes(path.read_bytes())
        assert not (moved / "checkpoints").exists() and (moved / "resume" / "state.pkl").is_file()
        shutil.rmtree(run)
        run = moved

    again = CliRunner().invoke(app, ["bench", "--resume", str(run)])
    assert again.exit_code == 0, again.output
    assert "resumed at step" in again.output

    mine, theirs = _parameters(run / "model.zip", algo), _parameters(reference / "model.zip", algo)
    assert mine.keys() == theirs.keys()
    for key in theirs:
        assert torch.equal(mine[key], theirs[key]), key
    assert _episodes(run) == _episodes(reference)  # each episode logged once, as uninterrupted
    if evals:
        assert (run / "evaluations.csv").read_text() == (reference / "evaluations.csv").read_text()
        best, best_ref = (
            _parameters(run / "best_model.zip", algo),
            _parameters(reference / "best_model.zip", algo),
        )
        assert all(torch.equal(best[k], best_ref[k]) for k in best_ref)

    done = CliRunner().invoke(app, ["bench", "--resume", str(run)])  # a finished run: evaluation only
    assert done.exit_code == 0, done.output
    assert "resumed at step" not in done.output


def test_resume_of_a_folder_that_is_not_a_training_run_is_one_line(tmp_path):
    result = CliRunner().invoke(app, ["bench", "--resume", str(tmp_path)])
    assert result.exit_code == 2
    assert "not a bench training run folder" in result.output
