"""Carry a leaderboard to another machine or a later session: ``hympc-train leaderboard
--pack DIR`` copies what it has done into ``DIR``, ``--unpack DIR`` puts it back, and the same
``hympc-train leaderboard`` continues from there.

Why: the leaderboard trains for a day on 2 cores, longer than a machine or a session may last,
and ``runs/`` is local. A pack is a folder of plain files that goes where ``runs/`` cannot
(a git commit, an archive, another node): the state file, its plan and logs, what the final
phase wrote beside them (the artefacts, the selection, the merged board) and the run folder of
every step in the state, at the same paths under ``DIR`` as under the working folder.

What a pack leaves out, because no later step reads it:

* ``checkpoints/`` (SB3's model every ``bench.checkpoint_every`` steps: 100 zips per run) and
  ``tb/`` (TensorBoard; ``evaluations.csv`` and ``monitor/`` hold the curves);
* the half-written ``.resume.tmp`` and ``.resume.old`` of any run;
* in a complete step's folder (:data:`SKIPPED_WHEN_COMPLETE`): its resume point, the networks
  of its learning curve's points and the SB3 model of each validation evaluation (the curves'
  tables and the best model stay).

An unfinished step is packed as it is, so the restart continues it with its ``--resume`` (the
result of an uninterrupted run), unless its folder would take more than ``max_partial_mb``
(an SB3 run's resume point holds its 64 envs pickled, 7 MB on level 1 and 30 MB on the
course, ``benchmarks/resume_point_size.py``, with SAC's replay buffer besides) or it is an SB3
run with no complete resume point. Such a step is left out and its lines are dropped from the
packed state, so the restart trains it again from its start in a new folder, to the same
result (the runs are seeded). The leaderboard must be stopped first (a kill is what it is
built to survive; a pack taken while it runs could catch a file being written): ``pack`` is an
error while ``<state>.pid`` names a live process.

``--unpack`` copies every file of the pack to the same path under the working folder. A file
that is already there with other content is an error naming it (the local leaderboard went on
after the pack was taken), unless ``force``.
"""

from __future__ import annotations

import fnmatch
import json
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

from hympc_env.machine import describe
from hympc_train.leaderboard import Leaderboard, State, Step, jobs
from hympc_train.sb3_resume import has_resume_point

MANIFEST = "PACK.json"
"""The pack's own file: what it holds and what it left out (and the mark of a pack folder,
which ``pack`` may empty and write again)."""
SKIPPED_DIRS = ("checkpoints", "tb", ".resume.tmp", ".resume.old")
SKIPPED_WHEN_COMPLETE = ("resume/*", "curve/*/policy.pt", "curve/gate_predictor.pt", "evals/*/model.zip")
"""Files of a complete step that no later step reads: its resume point, the networks of its
learning curve's points and their predictor copy (``validation_curve.csv`` holds the curve),
the SB3 model of each validation evaluation (``evaluations.csv`` and ``best_model.zip``)."""


@dataclass
class Packed:
    """What :func:`pack` wrote."""

    files: int = 0
    bytes: int = 0
    steps: list[str] = field(default_factory=list)
    """Steps packed (complete or to continue)."""
    again: dict[str, str] = field(default_factory=dict)
    """Steps left out, that a restart trains again from their start: key -> why."""

    def summary(self) -> str:
        text = f"packed {len(self.steps)} steps, {self.files} files, {self.bytes / 1e6:.1f} MB"
        if self.again:
            text += "; to train again from their start: " + ", ".join(
                f"{key} ({why})" for key, why in sorted(self.again.items())
            )
        return text


def _steps(board: Leaderboard) -> dict[str, Step]:
    steps = {step.key: step for job in jobs(board.plan, board.threads) for step in job.steps}
    steps.update({step.key: step for step in board.eval_steps()})
    return steps


def packed_files(folder: Path, keep_resume: bool) -> list[Path]:
    """The files of a run folder a pack keeps (``keep_resume``: the folder's step is unfinished,
    so its resume point and everything it wrote so far go in)."""
    out = []
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder)
        if not path.is_file() or any(p in SKIPPED_DIRS for p in rel.parts[:-1]):
            continue
        if not keep_resume and any(
            fnmatch.fnmatch(rel.as_posix(), pattern) for pattern in SKIPPED_WHEN_COMPLETE
        ):
            continue
        out.append(path)
    return out


def _relative(path: str, cwd: Path) -> Path:
    p = Path(path)
    if p.is_absolute():
        try:
            return p.relative_to(cwd)
        except ValueError:
            raise ValueError(f"pack: run folder {path} is outside the working folder {cwd}") from None
    if ".." in p.parts:
        raise ValueError(f"pack: run folder {path} is outside the working folder")
    return p


