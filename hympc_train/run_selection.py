"""Which training run of a method to ship, chosen on validation seeds (SPEC section 11).

The leaderboard flies every run of a trained method (``ppo@0``, ``ppo@1``, ...) twice: on
validation seeds (``eval.seed`` of the validation run, disjoint from the evaluation seeds) to
choose, and on the evaluation seeds to score. :func:`select` reads the validation run's rows
and picks, per level and method, the run with the highest validation success; a tie goes to the
lower mean traversal error on the same episodes (as the best constant's), then to the lower run
index, so the choice never looks at the evaluation seeds and is the same on every machine.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from hympc_train.levels_aggregate import RUN, base_method


def run_index(key: str) -> int:
    """``ppo@3`` -> 3; a method without ``@`` is run 0."""
    _, at, index = key.partition(RUN)
    return int(index) if at else 0


def _error(row: dict[str, Any]) -> float:
    """A row's mean traversal error (m); infinite where it has none (no gate crossed)."""
    try:
        error = float(row.get("error_mean_m", ""))
    except ValueError:
        return math.inf
    return error if math.isfinite(error) else math.inf


def select(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per level and trained method (the methods whose keys carry ``@``): the chosen
    ``key``, its validation ``success`` and ``episodes``, and every run's success
    (``candidates``, key -> success), sorted by level and method."""
    groups: dict[tuple[int, str], list[dict[str, Any]]] = {}
    for r in rows:
        if RUN in r["method"]:
            groups.setdefault((int(r["level"]), base_method(r["method"])), []).append(r)
    out = []
    for (level, method), runs in sorted(groups.items()):
        best = max(runs, key=lambda r: (float(r["success_rate"]), -_error(r), -run_index(r["method"])))
        out.append(
            {
                "level": level,
                "env_id": best.get("env_id", ""),
                "method": method,
                "key": best["method"],
                "success": float(best["success_rate"]),
                "episodes": int(float(best["episodes"])),
                "candidates": {
                    r["method"]: float(r["success_rate"])
                    for r in sorted(runs, key=lambda r: run_index(r["method"]))
                },
            }
        )
    return out


def read_levels_csv(run_dir: Path) -> list[dict[str, Any]]:
    """The rows of a levels run's ``levels.csv``."""
    path = Path(run_dir) / "levels.csv"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: not found (a levels run folder has one when it is complete)")
    with path.open() as f:
        return list(csv.DictReader(f))
