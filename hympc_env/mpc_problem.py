"""What every MPC solver of the env shares, without CasADi: the settings (:class:`MPCConfig`),
the input bounds, the hover guess, the plan shift, and each problem's warm-start memory.

A solver (:class:`hympc_env.fast_mpc.ILQRSolver`, :class:`hympc_env.mpc.MPCSolver`) solves
``problems`` independent MPC problems, one per env of a vector env (one for the single env).
It owns, per problem, what the next solve starts from (:class:`WarmStarts`): the plan applied
last (shifted by a step), the planning API's solutions of this control step, and (iLQR) the
solutions of this step and the previous one nearest in (lambda, passing instant). The env
only says which problem it is (its ``slot``) and which control step it is at.

Units: states ``[p (m), v (m/s), q]`` in the world frame, inputs ``[c (m/s^2), w (rad/s)]``
in the body frame, times in seconds.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, NamedTuple

import numpy as np

from hympc_env.quadrotor import hover_input


@dataclass(frozen=True)
class MPCConfig:
    """The MPC's settings (SPEC section 4), derived from an :class:`~hympc_env.EnvConfig`
    (:meth:`from_env`): each field is the env field ``mpc_<name>`` where there is one
    (``mpc_solver``, ``mpc_tol``, ...), else the env field of the same name (``horizon_steps``,
    ``dt_s``, the thrust and rate bounds, ``q_input``, ``prediction_horizon_s``, the scale of
    passing instants when warm starts are matched). Their docstrings there say what each does."""

    solver: str
    horizon_steps: int
    dt_s: float
    gravity_mps2: float
    thrust_min_mps2: float
    thrust_max_mps2: float
    body_rate_max_radps: float
    q_input: tuple[float, ...]
    max_iter: int
    tol: float
    plan_max_iter: int
    plan_tol: float
    plan_chains: int
    threads: int | None
    warm_starts: int
    objective_scale: float
    prediction_horizon_s: float

    @classmethod
    def from_env(cls, cfg: Any) -> MPCConfig:
        """The MPC settings of an env config (an :class:`MPCConfig` is returned as is)."""
        if isinstance(cfg, MPCConfig):
            return cfg
        values = {}
        for f in fields(cls):
            env_name = f"mpc_{f.name}" if hasattr(cfg, f"mpc_{f.name}") else f.name
            values[f.name] = getattr(cfg, env_name)
        return cls(**{**values, "q_input": tuple(values["q_input"])})


NON_FINITE = "non-finite parameters"
"""The status of a problem that was not solved because a parameter is NaN or infinite (its
solution is the guess, not ok)."""


def finite_rows(n: int, *arrays: Any) -> np.ndarray:
    """(n,) bool: whether every number of row i of every array (each with n leading rows) is
    finite. The one finite-parameter check of every solver (``n=1``: the whole arrays)."""
    ok = np.ones(n, dtype=bool)
    for array in arrays:
        ok &= np.isfinite(np.asarray(array, dtype=np.float64)).reshape(n, -1).all(axis=1)
    return ok


def input_bounds(mcfg: MPCConfig, thrust_max: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(u_low, u_high)`` (4,): collective thrust in [thrust_min, thrust_max] m/s^2 (or the
    given ``thrust_max``), body rates in +-body_rate_max rad/s."""
    high = mcfg.thrust_max_mps2 if thrust_max is None else float(thrust_max)
    rate = mcfg.body_rate_max_radps
    return np.array([mcfg.thrust_min_mps2, -rate, -rate, -rate]), np.array([high, rate, rate, rate])


