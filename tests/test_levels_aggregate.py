"""The levels board over training runs: runs grouped by method, scores aggregated over runs x
levels with the stratified bootstrap (hympc_train/levels_aggregate.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import load_script

from hympc_train import levels_aggregate as agg
from hympc_train.levels_experiment import add_normalised_scores
from hympc_train.stats import wilson_interval

EPISODES = 100


def _rows(table: dict[str, tuple[float, float]]) -> list[dict]:
    """Rows of a board: method -> (success on level 1, success on level 2)."""
    rows = []
    for method, success in table.items():
        for i, level in enumerate((1, 2)):
            lo, hi = wilson_interval(round(success[i] * EPISODES), EPISODES)
            rows.append(
                {
                    "level": level,
                    "method": method,
                    "episodes": EPISODES,
                    "success_rate": success[i],
                    "success_lo": lo,
                    "success_hi": hi,
                }
            )
    add_normalised_scores(rows)
    return rows


BOARD = {
    "random": (0.1, 0.2),
    "decider": (0.9, 0.6),
    "standard-mpc": (0.3, 0.3),
    "ppo@0": (0.5, 0.4),
    "ppo@1": (0.7, 0.2),
    "ppo@2": (0.1, 0.6),
}


def test_runs_are_grouped_by_method_and_averaged_per_level():
    levels = {(r["method"], r["level"]): r for r in agg.per_level(_rows(BOARD))}
    ppo = levels[("ppo", 1)]
    assert ppo["runs"] == 3 and ppo["success_mean"] == pytest.approx((0.5 + 0.7 + 0.1) / 3)
    assert (ppo["success_min"], ppo["success_max"]) == (0.1, 0.7)
    assert ppo["success_lo"] < ppo["success_mean"] < ppo["success_hi"]
    # normalised: (s - random) / (decider - random), level 1: (0.5 - 0.1) / 0.8 ...
    assert ppo["score_mean"] == pytest.approx(np.mean([0.4 / 0.8, 0.6 / 0.8, 0.0]))
    assert ppo["score_lo"] < ppo["score_mean"] < ppo["score_hi"]
    # a method of one run: the Wilson intervals of its episodes, the score's mapped with it
    fixed = levels[("standard-mpc", 2)]
    assert fixed["runs"] == 1 and fixed["success_mean"] == 0.3
    assert (fixed["success_lo"], fixed["success_hi"]) == pytest.approx(wilson_interval(30, EPISODES))
    assert fixed["score_lo"] == pytest.approx((fixed["success_lo"] - 0.2) / 0.4)
    assert agg.base_method("ppo@12") == "ppo" and agg.base_method("decider") == "decider"


def test_the_aggregate_is_the_iqm_and_mean_over_runs_and_levels_with_p_of_improvement():
    rows, levels, left_out = agg.aggregate(_rows(BOARD))
    assert levels == [1, 2] and left_out == []
    by = {r["method"]: r for r in rows}
    ppo_scores = [0.5, 0.75, 0.0, 0.5, 0.0, 1.0]  # level 1 then level 2 ((s - 0.2) / 0.4)
    assert by["ppo"]["mean"] == pytest.approx(np.mean(ppo_scores))
    assert by["ppo"]["iqm"] == pytest.approx(np.mean(sorted(ppo_scores)[1:5]))  # int(0.25 * 6) = 1 cut
    assert by["ppo"]["iqm_lo"] <= by["ppo"]["iqm"] <= by["ppo"]["iqm_hi"]
    # standard MPC scores 0.25 on both levels; 2 of ppo's 3 runs beat it on each
    assert by["ppo"]["p_over_baseline"] == pytest.approx(2 / 3)
    assert by["decider"]["mean"] == 1.0 and by["random"]["mean"] == 0.0
    # one run: the interval comes from its 100 episodes per level (Jeffreys), the references fixed
    assert by["decider"]["iqm_lo"] < 1.0 < by["decider"]["iqm_hi"]
    assert by["random"]["mean_lo"] < 0.0 < by["random"]["mean_hi"]
    # standard MPC: success 0.3 on both levels of 100 episodes, scores 0.25 each; the mean of two
    # draws, (p1 - 0.1) / 0.8 and (p2 - 0.2) / 0.4 with p ~ Beta(30.5, 70.5) (std 0.0455), has a
    # standard deviation of about sqrt(0.00207 / 0.64 + 0.00207 / 0.16) / 2 = 0.064: +- 0.125
    mpc = by["standard-mpc"]
    assert mpc["mean"] == pytest.approx(0.25)
    assert mpc["mean_hi"] - mpc["mean_lo"] == pytest.approx(2 * 1.96 * 0.064, rel=0.15)
    assert "p_over_baseline" not in by["standard-mpc"]


def test_a_method_missing_a_level_or_a_run_is_left_out_and_named(tmp_path):
    rows = [r for r in _rows(BOARD) if not (r["method"] == "ppo@2" and r["level"] == 2)]
    _, levels, _ = agg.aggregate(rows)
    assert levels == [1]  # ppo's three runs are on level 1 only
    files = agg.write(rows, tmp_path)
    text = (tmp_path / "levels_aggregate.md").read_text()
    assert [f.name for f in files] == [
        "levels_aggregate.csv",
        "levels_aggregate.md",
        "levels_verdicts.md",
        "levels_verdicts.csv",
        "levels_aggregate.png",
    ]
    assert "Across levels [1]" in text and "| ppo | 3 |" in text and "## Level 2" in text
    csv_text = (tmp_path / "levels_aggregate.csv").read_text().splitlines()
    assert csv_text[0].startswith("level,method") and any(line.startswith("all,ppo") for line in csv_text)
    assert not any(math.isnan(r["iqm"]) for r in agg.aggregate(rows)[0])


def test_learning_curves_are_the_median_and_quartiles_over_runs_at_shared_steps(tmp_path):
    runs = {0: [0.0, 0.2, 0.6], 1: [0.2, 0.4, 0.8], 2: [0.1, 0.9, 1.0]}
    artefacts = {}
    for k, success in runs.items():
        folder = tmp_path / f"run{k}"
        folder.mkdir()
        (folder / "model.zip").write_bytes(b"")
        lines = ["timesteps,episodes,success_rate,error_mean_m,time_mean_s"]
        steps = (1024, 2048, 3072) if k else (1024, 2048, 3072, 4096)  # run 0 evaluated once more
        lines += [f"{t},5,{s},0.1,1.2" for t, s in zip(steps, [*success, 1.0], strict=False)]
        (folder / "evaluations.csv").write_text("\n".join(lines) + "\n")
        artefacts[f"ppo@{k}"] = str(folder / "model.zip")
    artefacts["hympc-nn"] = "examples/constant_agent.py:make_agent"  # no table: no curve
    tables = agg.evaluation_tables({1: artefacts})
    assert list(tables) == [(1, "ppo")] and len(tables[(1, "ppo")]) == 3
    steps, median, q25, q75 = agg.learning_curve(tables[(1, "ppo")])
    assert steps.tolist() == [1024, 2048, 3072]
    np.testing.assert_allclose(median, [0.1, 0.4, 0.8])
    np.testing.assert_allclose(q25, [0.05, 0.3, 0.7])
    np.testing.assert_allclose(q75, [0.15, 0.65, 0.9])
    files = agg.write(_rows(BOARD), tmp_path, level_artifacts={1: artefacts})
    assert (tmp_path / "levels_learning_curves.png").stat().st_size > 0
    assert tmp_path / "levels_learning_curves.png" in files


def test_the_script_merges_runs_and_scores_an_added_agent_against_the_board(tmp_path):
    import csv

    from hympc_train.levels_experiment import _write_csv

    board, mine = tmp_path / "board", tmp_path / "mine"
    board.mkdir(), mine.mkdir()
    rows = _rows({k: v for k, v in BOARD.items() if "@" not in k})
    _write_csv(rows, board / "levels.csv")
    added = [
        {"level": lv, "method": f"mine@{k}", "success_rate": s, "success_lo": 0.0, "success_hi": 1.0}
        for k, pair in enumerate([(0.5, 0.4), (0.7, 0.2)])
        for lv, s in zip((1, 2), pair, strict=True)
    ]
    _write_csv(added, mine / "levels.csv")  # flown alone: no references, no score in its file
    assert "score" not in next(csv.DictReader((mine / "levels.csv").open()))
    script = load_script("aggregate_levels")
    script.main([str(tmp_path / "out"), str(board), str(mine)])
    text = (tmp_path / "out" / "levels_aggregate.md").read_text()
    assert "| mine | 2 |" in text and "Across levels [1, 2]" in text
    # the merged rows themselves, each run scored against the board's random and decider
    merged = {(r["level"], r["method"]): r for r in csv.DictReader((tmp_path / "out" / "levels.csv").open())}
    assert float(merged[("1", "mine@0")]["score"]) == pytest.approx((0.5 - 0.1) / (0.9 - 0.1))
    assert float(merged[("2", "mine@1")]["score"]) == pytest.approx((0.2 - 0.2) / (0.6 - 0.2))
    table = (tmp_path / "out" / "levels.md").read_text()
    assert "### Level 1: `SwingingGateAgile-v1`" in table and "| mine@0 |" in table
    # a merged board is a board too: merged again with another run, the same rows and scores
    script.main([str(tmp_path / "again"), str(tmp_path / "out"), str(mine)])
    again = (tmp_path / "again" / "levels.csv").read_text()
    assert again == (tmp_path / "out" / "levels.csv").read_text()
    # an older board's single-run row of a method is dropped by name, the runs "mine@k" stay
    single = [
        {"level": lv, "method": "mine", "success_rate": 1.0, "success_lo": 0.0, "success_hi": 1.0}
        for lv in (1, 2)
    ]
    (tmp_path / "old").mkdir()
    _write_csv(single, tmp_path / "old" / "levels.csv")
    script.main([str(tmp_path / "out2"), str(board), str(tmp_path / "old"), str(mine), "--drop", "mine"])
    assert "| mine | 2 |" in (tmp_path / "out2" / "levels_aggregate.md").read_text()
    script.main([str(tmp_path / "out3"), str(board), str(tmp_path / "old"), str(mine)])
    assert "| mine | 3 |" in (tmp_path / "out3" / "levels_aggregate.md").read_text()


def test_search_learning_curves_from_the_distilled_runs_search_logs(tmp_path):
    """hyMPC's curve: the success of the last search episodes against samples, found through
    the distillation's ``--data`` (its meta.json), median and quartiles over runs."""
    import json

    artefacts = {}
    for k, successes in enumerate([[0, 0, 1, 1], [0, 1, 1, 1]]):
        search, distill = tmp_path / f"search{k}", tmp_path / f"distill{k}"
        search.mkdir(), distill.mkdir()
        lines = [
            json.dumps({"episode": i, "success": bool(s), "samples": 50}) for i, s in enumerate(successes)
        ]
        (search / "episodes.jsonl").write_text("\n".join(lines) + "\n")
        (distill / "meta.json").write_text(
            json.dumps({"argv": ["hympc-train", "distill", "--data", str(search / "data")]})
        )
        artefacts[f"hympc-nn@{k}"] = str(distill / "policy.pt")
    artefacts["ppo@0"] = str(tmp_path / "nowhere" / "model.zip")  # not a distilled run
    logs = agg.search_logs({1: artefacts})
    assert list(logs) == [(1, "hympc-nn")] and len(logs[(1, "hympc-nn")]) == 2
    samples, median, q25, q75 = agg.search_curve(logs[(1, "hympc-nn")], window=2, points=4)
    np.testing.assert_array_equal(samples, [50, 100, 150, 200])
    # run 0 over its last 2 episodes: 0, 0, 0.5, 1; run 1: 0, 0.5, 1, 1
    np.testing.assert_allclose(median, [0.0, 0.25, 0.75, 1.0])
    np.testing.assert_allclose(q25, [0.0, 0.125, 0.625, 1.0])
    assert agg.plot_learning_curves({}, tmp_path / "curves.png", logs) == tmp_path / "curves.png"


