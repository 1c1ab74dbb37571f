"""``hympc-train leaderboard --status``: how far every step of the leaderboard got, its wall
times, the runs per level and method, and an estimate of the training left.

It reads only what the steps leave behind (the state file, the jobs' logs in
``<state>.logs/`` and the run folders) and writes nothing, so it can run next to the
leaderboard at any time.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path
from typing import Any

from hympc_train.leaderboard import RUN_FOLDER, Leaderboard, Plan, State, Step, board_methods, jobs
from hympc_train.levels_aggregate import FIXED


def status_rows(board: Leaderboard) -> list[dict[str, Any]]:
    """Every step of the plan: its run folder, whether it is complete, how far it got
    (samples of a search, steps of an SB3 run at its last checkpoint) and its wall time
    summed over its commands (:func:`command_walls`) and as its run recorded it
    (:func:`recorded_wall`)."""
    state, out = State(board.state_path), []
    walls = command_walls(board.log_dir, state)
    steps = [step for job in jobs(board.plan, board.threads) for step in job.steps] + list(board.eval_steps())
    for step in steps:
        folder = state.get(step.key)
        path = Path(folder) if folder else None
        row = {
            "step": step.key,
            "folder": folder or "",
            "done": bool(path and (path / step.done).is_file()),
        }
        row["progress"] = _progress(step, path) if path and path.is_dir() else ""
        wall, estimated = walls.get(step.key, (None, False))
        row["wall_min"] = None if wall is None else round(wall / 60, 1)
        row["wall_estimated"] = estimated
        recorded = recorded_wall(step, path) if path and path.is_dir() else None
        row["recorded_min"] = None if recorded is None else round(recorded / 60, 1)
        row["fraction"] = 1.0 if row["done"] else (_fraction(step, path) if path and path.is_dir() else 0.0)
        row["validation"] = final_validation(step, path) if row["done"] and path else None
        out.append(row)
    return out


def command_walls(log_dir: Path, state: State) -> dict[str, tuple[float, bool]]:
    """Step key -> (wall time in s summed over its commands, whether part of it is estimated),
    from the jobs' logs: a command that ended has its ``# exit ... after S s`` line; one killed
    with its session has none, and its end is taken as the last change to a file of its run
    folder (or the next command's start, if earlier). Commands without a start time (logs of
    older versions) are not counted."""
    import datetime as dt

    by_folder: dict[str, list[str]] = {}  # (a distillation's folder is its curve's too)
    if state.path.is_file():
        for line in state.path.read_text().splitlines():
            key, _, folder = line.partition(" ")
            if key not in by_folder.setdefault(folder, []):
                by_folder[folder].append(key)
    out: dict[str, tuple[float, bool]] = {}
    for log in sorted(Path(log_dir).glob("*.log")):
        blocks: list[dict[str, Any]] = []
        for line in log.read_text(errors="replace").splitlines():
            if line.startswith("$ hympc-train ") and "# started " in line:
                started = dt.datetime.fromisoformat(line.rsplit("# started ", 1)[1].strip()).timestamp()
                command = line.split()[2] if len(line.split()) > 2 else ""
                blocks.append({"start": started, "folder": None, "wall": None, "command": command})
            elif blocks and line.startswith(RUN_FOLDER) and blocks[-1]["folder"] is None:
                blocks[-1]["folder"] = line[len(RUN_FOLDER) :].strip()
            elif blocks and line.startswith("# exit ") and " after " in line:
                blocks[-1]["wall"] = float(line.split(" after ")[1].split()[0])
        for i, block in enumerate(blocks):
            keys = by_folder.get(block["folder"] or "", [])
            key = next((k for k in keys if _command_of(k) == block["command"]), keys[-1] if keys else None)
            if key is None:
                continue
            estimated = block["wall"] is None
            if estimated:
                files = [f for f in Path(block["folder"]).rglob("*") if f.is_file()]
                end = max((f.stat().st_mtime for f in files), default=block["start"])
                if i + 1 < len(blocks):
                    end = min(end, blocks[i + 1]["start"])
                block["wall"] = max(0.0, end - block["start"])
            total, guessed = out.get(key, (0.0, False))
            out[key] = (total + block["wall"], guessed or estimated)
    return out


def _command_of(key: str) -> str:
    """The ``hympc-train`` command of a step's key (``ppo1_0``: bench)."""
    name = key.rstrip("0123456789_")
    return {"ppo": "bench", "sac": "bench", "validation": "eval", "levels": "eval"}.get(name, name)


