"""What the levels board says, pair by pair (hympc_train/levels_verdicts.py)."""

from __future__ import annotations

import csv

import pytest

from hympc_train import levels_aggregate as agg
from hympc_train import levels_verdicts as lv
from tests.test_levels_aggregate import _rows


@pytest.mark.parametrize(
    "lo, hi, word",
    [
        (0.51, 0.9, lv.ABOVE),
        (0.1, 0.49, lv.BELOW),
        (0.5, 0.9, lv.APART),
        (0.2, 0.5, lv.APART),
        (0.5, 0.5, lv.APART),
    ],
)
def test_a_verdict_needs_the_whole_interval_on_one_side_of_a_half(lo, hi, word):
    assert lv.verdict(lo, hi) == word


BOARD = {
    "random": (0.1, 0.2),
    "decider": (0.9, 0.8),
    "planner": (0.8, 0.7),
    "standard-mpc": (0.2, 0.2),
    "best-constant": (0.3, 0.3),
    "hympc-nn@0": (0.60, 0.55),
    "hympc-nn@1": (0.65, 0.50),
    "hympc-nn@2": (0.70, 0.60),
    "ppo@0": (0.60, 0.10),
    "ppo@1": (0.70, 0.70),
    "ppo@2": (0.65, 0.30),
}


def test_each_trained_method_is_set_against_standard_mpc_the_trained_the_planner_and_the_decider(tmp_path):
    rows = _rows(BOARD)
    files = agg.write(rows, tmp_path)
    assert tmp_path / "levels_verdicts.md" in files and tmp_path / "levels_verdicts.csv" in files
    with (tmp_path / "levels_verdicts.csv").open() as f:
        got = {(r["level"], r["row"], r["column"]): r for r in csv.DictReader(f)}
    # hympc-nn's three runs are above standard MPC (20 % of 100 episodes) on both levels
    for level in ("1", "2", "all"):
        assert got[(level, "hympc-nn", "standard-mpc")]["verdict"] == lv.ABOVE
        assert got[(level, "hympc-nn", "decider")]["verdict"] == lv.BELOW
    # ppo's runs spread from 10 to 70 % on level 2: not told apart from hympc-nn there
    assert got[("2", "hympc-nn", "ppo")]["verdict"] == lv.APART
    assert float(got[("2", "hympc-nn", "ppo")]["p"]) == pytest.approx(
        agg.probability_of_improvement(
            [[s] for s in (0.35 / 0.6, 0.3 / 0.6, 0.4 / 0.6)],  # hympc-nn: (s - 0.2) / 0.6
            [[s] for s in (-0.1 / 0.6, 0.5 / 0.6, 0.1 / 0.6)],  # ppo
        )
    )
    # the fixed methods are not rows, and only standard MPC, the planner and the decider columns
    assert {r for _, r, _ in got} == {"hympc-nn", "ppo"}
    assert {c for _, _, c in got} == {"standard-mpc", "planner", "decider", "hympc-nn", "ppo"}
    text = (tmp_path / "levels_verdicts.md").read_text()
    table = text.split("## hympc-nn")[1].split("##")[0]
    against = [line.split(" | ")[0].lstrip("| ") for line in table.splitlines() if line.startswith("| ")][2:]
    assert against == ["standard-mpc", "ppo", "planner", "decider"]
    assert "| level 1 | level 2 | across levels [1, 2] |" in table and "**above** " in table