def test_the_validation_curves_of_distilled_runs_are_read_against_samples(tmp_path):
    """``hympc-train curve``'s ``validation_curve.csv`` next to a run's policy.pt: median and
    quartiles over runs at the samples every run has, in the plot's second row."""
    artefacts = {}
    for k, success in enumerate([[0.2, 0.5, 0.6], [0.4, 0.7, 0.6]]):
        folder = tmp_path / f"distill{k}"
        folder.mkdir()
        lines = ["samples,episodes,success_rate,error_mean_m,time_mean_s,wall_s"]
        lines += [f"{n},10,{v},0.3,1.1,12.5" for n, v in zip((500, 1000, 1500), success, strict=True)]
        (folder / "validation_curve.csv").write_text("\n".join(lines) + "\n")
        artefacts[f"hympc-nn@{k}"] = str(folder / "policy.pt")
    assert agg.evaluation_tables({2: artefacts}) == {}  # not an SB3 run's evaluations.csv
    tables = agg.evaluation_tables({2: artefacts}, "validation_curve.csv")
    assert list(tables) == [(2, "hympc-nn")] and len(tables[(2, "hympc-nn")]) == 2
    samples, median, q25, q75 = agg.learning_curve(tables[(2, "hympc-nn")])
    assert samples.tolist() == [500, 1000, 1500]
    np.testing.assert_allclose(median, [0.3, 0.6, 0.6])
    np.testing.assert_allclose(q25, [0.25, 0.55, 0.6])
    path = tmp_path / "curves.png"
    assert agg.plot_learning_curves({}, path, None, tables) == path and path.stat().st_size > 0