def hover_guess(x0: np.ndarray, horizon: int, u_hover: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hover in place: every state ``x0`` (H+1, 10), every input hover (H, 4)."""
    states = np.tile(np.asarray(x0, dtype=np.float64), (horizon + 1, 1))
    return states, np.tile(u_hover, (horizon, 1))


def shift_plan(states: np.ndarray, inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The plan one step later: drop the first stage, repeat the last."""
    return np.vstack([states[1:], states[-1:]]), np.vstack([inputs[1:], inputs[-1:]])


@dataclass(frozen=True)
class MPCSolution:
    """One MPC solve.

    states: (H+1, 10) predicted drone states at ``0, d, ..., H d``.
    inputs: (H, 4) planned inputs; ``inputs[0]`` is applied.
    ok: whether the solver reported success.
    status: the solver's return status text.
    solve_time_s: wall time of the solve (s).
    iterations: solver iterations (-1 if unknown).
    """

    states: np.ndarray
    inputs: np.ndarray
    ok: bool
    status: str
    solve_time_s: float
    iterations: int


class ProblemBatch(NamedTuple):
    """The step MPC problems of N envs, as arrays with a leading axis N: what a solver solves.

    slots (N,): each problem's warm-start memory in the solver (the env's index in a vector
    env, 0 alone); steps (N,): each env's control step (warm starts remember per step).
    x0 (N, 10), reference and weight (N, H, 10), target and terminal_weight (N, 10): the MPC's
    parameters (:mod:`hympc_env.mpc_cost`); lam, t_p (N,): the decisions they encode.
    extra_acceleration (N, 3) and thrust_max (N,): the model each problem plans with, a known
    constant acceleration (m/s^2, world frame; zeros unless a privileged MPC is told the wind)
    and the maximum collective thrust (m/s^2; lower where a privileged MPC is told a weaker
    motor), SPEC section 10.
    """

    slots: np.ndarray
    steps: np.ndarray
    x0: np.ndarray
    reference: np.ndarray
    weight: np.ndarray
    target: np.ndarray
    terminal_weight: np.ndarray
    lam: np.ndarray
    t_p: np.ndarray
    extra_acceleration: np.ndarray
    thrust_max: np.ndarray

    @property
    def size(self) -> int:
        return int(self.slots.shape[0])

    def finite(self) -> np.ndarray:
        """(N,) whether each problem's parameters are all finite."""
        n = self.size
        return finite_rows(
            n,
            self.x0,
            self.reference,
            self.weight,
            self.target,
            self.terminal_weight,
            self.extra_acceleration,
            self.thrust_max,
        )


class SolutionBatch(NamedTuple):
    """A solver's answer to a :class:`ProblemBatch`, row for row.

    states (N, H+1, 10), inputs (N, H, 4): each solution; ok (N,), status (N strings),
    solve_time_s (N,), iterations (N,); applied (N, 4): the input each env applies now (the
    solution's first, or on failure the shifted previous plan's, hover without one).
    """

    states: np.ndarray
    inputs: np.ndarray
    ok: np.ndarray
    status: tuple[str, ...]
    solve_time_s: np.ndarray
    iterations: np.ndarray
    applied: np.ndarray

    def solution(self, row: int) -> MPCSolution:
        """Row ``row`` as an :class:`MPCSolution`."""
        return MPCSolution(
            self.states[row],
            self.inputs[row],
            bool(self.ok[row]),
            self.status[row],
            float(self.solve_time_s[row]),
            int(self.iterations[row]),
        )


@dataclass
class WarmStarts:
    """One problem's warm-start memory (what its next solve may start from).

    plan: the plan applied last ``(states (H+1, 10), inputs (H, 4))``, or None.
    planned: the planning API's candidates of step ``planned[0]``: ``(step, lambdas, t_ps,
    states, inputs, ok)``, or None.
    memory, previous: remembered solutions (iLQR) of this step and of the step before:
    ``{"step", "lam", "t_p", "inputs"}``.
    """

    plan: tuple[np.ndarray, np.ndarray] | None = None
    planned: tuple | None = None
    memory: dict[str, Any] | None = None
    previous: dict[str, Any] | None = None

    def shifted_plan(self) -> tuple[np.ndarray, np.ndarray] | None:
        return None if self.plan is None else shift_plan(*self.plan)

    def planned_guess(self, step: int, lam: float, t_p: float):
        """The planning API's solution of the same decision at this step if it computed one,
        else the shifted previous plan (the CasADi solvers' warm start)."""
        if self.planned is not None and self.planned[0] == step:
            _, lams, t_ps, states, inputs, ok = self.planned
            close = (np.abs(lams - lam) < 1e-6) & (np.abs(t_ps - t_p) < 1e-6) & ok
            match = np.flatnonzero(close)
            if match.size:
                return states[match[0]], inputs[match[0]]
        return self.shifted_plan()

    def remember(
        self, step: int, lam: np.ndarray, t_p: np.ndarray, inputs: np.ndarray, ok: np.ndarray
    ) -> None:
        """Keep this step's solutions (and the previous step's) as warm starts."""
        if not ok.any():
            return
        self._rotate(step)
        entry = {"step": step, "lam": lam[ok], "t_p": t_p[ok], "inputs": inputs[ok]}
        if self.memory is None:
            self.memory = entry
            return
        for key in ("lam", "t_p", "inputs"):
            self.memory[key] = np.concatenate([self.memory[key], entry[key]])

    def _rotate(self, step: int) -> None:
        """Keep only this step's memory and the previous step's."""
        memory, previous = self.memory, self.previous
        if memory is not None and memory["step"] != step:
            previous = memory if memory["step"] == step - 1 else None
            memory = None
        if previous is not None and previous["step"] != step - 1:
            previous = None
        self.memory, self.previous = memory, previous

    def pool(self, step: int, lam: np.ndarray, t_p: np.ndarray, k: int, dt: float, horizon_s: float):
        """``(pool (P, H, 4), options (B, min(k, P)))``: the ``k`` remembered solutions nearest
        to each candidate in (lambda, passing instant), or None if there are none.
        Previous-step solutions are shifted by one step (their passing instant is ``t_p - dt``
        from now)."""
        self._rotate(step)
        keys_lam, keys_tp, pools = [], [], []
        if self.memory is not None:
            keys_lam.append(self.memory["lam"])
            keys_tp.append(self.memory["t_p"])
            pools.append(self.memory["inputs"])
        if self.previous is not None:
            keys_lam.append(self.previous["lam"])
            keys_tp.append(self.previous["t_p"] - dt)
            inputs = self.previous["inputs"]
            pools.append(np.concatenate([inputs[:, 1:], inputs[:, -1:]], axis=1))
        if not pools:
            return None
        pool = pools[0] if len(pools) == 1 else np.concatenate(pools)
        if k >= pool.shape[0]:  # every remembered solution is an option
            return pool, np.tile(np.arange(pool.shape[0], dtype=np.int64), (lam.size, 1))
        pool_lam = np.concatenate(keys_lam)
        pool_tp = np.concatenate(keys_tp)
        distance = np.abs(lam[:, None] - pool_lam[None, :]) + np.abs(t_p[:, None] - pool_tp[None, :]) / max(
            horizon_s, 1e-9
        )
        return pool, np.argpartition(distance, k - 1, axis=1)[:, :k].astype(np.int64)


class StepSolver:
    """What both MPC solvers share: settings, bounds, and ``problems`` warm-start memories.

    Subclasses implement :meth:`solve_many` (B candidates of one problem from one state) and
    :meth:`_solve_problems` (one solve per problem, each from its own state and guess).
    """

    kind = "base"

    def __init__(self, mcfg: MPCConfig, problems: int = 1) -> None:
        self.mcfg = mcfg
        self.horizon = mcfg.horizon_steps
        self.u_hover = hover_input(mcfg.gravity_mps2)
        self.u_low, self._u_high = input_bounds(mcfg)
        self.warm: list[WarmStarts] = [WarmStarts() for _ in range(max(1, int(problems)))]

    # --- problems and their memory ------------------------------------------------------------
    @property
    def problems(self) -> int:
        return len(self.warm)

    @property
    def remembers(self) -> bool:
        """Whether solutions are remembered as warm starts (the iLQR with ``warm_starts > 0``)."""
        return self.kind == "ilqr" and self.mcfg.warm_starts > 0

    def reset_problem(self, slot: int = 0) -> None:
        """Forget problem ``slot``'s plan and memory (a new episode)."""
        self.warm[slot] = WarmStarts()

    def set_plan(self, slot: int, plan: tuple[np.ndarray, np.ndarray] | None) -> None:
        """Start problem ``slot`` from this plan (its memory is cleared)."""
        self.warm[slot] = WarmStarts(plan=plan)

    def plan_of(self, slot: int = 0) -> tuple[np.ndarray, np.ndarray] | None:
        """The plan problem ``slot`` applied last, or None."""
        return self.warm[slot].plan

    def upper_bound(self, thrust_max: float | None = None) -> np.ndarray:
        """Input upper bounds (4,) with this maximum thrust (None: ``thrust_max_mps2``)."""
        return input_bounds(self.mcfg, thrust_max)[1]

    @property
    def u_high(self) -> np.ndarray:
        """Input upper bounds (4,) of the SPEC's model (a problem may be told a lower thrust)."""
        return self._u_high

    def initial_guess(self, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hover in place: every state ``x0``, every input hover."""
        return hover_guess(x0, self.horizon, self.u_hover)

    shift = staticmethod(shift_plan)

    # --- the control step -----------------------------------------------------------------------
    def solve_steps(self, batch: ProblemBatch) -> SolutionBatch:
        """Solve each env's step problem (one call for all; problems on distinct slots).

        Each starts from its own memory: the lowest-objective of its shifted plan (or hover)
        and (iLQR) its ``warm_starts`` nearest remembered solutions; without remembered ones,
        the planning API's solution of the same decision if there is one. Updates each
        problem's plan and memory. A failed solve applies the shifted previous plan's first
        input (hover without one), SPEC section 4.
        """
        mcfg = self.mcfg
        guesses, pools = [], []
        for row in range(batch.size):
            warm = self.warm[int(batch.slots[row])]
            step, lam, t_p = int(batch.steps[row]), batch.lam[row : row + 1], batch.t_p[row : row + 1]
            pool = (
                warm.pool(step, lam, t_p, mcfg.warm_starts, mcfg.dt_s, mcfg.prediction_horizon_s)
                if self.remembers
                else None
            )
            guesses.append(
                warm.shifted_plan()
                if pool is not None
                else warm.planned_guess(step, float(lam[0]), float(t_p[0]))
            )
            pools.append(pool)
        solutions = self._solve_problems(batch, guesses, pools)
        applied = np.empty((batch.size, len(self.u_hover)))
        for row, solution in enumerate(solutions):
            warm = self.warm[int(batch.slots[row])]
            if solution.ok:
                if self.remembers:
                    warm.remember(
                        int(batch.steps[row]),
                        batch.lam[row : row + 1],
                        batch.t_p[row : row + 1],
                        solution.inputs[None],
                        np.array([True]),
                    )
                warm.plan = (solution.states, solution.inputs)
                applied[row] = solution.inputs[0]
            else:
                warm.plan = warm.shifted_plan()
                applied[row] = self.u_hover if warm.plan is None else warm.plan[1][0]
        return SolutionBatch(
            np.stack([s.states for s in solutions]) if solutions else np.empty((0, self.horizon + 1, 10)),
            np.stack([s.inputs for s in solutions]) if solutions else np.empty((0, self.horizon, 4)),
            np.array([s.ok for s in solutions], dtype=bool),
            tuple(s.status for s in solutions),
            np.array([s.solve_time_s for s in solutions], dtype=np.float64),
            np.array([s.iterations for s in solutions], dtype=np.int64),
            applied,
        )

    def plan_candidates(
        self,
        slot: int,
        step: int,
        x0: np.ndarray,
        terms: Any,
        target: np.ndarray,
        lam: np.ndarray,
        t_p: np.ndarray,
        extra_acceleration: np.ndarray | None = None,
        thrust_max: float | None = None,
    ) -> list[MPCSolution]:
        """The planning API: B candidate decisions of problem ``slot`` at ``step`` from ``x0``
        (``terms``: their :class:`~hympc_env.mpc_cost.CostTerms`), solved in order of
        (lambda, t_p) with ``plan_max_iter``; each starts from its chain predecessor, the
        shifted plan and (iLQR) its nearest remembered solutions. The solutions are
        remembered for the step's own solve. ``extra_acceleration`` and ``thrust_max``: the
        model the candidates plan with (:class:`ProblemBatch`; None: the SPEC's)."""
        mcfg = self.mcfg
        warm = self.warm[slot]
        pool = (
            warm.pool(step, lam, t_p, mcfg.warm_starts, mcfg.dt_s, mcfg.prediction_horizon_s)
            if self.remembers
            else None
        )
        solutions = self.solve_many(
            x0,
            terms.reference,
            terms.weight,
            target,
            terms.terminal_weight,
            guess=warm.shifted_plan(),
            order=np.lexsort((t_p, lam)),
            max_iter=mcfg.plan_max_iter,
            extra_acceleration=extra_acceleration,
            thrust_max=thrust_max,
            **({} if pool is None else {"warm_pool": pool, "tol": mcfg.plan_tol}),
        )
        states = np.stack([s.states for s in solutions])
        inputs = np.stack([s.inputs for s in solutions])
        ok = np.array([s.ok for s in solutions], dtype=bool)
        warm.planned = (step, lam.copy(), t_p.copy(), states, inputs, ok)
        if self.remembers:
            warm.remember(step, lam, t_p, inputs, ok)
        return solutions

    # --- for subclasses ---------------------------------------------------------------------------
    def solve_many(self, x0, reference, weight, target, terminal_weight, **kwargs) -> list[Any]:
        raise NotImplementedError

    def _solve_problems(self, batch: ProblemBatch, guesses: list, pools: list) -> list[MPCSolution]:
        raise NotImplementedError
