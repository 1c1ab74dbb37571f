"""Print the table of the trained artefacts shipped in the package, from their manifests.

    python scripts/shipped_table.py                  # every id with a policy.pt, ppo.zip or sac.zip
    python scripts/shipped_table.py --ids SwingingGateAgile-v1,SwingingGateCourse-v1

One row per shipped network or agent (``hympc_env/pretrained/<id>/<file>.json``, written by
``scripts/ship_pretrained.py``): the id, the method, the run it came from, its training budget,
how it was chosen (for the leaderboard's runs: its validation success among its method's runs)
and its evaluation figures (success with its 95 % interval over the evaluation episodes, and
for the leaderboard's runs the normalised score: random 0, the decider 1). The README's table
of shipped weights is this script's output, so its numbers are those of the manifests.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hympc_env.pretrained import KINDS, PRETRAINED_DIR

TRAINED = {"policy": "hyMPC-NN", "hympc-ts": "hyMPC-TS", "hympc-ens": "hyMPC-ens", "ppo": "PPO", "sac": "SAC"}
"""Artefact kind of a trained decision layer -> the method's name in the table."""


def _float(value: object) -> float | None:
    return None if value in (None, "") else float(value)


def _success(evaluation: dict | None) -> str:
    if not evaluation or _float(evaluation.get("success_rate")) is None:
        return "-"
    rate, lo, hi = (_float(evaluation.get(k)) for k in ("success_rate", "success_lo", "success_hi"))
    text = f"{100 * rate:.0f} %"
    if lo is not None and hi is not None:
        text += f" [{100 * lo:.0f}, {100 * hi:.0f}]"
    return f"{text} ({int(float(evaluation['episodes']))} ep.)" if evaluation.get("episodes") else text


def _score(evaluation: dict | None) -> str:
    score = _float((evaluation or {}).get("score"))
    if score is None:
        return "-"
    lo, hi = _float(evaluation.get("score_lo")), _float(evaluation.get("score_hi"))
    return f"{score:.2f}" + (f" [{lo:.2f}, {hi:.2f}]" if lo is not None and hi is not None else "")


def _budget(manifest: dict) -> str:
    b = manifest.get("budget") or {}
    if "expert_labels" in b:
        return f"{b['expert_labels']} labels of the {b['expert']}" + (
            f" on a {b['search_samples']}-sample search" if b.get("search_samples") else ""
        )
    if "env_steps" in b:
        return f"{b['env_steps']:,} steps x {b['n_envs']} envs"
    if "search_samples" in b:
        return f"{b['search_samples']} search samples"
    return "-"


def _chosen(manifest: dict) -> str:
    chosen = manifest.get("chosen")
    if not chosen:
        return "-"
    key = manifest.get("evaluation", {}).get("method", "?")
    candidates = chosen.get("candidates", {})
    rates = ", ".join(f"{100 * v:.0f}" for v in candidates.values())
    return f"{key}, of {len(candidates)} runs ({rates} % on {chosen['validation_episodes']} validation ep.)"


def rows(ids: list[str] | None = None, root: Path = PRETRAINED_DIR) -> list[dict[str, str]]:
    """One row per shipped trained artefact under ``root`` (of ``ids``, or of every id)."""
    out = []
    for folder in sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith("_")):
        if ids is not None and folder.name not in ids:
            continue
        for kind, method in TRAINED.items():
            manifest_path = folder / f"{KINDS[kind]}.json"
            if not manifest_path.is_file():
                continue
            manifest = json.loads(manifest_path.read_text())
            evaluation = manifest.get("evaluation")
            out.append(
                {
                    "id": folder.name,
                    "method": method,
                    "run": manifest.get("source_run", "-"),
                    "budget": _budget(manifest),
                    "chosen": _chosen(manifest),
                    "success": _success(evaluation),
                    "score": _score(evaluation),
                }
            )
    return out


def markdown(table: list[dict[str, str]]) -> str:
    head = ["id", "method", "run", "budget", "chosen (validation seeds)", "success [95 % CI]"]
    head.append("normalised score")
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    for r in table:
        cells = [f"`{r['id']}`", r["method"], f"`{r['run']}`", r["budget"], r["chosen"], r["success"]]
        cells.append(r["score"])
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ids", help="comma-separated ids (default: every id that ships a trained artefact)")
    parser.add_argument("--root", type=Path, default=PRETRAINED_DIR, help="the pretrained folder")
    args = parser.parse_args()
    ids = args.ids.split(",") if args.ids else None
    table = rows(ids, args.root)
    if not table:
        raise SystemExit(f"no shipped policy.pt, ppo.zip or sac.zip under {args.root} for {ids or 'any id'}")
    print(markdown(table))


if __name__ == "__main__":
    main()
