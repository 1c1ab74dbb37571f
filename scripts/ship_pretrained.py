"""Copy a trained artefact into the package (``hympc_env/pretrained/<EnvId>/``) with its manifest.

    python scripts/ship_pretrained.py --env-id SwingingGate-v0 --kind policy \\
        --source runs/distill/<run>/policy.pt --run runs/distill/<run> \\
        --command "hympc-train distill --data runs/search/<run>" \\
        [--eval runs/eval/<run>/summary_hympc-nn.json]

    python scripts/ship_pretrained.py --env-id SwingingGates-v1 --kind gate_predictor --gates 3 \
        --source runs/eval/<run>/gate_predictor.pt --run runs/eval/<run>   # one file per gate

    python scripts/ship_pretrained.py --selected runs/levels_leaderboard_selected.json \
        --board runs/levels_leaderboard_board [--methods hympc-ens,hympc-ts]   # the runs it chose

``--selected``: the runs that ``hympc-train leaderboard`` chose on validation seeds (one per
level and trained method: hyMPC-NN's ``policy.pt`` and a distilled method's (``hympc-ens.pt``,
``hympc-ts.pt``, its ensemble in one file), PPO's and SAC's ``model.zip``), each
shipped under its level's id with the figures of its row ``<method>@<run>`` on the board's
``levels.csv`` (the merged board's, ``<state>_board/``, scores it against the fixed
methods), its training budget and how it was chosen (the validation run, every run's
validation success).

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
import sys
from pathlib import Path

from hympc_env.levels import get_level
from hympc_env.predictors import PREDICTOR_FORMAT, predictor_file
from hympc_env.pretrained import KINDS, PRETRAINED_DIR, recipe_hash
from hympc_train.config import load_config
from hympc_train.nn_policy import embed_ensemble, save_checkpoint
from hympc_train.registry import DISTILLED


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


KIND_OF = {"hympc-nn": "policy", **{m: m for m in DISTILLED.names()}, "ppo": "ppo", "sac": "sac"}
"""Trained method of the leaderboard -> artefact kind."""


def budget(run: Path) -> dict:
    """The training budget of a run folder: an SB3 run's steps and envs (bench_request.json),
    a distillation's search samples (the config of its ``--data`` run)."""
    request = run / "bench_request.json"
    if request.is_file():
        r = json.loads(request.read_text())
        return {"env_steps": r["timesteps"], "n_envs": r["n_envs"]}
    dagger = run / "dagger_summary.json"
    if dagger.is_file():  # the dagger recipe: its expert's labels (the decider's need no search)
        summary = json.loads(dagger.read_text())
        rounds = summary["rounds"]
        labels = sum(r["labels"] for r in rounds if r.get("source") != "search")
        out = {"expert": summary["expert"], "expert_labels": labels, "rounds": len(rounds) - 1}
        if summary["expert"] == "decider":
            return out
        return {**out, **budget_of_search(run)}
    return budget_of_search(run)


def budget_of_search(run: Path) -> dict:
    """A distillation's search: its folder and samples (the config of its ``--data`` run)."""
    argv = json.loads((run / "meta.json").read_text())["argv"]
    if "--data" not in argv:
        return {}
    search = Path(argv[argv.index("--data") + 1])
    search = search.parent if search.name == "data" else search
    return {
        "search_run": str(search),
        "search_samples": load_config(search / "config.yaml").search.budget_samples,
    }


def _number(text: str) -> int | float | str | None:
    """A CSV cell as JSON would hold it: a whole number, a float, None for an empty cell, else the text."""
    if text == "":
        return None
    try:
        value = float(text)
    except ValueError:
        return text
    return int(value) if value.is_integer() and "." not in text and "e" not in text.lower() else value


