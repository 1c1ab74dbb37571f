"""Compare two trees of run folders (e.g. the smoke pipeline before and after a change).

    python scripts/compare_runs.py OLD_ROOT NEW_ROOT

Run folders are matched by command and name (their timestamps differ). Every file both trees
hold is compared byte for byte, except what a rerun cannot repeat: wall times (``wall*``,
``seconds``, ``decision_ms``, ``ms per decision``), absolute paths, TensorBoard event files,
the console logs, ``meta.json`` and the PNG/GIF renderings (their pixels are not compared).
CSV, JSON and JSONL files are compared field by field with those fields removed, NPZ files
array by array (the zip's timestamps differ), Markdown tables without their ``ms per
decision`` column. Files only one tree holds are listed. Exit code 1 if anything compared differs.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

SKIP_KEYS = {"decision_ms", "seconds", "root", "checkpoint", "gate_predictor", "data", "files"}
SKIP_SUFFIXES = (".txt", ".png", ".gif", "meta.json", ".log")


def _drop(key: str) -> bool:
    return key in SKIP_KEYS or "wall" in key or key.endswith("_path")


def _clean(value):
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items() if not _drop(k)}
    if isinstance(value, list):
        return [_clean(v) for v in value]
    return value


def _files(root: Path) -> dict[str, Path]:
    out = {}
    for path in root.rglob("*"):
        if path.is_file() and "tfevents" not in path.name:
            parts = list(path.relative_to(root).parts)
            if len(parts) > 1 and "_" in parts[1]:
                parts[1] = parts[1].split("_", 1)[1]  # drop the timestamp
            out["/".join(parts)] = path
    return out


def _table(path: Path) -> list[list[str]]:
    out, drop = [], set()
    for line in path.read_text().splitlines():
        cells = [c.strip() for c in line.split("|")]
        if "ms per decision" in cells:  # a table's head: drop that column in its rows
            drop = {cells.index("ms per decision")}
        elif not line.startswith("|"):
            drop = set()
        out.append([c for i, c in enumerate(cells) if i not in drop])
    return out


def same(a: Path, b: Path) -> bool:
    name = a.name
    if name.endswith(".csv"):

        def rows(p):
            return [{k: v for k, v in r.items() if not _drop(k)} for r in csv.DictReader(p.open())]

        return rows(a) == rows(b)
    if name.endswith(".jsonl"):
        return [_clean(json.loads(x)) for x in a.read_text().splitlines()] == [
            _clean(json.loads(x)) for x in b.read_text().splitlines()
        ]
    if name.endswith(".json"):
        return _clean(json.loads(a.read_text())) == _clean(json.loads(b.read_text()))
    if name.endswith(".yaml"):

        def lines(p):
            return [x for x in p.read_text().splitlines() if not x.strip().startswith("root:")]

        return lines(a) == lines(b)
    if name.endswith(".npz"):
        with np.load(a) as x, np.load(b) as y:
            return sorted(x.files) == sorted(y.files) and all(np.array_equal(x[k], y[k]) for k in x.files)
    if name.endswith(".md"):
        return _table(a) == _table(b)
    return a.read_bytes() == b.read_bytes()


def main(old: str, new: str) -> int:
    fa, fb = _files(Path(old)), _files(Path(new))
    common = sorted(k for k in set(fa) & set(fb) if not k.endswith(SKIP_SUFFIXES))
    print("only in", old, sorted(set(fa) - set(fb)))
    print("only in", new, sorted(set(fb) - set(fa)))
    differ = [k for k in common if not same(fa[k], fb[k])]
    for k in differ:
        print("DIFFERS:", k)
    print(f"{len(common)} files compared, {len(differ)} differ")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
