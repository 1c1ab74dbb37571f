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
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml

from hympc_env.config import ConfigError, EnvConfig, check_type, coerce_value, make_config
from hympc_train.registry import POLICIES

PAPER_POLICY_NAMES = POLICIES.names(paper=True)
"""The five policies of the paper (SPEC section 7)."""
PREDICTOR_NAMES = ("mlp", "oracle", "constant_velocity")
TP_GRID_STEP_S = 0.02
"""Default spacing of the t_p candidates 0, step, ..., T_p (s): one control step, 51 candidates."""
INPUT_KINDS = ("relative", "full")
"""Inputs of the distilled networks (:class:`DistillConfig`.inputs)."""


@dataclass(frozen=True)
class SearchConfig:
    """Algorithm 1 (Gaussian policy search at each step) and Algorithm 2's data collection."""

    mu0: float = 0.5
    """Initial mean of the Gaussian over lambda."""
    sigma0: float = 0.3
    """Initial standard deviation over lambda."""
    n_samples: int = 5
    """N: lambdas drawn per iteration (samples are clipped to [0, 1])."""
    tp_grid_step_s: float = TP_GRID_STEP_S
    """Spacing of the t_p candidates 0, step, ..., T_p (s)."""
    zeta: float = 3.0
    """Inverse temperature of the soft-max weights w_i = exp(zeta (R_i - max R))."""
    sigma_min: float = 0.01
    """Floor of the updated standard deviation."""
    sigma_tol: float = 0.02
    """Stop iterating when sigma falls below this."""
    max_iters: int = 5
    """Iteration limit of Algorithm 1 per control step."""
    output: Literal["mean", "sample"] = "mean"
    """Decision lambda* = the final mean, or one sample of the final Gaussian."""
    budget_samples: int = 3000
    """Samples (control steps) to collect; the dataset ends with exactly this many."""
    predictor_pretrain_s: float = 60.0
    """Seconds the mlp gate predictor watches the gate swing (random swings of 5 s) before
    any flight; saved in the run folder and loaded by every episode."""
    workers: int = 1
    """Worker processes (or Ray actors, ``run.backend``) over episodes (results do not depend on it)."""


@dataclass(frozen=True)
class DistillConfig:
    """Hyper-parameters of the Algorithm 2 distillation (SPEC section 8)."""

    hidden: int = 256
    """Units in each hidden layer of both MLPs (paper: 256)."""
    layers: int = 2
    """Number of hidden ELU layers of both MLPs (paper: 2)."""
    lr: float = 1e-3
    """Adam learning rate."""
    batch_size: int = 256
    """Mini-batch size (samples)."""
    max_epochs: int = 300
    """Upper bound on the number of passes over the training split."""
    val_fraction: float = 0.2
    """Fraction of the episodes held out for validation (samples if there is a single episode);
    0 trains on everything and early-stops on the training loss."""
    patience: int = 25
    """Early stopping: stop after this many epochs in which neither net improved its validation loss."""
    weight_decay: float = 0.0
    """Adam L2 weight decay."""
    inputs: str = "relative"
    """Network input: ``"relative"`` = ``obs[:, :10]`` (the paper's o_t = x^g - x^q),
    ``"full"`` = all 20 entries."""
    min_delta: float = 0.0
    """Early stopping: smallest decrease of the validation loss (scaled MSE) that counts as an improvement."""

    def __post_init__(self) -> None:
        checks = [
            (isinstance(self.hidden, int) and self.hidden >= 1, "hidden must be an integer >= 1"),
            (isinstance(self.layers, int) and self.layers >= 1, "layers must be an integer >= 1"),
            (math.isfinite(self.lr) and self.lr > 0, "lr must be a finite number > 0"),
            (isinstance(self.batch_size, int) and self.batch_size >= 1, "batch_size must be an integer >= 1"),
            (isinstance(self.max_epochs, int) and self.max_epochs >= 1, "max_epochs must be an integer >= 1"),
            (0.0 <= self.val_fraction < 1.0, "val_fraction must be in [0, 1)"),
            (isinstance(self.patience, int) and self.patience >= 1, "patience must be an integer >= 1"),
            (math.isfinite(self.weight_decay) and self.weight_decay >= 0, "weight_decay must be >= 0"),
            (self.inputs in INPUT_KINDS, f"inputs must be one of {INPUT_KINDS}"),
            (math.isfinite(self.min_delta) and self.min_delta >= 0, "min_delta must be >= 0"),
        ]
        for ok, message in checks:
            if not ok:
                raise ValueError(f"DistillConfig: {message} (got {self})")


