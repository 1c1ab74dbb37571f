"""Registries: name -> record of every policy, SB3 algorithm and experiment.

The CLI's choices and help, the config's validation and the dispatch in
:mod:`hympc_train.policies`, :mod:`hympc_train.bench` and :mod:`hympc_train.experiments`
read these tables and nothing else. An entry names its implementation as ``"module:attr"``
(imported when first used, so this module and a config import neither torch nor the trainer)
or as the object itself. The generic :class:`~hympc_env.registry.Registry` is the env's
(gate predictors and MPC solvers, :mod:`hympc_env.registry`).

Adding one is one entry here, or one call from any file of your own (then it exists in the
processes that import that file; the local worker pool spawns fresh processes, so fly such a
policy with one worker or import your file from a module the workers import):

    from hympc_train.policies import Policy
    from hympc_train.registry import POLICIES, PolicyEntry

    class AlwaysPass(Policy):
        name = "always-pass"
        def decide(self, core, obs):
            return 0.0, 0.5, {}

    POLICIES.add(PolicyEntry("always-pass", "lambda 0, t_p 0.5 s", AlwaysPass))

``tests/test_registry.py`` does exactly this and flies the new policy through ``hympc-train eval``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hympc_env.registry import Registry, resolve


@dataclass(frozen=True)
class PolicyEntry:
    """A high-level policy (:class:`hympc_train.policies.Policy` subclass)."""

    name: str
    summary: str
    target: Any
    """The class, or ``"module:Class"``."""
    needs: str | None = None
    """What it cannot be built without: ``"checkpoint"`` (``--checkpoint``), ``"agent"``
    (``--agent``) or ``"constant"`` (``eval.constant_decision``, always set)."""
    paper: bool = False
    """One of the paper's five policies (SPEC section 7; the ``policies`` table)."""
    nameable: bool = True
    """A config or ``--policy`` may name it (the ``agent`` policy is made by ``--agent``)."""

    def load(self) -> type:
        return resolve(self.target)


@dataclass(frozen=True)
class AlgoEntry:
    """A Stable-Baselines3 algorithm that ``hympc-train bench`` can train."""

    name: str
    summary: str
    target: str
    """``"stable_baselines3:PPO"``-style class path."""
    on_policy: bool
    """On-policy (rollouts of ``bench.ppo_n_steps``) or off-policy (replay buffer) settings."""

    def load(self) -> type:
        return resolve(self.target)


@dataclass(frozen=True)
class ExperimentEntry:
    """An experiment of ``hympc-train eval --experiment NAME`` (:mod:`hympc_train.experiments`).

    A flight experiment is ``target="hympc_train.experiments:flight"`` with ``cells`` and
    ``report``: the pipeline flies the cells, logs and resumes their episodes, and the report
    makes the experiment's own rows, tables and plots. Any other runner does its own work."""

    name: str
    summary: str
    target: Any
    """Runner ``f(request: ExperimentRequest) -> (rows, files)``, or ``"module:function"``."""
    methods_key: str | None = None
    """The ``experiments`` config field listing its methods (None: it flies no policy)."""
    cells: Any = None
    """Flight experiments: ``f(experiments_config, methods) -> list[Cell]``, or
    ``"module:function"``."""
    report: Any = None
    """Flight experiments: ``f(flights: Flights) -> (rows, files)``: its rows, tables and plots
    (None: :func:`hympc_train.experiments.standard_report`)."""
    check: Any = None
    """``f(cfg, methods) -> None`` raising on inputs it cannot fly, before any run folder
    (None: every method must be a policy, hympc-nn with a checkpoint)."""
    checkpoint: bool = True
    """``--checkpoint`` (or the shipped networks) is what hympc-nn flies with."""
    flies: bool = True
    """It flies episodes (``eval.episodes`` per cell); False for the predictor experiment."""
    log: str = "episodes"
    """Its log ``<name>_<log>.jsonl``, which ``eval --resume RUN_DIR`` continues from."""
    options: Any = None
    """Its part of the ``experiments`` config section (a dataclass of
    :data:`hympc_train.config.EXPERIMENT_OPTIONS`, or ``"module:Class"``): its keys, ranges and
    checks; None: it has no options of its own."""
    resume_keys: tuple[str, ...] = ()
    """Config keys (prefixes) a ``--resume`` may ``--set`` besides ``eval.workers``, ``run.*``
    and its methods (they change what is added, not what is flown)."""

    def load(self) -> Any:
        return resolve(self.target)

    @property
    def log_name(self) -> str:
        return f"{self.name}_{self.log}.jsonl"


