"""A fake ``hympc-train`` for tests/test_leaderboard.py: each command makes a run folder under
``runs/<command>/`` (``curve`` uses its ``--distill`` folder), prints it as the real one does
and writes the file that says it is complete (``FAKE_STOP=<key>`` exits 3 before that file for
the command whose argv contains it, as a kill would leave it; ``FAKE_STOP_LATE=<key>`` exits 3
after an eval's tables, before its summary, as an eval failing in its plots would; ``FAKE_SLEEP=<s>``
sleeps first, its pid in ``pids.txt``). Every call is appended to ``calls.txt``."""

import csv
import json
import sys
from pathlib import Path

DONE = {
    "search": "search_summary.json",
    "distill": "policy.pt",
    "curve": "curve_summary.json",
    "bench": "model.zip",
    "eval": "levels_summary.json",
}


def _value(argv, name):
    return argv[argv.index(name) + 1] if name in argv else None


def _sets(argv):
    return dict(argv[i + 1].split("=", 1) for i, a in enumerate(argv) if a == "--set")


def main(argv):
    import os

    with open("calls.txt", "a") as f:
        f.write(" ".join(argv) + "\n")
    command = argv[0]
    resume = _value(argv, "--resume")
    if resume is not None:
        folder = Path(resume)
    elif command == "curve":  # it writes into the distillation's folder
        folder = Path(_value(argv, "--distill"))
    else:
        root = Path("runs") / command
        root.mkdir(parents=True, exist_ok=True)
        folder = root / f"run{len(list(root.iterdir())):03d}"
        folder.mkdir()
        (folder / "argv.json").write_text(json.dumps(argv))
    print(f"run folder: {folder}", flush=True)
    if os.environ.get("FAKE_SLEEP"):
        with open("pids.txt", "a") as f:
            f.write(f"{os.getpid()}\n")
        import time

        time.sleep(float(os.environ["FAKE_SLEEP"]))
    stop = os.environ.get("FAKE_STOP")
    if stop and stop in " ".join(argv) and resume is None:
        sys.exit(3)
    if command == "bench":
        (folder / "bench_summary.json").write_text("{}")
    if command == "eval":
        first = json.loads((folder / "argv.json").read_text())
        sets = _sets(first)
        levels = [int(n) for n in sets["experiments.levels"].strip("[]").split(",")]
        methods = _value(first, "--methods").split(",")
        validation = sets.get("eval.seed") == "300000"
        with (folder / "levels.csv").open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(
                ["level", "env_id", "method", "episodes", "success_rate", "success_lo", "success_hi"]
            )
            ids = {
                1: "SwingingGateAgile-v1",
                2: "SwingingGateUnknown-v1",
                3: "SwingingGateCourse-v1",
                4: "SwingingGateWindy-v1",
            }
            for n in levels:
                for k, m in enumerate(methods):
                    s = {"random": 0.2, "decider": 0.9}.get(m, 0.3 + 0.05 * k + (0.01 if validation else 0))
                    writer.writerow(
                        [n, ids[n], m, 20 if validation else 100, s, max(0, s - 0.1), min(1, s + 0.1)]
                    )
        (folder / "levels.md").write_text("| level | method |\n")
        late = os.environ.get("FAKE_STOP_LATE")
        if late and late in " ".join(first) and resume is None:
            sys.exit(3)
    (folder / DONE[command]).write_text("done")


if __name__ == "__main__":
    main(sys.argv[1:])
