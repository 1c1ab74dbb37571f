"""Typed configuration of ``hympc-train``: one YAML file, validated on load.

A file has the top-level keys ``seed``, ``level`` (a level of SPEC section 10: its number or
registered id; the ``env`` section then starts from that level's preset), ``env_id`` (another
env with the planning API, :attr:`TrainConfig.env_id`), ``env`` (fields of
:class:`hympc_env.EnvConfig`), ``search``, ``distill``, ``eval``, ``experiments``, ``bench``
and ``run``; every key is optional and defaults to the SPEC's numbers (level 0).
``--set key.sub=value`` overrides (values parsed as YAML) apply after the file. An unknown
key or a value of the wrong type is a :class:`ConfigError` naming the key and the file.
"""

from __future__ import annotations

import dataclasses
import difflib
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Literal

import yaml

from hympc_env.config import EnvConfig, keyword_hints, make_config
from hympc_env.registry import PREDICTORS
from hympc_env.validation import (
    ConfigError,
    check_fields,
    check_type,
    coerce_value,
    describe_type,
    field_error,
    ranged,
)
from hympc_train.registry import POLICIES

PAPER_POLICY_NAMES = POLICIES.names(paper=True)
"""The five policies of the paper (SPEC section 7)."""
TP_GRID_STEP_S = 0.02
"""Default spacing of the t_p candidates 0, step, ..., T_p (s): one control step, 51 candidates."""
InputKind = Literal["relative", "full"]
INPUT_KINDS = typing.get_args(InputKind)
"""Inputs of the distilled networks (:class:`DistillConfig`.inputs)."""


class _Checked:
    """A config section whose fields are checked on construction: types, finite numbers and
    the ranges beside the fields (:func:`hympc_env.validation.ranged`)."""

    def __post_init__(self) -> None:
        check_fields(self, "key")


@dataclass(frozen=True)
class SearchConfig(_Checked):
    """Algorithm 1 (Gaussian policy search at each step) and Algorithm 2's data collection."""

    mu0: float = ranged(0.5, "[0, 1]")
    """Initial mean of the Gaussian over lambda."""
    sigma0: float = ranged(0.3, "> 0")
    """Initial standard deviation over lambda."""
    n_samples: int = ranged(5, ">= 1")
    """N: lambdas drawn per iteration (samples are clipped to [0, 1])."""
    tp_grid_step_s: float = ranged(TP_GRID_STEP_S, "> 0")
    """Spacing of the t_p candidates 0, step, ..., T_p (s)."""
    zeta: float = ranged(3.0, ">= 0")
    """Inverse temperature of the soft-max weights w_i = exp(zeta (R_i - max R))."""
    sigma_min: float = ranged(0.01, ">= 0")
    """Floor of the updated standard deviation."""
    sigma_tol: float = ranged(0.02, ">= 0")
    """Stop iterating when sigma falls below this."""
    max_iters: int = ranged(5, ">= 1")
    """Iteration limit of Algorithm 1 per control step."""
    output: Literal["mean", "sample"] = "mean"
    """Decision lambda* = the final mean, or one sample of the final Gaussian."""
    budget_samples: int = ranged(3000, ">= 1")
    """Samples (control steps) to collect; the dataset ends with exactly this many."""
    predictor_pretrain_s: float = ranged(60.0, ">= 0")
    """Seconds the mlp gate predictor watches the gate swing (random swings of 5 s) before
    any flight; saved in the run folder and loaded by every episode."""
    workers: int = ranged(1, ">= 1")
    """Worker processes (or Ray actors, ``run.backend``) over episodes (results do not depend on it)."""


