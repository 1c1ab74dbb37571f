"""Trained artefacts shipped with the package, one folder per registered id.

``hympc_env/pretrained/<EnvId>/`` holds, where they exist:

- ``gate_predictor.pt``: the mlp gate predictor after watching the gate (what ``hympc-train``
  trains in a run folder before flying; levels with ``cold_predictor`` have none, since their
  predictor starts every episode untrained);
- ``policy.pt``: the distilled hyMPC networks (``hympc-train eval --policy hympc-nn``);
- ``hympc-ens.pt``, ``hympc-ts.pt``: the networks of the leaderboard's distilled methods
  (``eval --policy hympc-ens``; five network pairs in one file);
- ``ppo.zip``, ``sac.zip``: Stable-Baselines3 PPO and SAC agents (the levels leaderboard's
  ``ppo`` and ``sac`` rows; of its several training runs, the one chosen on validation seeds).

Next to each file, ``<file>.json`` is its manifest: the level, the commit and the command
that made it, the hash of the recipe (:func:`recipe_hash`) and its evaluation figures.
``gym.make(id, predictor_path="pretrained")`` loads the shipped predictor of ``id`` (what
``gym.make(id)`` does by default for the current ids of level 0 and level 1,
:mod:`hympc_env.registration`); the multi-gate ``SwingingGates-v1`` loads level 0's
single-gate predictor for each of its gates (the same pendulum). The artefacts are filed under
the id of the runs that made them (``SwingingGate-v0``, ``SwingingGateAgile-v0``); the
current versions of those ids use them (:data:`SHARES`: the same task).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path
from typing import Any

PRETRAINED_DIR = Path(__file__).resolve().parent
KINDS = {
    "gate_predictor": "gate_predictor.pt",
    "policy": "policy.pt",
    "hympc-ens": "hympc-ens.pt",
    "hympc-ts": "hympc-ts.pt",
    "ppo": "ppo.zip",
    "sac": "sac.zip",
}
"""Artefact kind -> file name (``policy``: hympc-nn's networks; ``hympc-ens``, ``hympc-ts``: the
networks of the leaderboard's distilled methods of those names, an ensemble in one file)."""


def policy_kind(policy: str | None) -> str:
    """The artefact kind of a policy that flies networks: a distilled method's own
    (``hympc-ts``, ``hympc-ens``), else hympc-nn's ``policy``."""
    return policy if policy in KINDS and policy.startswith("hympc-") else "policy"


VERSIONS = {
    "SwingingGate-v1": "SwingingGate-v0",
    "SwingingGates-v1": "SwingingGates-v0",
    "SwingingGateAgile-v1": "SwingingGateAgile-v0",
}
"""New version -> old version of the same world (:mod:`hympc_env.registration`): the v1 ids
only load the shipped predictor by default, so artefacts made on one fit the other, and a
predictor's recipe is the same."""
SHARES = {"SwingingGates-v0": "SwingingGate-v0"}
"""Ids that use another id's artefacts where they have none of their own: three gates fly level
0's single-gate networks (as the paper does), and ``SwingingGates-v0`` with
``predictor_path="pretrained"`` level 0's single-gate predictor for each gate."""
_NOT_HASHED = ("predictor_path", "mpc_threads", "step_threads", "predictor_rollout")
"""Env fields that do not change what watching the gate trains (it learns, it does not roll out)."""


def _bare(env_id: str) -> str:
    return env_id.split(":", 1)[-1]


def _homes(env_id: str) -> list[str]:
    """The folders where ``env_id``'s artefacts may be, in order: its own, its previous
    version's (:data:`VERSIONS`), then the one it shares (:data:`SHARES`)."""
    env_id = _bare(env_id)
    older = VERSIONS.get(env_id)
    homes = [env_id, *([older] if older else [])]
    return homes + [SHARES[h] for h in homes if h in SHARES]


def _files(path: Path) -> list[Path]:
    """The files of a shipped artefact: ``path``, or one per gate (``name.g<i>.pt``)."""
    if path.is_file():
        return [path]
    return sorted(path.parent.glob(f"{path.stem}.g*{path.suffix}"))


def find(env_id: str, kind: str) -> Path | None:
    """The shipped artefact ``kind`` of ``env_id`` (``module:Id`` accepted), or None: a file,
    or for a predictor of several gates the common name of its ``.g<i>.pt`` files. Every file's
    sha256 is checked against its manifest first (:func:`verify`)."""
    if kind not in KINDS:
        raise ValueError(f"unknown artefact kind {kind!r}; choose from {list(KINDS)}")
    for home in _homes(env_id):
        path = PRETRAINED_DIR / home / KINDS[kind]
        files = _files(path)
        if files:
            for file in files:
                verify(file)
            return path
    return None


def is_per_gate(path: str | Path) -> bool:
    """Whether a shipped predictor is one file per gate (else one file for every gate)."""
    return not Path(path).is_file()


_VERIFIED: dict[tuple[str, int, int], str] = {}


class TamperedArtifactError(ValueError):
    """A shipped artefact whose bytes are not those its manifest names."""


def verify(path: str | Path) -> None:
    """Raise :class:`TamperedArtifactError` (one line, naming the file) unless ``path``'s
    sha256 is the ``file_sha256`` of its manifest (checked once per file version)."""
    path = Path(path)
    stat = path.stat()
    key = (str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    want = manifest(path).get("file_sha256")
    if want is None or _VERIFIED.get(key) == want:
        return
    got = hashlib.sha256(path.read_bytes()).hexdigest()
    if got != want:
        raise TamperedArtifactError(
            f"{path}: sha256 {got[:16]}... is not its manifest's {want[:16]}...: the shipped file was "
            "changed or damaged; reinstall hympc"
        )
    _VERIFIED[key] = want


def require(env_id: str, kind: str) -> Path:
    """:func:`find`, or a ``FileNotFoundError`` naming the ids that have one."""
    path = find(env_id, kind)
    if path is None:
        have = ", ".join(available(kind)) or "none"
        raise FileNotFoundError(
            f"no shipped {kind.replace('_', ' ')} for {_bare(env_id)!r}; shipped for: {have}"
        )
    return path


def available(kind: str) -> list[str]:
    """The registered ids with a shipped artefact ``kind`` (their own or one they use)."""
    from hympc_env.registration import CURRENT_IDS, PREVIOUS_IDS

    return sorted(env_id for env_id in CURRENT_IDS + PREVIOUS_IDS if find(env_id, kind) is not None)


def manifest(path: str | Path) -> dict[str, Any]:
    """The manifest next to a shipped artefact."""
    return json.loads(Path(f"{path}.json").read_text())


def recipe_hash(env_id: str, env_cfg: Any, watch_s: float, seed: int) -> str:
    """What determines a watched gate predictor: the id, the env config (but the fields of
    ``_NOT_HASHED``), the seconds watched and the seed (16 hex digits)."""
    env_id = VERSIONS.get(_bare(env_id), _bare(env_id))  # a new version of the id: the same recipe
    text = json.dumps(
        {"env_id": env_id, "env": _task_fields(env_cfg), "watch_s": watch_s, "seed": seed}, sort_keys=True
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _task_fields(env_cfg: Any) -> dict[str, Any]:
    """The env's fields but ``_NOT_HASHED``, with every registered gate model's parameters by
    keyword (defaults included: the same text as when they were fields of the env config)."""
    from hympc_env.gate_models import gate_keywords

    fields = {k: v for k, v in dataclasses.asdict(env_cfg).items() if k not in _NOT_HASHED}
    fields.pop("gate_params", None)
    return {**fields, **{name: getattr(env_cfg, name) for name in gate_keywords()}}


def is_registered_task(env_id: str, env_cfg: Any, watch_s: float, seed: int) -> bool:
    """Whether a run of ``env_cfg`` whose mlp predictor watches the gate for ``watch_s``
    seconds with ``seed`` first is the task ``gym.make(env_id)`` builds: the id loads its
    shipped predictor by default, that predictor was watched for ``watch_s`` seconds with
    ``seed``, and ``env_cfg`` is the id's world (every field but those of ``_NOT_HASHED``)."""
    from hympc_env.registration import registered_config

    try:
        task = registered_config(env_id)
    except ValueError:
        return False
    if task.predictor_path != "pretrained":
        return False
    path = find(env_id, "gate_predictor")
    if path is None:
        return False
    m = manifest(_files(path)[0])
    if m.get("watch_s") != watch_s or m.get("seed") != seed:
        return False
    return _task_fields(env_cfg) == _task_fields(task)


def matching_predictor(env_id: str, env_cfg: Any, watch_s: float, seed: int) -> Path | None:
    """The shipped gate predictor of ``env_id`` if it is exactly what watching the gate for
    ``watch_s`` seconds with ``seed`` in ``env_cfg``'s world would train; else None."""
    if env_cfg.n_gates > 1:
        return None  # several gates: one predictor file per gate; the shipped ones are single
    path = find(env_id, "gate_predictor")
    if path is None:
        return None
    return path if manifest(path).get("recipe_hash") == recipe_hash(env_id, env_cfg, watch_s, seed) else None


__all__ = [
    "KINDS",
    "TamperedArtifactError",
    "PRETRAINED_DIR",
    "available",
    "find",
    "is_per_gate",
    "is_registered_task",
    "manifest",
    "matching_predictor",
    "recipe_hash",
    "require",
    "verify",
]