@dataclass(frozen=True)
class EvalConfig:
    """``hympc-train eval``: seeded evaluation episodes."""

    episodes: int = 20
    """E: episodes per policy."""
    seed: int = 100_000
    """Seed of the evaluation episodes (kept apart from the search's)."""
    tp_grid_step_s: float = TP_GRID_STEP_S
    """t_p grid of the grid-search baselines (high-mpc, manual-mpc, privileged)."""
    constant_decision: tuple[float, float] = (0.0, 0.6)
    """``(lambda, t_p in s)`` of the ``constant`` policy."""
    workers: int = 1
    """Worker processes (or Ray actors, ``run.backend``) over episodes (results do not depend on it)."""


LEVEL_METHODS = (
    "random",
    "best-constant",
    "standard-mpc",
    "privileged",
    "hympc-gaussian",
    "hympc-nn",
    "ppo",
)
"""Default methods of the ``levels`` experiment: policy names, ``best-constant``, and keys of
``levels_artifacts`` (``ppo``)."""


@dataclass(frozen=True)
class ExperimentConfig:
    """``hympc-train eval --experiment NAME``: the paper's experiments (SPEC section 9).

    Every method of an experiment flies the same ``eval.episodes`` seeded episodes per cell.
    "hyMPC" in the sweeps is the distilled network (``hympc-nn``); add ``hympc-gaussian``
    to a ``*_methods`` list to fly Algorithm 1 online as well.
    """

    policies_methods: tuple[str, ...] = PAPER_POLICY_NAMES
    """Methods of the ``policies`` table (single gate)."""
    distance_methods: tuple[str, ...] = ("hympc-nn", "high-mpc")
    """Methods of the initial-distance sweep."""
    distances_m: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    """Initial axial distances from the gate plane (m); the drone starts at the default y, z."""
    thrust_methods: tuple[str, ...] = ("hympc-nn",)
    """Methods of the thrust-degradation sweep."""
    thrust_factors: tuple[float, ...] = (0.6, 0.7, 0.8, 0.9, 1.0)
    """Simulated maximum-thrust factors k (the MPC still plans with the full thrust)."""
    multigate_methods: tuple[str, ...] = ("hympc-nn",)
    """Methods of the multi-gate flight (the single-gate networks, unchanged)."""
    multigate_gates: int = 3
    """Gates in the multi-gate flight (pivots ``env.gate_spacing_m`` apart)."""
    predictor_names: tuple[str, ...] = ("mlp", "oracle", "constant_velocity")
    """Gate predictors whose accuracy is measured."""
    predictor_watch_s: tuple[float, ...] = (0.0, 2.0, 5.0, 10.0, 20.0, 40.0, 60.0, 120.0)
    """Seconds of watching the gate after which the prediction RMSE is measured (increasing)."""
    predictor_horizons_s: tuple[float, ...] = (0.5, 1.0)
    """Look-ahead times of the prediction RMSE (s)."""
    predictor_eval_swings: int = 10
    """Held-out swings (seeded from ``eval.seed``) the RMSE is measured on."""
    predictor_swing_s: float = 3.0
    """Length of one evaluation swing (s)."""
    video_fps: int = 25
    """Frame rate of the ``--video`` GIF (every ``50 / video_fps``-th simulator frame)."""
    levels: tuple[str | int, ...] = (
        "SwingingGateAgile-v0",
        "SwingingGateUnknown-v0",
        "SwingingGateCourse-v0",
        "SwingingGateWindy-v0",
    )
    """Levels of the ``levels`` experiment (ids or numbers; ``hympc_env.levels``); tables are in
    level order."""
    levels_methods: tuple[str, ...] = LEVEL_METHODS
    """Methods of the ``levels`` experiment: policy names, ``best-constant``, or keys of
    ``levels_artifacts`` (outside agents such as ``ppo``)."""
    levels_train_episodes: int = 20
    """Training-seed episodes per constant decision when choosing the best constant."""
    levels_train_seed: int = 200_000
    """Seed of those training episodes (disjoint from ``eval.seed``'s episodes; checked)."""
    levels_gaussian_episodes: int = 20
    """Evaluation episodes of ``hympc-gaussian`` per level (Algorithm 1 online is slow)."""
    levels_gaussian_levels: tuple[str | int, ...] | None = None
    """Levels ``hympc-gaussian`` flies on (None: all of ``levels``); the table says where it did not."""
    levels_artifacts: str | None = None
    """YAML file: level id -> method -> trained artefact (``hympc-nn``: policy.pt, ``ppo``: model.zip)."""

    def __post_init__(self) -> None:
        valid = POLICIES.names(nameable=True)
        for key in ("policies_methods", "distance_methods", "thrust_methods", "multigate_methods"):
            bad = [m for m in getattr(self, key) if m not in valid]
            if bad or not getattr(self, key):
                raise ConfigError(f"key {key!r}: unknown or no method(s) {bad}; valid: {list(valid)}")
        bad = [p for p in self.predictor_names if p not in PREDICTOR_NAMES]
        if bad:
            raise ConfigError(f"key 'predictor_names': unknown {bad}; valid: {list(PREDICTOR_NAMES)}")
        if list(self.predictor_watch_s) != sorted(self.predictor_watch_s) or min(self.predictor_watch_s) < 0:
            raise ConfigError(
                f"key 'predictor_watch_s' must be increasing and >= 0, got {self.predictor_watch_s}"
            )
        if self.multigate_gates < 2:
            raise ConfigError(f"key 'multigate_gates' must be >= 2, got {self.multigate_gates}")
        if self.video_fps < 1:
            raise ConfigError(f"key 'video_fps' must be >= 1, got {self.video_fps}")
        from hympc_env.levels import get_level

        for key in ("levels", "levels_gaussian_levels"):
            for name in getattr(self, key) or ():
                try:
                    get_level(name)
                except ValueError as exc:
                    raise ConfigError(f"key {key!r}: {exc}") from None
        for key in ("levels_train_episodes", "levels_gaussian_episodes"):
            if getattr(self, key) < 1:
                raise ConfigError(f"key {key!r} must be >= 1, got {getattr(self, key)}")


