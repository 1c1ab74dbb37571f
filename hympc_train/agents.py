"""Outside agents on the eval protocol: SB3 ``model.zip`` files and ``module:callable`` entry points.

An *agent spec* is a string:

- ``path/to/model.zip``: a Stable-Baselines3 model (extra ``sb3``). The algorithm is read from
  ``agent.json`` next to the file (written by ``hympc-train bench``), else from the policy
  class recorded in the zip, else PPO, SAC and TD3 are tried in turn. Actions come from
  ``model.predict(obs, deterministic=True)``.
- ``module:callable`` or ``path/to/file.py:callable``: the callable is called with no
  arguments and returns an object with ``predict(obs) -> action`` (an SB3-style
  ``(action, state)`` tuple is accepted too).

The action is the env's: ``Box(-1, 1, (2,))``, affine in ``(lambda, t_p)``; the observation is
the env's 20-vector (see :class:`hympc_env.envs.swinging_gate.SwingingGateEnv`).

Both kinds are code: a callable runs when its module is imported, and an SB3 zip holds pickled
Python objects that SB3 unpickles on loading. Load only agents you trust (gate predictors and
policy checkpoints, in contrast, are read as plain data).
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import re
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from hympc_train.registry import ALGOS


class AgentError(ValueError):
    """An agent spec that cannot be loaded or an agent that returns a bad action."""


def agent_label(spec: str) -> str:
    """A short name for tables and file names: the algo of a bench run, else the spec's stem."""
    if spec.endswith(".zip"):
        meta = Path(spec).with_name("agent.json")
        if meta.is_file():
            return json.loads(meta.read_text()).get("label", Path(spec).stem)
        return Path(spec).stem
    return spec.rsplit(":", 1)[-1]


def safe_filename(label: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", label)


def _sb3_class(name: str):
    try:
        return ALGOS.get(name).load()
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise AgentError("SB3 agents need the optional extra: pip install 'hympc[sb3]'") from exc


def _algo_of_zip(path: Path) -> str | None:
    meta = path.with_name("agent.json")
    if meta.is_file():
        algo = json.loads(meta.read_text()).get("algo")
        if algo in ALGOS:
            return algo
    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
    except (KeyError, zipfile.BadZipFile, json.JSONDecodeError) as exc:
        raise AgentError(f"{path} is not a Stable-Baselines3 model zip ({exc})") from None
    module = str(data.get("policy_class", {}).get("__module__", ""))
    for algo in ALGOS.names():
        if f".{algo}." in module:
            return algo
    return None


class _SB3Agent:
    def __init__(self, model: Any) -> None:
        self.model = model

    def predict(self, obs: np.ndarray) -> np.ndarray:
        action, _ = self.model.predict(obs, deterministic=True)
        return action


def load_sb3(path: str | Path) -> _SB3Agent:
    """Load an SB3 model zip (CPU) as an agent."""
    path = Path(path)
    if not path.is_file():
        raise AgentError(f"agent model not found: {path}")
    algo = _algo_of_zip(path)
    candidates = [algo] if algo else list(ALGOS.names())
    errors = []
    for name in candidates:
        try:
            return _SB3Agent(_sb3_class(name).load(str(path), device="cpu"))
        except AgentError:
            raise
        except Exception as exc:  # noqa: BLE001 - report every attempt
            errors.append(f"{name}: {exc}")
    raise AgentError(f"could not load {path} as an SB3 model ({'; '.join(errors)})")


def load_entry_point(spec: str) -> Any:
    """Call ``module:callable`` (or ``file.py:callable``) and check it returns an agent."""
    if ":" not in spec:
        raise AgentError(
            f"agent {spec!r}: expected model.zip, module:callable or file.py:callable (all three run code: "
            "give only agents you trust)"
        )
    target, attr = spec.rsplit(":", 1)
    if target.endswith(".py"):
        file = Path(target)
        if not file.is_file():
            raise AgentError(f"agent file not found: {file}")
        name = f"hympc_agent_{safe_filename(file.stem)}"
        module_spec = importlib.util.spec_from_file_location(name, file)
        assert module_spec is not None and module_spec.loader is not None
        module = importlib.util.module_from_spec(module_spec)
        sys.modules[name] = module
        module_spec.loader.exec_module(module)
    else:
        try:
            module = importlib.import_module(target)
        except ImportError as exc:
            raise AgentError(f"agent {spec!r}: cannot import module {target!r} ({exc})") from None
    factory = getattr(module, attr, None)
    if not callable(factory):
        raise AgentError(f"agent {spec!r}: {target!r} has no callable {attr!r}")
    agent = factory()
    if not callable(getattr(agent, "predict", None)):
        raise AgentError(
            f"agent {spec!r}: {attr}() returned {type(agent).__name__}, which has no predict(obs)"
        )
    return agent


def load_agent(spec: str) -> Any:
    """The agent named by ``spec`` (see the module docstring)."""
    if spec.endswith(".zip"):
        return load_sb3(spec)
    return load_entry_point(spec)


def checked_action(raw: Any, spec: str) -> np.ndarray:
    """The agent's action as a finite float array of shape (2,), or an :class:`AgentError`."""
    if isinstance(raw, tuple):
        raw = raw[0]
    action = np.asarray(raw, dtype=np.float64).reshape(-1)
    if action.shape != (2,) or not np.all(np.isfinite(action)):
        raise AgentError(f"agent {spec!r} returned {raw!r}; expected 2 finite numbers in [-1, 1]")
    return action
