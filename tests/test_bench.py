"""``hympc-train bench`` (SB3 on the native vector env, on SubprocVecEnv) and outside agents."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import SMOKE, STUB, run_dir_of
from typer.testing import CliRunner

from hympc_train.bench import learning_curve
from hympc_train.cli import app

pytest.importorskip("stable_baselines3")
runner = CliRunner()
HERE = Path(__file__).resolve().parent


def _invoke(*args: str):
    """A command on the smoke config and the stub env (SB3 learns on it in seconds)."""
    return runner.invoke(app, [*args, "--config", str(SMOKE), *STUB])


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory, search_run) -> Path:
    root = tmp_path_factory.mktemp("bench")
    result = _invoke(
        "bench", "--agent", "ppo", "--n-envs", "2", "--timesteps", "256", "--set", f"run.root={root}",
        "--eval-freq", "128", "--set", "bench.eval_episodes=1", "--set", "bench.vec_env=subproc",
        "--gate-predictor", str(search_run / "gate_predictor.pt"),
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    return run_dir_of(result.output)


def test_bench_trains_on_the_native_vector_env_by_default(tmp_path):
    """The real env (oracle predictor: nothing to pre-train), 4 envs in one native vector env
    behind SB3's VecEnv and VecMonitor."""
    result = runner.invoke(
        app,
        ["bench", "--agent", "ppo", "--n-envs", "4", "--timesteps", "128", "--config", str(SMOKE),
         "--set", f"run.root={tmp_path}", "--set", "env.predictor=oracle", "--set", "eval.episodes=1"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    run = run_dir_of(result.output)
    agent = json.loads((run / "agent.json").read_text())
    assert agent["vec_env"] == "native" and agent["n_envs"] == 4 and agent["timesteps"] >= 128
    (monitor,) = (run / "monitor").glob("*.monitor.csv")  # one VecMonitor for the 4 envs
    assert monitor.read_text().splitlines()[1] == "r,l,t,gates_passed"


def test_bench_native_on_an_env_without_a_vector_env_says_what_to_do(tmp_path):
    result = _invoke("bench", "--agent", "ppo", "--timesteps", "64", "--set", f"run.root={tmp_path}")
    assert result.exit_code != 0
    assert "bench.vec_env=subproc" in result.output


def test_bench_ppo_trains_on_subprocess_envs_and_evaluates(ppo_run):
    agent = json.loads((ppo_run / "agent.json").read_text())
    assert agent["algo"] == "ppo" and agent["n_envs"] == 2 and agent["timesteps"] >= 256
    assert agent["env_id"] == STUB[1].split("=", 1)[1]
    monitors = sorted((ppo_run / "monitor").glob("*.monitor.csv"))
    assert len(monitors) == 2  # one Monitor per subprocess env
    assert (ppo_run / "model.zip").is_file() and (ppo_run / "learning_curve.png").stat().st_size > 0
    assert list((ppo_run / "checkpoints").glob("ppo_*_steps.zip"))
    curve = learning_curve(ppo_run / "monitor", n_gates=1)
    assert curve["timesteps"].size == curve["success"].size
    summary = json.loads((ppo_run / "bench_summary.json").read_text())
    assert summary["policy"] == "ppo" and summary["episodes"] == 2
    assert 0.0 <= summary["success_rate"] <= 1.0
    hp = agent["hyperparameters"]  # smoke.yaml's bench fields over the shipped ppo.yml
    assert hp["n_steps"] == 64 and hp["policy_kwargs"] == {"net_arch": [32, 32]} and hp["gamma"] == 0.99
    from hympc_train.jsonio import strict_loads

    for f in [*ppo_run.glob("*.json"), *ppo_run.glob("*.jsonl")]:  # standard JSON
        for line in f.read_text().splitlines() if f.suffix == ".jsonl" else [f.read_text()]:
            strict_loads(line)


def test_bench_logs_training_and_evaluation_to_tensorboard(ppo_run):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    rows = (ppo_run / "evaluations.csv").read_text().splitlines()
    assert rows[0].startswith("timesteps,episodes,success_rate") and len(rows) >= 2
    assert (ppo_run / "best_model.zip").is_file()
    (events,) = (ppo_run / "tb").glob("ppo_*")
    acc = EventAccumulator(str(events))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {"eval/success_rate", "train/value_loss", "rollout/ep_rew_mean"} <= tags


def test_saved_model_evaluates_identically_through_eval(ppo_run, tmp_path, search_run):
    result = _invoke(
        "eval", "--agent", str(ppo_run / "model.zip"), "--set", f"run.root={tmp_path}",
        "--gate-predictor", str(search_run / "gate_predictor.pt"),
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    again = json.loads((run_dir_of(result.output) / "eval_summary_ppo.json").read_text())
    first = json.loads((ppo_run / "eval_summary_ppo.json").read_text())
    for key in ("success_rate", "error_mean_m", "time_mean_s", "mpc_failures", "per_gate"):
        assert again[key] == first[key], key


@pytest.mark.parametrize(
    "spec",
    ["agents_for_tests:make_constant_agent", str(HERE / "agents_for_tests.py") + ":make_constant_agent"],
)
def test_entry_point_agent_is_evaluated(spec, tmp_path):
    result = _invoke(
        "eval", "--agent", spec, "--episodes", "2", "--workers", "2", "--set", f"run.root={tmp_path}"
    )
    assert result.exit_code == 0, result.output
    summary = json.loads((run_dir_of(result.output) / "eval_summary_make_constant_agent.json").read_text())
    assert summary["episodes"] == 2 and summary["policy"] == "make_constant_agent"
    assert summary["agent"] == spec and 0.0 <= summary["success_rate"] <= 1.0


@pytest.mark.parametrize(
    "spec, message",
    [
        ("missing/model.zip", "agent model not found"),
        ("agents_for_tests:no_such_function", "has no callable"),
        ("no_such_module_xyz:make", "cannot import module"),
        ("agents_for_tests:make_nothing", "has no predict"),
        ("agents_for_tests:make_nan_agent", "expected 2 finite numbers"),
    ],
)
def test_bad_agents_are_clear_errors(spec, message, tmp_path):
    result = _invoke("eval", "--agent", spec, "--episodes", "1", "--set", f"run.root={tmp_path}")
    assert result.exit_code == 2, result.output
    assert message in result.output


def test_bench_rejects_unknown_algorithm(tmp_path):
    result = _invoke("bench", "--agent", "dqn", "--set", f"run.root={tmp_path}")
    assert result.exit_code == 2
    assert "dqn" in result.output


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_every_current_id_has_its_own_shipped_hyperparameters(algo):
    import yaml

    from hympc_env.registration import CURRENT_IDS
    from hympc_train.bench import HYPERPARAMS_DIR

    table = yaml.safe_load((HYPERPARAMS_DIR / f"{algo}.yml").read_text())
    assert set(CURRENT_IDS) <= set(table)


def test_a_run_on_the_registered_task_evaluates_with_the_shipped_predictor(tmp_path):
    """bench trains the registered task with its shipped predictor ("pretrained") and hands
    that name to the evaluation: it is the id's predictor, not a file to look for (the
    evaluation of a 1M-step PPO run failed on it with "checkpoint not found: pretrained")."""
    from hympc_train.config import load_config
    from hympc_train.env_setup import gate_predictor_path

    cfg = load_config(HERE.parent / "configs" / "paper.yaml")
    assert gate_predictor_path(cfg, tmp_path, "pretrained") == "pretrained"
    with pytest.raises(FileNotFoundError, match="not found"):
        gate_predictor_path(cfg, tmp_path, str(tmp_path / "missing.pt"))


def test_a_course_predictor_is_found_by_its_per_gate_files(tmp_path):
    """A course's predictor is one file per gate (``gate_predictor.g<i>.pt``): the path that
    names them all is found when every gate's file is there, and a missing gate is named. The
    validation of the course's runs 1-4 (each with the predictor it watched itself) failed with
    "checkpoint not found: .../gate_predictor.pt" before."""
    from hympc_env.predictors import predictor_file
    from hympc_train.config import load_config
    from hympc_train.env_setup import gate_predictor_path

    cfg = load_config(HERE.parent / "configs" / "levels" / "level3.yaml")
    n = cfg.env.n_gates
    assert n > 1
    path = tmp_path / "gate_predictor.pt"
    for i in range(n - 1):
        Path(predictor_file(path, i, n)).write_bytes(b"")
    with pytest.raises(FileNotFoundError, match=rf"gate_predictor\.g{n - 1}\.pt"):
        gate_predictor_path(cfg, tmp_path, str(path))
    Path(predictor_file(path, n - 1, n)).write_bytes(b"")
    assert gate_predictor_path(cfg, tmp_path, str(path)) == str(path)


def test_a_subprocess_run_trains_without_resume_points(ppo_run):
    """Subprocess envs live in other processes: the run trains and checkpoints, and takes no
    resume points (hympc_train/sb3_resume.py; tests/test_bench_resume.py resumes in-process runs)."""
    assert list((ppo_run / "checkpoints").glob("ppo_*_steps.zip"))
    assert not (ppo_run / "resume").exists()


def test_off_policy_gradient_steps_come_from_the_shipped_file_or_the_config():
    """The levels' SAC entries ship 16 gradient steps per vector step (sac.yml), ids without
    the key get SB3's 1, and ``bench.off_policy_gradient_steps`` overrides both."""
    from hympc_train.bench import model_settings
    from hympc_train.config import load_config

    cfg = load_config(HERE.parent / "configs" / "paper.yaml")
    assert model_settings("sac", cfg, "SwingingGateAgile-v1")["gradient_steps"] == 16
    assert model_settings("sac", cfg, "SwingingGate-v1")["gradient_steps"] == 1
    assert model_settings("ppo", cfg, "SwingingGateAgile-v1")["n_steps"] == 128
    cfg = load_config(HERE.parent / "configs" / "paper.yaml", ["bench.off_policy_gradient_steps=4"])
    assert model_settings("td3", cfg, "SwingingGateAgile-v1")["gradient_steps"] == 4