def pack(board: Leaderboard, dest: Path, max_partial_mb: float = 64.0, cwd: Path | None = None) -> Packed:
    """Copy the leaderboard of ``board`` (its state file, what lies beside it, every step's run
    folder) into ``dest`` (see the module docstring). ``dest`` must be new, empty or an earlier
    pack: it is emptied first, so a file the leaderboard replaced does not linger."""
    cwd = Path.cwd() if cwd is None else Path(cwd)
    dest = Path(dest)
    state_path = board.state_path if board.state_path.is_absolute() else cwd / board.state_path
    if not state_path.is_file():
        raise FileNotFoundError(f"pack: no leaderboard state {board.state_path}")
    pid = board.running()
    if pid is not None:
        raise RuntimeError(f"pack: leaderboard {board.state_path} is running (pid {pid}); stop it first")
    if dest.exists():
        if not dest.is_dir() or (any(dest.iterdir()) and not (dest / MANIFEST).is_file()):
            raise FileExistsError(f"pack: {dest} exists and is not a pack ({MANIFEST} missing)")
        shutil.rmtree(dest)
    steps, state, out = _steps(board), State(state_path), Packed()
    # a folder is complete when every step that names it is (a curve writes in its distillation's)
    chosen: dict[Path, list[str]] = {}
    for key in dict.fromkeys(line.partition(" ")[0] for line in state_path.read_text().splitlines()):
        folder = state.get(key)
        if folder is None or not key:
            continue
        if key not in steps:
            raise ValueError(f"pack: state key {key!r} is not a step of this leaderboard's plan")
        chosen.setdefault(_relative(folder, cwd), []).append(key)
    copies: dict[Path, Path] = {}
    for folder, keys in chosen.items():
        src = cwd / folder
        complete = all((src / steps[k].done).is_file() for k in keys)
        if not src.is_dir():
            out.again.update({k: "no run folder" for k in keys})
            continue
        files = packed_files(src, keep_resume=not complete)
        if not complete:
            size = sum(p.stat().st_size for p in files)
            sb3 = any(steps[k].resume[:1] == ("bench",) for k in keys)
            if sb3 and not has_resume_point(src):
                out.again.update({k: "no resume point yet" for k in keys})
                continue
            if size > max_partial_mb * 1e6:
                why = f"unfinished, {size / 1e6:.0f} MB > {max_partial_mb:g} MB"
                out.again.update({k: why for k in keys})
                continue
        out.steps.extend(keys)
        copies.update({p: folder / p.relative_to(src) for p in files})
    state_rel = _relative(str(state_path), cwd)
    beside = (  # the plan, the logs, and what the final phase writes (Leaderboard's properties)
        state_path.name + ".plan.json",
        board.log_dir.name,
        Path(board.artifacts_file).name,
        Path(board.selected_file).name,
        Path(board.board_dir).name,
    )
    for name in beside:
        p = state_path.parent / name
        found = [p] if p.is_file() else sorted(x for x in p.rglob("*") if x.is_file())
        copies.update({f: state_rel.parent / f.relative_to(state_path.parent) for f in found})
    kept = [line for line in state_path.read_text().splitlines() if line.partition(" ")[0] not in out.again]
    dest.mkdir(parents=True)
    for src, rel in copies.items():
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, target)
        out.files += 1
        out.bytes += target.stat().st_size
    (dest / state_rel).write_text("".join(f"{line}\n" for line in kept))
    manifest = {
        "packed": time.strftime("%Y-%m-%dT%H:%M:%S"),
        "machine": describe(),
        "state": str(state_rel),
        "steps": out.steps,
        "train_again": out.again,
        "left_out": [f"{d}/" for d in SKIPPED_DIRS]
        + [f"{p} of complete steps" for p in SKIPPED_WHEN_COMPLETE],
        "files": sorted([str(state_rel), *(str(rel) for rel in copies.values())]),
    }
    (dest / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n")
    return out


def unpack(src: Path, cwd: Path | None = None, force: bool = False) -> int:
    """Copy the pack ``src`` into the working folder; returns the files written (identical
    files already there are not counted). A file there with other content is a
    ``FileExistsError`` naming it, unless ``force``."""
    cwd = Path.cwd() if cwd is None else Path(cwd)
    src = Path(src)
    if not (src / MANIFEST).is_file():
        raise FileNotFoundError(f"unpack: {src} is not a pack (no {MANIFEST}; write one with --pack)")
    files = json.loads((src / MANIFEST).read_text())["files"]
    missing = [f for f in files if not (src / f).is_file()]
    if missing:
        raise FileNotFoundError(f"unpack: {src} lacks {len(missing)} of its files, e.g. {missing[0]}")
    differ = [f for f in files if (cwd / f).is_file() and (cwd / f).read_bytes() != (src / f).read_bytes()]
    if differ and not force:
        raise FileExistsError(
            f"unpack: {len(differ)} files here differ from the pack's, e.g. {differ[0]} "
            "(this leaderboard went on after the pack was taken?); --force overwrites them"
        )
    written = 0
    for f in files:
        target = cwd / f
        if target.is_file() and f not in differ:
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src / f, target)
        written += 1
    return written


__all__ = ["MANIFEST", "Packed", "pack", "packed_files", "unpack"]
