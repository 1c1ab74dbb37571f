"""Re-save gate predictor files in the current file format (``PREDICTOR_FORMAT``), same floats.

Reads every file given (default: the shipped ``hympc_env/pretrained/*/gate_predictor.pt``),
writes it again with :meth:`MLPPredictor.save`, reads the new file back and checks that every
weight, optimiser moment, normaliser statistic, replay-memory entry, random-generator state and
counter is exactly what the old file held; then updates the manifest next to a shipped file
(``file_sha256``, ``file_format``). Run once when the format changed (issue 26: format 2)::

    python scripts/resave_predictors.py
    python scripts/resave_predictors.py runs/search/<run>/gate_predictor.pt
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path

import numpy as np

from hympc_env.predictors import PREDICTOR_FORMAT, MLPPredictor, read_predictor_file
from hympc_env.pretrained import PRETRAINED_DIR


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if hasattr(a, "detach") or isinstance(a, np.ndarray):
        x = np.asarray(a.detach().numpy() if hasattr(a, "detach") else a)
        y = np.asarray(b.detach().numpy() if hasattr(b, "detach") else b)
        return x.shape == y.shape and np.array_equal(x, y)
    return a == b


def resave(path: Path) -> str:
    old = read_predictor_file(path)
    hidden = int(old["net"]["0.weight"].shape[0])
    predictor = MLPPredictor(float(old["dt"]), hidden=hidden)
    predictor.load_state_dict(old)
    before = predictor.state_dict()
    predictor.save(path)
    new = read_predictor_file(path)
    if new.get("format") != PREDICTOR_FORMAT:
        raise SystemExit(f"{path}: wrote format {new.get('format')!r}")
    again = MLPPredictor(float(new["dt"]), hidden=hidden)
    again.load_state_dict(new)
    if not _same(before, again.state_dict()):
        raise SystemExit(f"{path}: the re-saved predictor differs from the old one")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    manifest = Path(f"{path}.json")
    if manifest.is_file():
        data = json.loads(manifest.read_text())
        data["file_sha256"] = digest
        data["file_format"] = PREDICTOR_FORMAT
        manifest.write_text(json.dumps(data, indent=2) + "\n")
    return digest


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="*", type=Path)
    args = parser.parse_args()
    files = args.files or sorted(PRETRAINED_DIR.glob("*/gate_predictor.pt"))
    for path in files:
        print(f"{path}: format {PREDICTOR_FORMAT}, sha256 {resave(path)}")


if __name__ == "__main__":
    main()
