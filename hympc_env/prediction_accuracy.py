"""How well a gate predictor predicts: position RMSE at fixed look-ahead times (SPEC section 5).

For each evaluation swing the true gate trajectory is integrated from a drawn initial
state of the gate model (:mod:`hympc_env.gate_models`); the predictor watches it state by
state (a learning predictor learns during the swing, as in flight, and is restored
afterwards, so evaluating never teaches it), and every
``query_every`` steps it predicts the next ``max(horizons)`` seconds. The error at look-ahead
``h`` is the distance between the predicted and the true gate centre ``h`` seconds later
(world frame, m); the RMSE is over all queries of all swings. The first query is made once
the predictor has seen two states (an mlp predictor needs ``x_{t-d}`` and ``x_t``).

:func:`learning_curve` lets an env's predictors watch the gate swing in stages
(:meth:`SwingingGateEnv.watch_gates`) and measures the RMSE after each stage: the mlp's
accuracy as it learns, against the oracle (the true model) and constant-velocity extrapolation.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence

import numpy as np

from hympc_env.gate_models import GateModel
from hympc_env.predictors import GatePredictor
from hympc_env.threads import limited


def draw_swings(model: GateModel, n: int, seed: int) -> list[np.ndarray]:
    """``n`` initial states of ``model`` drawn with its sampler, one swing at a time."""
    rng = np.random.default_rng(seed)
    return [model.sample_initial(rng, 1)[0] for _ in range(n)]


def prediction_rmse(
    predictor: GatePredictor,
    model: GateModel,
    swings: Sequence[np.ndarray],
    dt: float,
    substeps: int,
    horizons_s: Sequence[float] = (0.5, 1.0),
    swing_s: float = 3.0,
    query_every: int = 5,
) -> dict[float, float]:
    """Position RMSE (m) of ``predictor`` at each look-ahead in ``horizons_s`` (s).

    ``predictor`` is left as it was: a learning predictor (one with ``state_dict``) is
    restored after each swing, any other one is watched through a deep copy. It learns and
    predicts with one BLAS and torch thread, as inside the env (:mod:`hympc_env.threads`).
    """
    with limited(1):
        return _prediction_rmse(predictor, model, swings, dt, substeps, horizons_s, swing_s, query_every)


def _prediction_rmse(predictor, model, swings, dt, substeps, horizons_s, swing_s, query_every):
    steps = [int(round(h / dt)) for h in horizons_s]
    if min(steps) < 1:
        raise ValueError(f"horizons_s must be at least one step ({dt} s), got {list(horizons_s)}")
    n_max = max(steps)
    n_swing = int(round(swing_s / dt))
    if n_swing <= n_max + 1:
        raise ValueError(f"swing_s={swing_s} must exceed the longest horizon {max(horizons_s)} s")
    squared: list[list[float]] = [[] for _ in steps]
    for initial in swings:
        states = model.rollout_states(initial, dt, n_swing, substeps)
        truth = model.pose(states)  # (n_swing + 1, 10)
        snapshot = copy.deepcopy(predictor.state_dict()) if hasattr(predictor, "state_dict") else None
        watcher = predictor if snapshot is not None else copy.deepcopy(predictor)
        watcher.reset(truth[0], states[0])
        for i in range(1, n_swing - n_max + 1):
            watcher.observe(truth[i], states[i])
            if i % query_every:
                continue
            predicted = watcher.predict(n_max)
            for j, s in enumerate(steps):
                squared[j].append(float(np.sum((predicted[s, :3] - truth[i + s, :3]) ** 2)))
        if snapshot is not None:
            predictor.load_state_dict(snapshot)
    return {h: float(np.sqrt(np.mean(sq))) for h, sq in zip(horizons_s, squared, strict=True)}


def learning_curve(
    core,
    watch_s: Sequence[float],
    swings: Sequence[np.ndarray],
    horizons_s: Sequence[float] = (0.5, 1.0),
    swing_s: float = 3.0,
    seed: int = 0,
    on_stage: Callable[[float], None] | None = None,
) -> list[dict[str, float]]:
    """RMSE of gate 0's predictor of the unwrapped env ``core`` after watching ``watch_s`` seconds.

    ``watch_s`` is increasing; between two entries the env's predictors watch the gate for the
    difference (:meth:`watch_gates`, with seed ``seed + stage``). Predictors that do not learn
    give the same figures at every stage. Returns rows ``{"watched_s", "horizon_s", "rmse_m"}``.
    """
    cfg = core.cfg
    rows: list[dict[str, float]] = []
    watched = 0.0
    for stage, target in enumerate(watch_s):
        if target < watched - 1e-9:
            raise ValueError(f"watch_s must be increasing, got {list(watch_s)}")
        if target > watched:
            core.watch_gates(target - watched, seed=seed + stage)
            watched = float(target)
        rmse = prediction_rmse(
            core.predictors[0], core.gates[0].model, swings, cfg.dt_s, cfg.sim_substeps, horizons_s, swing_s
        )
        rows.extend({"watched_s": watched, "horizon_s": h, "rmse_m": r} for h, r in rmse.items())
        if on_stage is not None:
            on_stage(watched)
    return rows
