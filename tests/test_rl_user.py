"""The env as an RL user meets it (issue 22): the id is the task that eval and bench score,
``info["is_success"]``, the vector env's Gymnasium interface (frames per env, RecordVideo,
call / get_attr / set_attr) and copies of stepped envs that continue identically."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest

import hympc_env
from hympc_env.levels import get_level
from hympc_env.registration import CURRENT_IDS, PREVIOUS_IDS
from hympc_train.config import load_config
from hympc_train.env_setup import env_id_for, prepare_gate_predictor
from hympc_train.evaluate import episode_job

ACTIONS = np.array([[0.3, -0.2], [-0.5, 0.4], [1.0, -1.0], [0.0, 0.0]], dtype=np.float32)


def _config_of(env_id: str):
    """The shipped config whose runs fly ``env_id`` (what a user gives ``--config``)."""
    if env_id.startswith("SwingingGates-"):
        return load_config("multigate")
    level = get_level(env_id)
    return load_config(None) if level.number == 0 else load_config(f"levels/level{level.number}")


def _first_steps(env, seed: int, steps: int = 6) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for k in range(steps):
        out.append(env.step(ACTIONS[k % len(ACTIONS)])[0])
    return np.stack(out)


def _predictor_weights(env) -> list[dict]:
    return [p.net.state_dict() for p in getattr(env.unwrapped, "predictors", []) if hasattr(p, "net")]


def _same_weights(a: list[dict], b: list[dict]) -> bool:
    return len(a) == len(b) and all(
        x.keys() == y.keys() and all(np.array_equal(x[k].numpy(), y[k].numpy()) for k in x)
        for x, y in zip(a, b, strict=True)
    )


@pytest.mark.parametrize("env_id", CURRENT_IDS)
def test_the_id_is_the_task_eval_and_bench_fly(env_id, tmp_path):
    """``gym.make(id)`` and the env of ``eval`` / ``bench`` with the id's shipped config: the
    same predictor weights and the same first steps for the same seed."""
    from hympc_train.bench import training_env_kwargs

    cfg = _config_of(env_id)
    assert env_id_for(cfg).split(":")[-1] == env_id
    job = episode_job(cfg, "hympc-nn", prepare_gate_predictor(cfg, tmp_path, {"predictor": "mlp"}))
    assert job.env_id.split(":")[-1] == env_id
    made = gym.make(env_id)
    flown = gym.make(job.env_id, **job.env_kwargs)
    assert _same_weights(_predictor_weights(made), _predictor_weights(flown))
    if get_level(env_id.replace("Gates-", "Gate-")).task_kwargs:
        assert _predictor_weights(made) and made.unwrapped.predictors[0].updates > 0  # the watched one
    np.testing.assert_array_equal(_first_steps(made, 7), _first_steps(flown, 7))
    bench = gym.make_vec(env_id_for(cfg), num_envs=1, **training_env_kwargs(cfg, tmp_path))
    vec = gym.make_vec(env_id, num_envs=1)
    assert _same_weights(_predictor_weights(bench.envs[0]), _predictor_weights(vec.envs[0]))
    bench.reset(seed=3)
    vec.reset(seed=3)
    for k in range(4):
        a = bench.step(ACTIONS[k : k + 1])[0]
        np.testing.assert_array_equal(a, vec.step(ACTIONS[k : k + 1])[0])


def test_previous_versions_stay_registered_with_the_untrained_predictor():
    assert set(PREVIOUS_IDS) == {
        "SwingingGate-v0",
        "SwingingGates-v0",
        "SwingingGateAgile-v0",
        "SwingingGateUnknown-v0",  # previous worlds (issue 23): cold predictors
        "SwingingGateCourse-v0",
        "SwingingGateWindy-v0",
    }
    for env_id in PREVIOUS_IDS:
        env = gym.make(env_id).unwrapped
        assert env.cfg.predictor_path is None and env.predictors[0].updates == 0
    new = gym.make("SwingingGate-v1", predictor_path=None).unwrapped
    assert new.cfg == gym.make("SwingingGate-v0").unwrapped.cfg


def test_changing_the_predictor_of_a_watched_id_says_how():
    with pytest.raises(hympc_env.ConfigError, match="predictor_path=None"):
        gym.make("SwingingGateAgile-v1", predictor_hidden=16)
    assert (
        gym.make(
            "SwingingGateAgile-v1", predictor_hidden=16, predictor_path=None
        ).unwrapped.cfg.predictor_hidden
        == 16
    )


# --- is_success -------------------------------------------------------------------------------------
def _fly(env, seed: int, action) -> tuple[dict, dict]:
    _, first = env.reset(seed=seed)
    while True:
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return first, info
        assert info["is_success"].dtype == bool and not info["is_success"]


@pytest.mark.parametrize("env_id", ["SwingingGate-v1", "SwingingGates-v1"])
def test_is_success_is_every_gate_within_the_radius_at_the_end(env_id):
    env = gym.make(env_id, predictor="oracle")
    radius = env.unwrapped.cfg.success_radius_m
    seen = set()
    for seed, action in [(0, np.array([-1.0, 0.0], np.float32)), (1, np.array([1.0, -0.9], np.float32))]:
        first, last = _fly(env, seed, action)
        assert first["is_success"].dtype == bool and not first["is_success"]
        assert last["is_success"] == bool(np.all(np.asarray(last["gate_errors_m"]) < radius))
        seen.add(bool(last["is_success"]))
    assert True in seen  # a flight that passes is among them


def test_is_success_in_the_vector_env_is_a_masked_array():
    envs = gym.make_vec("SwingingGate-v1", num_envs=2, predictor="oracle")
    _, info = envs.reset(seed=0)
    assert info["is_success"].dtype == bool and info["_is_success"].all() and not info["is_success"].any()
    ended = np.zeros(2, bool)
    while not ended.all():
        _, _, te, tr, info = envs.step(np.tile(np.array([-1.0, 0.0], np.float32), (2, 1)))
        for i in np.flatnonzero(te | tr):
            ended[i] = True
            assert info["is_success"][i] == bool(np.all(info["gate_errors_m"][i] < 0.4))


def test_sb3_eval_callback_reports_a_success_rate(tmp_path):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import EvalCallback

    from hympc_env.sb3 import make_sb3_vec_env

    train = make_sb3_vec_env("SwingingGate-v1", n_envs=2, seed=0, predictor="oracle")
    evaluation = make_sb3_vec_env("SwingingGate-v1", n_envs=1, seed=100, predictor="oracle")
    callback = EvalCallback(evaluation, n_eval_episodes=2, eval_freq=32, log_path=str(tmp_path), verbose=0)
    PPO("MlpPolicy", train, n_steps=32, batch_size=32, n_epochs=1, seed=0).learn(64, callback=callback)
    assert len(callback._is_success_buffer) == 2
    assert "successes" in np.load(tmp_path / "evaluations.npz").files


# --- the vector env's Gymnasium interface -------------------------------------------------------------
def test_render_gives_a_frame_per_env_and_record_video_writes_one(tmp_path):
    envs = gym.make_vec("SwingingGate-v1", num_envs=3, predictor="oracle", render_mode="rgb_array")
    envs.reset(seed=0)
    frames = envs.render()
    assert isinstance(frames, tuple) and len(frames) == 3
    assert all(f.ndim == 3 and f.shape[2] == 3 and f.dtype == np.uint8 for f in frames)
    pytest.importorskip("moviepy")
    from gymnasium.wrappers.vector import RecordVideo

    recorded = RecordVideo(envs, str(tmp_path / "videos"), episode_trigger=lambda k: k == 0, video_length=5)
    recorded.reset(seed=0)
    for _ in range(6):
        recorded.step(np.zeros((3, 2), np.float32))
    recorded.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


def test_call_get_attr_and_set_attr_reach_the_single_envs():
    envs = gym.make_vec("SwingingGate-v1", num_envs=2, predictor="oracle")
    envs.reset(seed=0)
    assert envs.get_attr("gate_index") == (0, 0)
    states = envs.call("gate_states")
    assert len(states) == 2 and all(
        np.array_equal(s, e.gate_states()) for s, e in zip(states, envs.envs, strict=True)
    )
    assert envs.call("render_mode") == (None, None)  # an attribute through call
    envs.set_attr("fuzz_note", ["a", "b"])
    assert envs.get_attr("fuzz_note") == ("a", "b")
    envs.set_attr("fuzz_note", "c")
    assert envs.get_attr("fuzz_note") == ("c", "c")
    with pytest.raises(ValueError, match="2 values"):
        envs.set_attr("fuzz_note", [1, 2, 3])


# --- copies -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("predictor", ["oracle", "constant_velocity", "mlp"])
@pytest.mark.parametrize("env_id", CURRENT_IDS)
def test_stepped_envs_pickle_and_copy_and_continue_identically(env_id, predictor):
    single = gym.make(env_id, predictor=predictor)
    vector = gym.make_vec(env_id, num_envs=2, predictor=predictor)
    for env, actions in ((single, ACTIONS), (vector, np.stack([ACTIONS, ACTIONS[::-1]], axis=1))):
        env.reset(seed=5)
        for k in range(3):
            env.step(actions[k])
        copies = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
        for k in range(3, 6):
            want = env.step(actions[k % len(actions)])
            for other in copies:
                got = other.step(actions[k % len(actions)])
                np.testing.assert_array_equal(got[0], want[0])
                np.testing.assert_array_equal(got[1], want[1])


# --- standard JSON ------------------------------------------------------------------------------------
def test_jsonio_writes_missing_values_as_null_and_refuses_nothing_else():
    from hympc_train import jsonio

    row = {
        "errors": [0.1, float("inf")],
        "mean": float("nan"),
        "n": np.int64(3),
        "a": np.array([1.0, -np.inf]),
    }
    text = jsonio.dumps(row)
    assert jsonio.strict_loads(text) == {"errors": [0.1, None], "mean": None, "n": 3, "a": [1.0, None]}
    with pytest.raises(ValueError, match="NaN"):
        jsonio.strict_loads('{"x": NaN}')
    assert jsonio.number(None, np.inf) == np.inf and np.isnan(jsonio.number(None))


def test_every_output_file_is_standard_json(search_run, smoke_checkpoint, tmp_path):
    """The search, distill and eval run folders (an eval whose episodes all miss, so that the
    mean time of the successful ones is missing) parse with a strict JSON reader; the episode
    log reads back."""
    from typer.testing import CliRunner

    from hympc_train import jsonio
    from hympc_train.cli import app
    from hympc_train.rollout import EpisodeResult

    result = CliRunner().invoke(
        app,
        ["eval", "--policy", "random", "--config", "smoke", "--episodes", "2",
         "--set", f"run.root={tmp_path}", "--set", "run.progress=false",
         "--set", "env.success_radius_m=0.01"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    folders = [search_run, smoke_checkpoint.parent, *tmp_path.glob("eval/*")]
    files = [f for d in folders for f in d.iterdir() if f.suffix in (".json", ".jsonl")]
    assert {f.suffix for f in files} == {".json", ".jsonl"}
    for f in files:
        for line in f.read_text().splitlines() if f.suffix == ".jsonl" else [f.read_text()]:
            jsonio.strict_loads(line)
    (log,) = tmp_path.glob("eval/*/eval_episodes_random.jsonl")
    (summary,) = tmp_path.glob("eval/*/eval_summary_random.json")
    assert jsonio.strict_loads(summary.read_text())["success_rate"] == 0.0
    assert "null" in summary.read_text()  # the mean time over no successful episode: missing
    values = jsonio.strict_loads(summary.read_text())
    assert values["success_lo"] == 0.0 and 0.0 < values["success_hi"] < 1.0  # Wilson, 0 of 2
    assert values["return_lo"] <= values["return_mean"] <= values["return_hi"]
    for line in log.read_text().splitlines():
        episode = EpisodeResult.from_summary(jsonio.strict_loads(line))
        assert episode.success == all(e < 0.01 for e in episode.gate_errors_m)


# --- outside agents -----------------------------------------------------------------------------------
AGENT_FILE = """
import numpy as np


