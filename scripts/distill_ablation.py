"""The distillation ablation of docs/BENCHMARK.md: recipes x inputs x rounds on the board's searches.

    python scripts/distill_ablation.py distill CELL [--levels 1,2,3,4] [--runs 3]
    python scripts/distill_ablation.py fly CELL [--levels 1,2,4] [--episodes 100] [--workers 1]
    python scripts/distill_ablation.py table [--root results/distill_ablation]
    python scripts/distill_ablation.py pack --into results/distill_ablation

Every cell distils the leaderboard's own searches (``results/levels_leaderboard/runs/search/``:
level n, run r, ``seed = r``, 3000 samples of Algorithm 1) with its settings, then flies the
three runs of each level on the **validation** seeds (``eval.seed = 300000``, the seeds that
choose; the board's evaluation seeds report the chosen cells). ``distill`` and ``fly`` skip
what is complete and continue what was interrupted (``distill --resume``, ``eval --resume``),
so the same command after a kill goes on. ``pack --into OUT`` copies what the table reads (configs,
summaries, fit records, episode logs, the flights' tables; no networks and no labels) into
``OUT/distill`` and ``OUT/eval``; ``table --root OUT`` reads that copy. ``table`` prints one row
per cell and level: success
over the runs (mean, 95 % t-interval over the 3 runs, and each run's), the networks'
validation loss of lambda beside its label-noise floor (the targets' step-to-step noise,
``target_spread``), and the wall time of making the networks on top of the search.
"""

from __future__ import annotations

import argparse
import csv
import glob
import json
import os
import statistics
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

BOARD = Path("results/levels_leaderboard/runs")
ROOT = Path("runs/distill")
FLIGHTS = Path("runs/eval")
KEEP_RUN = ("config.yaml", "meta.json", "data_source.txt", "distill_summary.json", "dagger_summary.json",
            "making.json", "round_*/fit.json", "round_*/episodes.jsonl")  # fmt: skip
KEEP_FLIGHTS = ("config.yaml", "meta.json", "levels.csv", "levels.md", "levels_summary.json",
                "levels_request.json", "levels_episodes.jsonl", "levels_sessions.json")  # fmt: skip
VALIDATION_SEED = 300000
FULL_ENS = ("distill.inputs=full", "distill.ensemble=5")


@dataclass(frozen=True)
class Cell:
    summary: str
    sets: tuple[str, ...] | None
    """The distillation's ``--set`` items (None: its networks come from another cell's run)."""
    source: str = ""
    """The cell whose run folder holds its networks (a member, a round), else its own."""
    policy: str = "policy.pt"
    data: str = ""
    """``cell:path``: distil the labels at ``path`` of that cell's run folder instead of the search."""


CELLS = {
    "paper": Cell("the board's hympc-nn: paper recipe, relative inputs, one network pair", None, "board"),
    "full": Cell(
        "paper recipe, full inputs, one network pair (member 0 of ens)", None, "ens", "member_0/policy.pt"
    ),
    "ens": Cell("paper recipe, full inputs, the mean of 5 pairs", FULL_ENS),
    "enscls": Cell(
        "ens with MLP_rho a classifier over the t_p grid (51 points; the most likely flown)",
        (*FULL_ENS, "distill.tp_head=classes"),
    ),
    "ts3": Cell(
        "ts with three DAgger rounds (4000 labels; beta 0.5, 0.25, 0.125)",
        (
            *FULL_ENS,
            "distill.recipe=dagger",
            "dagger.expert=decider",
            "dagger.rounds=3",
            "dagger.labels_per_round=1000",
        ),
    ),
    "tscls0": Cell(
        "the decider's labels on its own flights (1000 states), MLP_rho a t_p classifier, ens 5",
        (
            *FULL_ENS,
            "distill.tp_head=classes",
            "distill.recipe=dagger",
            "dagger.expert=decider",
            "dagger.rounds=0",
            "dagger.labels_per_round=1000",
        ),
    ),
    "ts0big": Cell(
        "ts0's 1000 labels fitted again by larger networks (3 x 512, patience 50), ens 5",
        (*FULL_ENS, "distill.hidden=512", "distill.layers=3", "distill.patience=50"),
        data="ts:round_0/labels",
    ),
    "ts0": Cell(
        "round 0 of ts: the decider's labels on its own flights, 1000 states, ens 5",
        None,
        "ts",
        "round_0/policy.pt",
    ),
    "ts": Cell(
        "teacher-student: round 0 the decider's flights, round 1 the students' (beta 0.5), "
        "1000 labels each, ens 5",
        (
            *FULL_ENS,
            "distill.recipe=dagger",
            "dagger.expert=decider",
            "dagger.rounds=1",
            "dagger.labels_per_round=1000",
        ),
    ),
    "dagger": Cell(
        "DAgger, expert Algorithm 1 (8 x 5 per label): round 1 on the students' states, 1000 labels, ens 5",
        (
            *FULL_ENS,
            "distill.recipe=dagger",
            "dagger.expert=search",
            "dagger.rounds=1",
            "dagger.labels_per_round=1000",
        ),
    ),
}


