"""Compare the episodes two runs of an experiment both hold (e.g. a sample of a leaderboard's
cells re-flown with the same seeds by newer code).

    python scripts/compare_episodes.py OLD/levels_episodes.jsonl NEW/levels_episodes.jsonl

Episodes are matched by their cell fields (``level``, ``cell``, ``value``), episode and seed;
every field but the wall times (``decision_wall_s``, ``wall_s``) must be equal. Prints the
count of matched episodes and each that differs; exit code 1 if any differs or none match.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

CELL = ("level", "cell", "value")
WALL = {"decision_wall_s", "wall_s"}


def _episodes(path: Path) -> dict[tuple, dict]:
    out = {}
    for line in path.read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue  # a torn line
        key = (*(row.get(k) for k in CELL), row["episode"], row["seed"])
        out[key] = {k: v for k, v in row.items() if k not in WALL}
    return out


def main(old: str, new: str) -> int:
    a, b = _episodes(Path(old)), _episodes(Path(new))
    common = sorted(set(a) & set(b), key=str)
    differ = [k for k in common if a[k] != b[k]]
    for k in differ:
        fields = sorted(f for f in set(a[k]) | set(b[k]) if a[k].get(f) != b[k].get(f))
        print("DIFFERS:", k, fields)
    print(f"{len(common)} episodes in both, {len(differ)} differ")
    return 1 if differ or not common else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
