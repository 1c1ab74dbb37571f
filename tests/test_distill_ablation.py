"""scripts/distill_ablation.py: every cell is a valid distillation, and the committed records
(results/distill_ablation) give the table docs/BENCHMARK.md shows."""

from pathlib import Path

from conftest import ROOT, load_script

from hympc_train.config import load_config


def test_every_cell_is_a_valid_distillation_or_names_one():
    ablation = load_script("distill_ablation")
    for name, cell in ablation.CELLS.items():
        if cell.sets is not None:
            load_config(ROOT / "configs" / "levels" / "level1.yaml", list(cell.sets))  # valid keys and values
        else:
            assert cell.source == "board" or ablation.CELLS[cell.source].sets is not None, name


def test_the_committed_records_give_benchmarks_table(monkeypatch):
    ablation = load_script("distill_ablation")
    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(ablation, "ROOT", Path("results/distill_ablation/distill"))
    monkeypatch.setattr(ablation, "FLIGHTS", Path("results/distill_ablation/eval"))
    rows = [line for line in ablation.table().splitlines()[2:]]
    text = (ROOT / "docs" / "BENCHMARK.md").read_text()
    assert len(rows) >= 10 and all(row in text for row in rows)