def recorded_wall(step: Step, folder: Path) -> float | None:
    """A step's wall time in s as its run folder records it, over all its sessions, None where
    it records none (yet): a search the sum of its episodes' ``wall_s`` (the flights, without
    start-up), an SB3 run its ``train_wall_s`` (training with its validation evaluations, once
    complete), a distillation its ``wall_time_s``, a validation curve the sum of its points'
    (once complete), a levels run the sum of its sessions. Unlike
    :func:`command_walls` it needs no log, so it also covers steps run before the logs had
    start times, and it is never an estimate."""

    def load(name: str, kind: type = dict) -> Any:  # (None for a file being written, or not a run's)
        try:
            data = json.loads((folder / name).read_text())
        except (OSError, ValueError):
            return None
        return data if isinstance(data, kind) else None

    command = step.argv[0]
    if command == "search":
        log = folder / "episodes.jsonl"
        if not log.is_file():
            return None
        lines = [line for line in log.read_text().splitlines() if line.strip()]
        return sum(float(json.loads(line).get("wall_s", 0.0)) for line in lines) if lines else None
    if command == "bench":
        training = (load("bench_summary.json") or {}).get("training")
        wall = training.get("train_wall_s") if isinstance(training, dict) else None
        return None if wall is None else float(wall)
    if command == "distill":
        rounds = (load("dagger_summary.json") or {}).get("rounds")
        if isinstance(rounds, list):  # a dagger recipe: every round's flights and fit, over its sessions
            return sum(float(r.get("wall_s_this_call", 0.0)) + float(r.get("wall_s", 0.0)) for r in rounds)
        wall = (load("distill_summary.json") or {}).get("wall_time_s")
        return None if wall is None else float(wall)
    if command == "curve":
        wall = (load("curve_summary.json") or {}).get("wall_s")
        return None if wall is None else float(wall)
    if command == "eval":
        sessions = load("levels_sessions.json", list)
        return None if not sessions else sum(float(s["wall_s"]) for s in sessions)
    return None


def final_validation(step: Step, folder: Path) -> float | None:
    """A complete run's last validation success (``bench.eval_seed``'s seeds): an SB3 run's
    last evaluation (``evaluations.csv``, at the end of its budget), a curve's last point (the
    run's own networks, ``validation_curve.csv``); None for other steps or without one."""
    import csv

    if step.argv[0] == "bench":
        table = folder / "evaluations.csv"
        if not table.is_file():
            return None
        with table.open() as f:
            rows = list(csv.DictReader(f))
        return float(rows[-1]["success_rate"]) if rows else None
    if step.argv[0] == "curve":
        from hympc_train.distill_curve import TABLE, read_table

        points = read_table(folder / TABLE)
        return points[max(points)]["success_rate"] if points else None
    return None


def _search_samples(folder: Path) -> tuple[int, int]:
    """``(samples, episodes)`` a search's ``episodes.jsonl`` holds."""
    log = folder / "episodes.jsonl"
    lines = [line for line in log.read_text().splitlines() if line.strip()] if log.is_file() else []
    return sum(json.loads(line).get("samples", 0) for line in lines), len(lines)


def _checkpoint_steps(folder: Path) -> int | None:
    """The steps of an SB3 run's last checkpoint, or of its resume point where the
    checkpoints are not there (a run carried by ``leaderboard --pack``), None before either."""
    steps = [int(f.name.split("_")[1]) for f in (folder / "checkpoints").glob("*_steps.zip")]
    if steps:
        return max(steps)
    import pickle

    from hympc_train.sb3_resume import RESUME_DIR, has_resume_point

    if not has_resume_point(folder):
        return None
    point = folder / RESUME_DIR / "state.pkl"
    with point.open("rb") as f:  # the run's own file (the envs inside stay bytes)
        return int(pickle.load(f)["num_timesteps"])


def _option(step: Step, name: str) -> int:
    return int(step.argv[step.argv.index(name) + 1])


