"""Choose the training run of each level and method to ship, on validation seeds.

    python scripts/select_runs.py VALIDATION_RUN [VALIDATION_RUN ...] ARTIFACTS_FILE OUT.json

``VALIDATION_RUN``: a levels run (``eval --experiment levels``) that flew the runs
``<method>@<k>`` of ``ARTIFACTS_FILE`` on validation seeds (``--set eval.seed=300000``); with
several, their rows together (a run flown in two of them is an error);
``OUT.json``: per level and method, the chosen run (the highest validation success, ties to
the lower mean traversal error, then the lower index: :mod:`hympc_train.run_selection`), its
artefact and every run's validation success. Prints one line per choice.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from hympc_train.levels_experiment import load_artifacts
from hympc_train.run_selection import read_levels_csv, select


def main(argv: list[str]) -> None:
    if len(argv) < 3:
        raise SystemExit(__doc__)
    run_dirs, artifacts_file, out = [Path(a) for a in argv[:-2]], argv[-2], Path(argv[-1])
    artifacts = load_artifacts(artifacts_file)
    rows, seen = [], {}
    for run_dir in run_dirs:
        if not (run_dir / "levels.csv").is_file():
            raise SystemExit(f"select_runs: {run_dir} has no levels.csv (not a levels run)")
        for row in read_levels_csv(run_dir):
            key = (str(row["level"]), row["method"])
            if key in seen:
                raise SystemExit(
                    f"select_runs: {row['method']} on level {row['level']} is in {seen[key]} and {run_dir}"
                )
            seen[key] = run_dir
            rows.append(row)
    chosen = select(rows)
    for c in chosen:
        c["artefact"] = artifacts.get(c["env_id"], {}).get(c["key"], "")
        c["validation_run"] = str(seen[(str(c["level"]), c["key"])])
        print(
            f"level {c['level']} {c['method']}: {c['key']} ({c['success']:.0%} of {c['episodes']} "
            f"validation episodes) -> {c['artefact']}"
        )
    out.write_text(json.dumps(chosen, indent=2) + "\n")


if __name__ == "__main__":
    main(sys.argv[1:])