_P = "hympc_train.policies:"
POLICIES: Registry[PolicyEntry] = Registry(
    "policy",
    (
        PolicyEntry(
            "hympc-gaussian", "Algorithm 1 online at every step", _P + "GaussianSearchPolicy", paper=True
        ),
        PolicyEntry(
            "hympc-nn", "the distilled networks MLP_theta, MLP_rho", _P + "NetworkPolicy", "checkpoint", True
        ),
        PolicyEntry("high-mpc", "lambda 0, best t_p, oracle gate model", _P + "HighMPCPolicy", paper=True),
        PolicyEntry(
            "manual-mpc", "lambda by distance (paper eq. 21), best t_p", _P + "ManualMPCPolicy", paper=True
        ),
        PolicyEntry(
            "standard-mpc", "track the predicted gate, no decision", _P + "StandardMPCPolicy", paper=True
        ),
        PolicyEntry(
            "privileged", "high-mpc told the gate, wind and thrust (SPEC 10)", _P + "PrivilegedPolicy"
        ),
        PolicyEntry("planner", "lambda 0, best t_p on the env's own prediction", _P + "PlannerPolicy"),
        PolicyEntry(
            "decider",
            "the planner's candidates scored on the true gate future (SPEC 11)",
            _P + "DeciderPolicy",
        ),
        PolicyEntry("random", "a uniform random action at every step", _P + "RandomPolicy"),
        PolicyEntry("constant", "eval.constant_decision at every step", _P + "ConstantPolicy", "constant"),
        PolicyEntry("agent", "an outside agent (--agent)", _P + "AgentPolicy", "agent", nameable=False),
        *(
            PolicyEntry(name, summary, _P + "NetworkPolicy", "checkpoint")
            for name, summary in (
                ("hympc-ens", "hympc-nn's networks on the full observation, the mean of 5"),
                ("hympc-ts", "observation-only networks taught by the privileged decider"),
            )
        ),
        PolicyEntry(
            "dagger-mix",
            "the dagger recipe's flights: networks or expert, labelled by the expert",
            "hympc_train.recipes.dagger_policy:DaggerMixPolicy",
            nameable=False,
        ),
    ),
)
"""Every policy. ``POLICIES.names(nameable=True)`` are the ones a config or ``--policy`` may name."""


@dataclass(frozen=True)
class RecipeEntry:
    """A distillation recipe (``distill.recipe``): ``run(cfg, data, run_dir, progress)`` makes
    the networks of ``run_dir`` from a search's ``data`` and returns the run's summary."""

    name: str
    summary: str
    target: Any
    """The function, or ``"module:function"``."""

    def load(self) -> Any:
        return resolve(self.target)


RECIPES: Registry[RecipeEntry] = Registry(
    "distillation recipe",
    (
        RecipeEntry(
            "paper",
            "Algorithm 2: fit the networks once on the search's data",
            "hympc_train.recipes.paper:run",
        ),
        RecipeEntry(
            "dagger",
            "round k flies the networks, the expert labels their states, fit again (DAgger)",
            "hympc_train.recipes.dagger:run",
        ),
    ),
)
"""The distillation recipes of ``hympc-train distill`` (one module each, :mod:`hympc_train.recipes`)."""


@dataclass(frozen=True)
class DistilledEntry:
    """A distilled method of the leaderboard: ``hympc-train distill`` of a hyMPC run's search
    with ``overrides`` (``--set`` items) on top of the level's config, flown as its own policy
    (the networks of its ``policy.pt``, like ``hympc-nn``'s)."""

    name: str
    summary: str
    overrides: tuple[str, ...]
    privileged: bool = False
    """Its expert saw what a controller is not told (the board says so beside its row)."""