def ship_selected(selected: Path, board: Path, into: Path, methods: list[str] | None = None) -> None:
    """Ship every run of ``selected`` (scripts/select_runs.py) with its board row (``board``:
    the leaderboard's merged board, whose ``levels.csv`` scores every run against the fixed
    methods, or its levels run)."""
    with (board / "levels.csv").open() as f:
        rows = {(r["env_id"], r["method"]): {k: _number(v) for k, v in r.items()} for r in csv.DictReader(f)}
    for choice in json.loads(selected.read_text()):
        if methods and choice["method"] not in methods:
            continue
        env_id, key = choice["env_id"], choice["key"]
        if (env_id, key) not in rows:
            raise SystemExit(f"{board}/levels.csv: no row of {key} on {env_id}")
        artefact = Path(choice["artefact"])
        args = argparse.Namespace(
            env_id=env_id, kind=KIND_OF[choice["method"]], source=artefact, run=artefact.parent,
            command=None, eval=None, levels_csv=None, method=None, gates=1, into=into,
            note=f"run {key} of the leaderboard, chosen on validation seeds",
        )  # fmt: skip
        extra = {
            "evaluation": {"source": str(board / "levels.csv"), **rows[(env_id, key)]},
            "budget": budget(artefact.parent),
            "chosen": {
                "by": "the highest validation success "
                "(ties: the lower mean traversal error, then the lower run index)",
                "validation_run": choice["validation_run"],
                "validation_success": choice["success"],
                "validation_episodes": choice["episodes"],
                "candidates": choice["candidates"],
            },
        }
        ship(args, artefact, None, extra)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--selected", type=Path, help="the leaderboard's choice (select_runs.py's JSON)")
    parser.add_argument("--board", type=Path, help="with --selected: the board's levels run")
    parser.add_argument("--into", type=Path, default=PRETRAINED_DIR, help="the package's pretrained folder")
    parser.add_argument("--methods", help="with --selected: only these methods (comma-separated)")
    if "--selected" in sys.argv:
        args = parser.parse_args()
        if args.board is None:
            raise SystemExit("--selected needs --board RUN_DIR (the levels run of the board)")
        ship_selected(args.selected, args.board, args.into, args.methods.split(",") if args.methods else None)
        return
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
    parser.add_argument(
        "--gates", type=int, default=1, help="a gate predictor of N gates: the files <source>.g<i>.pt"
    )
    args = parser.parse_args()
    if args.gates > 1:
        if args.kind != "gate_predictor":
            raise SystemExit("--gates is for --kind gate_predictor")
        for i in range(args.gates):
            ship(args, predictor_file(args.source, i, args.gates), i)
    else:
        ship(args, args.source, None)


def ship(args: argparse.Namespace, source: str | Path, gate: int | None, extra: dict | None = None) -> None:
    """Copy ``source`` into the package (``args.into``) under ``args.env_id`` and write its
    manifest (with ``extra``'s fields on top)."""
    level = get_level(args.env_id.replace("Gates-", "Gate-"))
    cfg = load_config(args.run / "config.yaml")
    if gate is not None:
        cfg = cfg.with_env(n_gates=args.gates)
    meta = json.loads((args.run / "meta.json").read_text())
    config_text = (args.run / "config.yaml").read_bytes()
    base = Path(args.into) / args.env_id / KINDS[args.kind]
    target = Path(predictor_file(base, gate, args.gates)) if gate is not None else base
    target.parent.mkdir(parents=True, exist_ok=True)
    embedded = None
    if args.kind != "gate_predictor" and target.suffix == ".pt":
        try:
            embedded = embed_ensemble(source)
        except Exception:  # not a torch file: copied as it is
            embedded = None
    if isinstance(embedded, dict) and isinstance(embedded.get("members"), list):
        save_checkpoint(embedded, target)  # an ensemble: its members inside, one file
    else:
        shutil.copyfile(source, target)
    manifest = {
        "env_id": args.env_id,
        "level": level.number,
        "kind": args.kind,
        "file_sha256": hashlib.sha256(target.read_bytes()).hexdigest(),
        "config_sha256": hashlib.sha256(config_text).hexdigest()[:16],
        "commit": meta.get("git_commit"),
        "source_run": str(args.run),
        "command": args.command or " ".join(["hympc-train", *meta["argv"][1:]]),
        "evaluation": _evaluation(args),
        "note": args.note,
        **(extra or {}),
    }
    if args.kind == "gate_predictor":
        manifest["recipe_hash"] = recipe_hash(args.env_id, cfg.env, cfg.search.predictor_pretrain_s, cfg.seed)
        manifest["file_format"] = PREDICTOR_FORMAT
        if gate is not None:
            manifest["gate"], manifest["gates"] = gate, args.gates
        manifest["watch_s"], manifest["seed"] = cfg.search.predictor_pretrain_s, cfg.seed
    Path(f"{target}.json").write_text(json.dumps(manifest, indent=2) + "\n")
    print(f"{target} ({target.stat().st_size / 1e6:.2f} MB) and its manifest")


if __name__ == "__main__":
    main()
