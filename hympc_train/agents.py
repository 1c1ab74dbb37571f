"""Outside agents on the eval protocol: SB3 ``model.zip`` files and ``module:callable`` entry points.

An *agent spec* is a string:

- ``path/to/model.zip``: a Stable-Baselines3 model (extra ``sb3``). The algorithm is read from
  ``agent.json`` next to the file (written by ``hympc-train bench``), else from the policy
  class recorded in the zip, else PPO, SAC and TD3 are tried in turn. Actions come from
  ``model.predict(obs, deterministic=True)``. If ``vecnormalize.pkl`` (or ``vec_normalize.pkl``)
  lies beside the zip, or in the folder named after its stem (rl-zoo3's layout:
  ``<env>.zip`` and ``<env>/vecnormalize.pkl``), its observation statistics normalise every
  observation first; a model whose rl-zoo3 ``config.yml`` says ``normalize`` without one is
  scored on raw observations with a warning.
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
    def __init__(self, model: Any, normalizer: Any = None) -> None:
        self.model = model
        self.normalizer = normalizer
        """SB3's ``VecNormalize`` statistics the model was trained with (or None)."""

    def predict(self, obs: np.ndarray) -> np.ndarray:
        if self.normalizer is not None:
            obs = self.normalizer.normalize_obs(np.asarray(obs, dtype=np.float32)).astype(np.float32)
        action, _ = self.model.predict(obs, deterministic=True)
        return action


VECNORMALIZE_FILES = ("vecnormalize.pkl", "vec_normalize.pkl")
"""Where SB3 users and rl-zoo3 save the observation statistics of a normalised run: beside
the model, or (rl-zoo3) in the folder named after the model's stem."""


def find_vecnormalize(model: Path) -> Path | None:
    """The ``VecNormalize`` statistics saved beside ``model`` (SB3's and rl-zoo3's layouts)."""
    for folder in (model.parent, model.parent / model.stem):
        for name in VECNORMALIZE_FILES:
            if (folder / name).is_file():
                return folder / name
    return None


def _trained_with_normalisation(model: Path) -> bool:
    """Whether rl-zoo3's saved hyperparameters (``<stem>/config.yml``) say ``normalize``."""
    import yaml

    config = model.parent / model.stem / "config.yml"
    if not config.is_file():
        return False

    class _Loader(yaml.SafeLoader):
        """rl-zoo3 writes an OrderedDict's Python tag: read it as its list of pairs."""

    _Loader.add_constructor(
        "tag:yaml.org,2002:python/object/apply:collections.OrderedDict",
        lambda loader, node: loader.construct_sequence(node, deep=True),
    )
    try:
        data = yaml.load(config.read_text(), Loader=_Loader)  # noqa: S506 - safe loader + one tag
        pairs = dict(data[0]) if isinstance(data, list) else dict(data)
    except (yaml.YAMLError, TypeError, ValueError, IndexError):
        return False
    value = pairs.get("normalize", False)
    return value not in (False, None, "false", "False")


def load_vecnormalize(path: Path) -> Any:
    """SB3's ``VecNormalize`` from its pickle (a pickle runs code: as the model zip, only from a
    source you trust), frozen for evaluation."""
    import pickle

    with path.open("rb") as f:
        normalizer = pickle.load(f)  # noqa: S301 - an SB3 artefact, code by nature (module docstring)
    normalizer.training = False
    normalizer.norm_reward = False
    return normalizer


def load_sb3(path: str | Path) -> _SB3Agent:
    """Load an SB3 model zip (CPU) as an agent."""
    path = Path(path)
    if not path.is_file():
        raise AgentError(f"agent model not found: {path}")
    algo = _algo_of_zip(path)
    candidates = [algo] if algo else list(ALGOS.names())
    errors = []
    stats = find_vecnormalize(path)
    if stats is None and _trained_with_normalisation(path):
        import warnings

        warnings.warn(
            f"{path} was trained with normalize: true (its config.yml) but no "
            f"{' or '.join(VECNORMALIZE_FILES)} is beside it: scoring it on raw observations",
            stacklevel=2,
        )
    normalizer = load_vecnormalize(stats) if stats is not None else None
    for name in candidates:
        try:
            return _SB3Agent(_sb3_class(name).load(str(path), device="cpu"), normalizer)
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