DISTILLED: Registry[DistilledEntry] = Registry(
    "distilled method",
    (
        DistilledEntry(
            "hympc-ens",
            "the paper's fit on the full observation, the mean of 5 networks",
            ("distill.inputs=full", "distill.ensemble=5"),
        ),
        DistilledEntry(
            "hympc-ts",
            "taught by the privileged decider: its labels on its own and on the student's states",
            (
                "distill.inputs=full",
                "distill.ensemble=5",
                "distill.recipe=dagger",
                "dagger.expert=decider",
                "dagger.rounds=1",
                "dagger.labels_per_round=1000",
            ),
            privileged=True,
        ),
    ),
)
"""The leaderboard's distilled methods beside ``hympc-nn`` (``Plan.distilled``; docs/BENCHMARK.md's
ablation chose them). Each is also a policy that flies a ``policy.pt`` (:data:`POLICIES`)."""

ALGOS: Registry[AlgoEntry] = Registry(
    "SB3 algorithm",
    (
        AlgoEntry("ppo", "PPO (on-policy)", "stable_baselines3:PPO", on_policy=True),
        AlgoEntry("sac", "SAC (off-policy)", "stable_baselines3:SAC", on_policy=False),
        AlgoEntry("td3", "TD3 (off-policy)", "stable_baselines3:TD3", on_policy=False),
    ),
)
"""The SB3 algorithms of ``hympc-train bench --agent NAME``."""

_F = "hympc_train.experiments:flight"
_C = "hympc_train.config:"
_X = "hympc_train.paper_experiments:"
EXPERIMENTS: Registry[ExperimentEntry] = Registry(
    "experiment",
    (
        ExperimentEntry(
            "policies",
            "every policy on one gate (the paper's table)",
            _F,
            "policies_methods",
            _X + "policies_cells",
            _X + "policies_report",
            options=_C + "PoliciesOptions",
        ),
        ExperimentEntry(
            "distance",
            "initial distances 1-6 m",
            _F,
            "distance_methods",
            _X + "distance_cells",
            _X + "distance_report",
            options=_C + "DistanceOptions",
        ),
        ExperimentEntry(
            "thrust",
            "maximum thrust scaled by 0.6-1.0",
            _F,
            "thrust_methods",
            _X + "thrust_cells",
            _X + "thrust_report",
            options=_C + "ThrustOptions",
        ),
        ExperimentEntry(
            "multigate",
            "three gates in a row",
            _F,
            "multigate_methods",
            _X + "multigate_cells",
            _X + "multigate_report",
            options=_C + "MultigateOptions",
        ),
        ExperimentEntry(
            "predictor",
            "gate-prediction RMSE of the predictors",
            _X + "predictor",
            flies=False,
            log="curves",
            options=_C + "PredictorOptions",
        ),
        ExperimentEntry(
            "levels",
            "every level x method, 95 % intervals (SPEC 10)",
            "hympc_train.levels_experiment:run_levels_experiment",
            "levels_methods",
            check="hympc_train.levels_experiment:check_inputs",
            checkpoint=False,
            options=_C + "LevelsOptions",
            resume_keys=("experiments.levels",),
        ),
    ),
)
"""The experiments of ``hympc-train eval --experiment NAME``."""


def missing_requirement(policy: str, provided: set[str]) -> str | None:
    """Why ``policy`` cannot fly with what is ``provided`` (``{"checkpoint", "agent", ...}``),
    or None. The one place that knows e.g. that hympc-nn needs a checkpoint."""
    from hympc_env.pretrained import available, policy_kind

    entry = POLICIES.get(policy)
    if entry.needs is None or entry.needs in provided:
        return None
    how = {
        "checkpoint": "--checkpoint PATH/policy.pt (from hympc-train distill; shipped for: "
        + (", ".join(available(policy_kind(policy))) or "none")
        + ")",
        "agent": "--agent model.zip|module:callable",
        "constant": "eval.constant_decision",
    }.get(entry.needs, entry.needs)
    return f"policy {policy!r} needs {how}"


__all__ = [
    "ALGOS",
    "EXPERIMENTS",
    "POLICIES",
    "RECIPES",
    "DISTILLED",
    "AlgoEntry",
    "DistilledEntry",
    "ExperimentEntry",
    "PolicyEntry",
    "RecipeEntry",
    "Registry",
    "missing_requirement",
    "resolve",
]
