"""An experiment with its own plot, added in this file alone (one registry entry), run through
``hympc-train eval --experiment``, killed mid-flight (SIGKILL of the CLI process) and resumed:
nothing logged is lost or flown twice, and the tables equal those of an uninterrupted run."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from conftest import ROOT, SMOKE, STUB, run_dir_of
from typer.testing import CliRunner

from hympc_train.cli import app
from hympc_train.experiments import Cell, Flights, flight_rows, write_csv, write_table
from hympc_train.plots import pyplot_agg
from hympc_train.policies import Policy
from hympc_train.registry import EXPERIMENTS, POLICIES, ExperimentEntry, PolicyEntry

NAME = "slow-sweep"
EPISODES = 4


class SlowPass(Policy):
    """lambda 0, t_p 0.6 s, 50 ms per decision: slow enough to be killed mid-run."""

    name = "slow-pass"

    def decide(self, core, obs):
        time.sleep(0.05)
        return 0.0, 0.6, {}


def sweep_cells(ex, methods):
    return [
        Cell(m, k, env_overrides={"thrust_factor": k}, sweep="thrust_factor")
        for m in methods
        for k in (0.8, 1.0)
    ]


def sweep_report(f: Flights):
    """Its own table and its own plot: success per cell as bars."""
    rows = flight_rows(f)
    plt = pyplot_agg()
    fig, ax = plt.subplots()
    ax.bar([c.label() for c in f.cells], [r["success_rate"] for r in rows])
    plot = f.path("_bars.png")
    fig.savefig(plot)
    plt.close(fig)
    table = write_table(rows, f.path(".md"), "thrust_factor", "thrust factor k")
    return rows, [write_csv(rows, f.path(".csv")), table, plot]


def register() -> None:
    """Add the policy and the experiment (in any process that calls this)."""
    if "slow-pass" not in POLICIES:
        POLICIES.add(PolicyEntry("slow-pass", "lambda 0, t_p 0.6 s, slowly", SlowPass))
    if NAME not in EXPERIMENTS:
        EXPERIMENTS.add(
            ExperimentEntry(
                NAME,
                "thrust 0.8 and 1.0",
                "hympc_train.experiments:flight",
                "policies_methods",
                sweep_cells,
                sweep_report,
            )  # fmt: skip
        )


def _args(root: Path) -> list[str]:
    return ["eval", "--experiment", NAME, "--methods", "slow-pass", "--episodes", str(EPISODES),
            "--workers", "1", "--config", str(SMOKE), "--set", f"run.root={root}", *STUB]  # fmt: skip


def _table(run: Path) -> list[dict[str, str]]:
    return [
        {k: v for k, v in r.items() if k != "decision_ms"}
        for r in csv.DictReader((run / f"{NAME}.csv").open())
    ]


def _parsed(line: str) -> dict | None:
    try:
        return json.loads(line)
    except json.JSONDecodeError:  # a line torn by the kill
        return None


def test_an_added_experiment_with_its_own_plot_resumes_after_a_kill(tmp_path):
    register()
    try:
        whole = CliRunner().invoke(app, _args(tmp_path / "whole"))
        assert whole.exit_code == 0, whole.output
        reference = run_dir_of(whole.output)
        assert (reference / f"{NAME}_bars.png").stat().st_size > 0
        # the same run in a process of its own, killed once two episodes are logged
        code = (
            "import sys, test_experiment_added as t; t.register(); from hympc_train.cli import main; main()"
        )
        proc = subprocess.Popen(
            [sys.executable, "-c", code, *_args(tmp_path / "killed")],
            cwd=ROOT,
            env={**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "tests"), str(ROOT)])},
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        deadline = time.monotonic() + 120
        logs: list[Path] = []
        while time.monotonic() < deadline and proc.poll() is None:
            logs = list((tmp_path / "killed").glob(f"eval/*/{NAME}_episodes.jsonl"))
            if logs and len(logs[0].read_text().splitlines()) >= 2:
                break
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        assert proc.wait() == -signal.SIGKILL, "the run ended before it was killed"
        (log,) = logs
        run = log.parent
        kept = log.read_text().splitlines()
        assert 2 <= len(kept) < 2 * EPISODES and not (run / f"{NAME}.csv").exists()
        again = CliRunner().invoke(app, ["eval", "--experiment", NAME, "--resume", str(run)])
        assert again.exit_code == 0, again.output
    finally:
        EXPERIMENTS.remove(NAME)
        POLICIES.remove("slow-pass")
    lines = log.read_text().splitlines()
    assert lines[: len(kept)] == kept  # what was logged stays as it was
    keys = [(r["cell"], r["episode"]) for r in map(_parsed, lines) if r is not None]
    assert len(keys) == len(set(keys)) == 2 * EPISODES  # nothing flown twice
    assert _table(run) == _table(reference)  # the same seeds give the same episodes
    assert (run / f"{NAME}_bars.png").stat().st_size > 0 and (run / f"{NAME}.md").is_file()
    assert len(json.loads((run / f"{NAME}_sessions.json").read_text())) == 1  # the killed one never ended