def test_the_improvement_table_has_every_trained_method_against_every_other(tmp_path):
    pairs = {(q["row"], q["column"]): q for q in agg.improvements(_rows(BOARD))}
    assert {r for r, _ in pairs} == {"ppo"}  # the fixed methods are columns only
    assert pairs[("ppo", "standard-mpc")]["p"] == pytest.approx(2 / 3)
    # the decider scores 1 on both levels: one of ppo's 6 run x level scores ties it (level 2, run 2)
    assert pairs[("ppo", "decider")]["p"] == pytest.approx((0 + 0.5 / 3) / 2)
    q = pairs[("ppo", "random")]
    assert q["lo"] <= q["p"] <= q["hi"]
    agg.write(_rows(BOARD), tmp_path)
    text = (tmp_path / "levels_aggregate.md").read_text()
    assert "Probability of improvement P(row > column)" in text and "\n| ppo | " in text
    # and per level: on level 1 ppo's runs score 0.5, 0.75 and 0 against standard MPC's 0.25
    level1 = text.split("## Level 1", 1)[1].split("## Level 2", 1)[0]
    assert "P(row > column) on level 1" in level1
    header, _, ppo_row = [line for line in level1.splitlines() if line.startswith("| ")][-3:]
    cells = dict(zip(header.split(" | ")[1:], ppo_row.split(" | ")[1:], strict=True))
    assert ppo_row.startswith("| ppo |") and cells["standard-mpc"].startswith("0.67 [")
    level1_pairs = {
        (q["row"], q["column"]): q for q in agg.improvements([r for r in _rows(BOARD) if r["level"] == 1])
    }
    assert level1_pairs[("ppo", "standard-mpc")]["p"] == pytest.approx(2 / 3)
    assert level1_pairs[("ppo", "decider")]["p"] == 0.0  # the decider scores 1 there, no run reaches it


