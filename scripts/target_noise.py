"""How much of the distillation targets a network can learn: one row per distillation run.

    python scripts/target_noise.py runs/distill/<run> [runs/distill/<run> ...]

For each run (a ``hympc-train distill`` folder, whose ``data_source.txt`` names its search):
the search's samples and episodes, the share of its episodes that passed, and for lambda and
t_p (t_p / T_p, the distillation's units) the targets' variance, their step-to-step noise
(:func:`hympc_train.dataset.target_spread`: what no network of ``o_t`` can follow) and the
networks' held-out MSE (``distill_summary.json``). Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from hympc_train.config import load_config
from hympc_train.dataset import load_dataset, target_spread


def row(run: Path) -> list[str]:
    """The table's row of one distillation run."""
    source = run / "data_source.txt"
    summary = run / "distill_summary.json"
    for path in (source, summary, run / "config.yaml"):
        if not path.is_file():
            raise FileNotFoundError(f"{run}: not a complete distillation ({path.name} missing)")
    data = load_dataset(source.read_text().strip())
    horizon = load_config(run / "config.yaml").env.prediction_horizon_s
    spread = target_spread(data, horizon)
    losses = json.loads(summary.read_text())["losses"]
    episodes = np.unique(data["episode"])
    passed = np.mean([data["success"][data["episode"] == e][0] for e in episodes])
    cells = [run.name, str(len(data["lam"])), str(len(episodes)), f"{passed:.0%}"]
    for key in ("lambda", "tp"):
        s = spread[key]
        cells += [f"{s['variance']:.3f}", f"{s['step_noise']:.3f}", f"{losses[key]['best_val']:.3f}"]
    return cells


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="hympc-train distill run folders")
    args = parser.parse_args(argv)
    head = [
        "distillation",
        "samples",
        "episodes",
        "episodes passed",
        "lambda variance",
        "lambda step noise",
        "lambda held-out MSE",
        "t_p/T_p variance",
        "t_p/T_p step noise",
        "t_p/T_p held-out MSE",
    ]
    try:
        rows = [row(run) for run in args.runs]
    except (FileNotFoundError, KeyError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print("| " + " | ".join(head) + " |")
    print("| " + " | ".join("---" for _ in head) + " |")
    for cells in rows:
        print("| " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
