"""The flights of the ``dagger`` recipe: the networks (or, on a share of the steps, the expert)
fly, and the expert labels every state visited.

At every control step the expert decides from the current state (its label); then a coin
(seeded per episode) says whether the expert's decision or the networks' is applied, with
probability ``beta`` the expert's (DAgger's mixture, Ross et al. 2011). The episode's samples
(:func:`hympc_train.rollout.run_episode`) hold the observation and the expert's label, not the
applied decision.

Experts:

- ``"search"``: Algorithm 1 (:func:`hympc_train.gaussian_search.gaussian_search`) with the
  label-time budget of ``spec.search``; the label is its fitted mean and the best ``t_p`` for
  it. With ``label_searches = m > 1``, m independent searches (their own random streams) and
  the label the mean of their fitted means, with the best ``t_p`` for that mean (one more
  planning call): the search's sampling noise divided by m.
- ``"decider"``: the privileged decider (:class:`hympc_train.policies.DeciderPolicy`): lambda 0
  and the grid ``t_p`` whose plan scores best against the gate's true future.
"""

from __future__ import annotations

import numpy as np

from hympc_train.gaussian_search import gaussian_search
from hympc_train.policies import Policy, PolicySpec, best_passing_time

EXPERTS = ("search", "decider")


class DaggerMixPolicy(Policy):
    """Networks and expert mixed with probability ``beta``, labelled by the expert."""

    name = "dagger-mix"
    env_overrides: dict = {}

    def __init__(self, spec: PolicySpec) -> None:
        if spec.expert not in EXPERTS:
            raise ValueError(f"dagger-mix: expert must be one of {EXPERTS}, got {spec.expert!r}")
        from hympc_train.nn_policy import load

        self.spec = spec
        self.student = load(spec.checkpoint) if spec.checkpoint is not None else None
        self._coin = np.random.default_rng(0)
        self._streams: list[np.random.Generator] = []

    @classmethod
    def from_spec(cls, spec: PolicySpec) -> Policy:
        return cls(spec)

    def reset(self, core, seed: int) -> None:
        self._coin = np.random.default_rng([seed, 0xDA])
        self._streams = [np.random.default_rng([seed, 0xA1, j]) for j in range(self.spec.label_searches)]

    def label(self, core) -> tuple[float, float, float]:
        """The expert's ``(lambda, t_p, sigma)`` at the current state (sigma: the searches'
        mean final standard deviation; 0 for the decider)."""
        grid_step = self.spec.search.tp_grid_step_s
        if self.spec.expert == "decider":
            t_p, _ = best_passing_time(core, 0.0, grid_step, score_on=core.true_gate_future())
            return 0.0, t_p, 0.0
        decisions = [gaussian_search(core, self.spec.search, rng) for rng in self._streams]
        if len(decisions) == 1:
            return decisions[0].lam, decisions[0].t_p, decisions[0].sigma
        lam = float(np.mean([d.mu for d in decisions]))
        t_p, _ = best_passing_time(core, lam, grid_step)
        return lam, t_p, float(np.mean([d.sigma for d in decisions]))

    def decide(self, core, obs):
        lam_e, tp_e, sigma = self.label(core)
        expert_flies = self.student is None or self._coin.random() < self.spec.beta
        if expert_flies:
            lam, t_p = lam_e, tp_e
        else:
            lam, t_p = (float(v) for v in self.student.predict(obs))
        return lam, t_p, {"label": (lam_e, tp_e), "label_sigma": sigma, "expert_flew": float(expert_flies)}


__all__ = ["DaggerMixPolicy", "EXPERTS"]