class Agent:
    def predict(self, obs):
        return np.array([np.nan, 0.0])


def make():
    return Agent()
"""


def test_an_agent_returning_nan_is_named_with_its_values(tmp_path):
    from typer.testing import CliRunner

    from hympc_train.cli import app

    (tmp_path / "nan_agent.py").write_text(AGENT_FILE)
    result = CliRunner().invoke(
        app,
        ["eval", "--agent", f"{tmp_path / 'nan_agent.py'}:make", "--config", "smoke", "--episodes", "1",
         "--set", f"run.root={tmp_path}", "--set", "run.progress=false", "--set", "eval.workers=1"],
    )  # fmt: skip
    assert result.exit_code == 2
    assert "array([nan, 0.])" in " ".join(result.output.split()).replace("[nan,  0.]", "[nan, 0.]")


def test_a_levels_artefact_can_be_an_entry_point(tmp_path):
    import yaml

    from hympc_train.levels_experiment import load_artifacts

    (tmp_path / "nan_agent.py").write_text(AGENT_FILE)
    spec = f"{tmp_path / 'nan_agent.py'}:make"
    file = tmp_path / "artifacts.yaml"
    file.write_text(
        yaml.safe_dump({"SwingingGateWindy-v0": {"mine": spec, "zoo": "hympc_train.agents:load_agent"}})
    )
    assert load_artifacts(str(file)) == {
        "SwingingGateWindy-v0": {"mine": spec, "zoo": "hympc_train.agents:load_agent"}
    }
    file.write_text(yaml.safe_dump({"SwingingGateWindy-v0": {"mine": "no_such_module_xyz:make"}}))
    with pytest.raises(FileNotFoundError, match="module:callable"):
        load_artifacts(str(file))


def test_the_episode_return_is_the_sum_of_the_rewards_in_both_eval_paths():
    from hympc_train.policies import PolicySpec, make_policy
    from hympc_train.rollout import run_episode, run_episodes_vector

    kwargs = {"predictor": "oracle"}
    spec = PolicySpec("constant", constant=(0.0, 0.5))
    env = gym.make("SwingingGate-v1", **kwargs)
    result = run_episode(env, make_policy(spec), 0, 11)
    env.reset(seed=11)
    total, done = 0.0, False
    while not done:
        _, reward, terminated, truncated, _ = env.step(env.unwrapped.decision_to_action(0.0, 0.5))
        total, done = total + reward, terminated or truncated
    assert result.episode_return == pytest.approx(total, abs=0) and result.episode_return != 0.0
    (vector,) = run_episodes_vector("SwingingGate-v1", kwargs, lambda: make_policy(spec), [(0, 11)], 1)
    assert vector.episode_return == result.episode_return


def test_the_levels_metrics_report_the_return_with_its_interval():
    from hympc_train.levels_experiment import _metrics
    from hympc_train.rollout import EpisodeResult

    def episode(k: int, ret: float) -> EpisodeResult:
        return EpisodeResult(k, k, "x", k % 2 == 0, [0.1], [1.0], [k % 2 == 0], False, 50, 0, 1e-4, 0.1, ret)

    m = _metrics([episode(k, float(k)) for k in range(10)], seed=0)
    assert m["return_mean"] == 4.5 and m["return_lo"] < 4.5 < m["return_hi"]
