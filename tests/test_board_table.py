"""scripts/board_table.py: a board's aggregate as one table, a row per method."""

import pytest
from conftest import load_script
from test_levels_aggregate import BOARD, _rows

from hympc_train import levels_aggregate as agg


def _script():
    return load_script("board_table")


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def test_a_row_per_method_with_its_levels_and_its_score_across_levels(tmp_path):
    rows = _rows({**BOARD, "mine@0": (0.2, 0.5), "mine@1": (0.4, 0.3)})
    agg.write(rows, tmp_path)
    lines = _script().table(tmp_path).splitlines()
    head = _cells(lines[0])
    assert head == ["method", "runs", "level 1", "level 2", "IQM (across levels)", "mean (across levels)"]
    body = {_cells(line)[0]: _cells(line) for line in lines[2:]}
    # the references first, then the trained methods, the fixed ones, and an outside agent last
    assert list(body) == ["decider", "ppo", "standard-mpc", "random", "mine"]
    levels = {(r["method"], r["level"]): r for r in agg.per_level(rows)}
    ppo = levels[("ppo", 1)]
    assert body["ppo"][1] == "3"
    assert body["ppo"][2] == (
        f"{100 * ppo['success_mean']:.0f} [{100 * ppo['success_lo']:.0f}, {100 * ppo['success_hi']:.0f}] %"
    )
    across = {r["method"]: r for r in agg.aggregate(rows)[0]}
    assert (
        body["ppo"][4]
        == f"{across['ppo']['iqm']:.2f} [{across['ppo']['iqm_lo']:.2f}, {across['ppo']['iqm_hi']:.2f}]"
    )
    assert body["mine"][1] == "2" and body["mine"][5].startswith(f"{across['mine']['mean']:.2f} [")
    assert body["standard-mpc"][3] == "30 [22, 40] %"  # one run: the Wilson interval of 30 of 100


def test_a_missing_aggregate_is_named(tmp_path):
    with pytest.raises(SystemExit, match="levels_aggregate.csv: no such file"):
        _script().main([str(tmp_path)])
