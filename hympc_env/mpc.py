"""The CasADi MPC of SPEC section 4: one compiled NLP whose parameters carry every decision.

Multiple shooting over ``H`` steps of ``d`` with the RK4 model of :mod:`hympc_env.quadrotor`,
decision variables ordered by stage ``[x_0, u_0, x_1, u_1, ..., x_H]`` (what fatrop's
structure detection needs), the initial state as an equality constraint, and box bounds on
the inputs. The objective is the diagonal quadratic of :mod:`hympc_env.mpc_cost`:

    J = s * ( sum_{k<H} (u_k - u_hover)^T Q_u (u_k - u_hover)
            + sum_{k=1..H} (x_k - r_k)^T diag(W_k) (x_k - r_k)
            + (x_H - x_target)^T diag(w_H) (x_H - x_target) )

with the scale ``s = mpc_objective_scale``. Parameters: ``x0`` (10), ``r`` (H x 10),
``W`` (H x 10), ``x_target`` (10), ``w_H`` (10) and a known extra acceleration ``a`` (3,
m/s^2, zero unless a privileged policy is told the wind: the problem's model). One
solver is built per env and reused for every policy, every candidate and every step.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from hympc_env.config import EnvConfig
from hympc_env.mpc_problem import NON_FINITE, MPCConfig, MPCSolution, ProblemBatch, StepSolver, finite_rows
from hympc_env.quadrotor import INPUT_DIM, STATE_DIM, casadi_dynamics


class MPCSolver(StepSolver):
    """The SPEC's MPC with a choice of CasADi back-end (``'fatrop'`` or ``'ipopt'``).

    ``problems`` independent problems (a vector env's envs) share the one compiled NLP and are
    solved one after another; each keeps its own warm starts (:class:`~hympc_env.mpc_problem.StepSolver`).
    """

    def __init__(
        self,
        cfg: EnvConfig | MPCConfig,
        solver: str | None = None,
        problems: int = 1,
        **solver_options: float,
    ) -> None:
        mcfg = MPCConfig.from_env(cfg)
        super().__init__(mcfg, problems)
        self.kind = solver or mcfg.solver
        nx, nu, horizon = STATE_DIM, INPUT_DIM, self.horizon
        _, step = casadi_dynamics(mcfg.gravity_mps2, mcfg.dt_s, substeps=1, with_accel=True)

        xs = [ca.MX.sym(f"x{k}", nx) for k in range(horizon + 1)]
        us = [ca.MX.sym(f"u{k}", nu) for k in range(horizon)]
        p_x0 = ca.MX.sym("x0", nx)
        p_ref = ca.MX.sym("ref", nx, horizon)
        p_w = ca.MX.sym("w", nx, horizon)
        p_target = ca.MX.sym("target", nx)
        p_wt = ca.MX.sym("w_target", nx)
        p_acc = ca.MX.sym("accel", 3)
        q_u = ca.DM(np.asarray(mcfg.q_input))

        objective = 0
        constraints = [xs[0] - p_x0]
        for k in range(horizon):
            du = us[k] - ca.DM(self.u_hover)
            objective += ca.dot(q_u * du, du)
            constraints.append(xs[k + 1] - step(xs[k], us[k], p_acc))
            dx = xs[k + 1] - p_ref[:, k]
            objective += ca.dot(p_w[:, k] * dx, dx)
        dx_t = xs[horizon] - p_target
        objective += ca.dot(p_wt * dx_t, dx_t)
        objective *= mcfg.objective_scale

        variables = []
        for k in range(horizon):
            variables += [xs[k], us[k]]
        variables.append(xs[horizon])
        nlp = {
            "x": ca.vertcat(*variables),
            "p": ca.vertcat(p_x0, ca.vec(p_ref), ca.vec(p_w), p_target, p_wt, p_acc),
            "f": objective,
            "g": ca.vertcat(*constraints),
        }
        self.n_var = nlp["x"].numel()
        self.n_eq = nlp["g"].numel()
        self._solver = ca.nlpsol("hympc_mpc", self.kind, nlp, self._options(solver_options))

        # Variable bounds: inputs boxed, states free.
        lbx = np.full(self.n_var, -np.inf)
        ubx = np.full(self.n_var, np.inf)
        stride = nx + nu
        for k in range(horizon):
            lbx[k * stride + nx : (k + 1) * stride] = self.u_low
            ubx[k * stride + nx : (k + 1) * stride] = self._u_high
        self._lbx, self._ubx = lbx, ubx
        self._zeros_g = np.zeros(self.n_eq)
        self._stride = stride
        self._accel = np.zeros(3)
        self._thrust_bound = float(self._u_high[0])

    def _use_model(self, extra_acceleration: np.ndarray | None, thrust_max: float | None) -> np.ndarray:
        """Put a problem's model into the NLP's parameters and bounds; its input bounds."""
        self._accel = np.zeros(3) if extra_acceleration is None else np.asarray(extra_acceleration, float)
        upper = self.upper_bound(thrust_max)
        if upper[0] != self._thrust_bound:
            self._thrust_bound = float(upper[0])
            for k in range(self.horizon):
                self._ubx[k * self._stride + STATE_DIM] = upper[0]
        return upper

    def _options(self, overrides: dict) -> dict:
        mcfg = self.mcfg
        if self.kind == "fatrop":
            fatrop = {
                "print_level": 0,
                "tol": 1e-6,
                "mu_init": 1e-8,
                "bound_push": 1e-6,
                "bound_frac": 1e-6,
                "max_iter": mcfg.max_iter,
            }
            fatrop.update(overrides)
            return {
                "print_time": False,
                "expand": True,
                "structure_detection": "auto",
                "equality": [True] * (STATE_DIM * (self.horizon + 1)),  # dynamics + x0
                "fatrop": fatrop,
                "debug": False,
            }
        if self.kind == "ipopt":
            ipopt = {
                "print_level": 0,
                "sb": "yes",
                "tol": 1e-6,
                "max_iter": mcfg.max_iter,
            }
            ipopt.update(overrides)
            return {"print_time": False, "expand": True, "ipopt": ipopt}
        raise ValueError(f"unknown MPC solver {self.kind!r}; choose 'fatrop' or 'ipopt'")

    # ------------------------------------------------------------------------------------------
    def pack(self, states: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        """Stage-ordered decision vector from (H+1, 10) states and (H, 4) inputs."""
        z = np.empty(self.n_var)
        nx = STATE_DIM
        for k in range(self.horizon):
            z[k * self._stride : k * self._stride + nx] = states[k]
            z[k * self._stride + nx : (k + 1) * self._stride] = inputs[k]
        z[self.horizon * self._stride :] = states[self.horizon]
        return z

    def unpack(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inverse of :meth:`pack`."""
        nx = STATE_DIM
        body = z[: self.horizon * self._stride].reshape(self.horizon, self._stride)
        states = np.vstack([body[:, :nx], z[self.horizon * self._stride :][None]])
        return states, body[:, nx:].copy()

    def solve_many(
        self,
        x0,
        reference,
        weight,
        target,
        terminal_weight,
        guess=None,
        order=None,
        max_iter=None,
        extra_acceleration=None,
        thrust_max=None,
        **_,
    ):
        """Solve B candidates one after another in ``order``, each
        warm-started from the previous successful solution (the first from ``guess``); results
        in input order. (``max_iter`` and the iLQR's warm-start options are accepted for
        interface parity; the NLP solver keeps its own limit.)"""
        batch = np.shape(reference)[0]
        order = range(batch) if order is None else order
        out: list[MPCSolution | None] = [None] * batch
        for b in order:
            solution = self.solve(
                x0, reference[b], weight[b], target, terminal_weight[b], guess, extra_acceleration, thrust_max
            )
            out[b] = solution
            if solution.ok:
                guess = (solution.states, solution.inputs)
        return out

    def solve(
        self,
        x0: np.ndarray,
        reference: np.ndarray,
        weight: np.ndarray,
        target: np.ndarray,
        terminal_weight: np.ndarray,
        guess: tuple[np.ndarray, np.ndarray] | None = None,
        extra_acceleration: np.ndarray | None = None,
        thrust_max: float | None = None,
    ) -> MPCSolution:
        """Solve from state ``x0`` with per-step ``reference``/``weight`` (H, 10), terminal
        ``target`` and ``terminal_weight`` (10,). ``guess`` warm-starts the primal variables
        (states (H+1, 10), inputs (H, 4)); by default hover in place. ``extra_acceleration``
        (3,) and ``thrust_max``: the model (None: the SPEC's)."""
        x0 = np.asarray(x0, dtype=np.float64)
        upper = self._use_model(extra_acceleration, thrust_max)
        if guess is None:
            guess = self.initial_guess(x0)
        states0, inputs0 = guess
        states0 = np.array(states0, dtype=np.float64, copy=True)
        states0[0] = x0
        z0 = self.pack(states0, np.clip(inputs0, self.u_low, upper))
        params = np.concatenate(
            [
                x0,
                np.asarray(reference, dtype=np.float64).reshape(-1),
                np.asarray(weight, dtype=np.float64).reshape(-1),
                np.asarray(target, dtype=np.float64),
                np.asarray(terminal_weight, dtype=np.float64),
                self._accel,
            ]
        )
        start = time.perf_counter()
        if not finite_rows(1, params, z0)[0]:
            # fatrop does not return on NaN parameters: never call it with them.
            states, inputs = self.unpack(z0)
            return MPCSolution(states, inputs, False, NON_FINITE, 0.0, 0)
        try:
            out = self._solver(
                x0=z0, p=params, lbx=self._lbx, ubx=self._ubx, lbg=self._zeros_g, ubg=self._zeros_g
            )
            stats = self._solver.stats()
            z = np.asarray(out["x"]).reshape(-1)
            ok = bool(stats.get("success", False)) and bool(np.all(np.isfinite(z)))
            status = str(stats.get("return_status", "unknown"))
            iterations = int(stats.get("iter_count", -1))
        except RuntimeError as exc:  # CasADi raises on hard numerical failures
            z, ok, status, iterations = z0, False, f"error: {exc}", -1
        elapsed = time.perf_counter() - start
        states, inputs = self.unpack(z)
        return MPCSolution(states, inputs, ok, status, elapsed, iterations)

    def _solve_problems(self, batch: ProblemBatch, guesses: list, pools: list) -> list[MPCSolution]:
        """One NLP solve per problem, in turn (CasADi has no batched solve)."""
        return [
            self.solve(
                batch.x0[i],
                batch.reference[i],
                batch.weight[i],
                batch.target[i],
                batch.terminal_weight[i],
                guesses[i],
                batch.extra_acceleration[i],
                float(batch.thrust_max[i]),
            )
            for i in range(batch.size)
        ]


__all__ = ["MPCSolution", "MPCSolver"]
