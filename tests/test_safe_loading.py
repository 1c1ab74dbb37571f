"""Files the project loads as data run no code; shipped artefacts are checked against their
manifests before use (issue 26)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

import hympc_env  # noqa: F401
from hympc_env import pretrained
from hympc_env.predictors import PREDICTOR_FORMAT, MLPPredictor, read_predictor_file

ROOT = Path(__file__).resolve().parents[1]


class _RunsACommand:
    """Pickles to ``os.system(command)``: what a malicious predictor file would hold."""

    def __init__(self, command: str) -> None:
        self.command = command

    def __reduce__(self):
        return (os.system, (self.command,))


def test_a_predictor_file_that_would_run_code_is_refused_without_running_it(tmp_path):
    marker = tmp_path / "ran"
    evil = tmp_path / "evil.pt"
    torch.save({"net": _RunsACommand(f"touch {marker}")}, evil)
    with pytest.raises(ValueError) as caught:
        gym.make("SwingingGate-v0", predictor_path=str(evil))
    message = str(caught.value)
    assert "\n" not in message and str(evil) in message and "not plain data" in message
    assert "weights_only" not in message  # torch's advice to load it unsafely is not passed on
    assert not marker.exists()


def test_predictor_files_round_trip_in_the_current_format(tmp_path):
    p = MLPPredictor(0.02, hidden=16, seed=3, memory=50)
    rng = np.random.default_rng(0)
    for _ in range(5):
        p.learn_batch(rng.normal(size=(7, 20)), rng.normal(size=(7, 10)))
    p.save(tmp_path / "p.pt")
    state = read_predictor_file(tmp_path / "p.pt")
    assert state["format"] == PREDICTOR_FORMAT
    assert torch.serialization.get_unsafe_globals_in_checkpoint(str(tmp_path / "p.pt")) == []
    q = MLPPredictor(0.02, hidden=16, seed=9, memory=50)
    q.load_state_dict(state)
    x, y = rng.normal(size=(3, 20)), rng.normal(size=(3, 10))
    p.learn_batch(x, y)
    q.learn_batch(x, y)
    assert all(np.array_equal(a, b) for (a, _), (b, _) in zip(p._weights, q._weights, strict=True))


def test_format_1_files_still_load(tmp_path):
    """Format 1 held numpy arrays: read through the allow-list of numeric array reconstruction."""
    p = MLPPredictor(0.02, hidden=16, seed=1, memory=50)
    p.learn_batch(np.ones((4, 20)), np.zeros((4, 10)))
    torch.save(p.state_dict(), tmp_path / "v1.pt")  # the old writer: numpy arrays inside
    assert torch.serialization.get_unsafe_globals_in_checkpoint(str(tmp_path / "v1.pt"))
    state = read_predictor_file(tmp_path / "v1.pt")
    q = MLPPredictor(0.02, hidden=16, seed=2, memory=50)
    q.load_state_dict(state)
    assert np.array_equal(q.state_dict()["inputs"], p.state_dict()["inputs"])


@pytest.mark.parametrize("path", sorted(pretrained.PRETRAINED_DIR.glob("*/gate_predictor.pt")), ids=str)
def test_shipped_predictors_are_format_2_and_plain_data(path):
    assert read_predictor_file(path)["format"] == PREDICTOR_FORMAT
    assert torch.serialization.get_unsafe_globals_in_checkpoint(str(path)) == []
    assert pretrained.manifest(path)["file_format"] == PREDICTOR_FORMAT


def test_every_torch_load_in_the_project_is_weights_only():
    for path in [
        *ROOT.glob("hympc_env/**/*.py"),
        *ROOT.glob("hympc_train/**/*.py"),
        *ROOT.glob("scripts/*.py"),
        *ROOT.glob("tests/**/*.py"),
        *ROOT.glob("benchmarks/*.py"),
    ]:
        if path.resolve() == Path(__file__).resolve():
            continue  # this test names the call it looks for
        for n, line in enumerate(path.read_text().splitlines(), 1):
            if "torch.load(" in line:
                assert "weights_only=True" in line, f"{path}:{n}: {line.strip()}"


def test_a_tampered_shipped_file_is_refused(tmp_path, monkeypatch):
    copy = tmp_path / "pretrained"
    shutil.copytree(pretrained.PRETRAINED_DIR, copy)
    monkeypatch.setattr(pretrained, "PRETRAINED_DIR", copy)
    assert (
        pretrained.find("SwingingGate-v0", "gate_predictor") == copy / "SwingingGate-v0" / "gate_predictor.pt"
    )
    target = copy / "SwingingGate-v0" / "gate_predictor.pt"
    data = bytearray(target.read_bytes())
    data[-100] ^= 0xFF
    target.write_bytes(bytes(data))
    with pytest.raises(pretrained.TamperedArtifactError) as caught:
        gym.make("SwingingGate-v0", predictor_path="pretrained")
    assert "\n" not in str(caught.value) and str(target) in str(caught.value)
    with pytest.raises(pretrained.TamperedArtifactError):
        pretrained.find("SwingingGate-v0", "gate_predictor")


def test_every_shipped_artefact_matches_its_manifest():
    files = [p for p in pretrained.PRETRAINED_DIR.glob("*/*") if p.suffix in (".pt", ".zip")]
    assert files
    for path in files:
        pretrained.verify(path)
        assert json.loads(Path(f"{path}.json").read_text())["file_sha256"]


def test_the_cli_reports_a_tampered_artefact_in_one_line(tmp_path):
    """``hympc-train`` with the package's shipped networks altered: one line on stderr, exit 2."""
    copy = tmp_path / "pretrained"
    shutil.copytree(pretrained.PRETRAINED_DIR, copy)
    target = copy / "SwingingGate-v0" / "policy.pt"
    data = bytearray(target.read_bytes())
    data[len(data) // 2] ^= 0xFF  # one byte inside the archive flipped
    target.write_bytes(bytes(data))
    code = (
        "import sys; from hympc_env import pretrained; from pathlib import Path; "
        f"pretrained.PRETRAINED_DIR = Path({str(copy)!r}); "
        "sys.argv = ['hympc-train', 'eval', '--policy', 'hympc-nn', '--config', 'smoke', '--episodes', '1']; "
        "from hympc_train.cli import main; main()"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=300
    )
    assert out.returncode == 2, out.stderr[-2000:]
    lines = [line for line in out.stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and str(target) in lines[0]
