"""Registries of the env side: gate predictors and MPC solvers, name -> entry.

``EnvConfig.predictor`` and ``EnvConfig.mpc_solver`` name an entry here; the config's
validation, the env's construction, ``hympc-train``'s choices and the flight check read these
tables and nothing else. An entry names its implementation as ``"module:attr"`` (imported when
first used, so a config imports neither torch nor CasADi) or as the object itself.

A new predictor is one file with its class plus one entry (from any module, in the processes
that import it)::

    from hympc_env.registry import PREDICTORS, PredictorEntry

    class StillPredictor:  # the gate stays where it was last seen
        def __init__(self, cfg, model, index): ...
        def reset(self, gate_state, model_state=None): ...
        def observe(self, gate_state, model_state=None): ...
        def predict(self, n_steps): ...  # (n_steps + 1, 13) gate states

    PREDICTORS.add(PredictorEntry("still", "the gate stays put", StillPredictor))
    gym.make("SwingingGate-v1", predictor="still", predictor_path=None)

``tests/test_registry.py`` does exactly this. The generic :class:`Registry` is also the one of
:mod:`hympc_train.registry` (policies, algorithms, experiments).
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, Generic, TypeVar


def resolve(target: Any) -> Any:
    """The object named by ``"module:attr"`` (imported now), or ``target`` itself."""
    if not isinstance(target, str):
        return target
    module, _, attr = target.partition(":")
    obj: Any = importlib.import_module(module)
    for part in attr.split("."):  # "module:Class.method" too
        obj = getattr(obj, part)
    return obj


@dataclass(frozen=True)
class PredictorEntry:
    """A gate predictor (:class:`hympc_env.predictors.GatePredictor`)."""

    name: str
    summary: str
    target: Any
    """Factory ``f(cfg: EnvConfig, model: GateModel, index: int) -> GatePredictor`` (a class
    with that constructor, or ``"module:attr"``): the predictor of gate ``index``, whose true
    model is ``model`` (a predictor that is not told the gate must not read it)."""
    learns: bool = False
    """It learns online and has weights (the mlp): it watches the gate before flying, is saved
    and loaded (``predictor_path``) and can start untrained (``cold_predictor``). (A vector
    env's envs share the :class:`~hympc_env.predictors.MLPPredictor` networks.)"""
    batch: Any = None
    """Optional ``f(predictors, n_steps) -> (B, n_steps + 1, 13)`` that predicts several envs'
    gates of this kind at once (a vector env's step; default: one by one)."""

    def load(self) -> Any:
        return resolve(self.target)


@dataclass(frozen=True)
class SolverEntry:
    """An MPC solver: a class ``f(cfg: EnvConfig, problems: int)`` with the
    :class:`hympc_env.mpc_problem.StepSolver` interface."""

    name: str
    summary: str
    target: Any
    """The class, or ``"module:Class"``."""

    def load(self) -> Any:
        return resolve(self.target)


E = TypeVar("E")


class Registry(Generic[E]):
    """Entries by name, in the order they were added."""

    def __init__(self, kind: str, entries: tuple[E, ...] = ()) -> None:
        self.kind = kind
        self._entries: dict[str, E] = {}
        for entry in entries:
            self.add(entry)

    def add(self, entry: E) -> E:
        """Register ``entry``; a name that is already taken is an error."""
        name = entry.name  # type: ignore[attr-defined]
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self._entries[name] = entry
        return entry

    def remove(self, name: str) -> None:
        """Unregister ``name`` (tests)."""
        del self._entries[name]

    def get(self, name: str) -> E:
        """The entry ``name``, or a ``ValueError`` that lists the choices."""
        try:
            return self._entries[name]
        except KeyError:
            raise ValueError(f"unknown {self.kind} {name!r}; choose one of {self.choices()}") from None

    def names(self, **where: Any) -> tuple[str, ...]:
        """Names of the entries whose fields equal ``where`` (e.g. ``learns=True``)."""
        return tuple(
            name for name, e in self._entries.items() if all(getattr(e, k) == v for k, v in where.items())
        )

    def choices(self, **where: Any) -> str:
        """``"a, b, c"``: the names for help texts and errors."""
        return ", ".join(self.names(**where))

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[E]:
        return iter(list(self._entries.values()))


_P = "hympc_env.predictors:"
PREDICTORS: Registry[PredictorEntry] = Registry(
    "predictor",
    (
        PredictorEntry(
            "mlp", "online-learned network of the gate's increments (hyMPC)", _P + "make_mlp", learns=True
        ),
        PredictorEntry("oracle", "the true gate model rolled out from the true state", _P + "make_oracle"),
        PredictorEntry(
            "constant_velocity",
            "the gate keeps its last seen velocity",
            _P + "make_constant_velocity",
            batch=_P + "ConstantVelocityPredictor.predict_many",
        ),
    ),
)
"""Every gate predictor (``EnvConfig.predictor``)."""

SOLVERS: Registry[SolverEntry] = Registry(
    "MPC solver",
    (
        SolverEntry(
            "ilqr", "box-constrained iLQR compiled with numba (the default)", "hympc_env.fast_mpc:ILQRSolver"
        ),
        SolverEntry("fatrop", "the CasADi NLP with fatrop (structure-exploiting)", "hympc_env.mpc:MPCSolver"),
        SolverEntry("ipopt", "the CasADi NLP with IPOPT", "hympc_env.mpc:MPCSolver"),
    ),
)
"""Every MPC solver (``EnvConfig.mpc_solver``)."""


def learns(predictor: str) -> bool:
    """Whether the predictor ``predictor`` learns online (:attr:`PredictorEntry.learns`)."""
    return PREDICTORS.get(predictor).learns


__all__ = ["PREDICTORS", "SOLVERS", "PredictorEntry", "Registry", "SolverEntry", "learns", "resolve"]