@dataclass(frozen=True)
class DistillConfig(_Checked):
    """Hyper-parameters of the Algorithm 2 distillation (SPEC section 8)."""

    hidden: int = ranged(256, ">= 1")
    """Units in each hidden layer of both MLPs (paper: 256)."""
    layers: int = ranged(2, ">= 1")
    """Number of hidden ELU layers of both MLPs (paper: 2)."""
    lr: float = ranged(1e-3, "> 0")
    """Adam learning rate."""
    batch_size: int = ranged(256, ">= 1")
    """Mini-batch size (samples)."""
    max_epochs: int = ranged(300, ">= 1")
    """Upper bound on the number of passes over the training split."""
    val_fraction: float = ranged(0.2, "[0, 1)")
    """Fraction of the episodes held out for validation (samples if there is a single episode);
    0 trains on everything and early-stops on the training loss."""
    patience: int = ranged(25, ">= 1")
    """Early stopping: stop after this many epochs in which neither net improved its validation loss."""
    weight_decay: float = ranged(0.0, ">= 0")
    """Adam L2 weight decay."""
    inputs: InputKind = "relative"
    """Network input: ``"relative"`` = ``obs[:, :10]`` (the paper's o_t = x^g - x^q),
    ``"full"`` = all 20 entries."""
    min_delta: float = ranged(0.0, ">= 0")
    """Early stopping: smallest decrease of the validation loss (scaled MSE) that counts as an improvement."""
    tp_head: Literal["regression", "classes"] = "regression"
    """``MLP_rho``'s output: ``"regression"`` (the paper's: one unit, MSE) or ``"classes"``:
    ``tp_bins`` units over the grid ``0, T_p / (tp_bins - 1), ..., T_p``, a cross-entropy loss
    on the grid point nearest the target, and the most likely one flown. The planner's and the
    decider's ``t_p`` is an argmax over that grid, which jumps between distant values where two
    passing times score alike: a regression averages the two, a classifier picks one."""
    tp_bins: int = ranged(51, ">= 2")
    """Grid points of the ``classes`` head (51: the search's grid of 0.02 s over 1 s)."""
    ensemble: int = ranged(1, ">= 1")
    """k: fit k pairs of networks (seeds ``seed``, ``seed + 1``, ...) on the same data; the
    policy flies the mean of their decisions (one pair: the paper's networks)."""
    recipe: str = "paper"
    """How the networks are made (:data:`hympc_train.registry.RECIPES`): ``"paper"`` fits them
    once on the search's data (Algorithm 2); ``"dagger"`` then flies them, labels the states
    they visit with an expert and fits them again, round after round (the ``dagger`` section)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        from hympc_train.registry import RECIPES

        if self.recipe not in RECIPES.names():
            raise field_error(
                "recipe", f"must be one of {', '.join(RECIPES.names())}, got {self.recipe!r}", "key"
            )


ExpertKind = Literal["search", "decider"]


@dataclass(frozen=True)
class DaggerConfig(_Checked):
    """The ``dagger`` recipe (:mod:`hympc_train.recipes.dagger`): round 0 fits the networks on
    the search's data; round k flies them on training episodes of its own seeds (the expert
    flies a share ``beta ** k`` of the steps), labels every visited state with the expert,
    adds the labels to the data and fits the networks again."""

    rounds: int = ranged(3, ">= 0")
    """Rounds after round 0 (0: the paper's networks)."""
    labels_per_round: int = ranged(1000, ">= 1")
    """States labelled by the expert in each round (whole episodes, the last one cut)."""
    beta: float = ranged(0.5, "[0, 1]")
    """Share of the steps of round 1 that the expert flies; round k: ``beta ** k``."""
    expert: ExpertKind = "search"
    """``"search"``: Algorithm 1 with its fitted mean as the label (the label-time budget below);
    ``"decider"``: the privileged decider (lambda 0, the best t_p scored on the gate's true
    future), a teacher that sees what the networks cannot (teacher-student); its round 0 is
    its own flights, not the search's data."""
    expert_n_samples: int = ranged(8, ">= 1")
    """Algorithm 1's lambdas per iteration when labelling (the flight's ``search.n_samples``: 5).
    A label of 8 x 5 samples costs about 0.4 s on one core at level 1; 10 x 8, about 1.4 s."""
    expert_max_iters: int = ranged(5, ">= 1")
    """Algorithm 1's iteration limit when labelling (the flight's ``search.max_iters``: 5)."""
    label_searches: int = ranged(1, ">= 1")
    """m: each label is the mean of m independent searches' fitted means (noise / m)."""
    workers: int = ranged(1, ">= 1")
    """Worker processes over the labelled episodes (results do not depend on it)."""


@dataclass(frozen=True)
class EvalConfig(_Checked):
    """``hympc-train eval``: seeded evaluation episodes."""

    episodes: int = ranged(20, ">= 1")
    """E: episodes per policy."""
    seed: int = ranged(100_000, ">= 0")
    """Seed of the evaluation episodes (kept apart from the search's)."""
    tp_grid_step_s: float = ranged(TP_GRID_STEP_S, "> 0")
    """t_p grid of the grid-search baselines (high-mpc, manual-mpc, privileged, planner, decider)."""
    constant_decision: tuple[float, float] = (0.0, 0.6)
    """``(lambda, t_p in s)`` of the ``constant`` policy."""
    workers: int = ranged(1, ">= 1")
    """Worker processes (or Ray actors, ``run.backend``) over episodes (results do not depend on it)."""
    vector_envs: int = ranged(0, ">= 0")
    """Fly up to this many episodes at once in one native vector env (one batched MPC solve
    per step, each env with its own predictors and policy; the same results as one by one).
    0: one episode per worker (``workers``). Used for ``eval --policy/--agent``; not with
    traces or the Ray backend. docs/PERFORMANCE.md says when it is faster."""

    def __post_init__(self) -> None:
        super().__post_init__()
        lam, t_p = self.constant_decision
        if not (0.0 <= lam <= 1.0 and t_p >= 0.0):
            raise field_error(
                "constant_decision",
                f"must be [lambda in [0, 1], t_p >= 0], got {list(self.constant_decision)}",
                "key",
            )


LEVEL_METHODS = (
    "random",
    "best-constant",
    "standard-mpc",
    "planner",
    "decider",
    "privileged",
    "hympc-gaussian",
    "hympc-nn",
    "ppo",
)
"""Default methods of the ``levels`` experiment: policy names, ``best-constant``, and keys of
``levels_artifacts`` (``ppo``)."""


def _check_methods(cfg: Any, key: str) -> None:
    valid = POLICIES.names(nameable=True)
    bad = [m for m in getattr(cfg, key) if m not in valid]
    if bad or not getattr(cfg, key):
        raise field_error(key, f"has unknown or no method(s) {bad}; valid: {', '.join(valid)}", "key")


@dataclass(frozen=True)
class PoliciesOptions:
    """The ``policies`` experiment's keys (``experiments.policies_*``)."""

    policies_methods: tuple[str, ...] = PAPER_POLICY_NAMES
    """Methods of the ``policies`` table (single gate)."""

    def _check(self) -> None:
        _check_methods(self, "policies_methods")


@dataclass(frozen=True)
class DistanceOptions:
    """The ``distance`` experiment's keys."""

    distance_methods: tuple[str, ...] = ("hympc-nn", "high-mpc")
    """Methods of the initial-distance sweep."""
    distances_m: tuple[float, ...] = ranged((1.0, 2.0, 3.0, 4.0, 5.0, 6.0), "> 0")
    """Initial axial distances from the gate plane (m); the drone starts at the default y, z."""

    def _check(self) -> None:
        _check_methods(self, "distance_methods")


@dataclass(frozen=True)
class ThrustOptions:
    """The ``thrust`` experiment's keys."""

    thrust_methods: tuple[str, ...] = ("hympc-nn",)
    """Methods of the thrust-degradation sweep."""
    thrust_factors: tuple[float, ...] = ranged((0.6, 0.7, 0.8, 0.9, 1.0), "> 0")
    """Simulated maximum-thrust factors k (the MPC still plans with the full thrust)."""

    def _check(self) -> None:
        _check_methods(self, "thrust_methods")


@dataclass(frozen=True)
class MultigateOptions:
    """The ``multigate`` experiment's keys."""

    multigate_methods: tuple[str, ...] = ("hympc-nn",)
    """Methods of the multi-gate flight (the single-gate networks, unchanged)."""
    multigate_gates: int = ranged(3, ">= 2")
    """Gates in the multi-gate flight (pivots ``env.gate_spacing_m`` apart)."""

    def _check(self) -> None:
        _check_methods(self, "multigate_methods")


@dataclass(frozen=True)
class PredictorOptions:
    """The ``predictor`` experiment's keys."""

    predictor_names: tuple[str, ...] = field(default_factory=PREDICTORS.names)
    """Gate predictors whose accuracy is measured (default: every registered one,
    :data:`hympc_env.registry.PREDICTORS`)."""
    predictor_watch_s: tuple[float, ...] = ranged((0.0, 2.0, 5.0, 10.0, 20.0, 40.0, 60.0, 120.0), ">= 0")
    """Seconds of watching the gate after which the prediction RMSE is measured (increasing)."""
    predictor_horizons_s: tuple[float, ...] = ranged((0.5, 1.0), "> 0")
    """Look-ahead times of the prediction RMSE (s)."""
    predictor_eval_swings: int = ranged(10, ">= 1")
    """Held-out swings (seeded from ``eval.seed``) the RMSE is measured on."""
    predictor_swing_s: float = ranged(3.0, "> 0")
    """Length of one evaluation swing (s)."""

    def _check(self) -> None:
        bad = [p for p in self.predictor_names if p not in PREDICTORS]
        if bad:
            raise field_error("predictor_names", f"has unknown {bad}; valid: {PREDICTORS.choices()}", "key")
        if not self.predictor_watch_s or list(self.predictor_watch_s) != sorted(self.predictor_watch_s):
            raise field_error(
                "predictor_watch_s", f"must be increasing, got {list(self.predictor_watch_s)}", "key"
            )


@dataclass(frozen=True)
class VideoOptions:
    """``--video``'s key (every flight experiment)."""

    video_fps: int = ranged(25, ">= 1")
    """Frame rate of the ``--video`` GIF (every ``50 / video_fps``-th simulator frame)."""

    def _check(self) -> None:
        return None


@dataclass(frozen=True)
class LevelsOptions:
    """The ``levels`` experiment's keys (``experiments.levels*``)."""

    levels: tuple[str | int, ...] = (
        "SwingingGateAgile-v1",
        "SwingingGateUnknown-v1",
        "SwingingGateCourse-v1",
        "SwingingGateWindy-v1",
    )
    """Levels of the ``levels`` experiment (ids or numbers; ``hympc_env.levels``); tables are in
    level order."""
    levels_methods: tuple[str, ...] = LEVEL_METHODS
    """Methods of the ``levels`` experiment: policy names, ``best-constant``, or keys of
    ``levels_artifacts`` (outside agents such as ``ppo``)."""
    levels_train_episodes: int = ranged(20, ">= 1")
    """Training-seed episodes per constant decision when choosing the best constant."""
    levels_train_seed: int = ranged(200_000, ">= 0")
    """Seed of those training episodes (disjoint from ``eval.seed``'s episodes; checked)."""
    levels_gaussian_episodes: int = ranged(20, ">= 1")
    """Evaluation episodes of ``hympc-gaussian`` per level (Algorithm 1 online is slow)."""
    levels_gaussian_levels: tuple[str | int, ...] | None = None
    """Levels ``hympc-gaussian`` flies on (None: all of ``levels``); the table says where it did not."""
    levels_artifacts: str | None = None
    """YAML file: level id -> method -> trained artefact (``hympc-nn``: policy.pt, ``ppo``: model.zip);
    None: the artefacts shipped in the package (``hympc_env/pretrained/``)."""

    def _check(self) -> None:
        from hympc_env.levels import get_level

        for key in ("levels", "levels_gaussian_levels"):
            for name in getattr(self, key) or ():
                try:
                    get_level(name)
                except ValueError as exc:
                    raise field_error(key, str(exc), "key") from None


EXPERIMENT_OPTIONS = (
    PoliciesOptions,
    DistanceOptions,
    ThrustOptions,
    MultigateOptions,
    PredictorOptions,
    VideoOptions,
    LevelsOptions,
)
"""The ``experiments`` section's parts, one per experiment, in the order of its keys."""


@dataclass(frozen=True)
class ExperimentConfig(_Checked, *reversed(EXPERIMENT_OPTIONS)):
    """``hympc-train eval --experiment NAME``: the paper's experiments (SPEC section 9) and the
    levels (SPEC section 10).

    One part per experiment (:data:`EXPERIMENT_OPTIONS`: its keys, ranges and checks; the
    keys are ``experiments.<experiment>_*``). Every method of an experiment flies the same
    ``eval.episodes`` seeded episodes per cell. "hyMPC" in the sweeps is the distilled network
    (``hympc-nn``); add ``hympc-gaussian`` to a ``*_methods`` list to fly Algorithm 1 online
    as well.
    """

    def __post_init__(self) -> None:
        super().__post_init__()
        for part in EXPERIMENT_OPTIONS:
            part._check(self)


@dataclass(frozen=True)
class BenchConfig(_Checked):
    """``hympc-train bench``: a Stable-Baselines3 agent trained on the env, then evaluated.

    The env is the config's ``env`` section (by default the paper's single gate with the mlp
    predictor, pre-trained by watching the gate as for ``eval``); SB3's defaults apply to
    everything not listed here.
    """

    timesteps: int = ranged(50_000, ">= 1")
    """Environment steps of training (summed over the parallel envs)."""
    n_envs: int = ranged(16, ">= 1")
    """Parallel training envs (summed steps count towards ``timesteps``)."""
    vec_env: Literal["native", "subproc"] = "native"
    """How they run: ``native`` (one native vector env in this process, one batched MPC solve
    per step, a gate predictor shared by the envs) or ``subproc`` (SB3's ``SubprocVecEnv`` of
    single envs, spawned, one process each: what the PPO/SAC rows of docs/BENCHMARK.md used)."""
    learning_rate: float | None = ranged(None, "> 0")
    """Adam learning rate. This field and the six below override the id's shipped
    hyperparameters (``hympc_train/hyperparams/<algo>.yml``, rl-zoo3's format); None takes them
    from there."""
    net_arch: tuple[int, ...] | None = ranged(None, ">= 1")
    """Hidden layers of the actor and critic MLPs (None: the shipped ``policy_kwargs``)."""
    gamma: float | None = ranged(None, "(0, 1]")
    """Discount factor (None: shipped)."""
    ppo_n_steps: int | None = ranged(None, ">= 1")
    """PPO: steps per env per rollout (None: the shipped ``n_steps``)."""
    ppo_batch_size: int | None = ranged(None, ">= 1")
    """PPO: minibatch size (None: the shipped ``batch_size``)."""
    off_policy_learning_starts: int | None = ranged(None, ">= 0")
    """SAC/TD3: random steps before learning starts (None: the shipped ``learning_starts``)."""
    off_policy_buffer_size: int | None = ranged(None, ">= 1")
    """SAC/TD3: replay buffer size (None: the shipped ``buffer_size``)."""
    off_policy_gradient_steps: int | None = ranged(None, ">= 1")
    """SAC/TD3: gradient steps after each step of the vector env, that is per ``n_envs``
    transitions (None: the shipped ``gradient_steps``, SB3's 1 where the file has none)."""
    checkpoint_every: int = ranged(10_000, ">= 0")
    """Save the model every this many steps into ``checkpoints/`` (0: never)."""
    torch_threads: int = ranged(1, ">= 1")
    """Torch threads of the learner process."""
    eval_freq: int = ranged(0, ">= 0")
    """Every this many training steps, fly ``eval_episodes`` episodes of the eval protocol (its
    first seeds) and log them to TensorBoard and ``evaluations.csv``, keeping the best model as
    ``best_model.zip`` (0: only the final evaluation)."""
    eval_episodes: int = ranged(5, ">= 1")
    """Episodes of each evaluation during training."""
    eval_seed: int = ranged(300_000, ">= 0")
    """Seed of those episodes: validation seeds, disjoint from ``eval.seed``'s (checked), so that
    ``best_model.zip`` is not chosen on the seeds it is finally scored on."""

    def __post_init__(self) -> None:
        super().__post_init__()


@dataclass(frozen=True)
class RunConfig(_Checked):
    """Where and how runs are recorded."""

    root: str = "runs"
    """Run folders go to ``<root>/<command>/<timestamp>_<name>_s<seed>/``."""
    name: str = "hympc"
    """Run name in the folder name."""
    progress: bool = True
    """Show rich progress bars."""
    backend: Literal["local", "ray"] = "local"
    """Where episodes fly: ``local`` worker processes, or ``ray`` actors (``pip install
    'hympc[ray]'``); ``*.workers`` sets their number, and results do not depend on either."""
    ray_address: str | None = None
    """Ray cluster of the ``ray`` backend: None = start a local Ray instance, ``"auto"`` = join
    the running cluster, or ``"ray://host:10001"``."""


@dataclass(frozen=True)
class TrainConfig:
    """Everything a ``hympc-train`` run depends on."""

    seed: int = 0
    """One seed for env resets, the search's random numbers and torch."""
    level: str | None = None
    """Registered id of the level flown (``hympc_env.levels``), or None for level 0 (the id
    then follows ``env.n_gates``)."""
    env_overrides: dict[str, Any] = field(default_factory=dict, compare=False)
    """The env fields this run changes on top of the level's preset: the file's ``env``
    section and ``--set env.*`` (checked, coerced; a key set to the preset's own value is no
    change). Saved as the ``env`` section of the run's ``config.yaml``."""
    env: EnvConfig = field(init=False)
    """The full env config, derived: the level's preset (:meth:`hympc_env.levels.Level.config`)
    with :attr:`env_overrides` on top. Change it with :meth:`with_env` (or ``level`` with
    ``dataclasses.replace``); it is never diffed back into overrides. Two configs are equal when
    they fly the same env, whatever the overrides that gave it."""
    env_id: str | None = None
    """Registered id to fly instead (``"module:Id"`` for spawned workers): any env with the
    planning API of ``SwingingGateEnv`` that takes the ``env`` fields as keywords (the tests fly
    a stub, ``tests/stub_env.py``). None: the level's id, or level 0's."""
    search: SearchConfig = field(default_factory=SearchConfig)
    distill: DistillConfig = field(default_factory=DistillConfig)
    dagger: DaggerConfig = field(default_factory=DaggerConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    experiments: ExperimentConfig = field(default_factory=ExperimentConfig)
    bench: BenchConfig = field(default_factory=BenchConfig)
    run: RunConfig = field(default_factory=RunConfig)

    def __post_init__(self) -> None:
        from hympc_env.levels import LEVELS, get_level

        level = LEVELS[0] if self.level is None else get_level(self.level)
        object.__setattr__(self, "env", level.config(**self.env_overrides))

    def with_env(self, **changes: Any) -> TrainConfig:
        """This config with more env overrides (the env is derived again)."""
        return dataclasses.replace(self, env_overrides={**self.env_overrides, **changes})

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (tuples as lists) for YAML: ``level`` and the ``env`` overrides (what the
        run changed on top of the level's preset), then the other sections in full."""
        out = {}
        for f in dataclasses.fields(self):
            if f.name == "env_overrides":
                continue
            value = self.env_overrides if f.name == "env" else getattr(self, f.name)
            out[f.name] = dataclasses.asdict(value) if dataclasses.is_dataclass(value) else value
        return _plain(out)


_SECTIONS = {
    "env": EnvConfig,
    "search": SearchConfig,
    "distill": DistillConfig,
    "dagger": DaggerConfig,
    "eval": EvalConfig,
    "experiments": ExperimentConfig,
    "bench": BenchConfig,
    "run": RunConfig,
}


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _did_you_mean(key: str, valid: list[str]) -> str:
    close = difflib.get_close_matches(key, valid, n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def _build_section(cls: type, values: dict[str, Any], name: str, source: _Sources) -> Any:
    """One section from its values; every error names ``name.key`` and where it was set."""
    hints = keyword_hints() if cls is EnvConfig else typing.get_type_hints(cls)
    hints = {k: v for k, v in hints.items() if typing.get_origin(v) is not ClassVar}
    out = {}
    for key, value in values.items():
        if key not in hints:
            valid = sorted(hints)
            listing = "the fields of hympc_env.EnvConfig" if cls is EnvConfig else ", ".join(valid)
            raise source.error(f"{name}.{key}", f"unknown key{_did_you_mean(key, valid)} (valid: {listing})")
        value = coerce_value(hints[key], value)
        if not check_type(value, hints[key]):
            raise source.error(f"{name}.{key}", f"must be {describe_type(hints[key])}, got {value!r}")
        out[key] = value
    try:
        return make_config(**out) if cls is EnvConfig else cls(**out)
    except ConfigError as exc:
        raise source.error(f"{name}.{exc.key}" if exc.key else name, exc.reason) from None


class _Sources:
    """Where each key of a config came from: ``file:line`` or the ``--set`` that set it."""

    def __init__(self, path: Path | None) -> None:
        self.path = path
        self.lines: dict[str, int] = {}
        self.sets: dict[str, str] = {}

    def read_yaml(self, path: Path) -> dict[str, Any]:
        text = path.read_text()
        try:
            loaded = yaml.safe_load(text) or {}
            self._index(yaml.compose(text), "")
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark is not None else str(path)
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            raise ConfigError(f"{where}: YAML syntax error: {problem}") from None
        if not isinstance(loaded, dict):
            raise ConfigError(f"{path}: the top level must be a mapping of keys (seed, env, search, ...)")
        return loaded

    def _index(self, node: Any, prefix: str) -> None:
        if isinstance(node, yaml.MappingNode):
            for key_node, value_node in node.value:
                path = f"{prefix}{key_node.value}"
                self.lines[path] = key_node.start_mark.line + 1
                self._index(value_node, path + ".")

    def where(self, key: str) -> str:
        """The source of ``key`` (or of the nearest section holding it)."""
        parts = key.split(".")
        for n in range(len(parts), 0, -1):
            prefix = ".".join(parts[:n])
            if prefix in self.sets:
                return self.sets[prefix]
            if prefix in self.lines:
                return f"{self.path}:{self.lines[prefix]}"
        for set_key, text in self.sets.items():  # a section created by a --set
            if set_key.startswith(key + "."):
                return text
        return str(self.path) if self.path is not None else "defaults"

    def error(self, key: str, reason: str) -> ConfigError:
        """``ConfigError("<source>: <key>: <reason>")``."""
        return ConfigError(f"{self.where(key)}: {key}: {reason}", key=key, reason=reason)


def _parse_override(text: str) -> tuple[list[str], Any]:
    if "=" not in text:
        raise ConfigError(f"--set {text!r}: expected key.sub=value")
    key, raw = text.split("=", 1)
    parts = [p for p in key.strip().split(".") if p]
    if not parts:
        raise ConfigError(f"--set {text!r}: empty key")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError as exc:
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"--set {text!r}: the value is not valid YAML ({problem})") from None
    return parts, value


_TOP_LEVEL = ("seed", "level", "env_id", *_SECTIONS)


CONFIG_DIR = Path(__file__).resolve().parent / "configs"
"""The configs shipped in the package (``configs/`` in a checkout links here)."""


def config_names() -> list[str]:
    """The names ``--config`` accepts besides paths: ``paper``, ``smoke``, ``levels/windy``..."""
    names = sorted(str(p.relative_to(CONFIG_DIR).with_suffix("")) for p in CONFIG_DIR.rglob("*.yaml"))
    return names + [f"levels/{name}" for name in sorted(_level_aliases())]


def _level_aliases() -> dict[str, str]:
    from hympc_env.levels import LEVELS

    return {
        lv.env_id.removeprefix("SwingingGate").rsplit("-v", 1)[0].lower(): f"levels/level{lv.number}"
        for lv in LEVELS[1:]
    }


def resolve_config_path(config: str | Path) -> Path:
    """A config file's path: ``config`` itself if it is a file, else the shipped config of that
    name (``paper``, ``levels/level4`` or ``levels/windy``, with or without ``.yaml``)."""
    path = Path(config)
    if path.is_file():
        return path
    name = str(config).removesuffix(".yaml")
    if name.startswith("levels/") and name.removeprefix("levels/") in _level_aliases():
        name = _level_aliases()[name.removeprefix("levels/")]
    shipped = CONFIG_DIR / f"{name}.yaml"
    if shipped.is_file():
        return shipped
    hint = _did_you_mean(name, config_names())
    raise ConfigError(f"config file not found: {config}{hint} (shipped names: {', '.join(config_names())})")


def load_config(
    path: str | Path | None = None,
    overrides: list[str] | None = None,
    options: dict[str, tuple[str, Any]] | None = None,
) -> TrainConfig:
    """Read a YAML file (or the defaults) and apply ``key.sub=value`` overrides.

    ``options`` maps command-line options to the keys they set (``{"eval.episodes": ("--episodes",
    5)}``), applied last and named in errors. Every error is a one-line :class:`ConfigError`
    naming the key, where it was set (``file:line``, the ``--set`` or the option) and what is
    allowed.
    """
    data: dict[str, Any] = {}
    source = _Sources(None if path is None else Path(path))
    if path is not None:
        path = resolve_config_path(path)
        source.path = path
        data = source.read_yaml(path)
    settings = [(text, *_parse_override(text)) for text in overrides or []]
    for key, (label, value) in (options or {}).items():
        settings.append((f"{label} {value}", key.split("."), value))
    for text, parts, value in settings:
        node = data
        for i, part in enumerate(parts[:-1]):
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(f"{text}: {'.'.join(parts[: i + 1])!r} is not a section")
        node[parts[-1]] = value
        source.sets[".".join(parts)] = text if text.startswith("--") else f"--set {text}"
    for key in data:
        if key not in _TOP_LEVEL:
            hint = _did_you_mean(str(key), list(_TOP_LEVEL))
            raise source.error(str(key), f"unknown top-level key{hint} (valid: {', '.join(_TOP_LEVEL)})")
    env_id = data.get("env_id")
    if env_id is not None and not isinstance(env_id, str):
        raise source.error("env_id", f"must be a registered env id (a string), got {env_id!r}")
    seed = data.get("seed", 0)
    if not check_type(seed, int) or seed < 0:
        raise source.error("seed", f"must be an integer >= 0, got {seed!r}")
    level = data.get("level")
    if level is not None:
        from hympc_env.levels import get_level

        try:
            level = get_level(level)
        except ValueError as exc:
            raise source.error("level", str(exc)) from None
    sections = {}
    overrides: dict[str, Any] = {}
    for name, cls in _SECTIONS.items():
        values = data.get(name) or {}
        if not isinstance(values, dict):
            raise source.error(name, f"must be a mapping of keys, got {values!r}")
        if name == "env":  # checked on top of the level's preset; the run keeps what it changes
            preset = level.config() if level else EnvConfig()
            env = _build_section(cls, {**(level.env_kwargs if level else {}), **values}, name, source)
            # as checked and coerced; a key set to the preset's own value changes nothing (the
            # full env sections of run folders saved before issue 25 load as their changes)
            overrides = {k: getattr(env, k) for k in values if getattr(env, k) != getattr(preset, k)}
            continue
        sections[name] = _build_section(cls, values, name, source)
    level_id = None if level is None or level.number == 0 else level.env_id
    return TrainConfig(seed=seed, level=level_id, env_id=env_id, env_overrides=overrides, **sections)


def save_config(cfg: TrainConfig, path: str | Path) -> None:
    """Write the resolved config as YAML (loadable by :func:`load_config`)."""
    Path(path).write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
