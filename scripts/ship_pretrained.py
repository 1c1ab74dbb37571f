"""Copy a trained artefact into the package (``hympc_env/pretrained/<EnvId>/``) with its manifest.

    python scripts/ship_pretrained.py --env-id SwingingGate-v0 --kind policy \\
        --source runs/distill/<run>/policy.pt --run runs/distill/<run> \\
        --command "hympc-train distill --data runs/search/<run>" \\
        [--eval runs/eval/<run>/summary_hympc-nn.json]

The manifest (``<file>.json``) records the level, the source run's config hash and commit, the
command that made the artefact, its evaluation figures (from an eval summary JSON, if given)
and, for a gate predictor, the recipe hash that ``hympc-train`` compares before it uses the
shipped file instead of watching the gate.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import shutil
from pathlib import Path

from hympc_env.levels import get_level
from hympc_env.pretrained import KINDS, PRETRAINED_DIR, recipe_hash
from hympc_train.config import load_config
from hympc_train.env_setup import env_id_for


def _evaluation(args: argparse.Namespace) -> dict | None:
    if args.eval is not None:
        return {"source": str(args.eval), **json.loads(args.eval.read_text())}
    if args.levels_csv is None:
        return None
    with args.levels_csv.open() as f:
        rows = [r for r in csv.DictReader(f) if r["env_id"] == args.env_id and r["method"] == args.method]
    if len(rows) != 1:
        raise SystemExit(
            f"{args.levels_csv}: expected one row of {args.method} on {args.env_id}, got {len(rows)}"
        )
    return {"source": str(args.levels_csv), **rows[0]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-id", required=True)
    parser.add_argument("--kind", required=True, choices=list(KINDS))
    parser.add_argument("--source", required=True, type=Path)
    parser.add_argument("--run", required=True, type=Path, help="run folder (config.yaml, meta.json)")
    parser.add_argument("--command", help="the command that made the artefact (default: the run's argv)")
    parser.add_argument("--eval", type=Path, help="eval summary JSON of the artefact")
    parser.add_argument(
        "--levels-csv", type=Path, help="a levels leaderboard's levels.csv to take figures from"
    )
    parser.add_argument("--method", help="the method's rows in --levels-csv")
    parser.add_argument("--note", default="")
    args = parser.parse_args()

    level = get_level(args.env_id)
    cfg = load_config(args.run / "config.yaml")
    meta = json.loads((args.run / "meta.json").read_text())
    config_text = (args.run / "config.yaml").read_bytes()
    target = PRETRAINED_DIR / level.env_id / KINDS[args.kind]
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(args.source, target)
    manifest = {
        "env_id": level.env_id,
        "level": level.number,
        "kind": args.kind,
        "file_sha256": hashlib.sha256(target.read_bytes()).hexdigest(),
        "config_sha256": hashlib.sha256(config_text).hexdigest()[:16],
        "commit": meta.get("git_commit"),
        "source_run": str(args.run),
        "command": args.command or " ".join(["hympc-train", *meta["argv"][1:]]),
        "evaluation": _evaluation(args),
        "note": args.note,
    }
    if args.kind == "gate_predictor":
        manifest["recipe_hash"] = recipe_hash(
            env_id_for(cfg), cfg.env, cfg.search.predictor_pretrain_s, cfg.seed
        )
        manifest["watch_s"], manifest["seed"] = cfg.search.predictor_pretrain_s, cfg.seed
    Path(f"{target}.json").write_text(json.dumps(manifest, indent=2) + "\n")
    print(f"{target} ({target.stat().st_size / 1e6:.2f} MB) and its manifest")


if __name__ == "__main__":
    main()