def search_folder(n: int, r: int) -> Path:
    found = sorted(glob.glob(str(BOARD / "search" / f"*_level{n}_s{r}")))
    if not found:
        raise SystemExit(f"distill_ablation: no search of level {n} run {r} under {BOARD}/search")
    return Path(found[-1])


def run_folder(cell: str, n: int, r: int) -> Path | None:
    """The run folder of ``cell``'s networks of level n run r (None: not made yet)."""
    spec = CELLS[cell]
    if spec.source == "board":
        found = sorted(glob.glob(str(BOARD / "distill" / f"*_level{n}_s{r}")))
    else:
        name = spec.source or cell
        found = sorted(glob.glob(str(ROOT / f"*_{name}-L{n}_s{r}_s{r}")))
    return Path(found[-1]) if found else None


def policy_file(cell: str, n: int, r: int) -> Path | None:
    folder = run_folder(cell, n, r)
    path = folder / CELLS[cell].policy if folder else None
    return path if path and path.is_file() else None


def _hympc(*args: str) -> None:
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    subprocess.run([sys.executable, "-m", "hympc_train", *args], check=True, env=env)


def distill(cell: str, levels: list[int], runs: int) -> None:
    spec = CELLS[cell]
    if spec.sets is None:
        raise SystemExit(
            f"distill_ablation: cell {cell!r} takes its networks from {spec.source!r}; distil that"
        )
    for n in levels:
        for r in range(runs):
            if policy_file(cell, n, r) is not None:
                continue
            folder = run_folder(cell, n, r)
            if folder is not None and (folder / "config.yaml").is_file() and "dagger" in "".join(spec.sets):
                _hympc("distill", "--resume", str(folder))
                continue
            sets = [a for s in spec.sets for a in ("--set", s)]
            data = search_folder(n, r)
            if spec.data:
                other, path = spec.data.split(":", 1)
                data = run_folder(other, n, r) / path
            _hympc(
                "distill", "--data", str(data), "--config", f"levels/level{n}",
                "--set", f"seed={r}", *sets, "--set", f"run.name={cell}-L{n}_s{r}",
                "--set", "run.progress=false",
            )  # fmt: skip


def flight_folder(cell: str, levels: list[int]) -> Path | None:
    tag = f"ablation-{cell}-L{''.join(map(str, levels))}"
    found = sorted(glob.glob(str(FLIGHTS / f"*_{tag}-levels_s0")))
    return Path(found[-1]) if found else None