@dataclass(frozen=True)
class BenchConfig:
    """``hympc-train bench``: a Stable-Baselines3 agent trained on the env, then evaluated.

    The env is the config's ``env`` section (by default the paper's single gate with the mlp
    predictor, pre-trained by watching the gate as for ``eval``); SB3's defaults apply to
    everything not listed here.
    """

    timesteps: int = 50_000
    """Environment steps of training (summed over the parallel envs)."""
    n_envs: int = 2
    """Parallel training envs (``SubprocVecEnv``, spawn, ``hympc_env:SwingingGate-v0``)."""
    learning_rate: float = 3e-4
    """Adam learning rate of every algorithm."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layers of the actor and critic MLPs."""
    gamma: float = 0.99
    """Discount factor."""
    ppo_n_steps: int = 512
    """PPO: steps per env per rollout."""
    ppo_batch_size: int = 64
    """PPO: minibatch size."""
    off_policy_learning_starts: int = 1000
    """SAC/TD3: random steps before learning starts."""
    off_policy_buffer_size: int = 100_000
    """SAC/TD3: replay buffer size."""
    checkpoint_every: int = 10_000
    """Save the model every this many steps into ``checkpoints/`` (0: never)."""
    torch_threads: int = 1
    """Torch threads of the learner process."""


