"""``eval --experiment levels``, its confidence intervals, the new policies and ``level`` configs."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import SMOKE, STUB, run_dir_of
from typer.testing import CliRunner

from hympc_env import LEVELS, ConfigError
from hympc_train.cli import app
from hympc_train.config import load_config
from hympc_train.levels_experiment import (
    BEST_CONSTANT,
    CONSTANT_GRID,
    _write_markdown,
    add_normalised_scores,
    flown_on,
    level_config,
    normalised,
    target_checks,
    training_seeds,
)
from hympc_train.policies import PolicySpec, make_policy
from hympc_train.stats import bootstrap_mean_interval, wilson_interval

ROOT = Path(__file__).resolve().parents[1]


# --- intervals -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "k, n, expected",
    [(0, 10, (0.0, 0.2775)), (10, 10, (0.7225, 1.0)), (5, 10, (0.2366, 0.7634)), (95, 100, (0.8882, 0.9785))],
)
def test_wilson_interval_matches_published_values(k, n, expected):
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(expected[0], abs=1e-4) and hi == pytest.approx(expected[1], abs=1e-4)
    assert all(math.isnan(v) for v in wilson_interval(0, 0))
    for n in (1, 3, 20, 100):  # the interval always holds the rate itself
        assert all(lo <= k / n <= hi for k in range(n + 1) for lo, hi in [wilson_interval(k, n)])


def test_bootstrap_interval_is_deterministic_and_covers_the_mean():
    values = np.random.default_rng(0).normal(1.0, 0.2, size=200)
    lo, hi = bootstrap_mean_interval(values, seed=3)
    assert (lo, hi) == bootstrap_mean_interval(values, seed=3)
    assert lo < values.mean() < hi
    # close to the normal interval +-1.96 s / sqrt(n) for a sample this size
    half = 1.96 * values.std(ddof=1) / math.sqrt(values.size)
    assert hi - lo == pytest.approx(2 * half, rel=0.15)
    assert bootstrap_mean_interval([0.3]) == (0.3, 0.3)
    assert all(math.isnan(v) for v in bootstrap_mean_interval([np.inf, np.nan]))


# --- policies and configs ----------------------------------------------------------------------------


def test_constant_and_random_policies():
    class Core:
        def action_to_decision(self, action):
            return float((action[0] + 1) / 2), float((action[1] + 1) / 2)

    constant = make_policy(PolicySpec("constant", constant=(0.25, 0.4)))
    assert constant.decide(Core(), None)[:2] == (0.25, 0.4)
    with pytest.raises(ValueError, match="decision"):
        make_policy(PolicySpec("constant"))
    rand = make_policy(PolicySpec("random"))
    rand.reset(Core(), seed=5)
    first = [rand.decide(Core(), None)[:2] for _ in range(50)]
    rand.reset(Core(), seed=5)
    assert first == [rand.decide(Core(), None)[:2] for _ in range(50)]
    lams = np.array([d[0] for d in first])
    assert lams.min() >= 0 and lams.max() <= 1 and lams.std() > 0.2


def test_level_key_starts_the_env_from_the_preset(tmp_path):
    level = LEVELS[3]
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump({"level": level.env_id, "env": {"predictor_hidden": 16}}))
    cfg = load_config(path)
    assert cfg.level == level.env_id
    assert cfg.env == level.config(predictor_hidden=16)
    assert load_config(None, ["level=2"]).level == LEVELS[2].env_id
    assert load_config(None, ["level=0"]).level is None
    with pytest.raises(ConfigError, match="unknown level"):
        load_config(None, ["level=SwingingGateNope-v0"])


@pytest.mark.parametrize("level", LEVELS[1:], ids=lambda lv: lv.env_id)
def test_level_config_files_name_the_level_and_fly_its_preset(level):
    path = ROOT / "configs" / "levels" / f"level{level.number}.yaml"
    cfg = load_config(path)
    assert cfg.level == level.env_id and cfg.env_overrides == {}
    assert "env" not in yaml.safe_load(path.read_text())  # the preset's numbers live once
    assert cfg.env == level.config()


def test_a_run_config_records_the_level_and_its_overrides_and_derives_the_env(tmp_path):
    from hympc_train.config import save_config

    level = LEVELS[4]
    cfg = load_config(None, [f"level={level.env_id}", "env.predictor_hidden=16", "env.wind_mean_mps2=1.5"])
    assert cfg.env_overrides == {"predictor_hidden": 16}  # 1.5 is the preset's own wind: no change
    assert cfg.env == level.config(predictor_hidden=16)
    save_config(cfg, tmp_path / "config.yaml")
    saved = yaml.safe_load((tmp_path / "config.yaml").read_text())
    assert saved["level"] == level.env_id and saved["env"] == {"predictor_hidden": 16}
    again = load_config(tmp_path / "config.yaml")
    assert again == cfg and again.env_overrides == cfg.env_overrides
    # moving to another level keeps the overrides and derives that level's env
    moved = level_config(cfg, LEVELS[1])
    assert moved.env == LEVELS[1].config(predictor_hidden=16) and moved.level == LEVELS[1].env_id
    assert cfg.with_env(n_gates=2).env == level.config(predictor_hidden=16, n_gates=2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.env = level.config()  # derived, never set
    # a saved config of before issue 25 (the full env section) loads as its changes
    old = {**saved, "env": _plain(dataclasses.asdict(cfg.env))}
    (tmp_path / "old.yaml").write_text(yaml.safe_dump(old))
    assert load_config(tmp_path / "old.yaml").env_overrides == {"predictor_hidden": 16}


def _plain(kwargs):
    return {k: list(v) if isinstance(v, tuple) else v for k, v in kwargs.items()}


def test_level_config_keeps_the_smoke_changes_on_every_level():
    smoke = load_config(SMOKE)
    moved = level_config(smoke, LEVELS[2])
    assert moved.level == LEVELS[2].env_id
    assert moved.env.predictor_hidden == smoke.env.predictor_hidden == 32
    assert moved.env.gate_models == LEVELS[2].env_kwargs["gate_models"]
    back = level_config(moved, LEVELS[0])
    assert back.level is None and back.env == smoke.env


def test_training_seeds_are_disjoint_from_evaluation_seeds():
    cfg = load_config(None, ["eval.episodes=100"])
    train = {s for _, s in training_seeds(cfg, 200)}
    from hympc_train.evaluate import evaluation_seeds

    assert len(train) == 200 and not train & {s for _, s in evaluation_seeds(cfg, 100)}
    clash = load_config(None, ["eval.episodes=5", "experiments.levels_train_seed=100000"])
    with pytest.raises(ConfigError, match="evaluation seeds"):
        training_seeds(clash, 5)


def test_target_checks():
    rows = [
        {"level": 1, "method": "privileged", "success_rate": 0.97},
        {"level": 1, "method": "random", "success_rate": 0.30},
        {"level": 1, "method": "best-constant", "success_rate": 0.80},
    ]
    t = target_checks(rows, 1)
    assert t["privileged_ok"] and t["random_ok"] and not t["gap_ok"]
    assert t["decider_ok"] is None and t["window_ok"] is None  # no decider flown
    assert target_checks(rows, 2)["privileged_ok"] is None
    rows.append({"level": 1, "method": "decider", "success_rate": 0.70})
    t = target_checks(rows, 1)
    assert not t["decider_ok"] and t["window_ok"] and not t["decider_gap_ok"]  # 70 < 80; 40 >= 40; 10 < 20
    rows[-1]["success_rate"] = 1.0
    t = target_checks(rows, 1)
    assert t["decider_ok"] and t["window_ok"] and t["decider_gap_ok"]


def test_normalised_score_puts_random_at_0_and_the_decider_at_1():
    rows = [
        {"level": 2, "method": m, "success_rate": r, "success_lo": r - 0.1, "success_hi": r + 0.1}
        for m, r in (("random", 0.2), ("planner", 0.5), ("decider", 0.8), ("privileged", 1.0))
    ]
    add_normalised_scores(rows)
    score = {r["method"]: r["score"] for r in rows}
    assert score == pytest.approx({"random": 0.0, "planner": 0.5, "decider": 1.0, "privileged": 4 / 3})
    planner = rows[1]
    assert (planner["score_lo"], planner["score_hi"]) == pytest.approx((1 / 3, 2 / 3))
    assert planner["score_privileged"] == pytest.approx(0.375)
    lo, hi = planner["score_privileged_lo"], planner["score_privileged_hi"]
    assert (lo, hi) == pytest.approx(((0.4 - 0.2) / 0.8, (0.6 - 0.2) / 0.8))
    assert math.isnan(normalised(0.5, 0.3, 0.3)) and math.isnan(normalised(0.5, None, 0.9))


# --- the experiment end to end (smoke config) --------------------------------------------------------


def test_levels_experiment_writes_tables_with_intervals_and_plots(tmp_path):
    """The experiment's machinery on the stub env (the levels' worlds: tests/test_levels.py)."""
    args = [
        "eval",
        "--experiment",
        "levels",
        "--config",
        str(SMOKE),
        "--methods",
        "random,best-constant,planner,decider,privileged",
        "--episodes",
        "1",
        "--set",
        "experiments.levels=[4]",
        "--set",
        "experiments.levels_train_episodes=1",
        "--set",
        f"run.root={tmp_path}",
        "--workers",
        "1",
        *STUB,
    ]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    run = run_dir_of(result.output)
    rows = list(csv.DictReader((run / "levels.csv").open()))
    assert [(r["level"], r["method"]) for r in rows] == [
        (str(n), m) for n in (4,) for m in ("random", "best-constant", "planner", "decider", "privileged")
    ]
    decider = next(r for r in rows if r["method"] == "decider")
    assert decider["score"] in ("1", "")  # normalised by itself (empty: random did as well)
    for r in rows:
        assert r["episodes"] == "1"
        lo, rate, hi = float(r["success_lo"]), float(r["success_rate"]), float(r["success_hi"])
        assert 0 <= lo <= rate <= hi <= 1
    constants = list(csv.DictReader((run / "levels_constants.csv").open()))
    assert len(constants) == len(CONSTANT_GRID)
    best = [r for r in rows if r["method"] == "best-constant"]
    for r in best:
        grid = [c for c in constants if c["level"] == r["level"]]
        assert float(r["success_rate"]) >= 0
        top = max(float(c["success_rate"]) for c in grid)
        label = r["label"]
        chosen = [c for c in grid if f"(lambda {float(c['lambda']):g}, t_p {float(c['t_p_s']):g} s)" in label]
        assert chosen and float(chosen[0]["success_rate"]) == top
    text = (run / "levels.md").read_text()
    assert "Calibration targets" in text and "[95 % CI]" in text and "SwingingGateWindy-v1" in text
    assert "normalised score" in text and "decider >= 80 %" in text
    for name in ("levels_success.png", "levels_paths_L4.png", "levels_summary.json"):
        assert (run / name).stat().st_size > 0
    aggregate = (run / "levels_aggregate.md").read_text()  # one run per method
    assert "## Level 4" in aggregate and "| decider | 1 |" in aggregate
    assert "Across levels [4]" in aggregate or "No aggregate" in aggregate  # 1 episode: decider = random?


@pytest.mark.parametrize(
    "extra, message",
    [
        # every level ships a PPO agent: an artefacts file that lists none for the course
        (
            [
                "--methods",
                "random,ppo",
                "--set",
                "experiments.levels=[3]",
                "--set",
                "experiments.levels_artifacts={tmp}/none.yaml",
            ],
            "needs a trained artefact",
        ),
        (["--set", "experiments.levels=[7]"], "unknown level"),
        (["--set", "experiments.levels_artifacts=missing.yaml"], "not found"),
    ],
)
def test_levels_experiment_errors_before_any_run(tmp_path, extra, message):
    (tmp_path / "none.yaml").write_text("SwingingGateCourse-v1: {}\n")
    extra = [e.replace("{tmp}", str(tmp_path)) for e in extra]
    args = ["eval", "--experiment", "levels", "--config", str(SMOKE), "--set", f"run.root={tmp_path}", *extra]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2
    assert message in result.output
    assert not (tmp_path / "eval").exists()


def test_levels_experiment_resumes_and_adds_methods(tmp_path):
    base = ["eval", "--experiment", "levels", "--episodes", "3", "--workers", "1"]
    sets = ["--set", "experiments.levels=[1]", "--set", f"run.root={tmp_path}", *STUB]
    first = CliRunner().invoke(app, [*base, "--config", str(SMOKE), "--methods", "random", *sets])
    assert first.exit_code == 0, first.output
    run = run_dir_of(first.output)
    full = (run / "levels_episodes.jsonl").read_text().splitlines()
    before = list(csv.DictReader((run / "levels.csv").open()))
    # an interruption: the last episode is lost and the line before it is torn
    (run / "levels_episodes.jsonl").write_text("\n".join(full[:1]) + "\n" + full[1][:20])
    again = CliRunner().invoke(
        app, [*base, "--resume", str(run), "--methods", "random,standard-mpc", "--set", "eval.workers=1"]
    )
    assert again.exit_code == 0, again.output
    rows = list(csv.DictReader((run / "levels.csv").open()))
    assert [r["method"] for r in rows] == ["random", "standard-mpc"]
    same = [k for k in before[0] if k != "decision_ms"]  # a wall time
    assert [rows[0][k] for k in same] == [before[0][k] for k in same]  # same seeds, same episodes
    log = (run / "levels_episodes.jsonl").read_text().splitlines()
    assert log[0] == full[0] and log[1] == full[1][:20]  # kept as it was; the torn line is skipped
    keys = [(r["cell"], r["episode"]) for r in map(json.loads, log[:1] + log[2:])]
    assert len(keys) == len(set(keys)) == 6  # nothing flown twice is logged twice
    assert len(json.loads((run / "levels_sessions.json").read_text())) == 2
    assert sorted(p.name for p in (run / "traces").iterdir()) == ["L1_random.npz", "L1_standard-mpc.npz"]
    bad = CliRunner().invoke(app, [*base, "--resume", str(run), "--set", "env.n_gates=2"])
    assert bad.exit_code == 2 and "may not change" in bad.output


def test_trained_methods_fly_only_where_they_have_an_artefact(tmp_path):
    one, two = LEVELS[1], LEVELS[2]
    artifacts = {one.env_id: {"hympc-nn": "p.pt", "ppo": "m.zip"}}
    assert flown_on("hympc-nn", one, artifacts, None) and not flown_on("hympc-nn", two, artifacts, None)
    assert flown_on("ppo", one, artifacts, None) and not flown_on("ppo", two, artifacts, None)
    assert flown_on("random", two, artifacts, None) and flown_on(BEST_CONSTANT, two, {}, None)
    assert flown_on("hympc-gaussian", two, {}, None) and not flown_on("hympc-gaussian", two, {}, [one])
    row = {"level": 1, "method": "random", "label": "random", "episodes": 2, "success_rate": 0.5,
           "success_lo": 0.1, "success_hi": 0.9, "error_mean_m": 0.2, "error_lo_m": 0.1,
           "error_hi_m": 0.3, "time_mean_s": 1.0, "time_lo_s": 0.9, "time_hi_s": 1.1,
           "mpc_failures": 0, "crashes": 0, "decision_ms": 0.1}  # fmt: skip
    text = _write_markdown([row], [one], tmp_path / "levels.md", {1: ["ppo"]}).read_text()
    assert "Not flown on this level: ppo" in text


def test_without_an_artefacts_file_the_shipped_ones_fly():
    from hympc_train.levels_experiment import load_artifacts

    shipped = load_artifacts(None)
    leaderboard = [
        "SwingingGateAgile-v1",
        "SwingingGateCourse-v1",
        "SwingingGateUnknown-v1",
        "SwingingGateWindy-v1",
    ]
    before = ["SwingingGateCourse-v0", "SwingingGateUnknown-v0", "SwingingGateWindy-v0"]
    assert sorted(shipped) == sorted(leaderboard + before)
    assert sorted(shipped.pop("SwingingGateCourse-v0")) == ["hympc-nn"]  # no PPO on the old course
    for env_id in leaderboard:  # the leaderboard's chosen runs
        assert sorted(shipped[env_id]) == ["hympc-nn", "ppo", "sac"]
    for env_id in before[1:]:
        assert sorted(shipped[env_id]) == ["hympc-nn", "ppo"]
    assert all(Path(p).is_file() for methods in shipped.values() for p in methods.values())