def fly(cell: str, levels: list[int], runs: int, episodes: int, workers: int) -> Path:
    import yaml

    from hympc_env.levels import get_level

    artifacts = {}
    for n in levels:
        entries = {}
        for r in range(runs):
            path = policy_file(cell, n, r)
            if path is None:
                raise SystemExit(
                    f"distill_ablation: {cell} level {n} run {r} has no networks; run distill first"
                )
            entries[f"hympc-nn@{r}"] = str(path)
        artifacts[get_level(n).env_id] = entries
    tag = f"ablation-{cell}-L{''.join(map(str, levels))}"
    file = FLIGHTS.parent / "ablation" / f"{tag}_artifacts.yaml"
    file.parent.mkdir(parents=True, exist_ok=True)
    file.write_text(yaml.safe_dump(artifacts, sort_keys=False))
    done = flight_folder(cell, levels)
    if done is not None and (done / "levels_summary.json").is_file():
        return done
    if done is not None:
        _hympc("eval", "--experiment", "levels", "--resume", str(done), "--workers", str(workers))
        return done
    methods = ",".join(f"hympc-nn@{r}" for r in range(runs))
    _hympc(
        "eval", "--experiment", "levels", "--config", "paper", "--episodes", str(episodes),
        "--methods", methods,
        "--workers", str(workers), "--set", f"experiments.levels=[{', '.join(map(str, levels))}]",
        "--set", f"experiments.levels_artifacts={file}", "--set", f"eval.seed={VALIDATION_SEED}",
        "--set", f"run.name={tag}", "--set", "run.progress=false",
    )  # fmt: skip
    return flight_folder(cell, levels)


def _t95(values: list[float]) -> tuple[float, float]:
    """Mean and the half-width of its 95 % t-interval over runs."""
    from scipy import stats

    m = statistics.fmean(values)
    if len(values) < 2:
        return m, float("nan")
    return m, float(stats.t.ppf(0.975, len(values) - 1) * statistics.stdev(values) / len(values) ** 0.5)


def _making(cell: str, folder: Path) -> tuple[float, int]:
    """Wall time (s) and labels of making the networks on top of the search (an ensemble's
    members are fitted one after the other: their times add up); a packed copy's
    ``making.json`` holds what :func:`pack` measured."""
    packed = folder / "making.json"
    if packed.is_file():
        record = json.loads(packed.read_text()).get(cell)
        if record is not None:
            return float(record["wall_s"]), int(record["labels"])
    summary = folder / "dagger_summary.json"
    if summary.is_file():
        rounds = json.loads(summary.read_text())["rounds"]
        if CELLS[cell].policy.startswith("round_0"):
            rounds = rounds[:1]
        labels = sum(r["labels"] for r in rounds if r.get("source") != "search")
        return sum(r.get("wall_s_this_call", 0.0) + r.get("wall_s", 0.0) for r in rounds), labels
    if CELLS[cell].policy.startswith("member_") or CELLS[cell].source == "board":  # one fit's own time
        return float(json.loads((folder / "distill_summary.json").read_text())["wall_time_s"]), 0
    from datetime import datetime

    started = datetime.fromisoformat(json.loads((folder / "meta.json").read_text())["started"])
    return (
        folder / "policy.pt"
    ).stat().st_mtime - started.timestamp(), 0  # the command's start to its networks


def _losses(cell: str, folder: Path) -> tuple[float, float, float, float]:
    """lambda's and t_p's best validation MSE of the networks flown (of an ensemble, its first
    pair's: the summaries record that one) and the noise floor of their targets (the
    step-to-step noise of :func:`hympc_train.distill.target_spread`)."""
    policy = CELLS[cell].policy
    if policy.startswith("round_"):  # one round of a dagger run: its fit
        record = json.loads((folder / Path(policy).parent / "fit.json").read_text())
    elif (folder / "dagger_summary.json").is_file():  # a dagger run: its last round
        record = json.loads((folder / "dagger_summary.json").read_text())["rounds"][-1]
    else:  # the paper's fit (of an ensemble, its first pair's, which is what "full" flies)
        record = json.loads((folder / "distill_summary.json").read_text())
    return tuple(
        record[a][k][b]
        for k in ("lambda", "tp")
        for a, b in (("losses", "best_val"), ("targets", "step_noise"))
    )