def _fraction(step: Step, folder: Path) -> float:
    """How much of an unfinished search or SB3 run is done (samples or checkpointed steps over
    its budget); 0 for other steps."""
    if step.argv[0] == "search" and "--budget" in step.argv:
        return min(1.0, _search_samples(folder)[0] / _option(step, "--budget"))
    if step.argv[0] == "bench" and "--timesteps" in step.argv:
        return min(1.0, (_checkpoint_steps(folder) or 0) / _option(step, "--timesteps"))
    return 0.0


def _progress(step: Step, folder: Path) -> str:
    """How far a step's run got: samples of a search, steps of an SB3 run's last checkpoint,
    points of a curve, episodes a levels run (validation, board) has flown."""
    if step.argv[0] == "search":
        samples, episodes = _search_samples(folder)
        return f"{samples} samples, {episodes} episodes"
    if step.argv[0] == "bench":
        steps = _checkpoint_steps(folder)
        return f"{steps} steps (checkpoint)" if steps is not None else ""
    if step.argv[0] == "curve":
        from hympc_train.distill_curve import TABLE, read_table

        return f"{len(read_table(folder / TABLE))} of {_option(step, '--points')} points"
    if step.argv[0] == "eval":
        log = folder / "levels_episodes.jsonl"
        flown = sum(1 for line in log.read_text().splitlines() if line.strip()) if log.is_file() else 0
        return f"{flown} episodes flown"
    return ""


def status_markdown(rows: list[dict[str, Any]]) -> str:
    """:meth:`Leaderboard.status` as a markdown table (``~``: the wall time includes a command
    killed with its session, whose end is estimated: :func:`command_walls`; "recorded": the
    run's own record, :func:`recorded_wall`)."""
    lines = [
        "| step | run folder | complete | progress | wall time (min) | recorded (min) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        wall = (
            "-" if r["wall_min"] is None else f"{'~' if r.get('wall_estimated') else ''}{r['wall_min']:.1f}"
        )
        recorded = "-" if r.get("recorded_min") is None else f"{r['recorded_min']:.1f}"
        done = "yes" if r["done"] else ("started" if r["folder"] else "-")
        lines.append(
            f"| {r['step']} | {r['folder'] or '-'} | {done} | {r['progress'] or '-'} | {wall} | {recorded} |"
        )
    return "\n".join(lines)


def _methods(plan: Plan) -> tuple[tuple[str, tuple[str, ...], int, str], ...]:
    """``(name, step keys of a run, runs per level, budget)`` of every trained method."""
    hympc = ("search", "distill", "curve") if plan.curve_points else ("search", "distill")
    return (
        (f"hyMPC ({' + '.join(('search', 'distillation', 'curve')[: len(hympc)])})", hympc,
         plan.runs_hympc, f"{plan.budget} samples"),
        *((m, (m,), plan.runs_hympc, "distilled (registry.DISTILLED)") for m in plan.distilled),
        ("PPO", ("ppo",), plan.runs_ppo, f"{plan.ppo_steps:,} steps x {plan.envs} envs"),
        ("SAC", ("sac",), plan.runs_sac, f"{plan.sac_steps:,} steps x {plan.envs} envs"),
    )  # fmt: skip


def _runs(
    rows: list[dict[str, Any]], plan: Plan
) -> dict[tuple[int, str], list[tuple[float | None, float, float | None]]]:
    """``(level, method) -> [(recorded wall time in min of a complete run, else None; the part
    of it done; its last validation success, else None), ...]``, one entry per planned run,
    from :meth:`Leaderboard.status`'s rows (a hyMPC run: all its steps complete, its search's
    part done, its curve's last point)."""
    by_step = {r["step"]: r for r in rows}
    out: dict[tuple[int, str], list[tuple[float | None, float, float | None]]] = {}
    for n in plan.levels:
        for name, keys, runs, _ in _methods(plan):
            for r in range(runs):
                steps = [by_step.get(f"{key}{n}_{r}", {}) for key in keys]
                recorded = [s.get("recorded_min") for s in steps]
                complete = all(s.get("done") for s in steps) and None not in recorded
                wall = sum(recorded) if complete else None  # type: ignore[arg-type]
                done = 1.0 if all(s.get("done") for s in steps) else float(steps[0].get("fraction") or 0.0)
                out.setdefault((n, name), []).append((wall, done, steps[-1].get("validation")))
    return out


