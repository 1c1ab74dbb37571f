"""High-level policies that choose ``(lambda, t_p)`` for the env (SPEC section 7).

| name | lambda | t_p | predictor |
| --- | --- | --- | --- |
| ``hympc-gaussian`` | Algorithm 1 online | Algorithm 1 | mlp |
| ``hympc-nn`` | ``MLP_theta(o_t)`` | ``MLP_rho(o_t)`` | mlp |
| ``high-mpc`` | 0 | best on the grid | oracle |
| ``manual-mpc`` | ``||p^q_t - p^g_t|| / ||p^q_0 - p^g_0||`` clipped to [0, 1] | best on the grid | mlp |
| ``standard-mpc`` | - (the env's ``cost_mode="standard"`` ignores the action) | - | mlp |
| ``privileged`` | 0 | best on the grid | oracle; the MPC told wind and thrust factor (SPEC sec. 10) |
| ``planner`` | 0 | best on the grid, scored on the env's own prediction | the env's |
| ``decider`` | 0 | best on the grid, scored on the gate's true future (SPEC sec. 11) | the env's |
| ``random`` | uniform in [0, 1] at every step | uniform in [0, T_p] | the env's |
| ``constant`` | a fixed ``lambda`` | a fixed ``t_p`` | the env's |
| ``agent`` | an outside agent's ``predict(obs) -> action`` (:mod:`hympc_train.agents`) | same | the env's |

A policy is built from a picklable :class:`PolicySpec` (so worker processes can rebuild it),
says which env settings it needs (:attr:`Policy.env_overrides`), is reset with the episode's
seed, and returns a decision for the current state of the unwrapped env.
:data:`hympc_train.registry.POLICIES` maps every name to its class and says what it needs
(a checkpoint, an agent); :func:`make_policy` checks that and builds it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hympc_train.config import TP_GRID_STEP_S, SearchConfig
from hympc_train.gaussian_search import gaussian_search
from hympc_train.registry import POLICIES, missing_requirement


@dataclass(frozen=True)
class PolicySpec:
    """What it takes to rebuild a policy anywhere: its name and plain arguments."""

    name: str
    search: SearchConfig = field(default_factory=SearchConfig)
    checkpoint: str | None = None
    tp_grid_step_s: float = TP_GRID_STEP_S
    agent: str | None = None
    """Agent spec of the ``agent`` policy: ``model.zip``, ``module:callable`` or ``file.py:callable``."""
    constant: tuple[float, float] | None = None
    """``(lambda, t_p in s)`` of the ``constant`` policy."""
    expert: str | None = None
    """The ``dagger-mix`` policy's expert: ``"search"`` (Algorithm 1 with ``search``) or ``"decider"``."""
    beta: float = 1.0
    """The ``dagger-mix`` policy's share of steps flown by its expert."""
    label_searches: int = 1
    """The ``dagger-mix`` policy's searches per label (their fitted means averaged)."""

    def provided(self) -> set[str]:
        """What this spec gives a policy that needs something (``registry.PolicyEntry.needs``)."""
        given = {"checkpoint": self.checkpoint, "agent": self.agent, "constant": self.constant}
        return {k for k, v in given.items() if v is not None}


class Policy:
    """Base class: ``decide(core, obs) -> (lambda, t_p, info)``."""

    name = "policy"
    env_overrides: dict[str, Any] = {}

    @classmethod
    def from_spec(cls, spec: PolicySpec) -> Policy:
        """Build the policy from its picklable spec."""
        return cls()

    def reset(self, core, seed: int) -> None:
        """Called after ``env.reset(seed=seed)``."""

    def decide(self, core, obs: np.ndarray) -> tuple[float, float, dict[str, float]]:
        raise NotImplementedError


class GaussianSearchPolicy(Policy):
    """hyMPC-Gaussian: Algorithm 1 at every control step (its random numbers from the seed)."""

    name = "hympc-gaussian"
    env_overrides = {"predictor": "mlp"}

    def __init__(self, search: SearchConfig) -> None:
        self.search = search
        self.rng = np.random.default_rng(0)

    @classmethod
    def from_spec(cls, spec: PolicySpec) -> Policy:
        return cls(spec.search)

    def reset(self, core, seed: int) -> None:
        self.rng = np.random.default_rng([seed, 0xA1])

    def decide(self, core, obs):
        d = gaussian_search(core, self.search, self.rng)
        return d.lam, d.t_p, {"mu": d.mu, "sigma": d.sigma, "iterations": d.iterations, "reward": d.reward}


class NetworkPolicy(Policy):
    """hyMPC-NN: the distilled networks ``MLP_theta`` and ``MLP_rho``."""

    name = "hympc-nn"
    env_overrides = {"predictor": "mlp"}

    def __init__(self, checkpoint: str) -> None:
        from hympc_train.nn_policy import load

        self.net = load(checkpoint)

    @classmethod
    def from_spec(cls, spec: PolicySpec) -> Policy:
        policy = cls(spec.checkpoint)
        policy.name = spec.name  # hympc-nn, or a distilled method of the board (hympc-ens, ...)
        return policy

    def decide(self, core, obs):
        lam, t_p = self.net.predict(obs)
        return float(lam), float(t_p), {}


def best_passing_time(
    core, lam: float, grid_step_s: float, score_on: np.ndarray | None = None
) -> tuple[float, float]:
    """The grid ``t_p`` with the highest ``R(Gamma)`` for ``lam``, and that reward, scored on
    the env's gate prediction or on ``score_on`` (:meth:`SwingingGateEnv.plan`)."""
    plan = core.plan(lam, core.passing_time_grid(grid_step_s), score_on=score_on)
    best = plan.best()
    return float(plan.passing_times_s[best]), float(plan.reward[best])


