"""One control step of N envs, in phases: the same code steps the single env (N = 1) and the
native vector env (:mod:`hympc_env.envs.vector`).

:func:`step_envs` is the whole step: **predict** the next gate of every env
(:class:`PredictorBank`), build the **cost terms** and the step problems at once
(:func:`problem_batch`), **solve** them in one call of the solver, **simulate** the drones at
once (:func:`simulate`), then per env the **gates and wind**, the **task** (crossing, reward,
termination, info) and the **observation** (:meth:`SwingingGateEnv.advance
<hympc_env.envs.swinging_gate.SwingingGateEnv.advance>`), and last the shared predictors
**learn** from what the envs observed. Every phase gives each env exactly the floats its own
single-env step gives (``tests/test_vector_env.py``, the recorded episodes of every level).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from hympc_env.mpc_cost import hybrid_cost_terms
from hympc_env.mpc_problem import ProblemBatch, StepSolver
from hympc_env.predictors import SharedMLP

if TYPE_CHECKING:
    from hympc_env.envs.swinging_gate import SwingingGateEnv


class PredictorBank:
    """The gate predictions of a group of envs, one per env (of its next gate) and control
    step, kept until the env's gates move, so that a step, the planning API and rendering of
    the same step see the same prediction.

    ``shared``: a vector env's mlp predictors shared by its envs (one per gate,
    :class:`~hympc_env.predictors.SharedMLP`), which predict for all envs of a gate in one
    roll-out and learn from their newest transitions in :meth:`learn`. ``batch``: a predictor
    kind's ``f(predictors, n_steps)`` that predicts many envs at once
    (:attr:`hympc_env.registry.PredictorEntry.batch`, e.g. constant velocity in one array
    operation). Otherwise each env's own predictor predicts (the oracle integrates each env's
    gate; a single env's mlp).
    """

    def __init__(
        self, shared: Sequence[SharedMLP] = (), batch: Callable[..., np.ndarray] | None = None
    ) -> None:
        self.shared = list(shared)
        self.batch = batch
        self._cache: dict[int, tuple[tuple[int, int], np.ndarray]] = {}

    @staticmethod
    def _key(env: SwingingGateEnv) -> tuple[int, int]:
        return min(env.gate_index, env.cfg.n_gates - 1), env.steps

    def forget(self, env: SwingingGateEnv) -> None:
        """Drop ``env``'s prediction (its gates or predictors changed)."""
        self._cache.pop(id(env), None)

    def prediction(self, env: SwingingGateEnv) -> np.ndarray:
        """``env``'s predicted next-gate states (max(H, P)+1, 10) from now (cached per step)."""
        key = self._key(env)
        cached = self._cache.get(id(env))
        if cached is None or cached[0] != key:
            cached = (key, env.predictors[key[0]].predict(env.n_predict))
            self._cache[id(env)] = cached
        return cached[1]

    def predict(self, envs: Sequence[SwingingGateEnv]) -> np.ndarray:
        """The predictions (N, max(H, P)+1, 10) of ``envs`` at this step. Shared mlp and
        constant-velocity predictors predict every env of a gate at once (and replace what a
        planning call of the same step cached), as do predictors with a ``batch``; the others
        predict per env (cached)."""
        if not (self.shared or self.batch is not None):
            return np.stack([self.prediction(env) for env in envs])
        groups: dict[int, list[int]] = {}
        for row, env in enumerate(envs):
            groups.setdefault(self._key(env)[0], []).append(row)
        out = np.empty((len(envs), envs[0].n_predict + 1, 10))
        for gate, rows in groups.items():
            views = [envs[r].predictors[gate] for r in rows]
            n_steps = envs[rows[0]].n_predict
            if self.shared:
                predictions = self.shared[gate].predict(views, n_steps)
            else:
                predictions = self.batch(views, n_steps)
            for r, prediction in zip(rows, predictions, strict=True):
                self._cache[id(envs[r])] = (self._key(envs[r]), prediction)
                out[r] = prediction
        return out

    def learn(self) -> None:
        """The shared predictors learn the transitions their envs observed (one batched step each)."""
        for shared in self.shared:
            shared.flush()


def problem_batch(
    envs: Sequence[SwingingGateEnv], lam: np.ndarray, t_p: np.ndarray, predictions: np.ndarray
) -> ProblemBatch:
    """The step problems of ``envs`` for their decisions ``(lam, t_p)`` (N,) and gate
    ``predictions``: the hybrid cost terms of all of them in one call (row i is env i's own;
    the standard MPC's per env, :mod:`hympc_env.mpc_cost`), their states, targets and models."""
    lam = np.asarray(lam, dtype=np.float64)
    t_p = np.asarray(t_p, dtype=np.float64)
    cfg = envs[0].cfg
    if cfg.cost_mode == "standard":
        rows = [env.cost_terms(lam[r : r + 1], t_p[r : r + 1]) for r, env in enumerate(envs)]
        reference = np.concatenate([t.reference for t in rows])
        weight = np.concatenate([t.weight for t in rows])
        terminal = np.concatenate([t.terminal_weight for t in rows])
    else:
        terms = hybrid_cost_terms(cfg, lam, t_p, np.stack([env.gate_now() for env in envs]), predictions)
        reference, weight, terminal = terms.reference, terms.weight, terms.terminal_weight
    models = [env.mpc_model() for env in envs]
    return ProblemBatch(
        np.array([env.slot for env in envs]),
        np.array([env.steps for env in envs]),
        np.stack([env.drone_state for env in envs]),
        reference,
        weight,
        np.stack([env.target_state() for env in envs]),
        terminal,
        lam,
        t_p,
        np.stack([m[0] for m in models]),
        np.array([m[1] for m in models], dtype=np.float64),
    )


def simulate(envs: Sequence[SwingingGateEnv], inputs: np.ndarray) -> np.ndarray:
    """The drones (N, 10) of ``envs`` after this step's ``inputs`` (N, 4), simulated at once
    (:meth:`~hympc_env.quadrotor.QuadrotorSimulator.step_many`: row i is env i's own step),
    each with its thrust factor and, on a windy level, its wind."""
    first = envs[0]
    wind = np.stack([env.wind.acceleration for env in envs]) if first.has_wind else None
    return first.sim.step_many(
        np.stack([env.drone_state for env in envs]),
        np.asarray(inputs, dtype=np.float64),
        np.stack([env.sim.u_high for env in envs]),
        wind,
    )


def step_envs(
    envs: Sequence[SwingingGateEnv],
    solver: StepSolver,
    bank: PredictorBank,
    lam: np.ndarray,
    t_p: np.ndarray,
    clipped: np.ndarray,
) -> list[tuple[np.ndarray, float, bool, bool, dict[str, Any]]]:
    """One control step of ``envs`` (one config, one ``solver`` holding a problem per env)
    with the decisions ``lam``, ``t_p`` (N,, natural units); ``clipped`` (N,) says which
    actions were clipped. Returns each env's ``(obs, reward, terminated, truncated, info)``."""
    if not envs:
        return []
    predictions = bank.predict(envs)
    solved = solver.solve_steps(problem_batch(envs, lam, t_p, predictions))
    drones = simulate(envs, solved.applied)
    out = [
        env.advance(
            solved.solution(r), solved.applied[r], float(lam[r]), float(t_p[r]), bool(clipped[r]), drones[r]
        )
        for r, env in enumerate(envs)
    ]
    bank.learn()
    return out


__all__ = ["PredictorBank", "problem_batch", "simulate", "step_envs"]