def table() -> str:
    lines = [
        "| cell | level | episodes x runs | success, mean over runs [95 % t-interval] | runs | "
        "held-out MSE (pair 0) / noise floor: lambda, t_p | making the networks (s, per run) | labels |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for cell in CELLS:
        folders = sorted(glob.glob(str(FLIGHTS / f"*_ablation-{cell}-L*_s0")))
        rows = {}
        for folder in folders:
            if not (Path(folder) / "levels_summary.json").is_file():
                continue  # (under way)
            with (Path(folder) / "levels.csv").open(newline="") as f:
                for row in csv.DictReader(f):
                    rows[(int(row["level"]), row["method"])] = row
        for n in sorted({k[0] for k in rows}):
            runs = sorted((k[1] for k in rows if k[0] == n), key=lambda m: int(m.split("@")[1]))
            rates = [float(rows[(n, m)]["success_rate"]) for m in runs]
            mean, half = _t95(rates)
            episodes = int(rows[(n, runs[0])]["episodes"])
            made = [run_folder(cell, n, int(m.split("@")[1])) for m in runs]
            walls = [_making(cell, f) for f in made if f]
            losses = [_losses(cell, f) for f in made if f]
            loss = [statistics.fmean(x[i] for x in losses) for i in range(4)]
            wall = statistics.fmean(w for w, _ in walls)
            lines.append(
                f"| {cell} | {n} | {episodes} x {len(runs)} | {mean:.0%} [{max(0, mean - half):.0%}, "
                f"{min(1, mean + half):.0%}] | {' / '.join(f'{x:.0%}' for x in rates)} | "
                f"{loss[0]:.4f} / {loss[1]:.4f}, {loss[2]:.4f} / {loss[3]:.4f} | {wall:.0f} | {walls[0][1]} |"
            )
    return "\n".join(lines)


def pack(out: Path) -> None:
    """Copy every cell's run folders and flights (:data:`KEEP_RUN`, :data:`KEEP_FLIGHTS`) into ``out``."""
    import shutil

    for cell, spec in CELLS.items():
        made = (
            [] if spec.source == "board" else sorted(glob.glob(str(ROOT / f"*_{spec.source or cell}-L*_s*")))
        )
        for folder in made:  # (the board's own networks are committed with the board)
            folder = Path(folder)
            target = out / "distill" / folder.name
            for pattern in KEEP_RUN:
                for file in folder.glob(pattern):
                    (target / file.relative_to(folder)).parent.mkdir(parents=True, exist_ok=True)
                    shutil.copyfile(file, target / file.relative_to(folder))
            if (folder / "policy.pt").is_file():
                making = (
                    json.loads((target / "making.json").read_text())
                    if (target / "making.json").is_file()
                    else {}
                )
                wall, labels = _making(cell, folder)
                making[cell] = {"wall_s": wall, "labels": labels}
                (target / "making.json").write_text(json.dumps(making, indent=2) + "\n")
        for folder in sorted(glob.glob(str(FLIGHTS / f"*_ablation-{cell}-L*_s0"))):
            folder = Path(folder)
            if not (folder / "levels_summary.json").is_file():
                continue
            (out / "eval" / folder.name).mkdir(parents=True, exist_ok=True)
            for name in KEEP_FLIGHTS:
                if (folder / name).is_file():
                    shutil.copyfile(folder / name, out / "eval" / folder.name / name)
    print(f"packed into {out}")


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("what", choices=("distill", "fly", "table", "pack"))
    parser.add_argument("cell", nargs="?", choices=tuple(CELLS))
    parser.add_argument("--levels", default="1,2,3,4")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--root", default=None, help="table: a packed copy (pack's OUT) instead of runs/")
    parser.add_argument("--into", default=None, help="pack: the folder to copy into")
    args = parser.parse_args(argv)
    global ROOT, FLIGHTS
    if args.root:
        ROOT, FLIGHTS = Path(args.root) / "distill", Path(args.root) / "eval"
    levels = [int(n) for n in args.levels.split(",")]
    if args.what == "pack":
        if args.into is None:
            parser.error("pack needs --into OUT")
        pack(Path(args.into))
        return
    if args.what != "table" and args.cell is None:
        parser.error(f"{args.what} needs a CELL: one of {', '.join(CELLS)}")
    if args.what == "distill":
        distill(args.cell, levels, args.runs)
    elif args.what == "fly":
        print(f"flights: {fly(args.cell, levels, args.runs, args.episodes, args.workers)}")
    else:
        print(table())


if __name__ == "__main__":
    main(sys.argv[1:])
