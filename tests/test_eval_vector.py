"""``eval.vector_envs``: evaluation episodes flown together in one native vector env give the
results of the per-episode path, episode for episode, in order."""

from __future__ import annotations

import json

import pytest
from conftest import SMOKE, run_dir_of
from typer.testing import CliRunner

from hympc_train.cli import app

runner = CliRunner()
KEYS = ("episode", "seed", "success", "gate_errors_m", "gate_times_s", "steps", "mpc_failures", "crash")


def _episodes(tmp_path, name: str, policy: str, *sets: str) -> list[dict]:
    args = [
        "eval",
        "--policy",
        policy,
        "--episodes",
        "3",
        "--config",
        str(SMOKE),
        "--set",
        f"run.root={tmp_path / name}",
    ]
    for item in ("env.predictor=oracle", *sets):
        args += ["--set", item]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    lines = (run_dir_of(result.output) / f"eval_episodes_{policy}.jsonl").read_text().splitlines()
    return [json.loads(line) for line in lines]


@pytest.mark.parametrize("policy", ["constant", "random"])
def test_vector_eval_equals_the_per_episode_path(tmp_path, policy):
    one_by_one = _episodes(tmp_path, "serial", policy)
    together = _episodes(tmp_path, "vector", policy, "eval.vector_envs=2")  # env 0 flies two episodes
    assert [e["episode"] for e in together] == [0, 1, 2]
    for a, b in zip(one_by_one, together, strict=True):
        assert {k: a[k] for k in KEYS} == {k: b[k] for k in KEYS}