def training_left(rows: list[dict[str, Any]], plan: Plan, workers: int) -> str:
    """An estimate of the training time left, from :meth:`Leaderboard.status`'s rows: every
    unfinished run at the median recorded wall time of its method's complete runs on its level
    (else on every level), less the part it has done (a hyMPC run: its search's), over
    ``workers`` jobs side by side."""
    runs = _runs(rows, plan)
    walls = {key: [w for w, _, _ in entries if w is not None] for key, entries in runs.items()}
    todo = [(key, done) for key, entries in runs.items() for _, done, _ in entries if done < 1.0]
    left, untimed, other_level = 0.0, 0, 0
    for (n, method), done in todo:
        same = walls[(n, method)]
        pool = same or [w for (_, m), ws in walls.items() if m == method for w in ws]
        if not pool:
            untimed += 1
            continue
        other_level += not same
        left += statistics.median(pool) * (1.0 - done)
    if not todo:
        return "Training left: none (every training run is complete)."
    text = (
        f"Training left: about {left / 60 / max(1, workers):.1f} h on {workers} workers "
        f"({len(todo)} unfinished runs, {left / 60:.1f} run-hours, each at the median wall time of "
        "its method's complete runs on its level, less what it has done"
    )
    if other_level:
        text += f"; {other_level} timed from other levels' runs, where a level's runs can cost more"
    if untimed:
        text += f"; {untimed} of methods with no complete run are not counted"
    return text + ")."


def flights_left(rows: list[dict[str, Any]], plan: Plan) -> str:
    """What the final phase flies after the training, from :meth:`Leaderboard.status`'s rows
    (its ``validation`` and ``levels`` steps): the validation flights of every run and the
    board's episodes, counted, not timed (no earlier step measures their cost)."""
    done = {r["step"]: bool(r.get("done")) for r in rows}
    levels = len(plan.levels)
    board_of = Leaderboard(plan)
    val_runs = len(board_of.to_fly(plan.fixed_validation))
    runs = len(board_of.to_fly(plan.fixed_boards))
    fixed = 0 if plan.fixed_boards else len(FIXED)
    gaussian = 0 if "hympc-gaussian" in board_methods(plan.fixed_boards) else plan.gaussian_episodes
    validation = val_runs * plan.val_episodes * levels
    board = (fixed + runs) * plan.episodes * levels + gaussian * levels
    parts = [
        f"the validation flights, {val_runs} runs x {plan.val_episodes} episodes on {levels} levels "
        f"({validation} episodes{', flown' if done.get('validation') else ''})",
        f"the board, {f'{fixed} fixed methods and ' if fixed else ''}{runs} trained runs x "
        f"{plan.episodes} episodes and hyMPC-Gaussian x {gaussian} on {levels} levels "
        f"({board} episodes{', flown' if done.get('levels') else ''})",
    ]
    text = "Then the final phase, counted, not timed: " + "; ".join(parts)
    if fixed:
        text += (
            f", and the best constant's choice on {plan.train_episodes} training episodes per "
            "constant; the planner, the decider, the privileged reference and hyMPC-Gaussian "
            "plan at every decision, and their episodes cost the most"
        )
    return text + "."


def method_markdown(rows: list[dict[str, Any]], plan: Plan) -> str:
    """The runs of every level and trained method: how many are complete, the budget of each,
    its recorded wall time (:func:`recorded_wall`; hyMPC: search + distillation + validation
    curve) and its last validation success (:func:`final_validation`: an early sign, on the
    learning curves' few validation episodes, not the board), median and range over the
    complete runs."""
    runs = _runs(rows, plan)
    lines = [
        "| level | method | runs complete | budget per run | wall time per run (min), median [min - max] "
        f"| last validation success ({plan.eval_episodes} episodes per run), median [min - max] |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for n in plan.levels:
        for name, _, planned, budget in _methods(plan):
            if planned == 0:
                continue
            walls = [w for w, _, _ in runs[(n, name)] if w is not None]
            wall = f"{statistics.median(walls):.0f} [{min(walls):.0f} - {max(walls):.0f}]" if walls else "-"
            vals = [100 * v for _, _, v in runs[(n, name)] if v is not None]
            val = f"{statistics.median(vals):.0f} [{min(vals):.0f} - {max(vals):.0f}] %" if vals else "-"
            lines.append(f"| {n} | {name} | {len(walls)} of {planned} | {budget} | {wall} | {val} |")
    return "\n".join(lines)