@dataclass(frozen=True)
class RunConfig:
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
    then follows ``env.n_gates``). ``env`` holds the level's preset with the file's changes."""
    env: EnvConfig = field(default_factory=EnvConfig)
    env_id: str | None = None
    """Registered id to fly instead (``"module:Id"`` for spawned workers): any env with the
    planning API of ``SwingingGateEnv`` that takes the ``env`` fields as keywords (the tests fly
    a stub, ``tests/stub_env.py``). None: the level's id, or level 0's."""
    search: SearchConfig = field(default_factory=SearchConfig)
    distill: DistillConfig = field(default_factory=DistillConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    experiments: ExperimentConfig = field(default_factory=ExperimentConfig)
    bench: BenchConfig = field(default_factory=BenchConfig)
    run: RunConfig = field(default_factory=RunConfig)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (tuples as lists) for YAML."""
        return _plain(dataclasses.asdict(self))


_SECTIONS = {
    "env": EnvConfig,
    "search": SearchConfig,
    "distill": DistillConfig,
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


def _build_section(cls: type, values: dict[str, Any], where: str) -> Any:
    if cls is EnvConfig:
        try:
            return make_config(**values)
        except ConfigError as exc:
            raise ConfigError(f"{where}: env: {exc}") from None
    hints = typing.get_type_hints(cls)
    out = {}
    for key, value in values.items():
        if key not in hints:
            raise ConfigError(f"{where}: unknown key {key!r} (valid: {sorted(hints)})")
        value = coerce_value(hints[key], value)
        if not check_type(value, hints[key]):
            raise ConfigError(f"{where}: key {key!r} must be {hints[key]}, got {value!r}")
        out[key] = value
    try:
        return cls(**out)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _parse_override(text: str) -> tuple[list[str], Any]:
    if "=" not in text:
        raise ConfigError(f"--set {text!r}: expected key.sub=value")
    key, raw = text.split("=", 1)
    parts = [p for p in key.strip().split(".") if p]
    if not parts:
        raise ConfigError(f"--set {text!r}: empty key")
    return parts, yaml.safe_load(raw) if raw.strip() else None


def load_config(path: str | Path | None = None, overrides: list[str] | None = None) -> TrainConfig:
    """Read a YAML file (or the defaults) and apply ``key.sub=value`` overrides."""
    data: dict[str, Any] = {}
    where = "defaults"
    if path is not None:
        path = Path(path)
        where = str(path)
        if not path.is_file():
            raise ConfigError(f"config file not found: {path}")
        loaded = yaml.safe_load(path.read_text()) or {}
        if not isinstance(loaded, dict):
            raise ConfigError(f"{where}: the top level must be a mapping")
        data = loaded
    for text in overrides or []:
        parts, value = _parse_override(text)
        node = data
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(f"--set {text!r}: {part!r} is not a section")
        node[parts[-1]] = value
    unknown = sorted(set(data) - set(_SECTIONS) - {"seed", "level", "env_id"})
    if unknown:
        raise ConfigError(
            f"{where}: unknown top-level key(s) {unknown}; valid: seed, level, env_id, {', '.join(_SECTIONS)}"
        )
    env_id = data.get("env_id")
    if env_id is not None and not isinstance(env_id, str):
        raise ConfigError(f"{where}: key 'env_id' must be a registered env id, got {env_id!r}")
    seed = data.get("seed", 0)
    if not check_type(seed, int):
        raise ConfigError(f"{where}: key 'seed' must be an integer, got {seed!r}")
    level = data.get("level")
    if level is not None:
        from hympc_env.levels import get_level

        try:
            level = get_level(level)
        except ValueError as exc:
            raise ConfigError(f"{where}: key 'level': {exc}") from None
    sections = {}
    for name, cls in _SECTIONS.items():
        values = data.get(name) or {}
        if not isinstance(values, dict):
            raise ConfigError(f"{where}: {name!r} must be a mapping")
        if name == "env" and level is not None:
            values = {**level.env_kwargs, **values}
        sections[name] = _build_section(cls, values, f"{where}: {name}")
    level_id = None if level is None or level.number == 0 else level.env_id
    return TrainConfig(seed=seed, level=level_id, env_id=env_id, **sections)


def save_config(cfg: TrainConfig, path: str | Path) -> None:
    """Write the resolved config as YAML (loadable by :func:`load_config`)."""
    Path(path).write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
