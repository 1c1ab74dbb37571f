"""Run folders: ``runs/<command>/<timestamp>_<name>_s<seed>/`` with everything to rerun.

Each holds ``config.yaml`` (the resolved config), ``meta.json`` (command line, package
versions, git commit, start time) and the command's metrics and artefacts.
"""

from __future__ import annotations

import datetime as dt
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path

from hympc_train import jsonio
from hympc_train.config import TrainConfig, save_config

PACKAGES = ("hympc", "numpy", "casadi", "gymnasium", "torch", "numba", "typer", "stable-baselines3")


def package_versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def git_commit() -> str | None:
    """Commit of the source tree (with ``-dirty`` if modified), or None outside git."""
    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=5,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return commit + ("-dirty" if dirty else "")


def new_run_dir(cfg: TrainConfig, command: str) -> Path:
    """Create and return a fresh run folder for ``command`` (with config and metadata)."""
    stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    base = Path(cfg.run.root) / command / f"{stamp}_{cfg.run.name}_s{cfg.seed}"
    path = base
    n = 1
    while path.exists():
        n += 1
        path = base.with_name(f"{base.name}-{n}")
    path.mkdir(parents=True)
    save_config(cfg, path / "config.yaml")
    write_meta(path, command)
    return path


def write_meta(path: Path, command: str, **extra) -> None:
    meta = {
        "command": command,
        "argv": sys.argv,
        "started": dt.datetime.now().isoformat(timespec="seconds"),
        "versions": package_versions(),
        "git_commit": git_commit(),
        "machine": {"platform": platform.platform(), "processor": platform.machine()},
        **extra,
    }
    name = (
        "meta.json" if not (path / "meta.json").exists() else f"meta_{dt.datetime.now():%Y%m%d-%H%M%S}.json"
    )
    (path / name).write_text(jsonio.dumps(meta, indent=2))
