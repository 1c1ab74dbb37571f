"""The README's Python snippets run (issue 22): the env, the vector env, and training with
SB3 and a CleanRL-style loop on the leaderboard's env, with the budgets cut so that the suite
stays short. The rl-zoo3 command is run by ``tests/test_rl_zoo.py``."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
CUTS = {
    "1_000_000 // 8": "48",  # the CleanRL loop: 48 vector steps
    ".learn(1_000_000, callback=callback)": ".learn(1_024, callback=callback)",
    "eval_freq=10_000": "eval_freq=32",
    "n_eval_episodes=5": "n_eval_episodes=1",
    "n_envs=16": "n_envs=2",
    "n_steps=512": "n_steps=256",
    "num_envs=64": "num_envs=4",
    'model.save("ppo_swinging_gate")': "",
}


def test_the_readme_has_the_snippets():
    text = "\n".join(BLOCKS)
    assert len(BLOCKS) >= 5 and "make_sb3_vec_env" in text and 'infos["is_success"]' in text


def test_the_readme_snippets_run_in_order(tmp_path, monkeypatch):
    pytest.importorskip("stable_baselines3")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for block in BLOCKS:
        for old, new in CUTS.items():
            block = block.replace(old, new)
        exec(compile(block, str(README), "exec"), namespace)  # noqa: S102 - the README's own code
    assert "successes" in namespace and "model" in namespace
