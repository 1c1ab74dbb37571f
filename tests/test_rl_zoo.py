"""rl-zoo3 on the hympc ids with the shipped hyperparameters (issue 22): its train command
runs on ``SwingingGate-v1``, and ``eval --agent`` of a model it trained with ``normalize: true``
feeds the model the normalised observations (skipped where rl-zoo3 is not installed:
``pip install 'hympc[zoo]'``)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("rl_zoo3")

from hympc_train.agents import find_vecnormalize, load_sb3  # noqa: E402
from hympc_train.bench import HYPERPARAMS_DIR, hyperparameters  # noqa: E402


def _zoo_train(tmp_path: Path, conf: Path, steps: int) -> Path:
    """``python -m rl_zoo3.train`` as the README shows it; the saved model's path."""
    logs = tmp_path / "logs"
    cmd = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "SwingingGate-v1",
        "--gym-packages", "hympc_env", "--conf-file", str(conf), "-n", str(steps),
        "--log-folder", str(logs), "--seed", "0", "--device", "cpu", "--eval-freq", "-1",
    ]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=1200, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    (model,) = logs.glob("ppo/SwingingGate-v1_*/SwingingGate-v1.zip")
    return model


def test_the_shipped_hyperparameters_train_with_rl_zoo3(tmp_path):
    model = _zoo_train(tmp_path, HYPERPARAMS_DIR / "ppo.yml", 2048)
    config = (model.parent / "SwingingGate-v1" / "config.yml").read_text()
    assert "n_steps" in config and "512" in config  # rl-zoo3 took the shipped entry
    assert find_vecnormalize(model) is None
    agent = load_sb3(model)
    assert agent.normalizer is None and np.asarray(agent.predict(np.zeros(20, np.float32))).shape == (2,)


def test_eval_agent_feeds_a_normalised_model_normalised_observations(tmp_path):
    entry = {**hyperparameters("ppo", "SwingingGate-v1"), "normalize": True, "n_steps": 256}
    conf = tmp_path / "ppo_normalized.yml"
    conf.write_text(yaml.safe_dump({"SwingingGate-v1": entry}))
    model = _zoo_train(tmp_path, conf, 512)
    stats = find_vecnormalize(model)
    assert stats is not None and stats.parent.name == "SwingingGate-v1"  # rl-zoo3's layout
    agent = load_sb3(model)
    assert agent.normalizer is not None
    seen = []
    predict = agent.model.predict

    def spy(obs, **kwargs):
        seen.append(np.array(obs))
        return predict(obs, **kwargs)

    agent.model.predict = spy
    raw = np.linspace(-3.0, 5.0, 20).astype(np.float32)
    agent.predict(raw)
    want = np.clip(
        (raw - agent.normalizer.obs_rms.mean)
        / np.sqrt(agent.normalizer.obs_rms.var + agent.normalizer.epsilon),
        -agent.normalizer.clip_obs,
        agent.normalizer.clip_obs,
    )
    np.testing.assert_allclose(seen[0], want, rtol=1e-5, atol=1e-5)
    assert not np.allclose(seen[0], raw)


def test_a_model_trained_normalised_without_its_statistics_warns(tmp_path):
    entry = {**hyperparameters("ppo", "SwingingGate-v1"), "normalize": True, "n_steps": 256}
    conf = tmp_path / "ppo_normalized.yml"
    conf.write_text(yaml.safe_dump({"SwingingGate-v1": entry}))
    model = _zoo_train(tmp_path, conf, 512)
    find_vecnormalize(model).unlink()
    with pytest.warns(UserWarning, match="normalize"):
        agent = load_sb3(model)
    assert agent.normalizer is None