class HighMPCPolicy(Policy):
    """high-MPC baseline: pure passing (lambda = 0), t_p searched with known gate dynamics."""

    name = "high-mpc"
    env_overrides = {"predictor": "oracle"}

    def __init__(self, grid_step_s: float) -> None:
        self.grid_step_s = grid_step_s

    @classmethod
    def from_spec(cls, spec: PolicySpec) -> Policy:
        return cls(spec.tp_grid_step_s)

    def decide(self, core, obs):
        t_p, reward = best_passing_time(core, 0.0, self.grid_step_s)
        return 0.0, t_p, {"reward": reward}


class PlannerPolicy(HighMPCPolicy):
    """The unprivileged online planner (SPEC section 11): high-MPC's decision (lambda = 0, the
    best t_p on the grid by R(Gamma)) made with the env's own predictor, noise and model,
    candidates scored on the env's own gate prediction. The strongest simple baseline in the
    env's action space: what plain planning gets without learning anything."""

    name = "planner"
    env_overrides: dict[str, Any] = {}


class DeciderPolicy(PlannerPolicy):
    """The privileged decider (SPEC section 11): the planner's candidates, planned by the env's
    own MPC with its own predictor, scored against the *true* future of the gate
    (:meth:`SwingingGateEnv.true_gate_future`). Only the decision layer is told the truth, so
    its success is the ceiling of an agent that chooses ``(lambda, t_p)``."""

    name = "decider"

    def decide(self, core, obs):
        t_p, reward = best_passing_time(core, 0.0, self.grid_step_s, score_on=core.true_gate_future())
        return 0.0, t_p, {"reward": reward}


class ManualMPCPolicy(Policy):
    """manual-MPC (paper eq. 21): lambda = current / initial drone-gate distance."""

    name = "manual-mpc"
    env_overrides = {"predictor": "mlp"}

    def __init__(self, grid_step_s: float) -> None:
        self.grid_step_s = grid_step_s
        self.initial_distance: float | None = None

    @classmethod
    def from_spec(cls, spec: PolicySpec) -> Policy:
        return cls(spec.tp_grid_step_s)

    def reset(self, core, seed: int) -> None:
        self.initial_distance = None

    def decide(self, core, obs):
        distance = float(np.linalg.norm(obs[:3]))
        if self.initial_distance is None or core.steps == 0:
            self.initial_distance = max(distance, 1e-6)
        lam = float(np.clip(distance / self.initial_distance, 0.0, 1.0))
        t_p, reward = best_passing_time(core, lam, self.grid_step_s)
        return lam, t_p, {"reward": reward}


class StandardMPCPolicy(Policy):
    """Standard MPC: tracks the predicted gate at every step (env ``cost_mode='standard'``)."""

    name = "standard-mpc"
    env_overrides = {"predictor": "mlp", "cost_mode": "standard"}

    def decide(self, core, obs):
        return 0.0, 0.0, {}


class PrivilegedPolicy(HighMPCPolicy):
    """The privileged reference of a level (SPEC section 10): high-MPC (lambda = 0, best t_p
    by R(Gamma)) told everything the level hides: the oracle gate model and true gate state,
    the current wind as a constant acceleration in the MPC's model, the thrust factor."""

    name = "privileged"
    env_overrides = {"predictor": "oracle", "privileged": True}


class RandomPolicy(Policy):
    """Uniform random actions in [-1, 1]^2 at every step (seeded by the episode)."""

    name = "random"

    def __init__(self) -> None:
        self.rng = np.random.default_rng(0)

    def reset(self, core, seed: int) -> None:
        self.rng = np.random.default_rng([seed, 0x5EED])

    def decide(self, core, obs):
        lam, t_p = core.action_to_decision(self.rng.uniform(-1.0, 1.0, size=2))
        return lam, t_p, {}


class ConstantPolicy(Policy):
    """The same ``(lambda, t_p)`` at every step."""

    name = "constant"

    def __init__(self, lam: float, passing_time_s: float) -> None:
        if not (0.0 <= lam <= 1.0 and passing_time_s >= 0.0):
            raise ValueError(
                f"constant decision needs lambda in [0, 1] and t_p >= 0, got {lam}, {passing_time_s}"
            )
        self.decision = (float(lam), float(passing_time_s))

    @classmethod
    def from_spec(cls, spec: PolicySpec) -> Policy:
        return cls(*spec.constant)

    def decide(self, core, obs):
        return self.decision[0], self.decision[1], {}


class AgentPolicy(Policy):
    """An outside agent (SB3 model or entry point) acting on the env's observation and action."""

    env_overrides: dict[str, Any] = {}

    def __init__(self, agent: str) -> None:
        from hympc_train.agents import agent_label, load_agent

        self.spec = agent
        self.agent = load_agent(agent)
        self.name = agent_label(agent)

    @classmethod
    def from_spec(cls, spec: PolicySpec) -> Policy:
        return cls(spec.agent)

    def decide(self, core, obs):
        from hympc_train.agents import checked_action

        action = np.clip(checked_action(self.agent.predict(obs), self.spec), -1.0, 1.0)
        lam, t_p = core.action_to_decision(action)
        return float(lam), float(t_p), {}


def make_policy(spec: PolicySpec) -> Policy:
    """Build the policy named in ``spec`` (``ValueError`` naming what is unknown or missing)."""
    entry = POLICIES.get(spec.name)
    problem = missing_requirement(spec.name, spec.provided())
    if problem is not None:
        raise ValueError(problem)
    return entry.load().from_spec(spec)


def policy_env_overrides(name: str) -> dict[str, Any]:
    """Env settings the named policy needs (without building it)."""
    return dict(POLICIES.get(name).load().env_overrides)