def test_a_board_at_0_and_100_percent_has_every_point_inside_its_interval_and_plots(tmp_path):
    # the leaderboard's dry run of 2026-12-18: one episode per method, the planner and the
    # decider at 100 %, standard MPC and hympc-nn's runs at 0 %; its plot raised matplotlib's
    # "'xerr' must not contain negative values" (the planner's upper bound below its score)
    board = {
        "random": (0.0, 0.0),
        "decider": (1.0, 1.0),
        "planner": (1.0, 1.0),
        "standard-mpc": (0.0, 0.0),
        "hympc-nn@0": (0.0, 0.0),
        "hympc-nn@1": (0.0, 0.0),
        "ppo@0": (1.0, 0.0),
        "ppo@1": (1.0, 1.0),
    }
    rows = _rows(board)
    table, _, _ = agg.aggregate(rows)
    for r in table:
        for name in ("iqm", "mean"):
            assert r[f"{name}_lo"] <= r[name] <= r[f"{name}_hi"], (r["method"], name)
        if "p_over_baseline" in r:
            assert r["p_lo"] <= r["p_over_baseline"] <= r["p_hi"], r["method"]
    for r in agg.improvements(rows):
        assert r["lo"] <= r["p"] <= r["hi"], (r["row"], r["column"])
    assert (tmp_path / "levels_aggregate.png") in agg.write(rows, tmp_path)
