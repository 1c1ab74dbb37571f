"""Every number of the environment in one typed dataclass (SPEC sections 2-6).

The generic checks (types, ranges, :class:`ConfigError`) live in :mod:`hympc_env.validation`.

:class:`EnvConfig` holds the SPEC's defaults; every field is also a keyword argument of
``gym.make("SwingingGate-v1", **kwargs)``. Unknown keywords and values of the wrong type
or range raise :class:`ConfigError` naming the field.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import typing
from dataclasses import dataclass
from typing import Any, Literal

from hympc_env.registry import PREDICTORS, SOLVERS
from hympc_env.validation import (  # noqa: F401  (first_line, check_type: re-exported)
    ConfigError,
    UnknownArgumentError,
    check_fields,
    check_type,
    coerce_value,
    field_error,
    first_line,
    ranged,
)

PredictorKind = str
"""A name of :data:`hympc_env.registry.PREDICTORS`."""
CostMode = Literal["hybrid", "standard"]
SolverKind = str
"""A name of :data:`hympc_env.registry.SOLVERS`."""
RolloutKind = Literal["exact", "float32"]


def _diag(*values: float) -> tuple[float, ...]:
    return tuple(float(v) for v in values)


@dataclass(frozen=True)
class EnvConfig:
    """Configuration of the swinging-gate environments. Units are in the field names.

    World frame: x forward (towards the gates), y left, z up. Times in seconds.
    """

    # --- time and physics -----------------------------------------------------------------
    dt_s: float = ranged(0.02, "> 0")
    """Control and simulation step d (s)."""
    gravity_mps2: float = ranged(9.81, "> 0")
    """Gravitational acceleration g (m/s^2)."""
    sim_substeps: int = ranged(4, "> 0")
    """RK4 stages per step in the simulator (drone and gates)."""
    thrust_min_mps2: float = 2.0
    """Lower bound of the mass-normalised collective thrust c (m/s^2)."""
    thrust_max_mps2: float = ranged(20.0, "> 0")
    """Upper bound of c that the MPC plans with (m/s^2)."""
    body_rate_max_radps: float = ranged(6.0, "> 0")
    """Bound on each body rate |w_i| (rad/s)."""
    thrust_factor: float = ranged(1.0, "> 0")
    """k: the simulated drone's maximum thrust is k * thrust_max_mps2 (robustness test)."""
    arm_length_m: float = ranged(0.3, "> 0")
    """Drone arm length, for drawing (m)."""

    # --- gates ------------------------------------------------------------------------------
    n_gates: int = ranged(1, "> 0")
    """Number of gates in a row (SwingingGates-v1 uses 3)."""
    gate_pivot_m: tuple[float, float, float] = (2.0, 0.0, 3.0)
    """Pivot of the first gate (m)."""
    gate_spacing_m: float = ranged(4.0, "> 0")
    """Distance between consecutive pivots along x (m)."""
    gate_arm_length_m: float = ranged(2.0, "> 0")
    """Pendulum arm L from pivot to gate centre (m)."""
    gate_damping_per_s: float = ranged(0.05, ">= 0")
    """Pendulum damping b (1/s)."""
    gate_width_m: float = ranged(1.0, "> 0")
    """Opening width along the gate's own y axis (m)."""
    gate_height_m: float = ranged(0.8, "> 0")
    """Opening height along the gate's own z axis (m)."""
    gate_theta_max_rad: float = ranged(math.pi / 4, "> 0")
    """Initial angle theta ~ U[-max, max] (rad)."""
    gate_theta_dot_max_radps: float = ranged(math.pi / 20, ">= 0")
    """Initial rate theta' ~ U[-max, max] (rad/s)."""
    gate_theta_min_rad: float = 0.0
    """Pendulum gates: draw the initial |theta| ~ U[min, gate_theta_max_rad] with a random sign
    instead (0: theta ~ U[-max, max], the paper's draw)."""
    gate_models: tuple[str, ...] = ("planar",)
    """Gate model of every gate (SPEC section 10; :mod:`hympc_env.gate_models`): ``planar``
    (the paper's), ``axial``, ``spring``, ``spherical``, ``sliding``. With several names,
    each gate's model is drawn uniformly from them at every reset."""
    gate_params: dict[str, Any] = dataclasses.field(default_factory=dict, hash=False)
    """The gate models' own parameters that differ from their defaults, by keyword
    ``gate_<model>_<field>`` (each model's ``params`` dataclass, with its ranges:
    :mod:`hympc_env.gate_models`), e.g. ``{"gate_spring_per_s2": 35.0}``. Give them as
    keywords (``gym.make(id, gate_spring_per_s2=35.0)``, ``env: {gate_spring_per_s2: 35.0}``);
    read them with :meth:`gate_params_of` or as attributes (``cfg.gate_spring_per_s2``)."""

    # --- scene and episode --------------------------------------------------------------------
    drone_start_m: tuple[float, float, float] = (-5.0, 0.0, 1.5)
    """Drone start position, at rest and level (m)."""
    target_behind_gate_m: float = ranged(2.0, ">= 0")
    """x_target lies this far behind the (next) gate along its normal, at rest height (m)."""
    success_radius_m: float = ranged(0.4, "> 0")
    """A crossing with traversal error below this is a success (m)."""
    box_z_min_m: float = 0.0
    """Flight box: lowest allowed z (m)."""
    box_z_max_m: float = 8.0
    """Flight box: highest allowed z (m)."""
    box_y_abs_max_m: float = ranged(5.0, "> 0")
    """Flight box: largest allowed |y| (m)."""
    box_behind_start_m: float = ranged(10.0, ">= 0")
    """Flight box: how far behind its start (along -x) the drone may go (m)."""
    box_past_last_gate_m: float = ranged(6.0, ">= 0")
    """Flight box: how far past the last gate plane (along +x) the drone may go (m)."""
    terminate_on_miss: bool = False
    """With several gates, end the episode at the first missed gate."""

    # --- stressors of the levels (SPEC section 10); every one is off by default -------------------
    wind_mean_mps2: float = ranged(0.0, ">= 0")
    """Wind: radius of the horizontal disc the episode's mean acceleration is drawn from (m/s^2)."""
    wind_gust_mps2: float = ranged(0.0, ">= 0")
    """Wind: stationary std sigma of the Ornstein-Uhlenbeck gust on each axis (m/s^2)."""
    wind_gust_time_s: float = ranged(1.0, "> 0")
    """Wind: correlation time tau of the gusts (s)."""
    gate_noise_position_m: float = ranged(0.0, ">= 0")
    """Sensing noise: std of the gate centre position the controller sees (m); traversal uses the truth."""
    gate_noise_velocity_mps: float = ranged(0.0, ">= 0")
    """Sensing noise: std of the gate centre velocity the controller sees (m/s)."""
    thrust_factor_range: tuple[float, float] | None = None
    """Draw the simulated thrust factor k ~ U[k_min, k_max] per episode (replaces thrust_factor)."""
    cold_predictor: bool = False
    """The mlp predictor starts every episode untrained (nothing loaded, nothing carried over
    from earlier episodes) and learns only online during the episode: while it watches the
    gate for ``predictor_warmup_s`` before the drone starts, and during the flight."""
    course_spacing_m: tuple[float, float] | None = None
    """Course: draw the distance between consecutive pivots along x ~ U[min, max] per episode
    (None: the fixed gate_spacing_m)."""
    course_offset_y_m: float = ranged(0.0, ">= 0")
    """Course: every pivot's y is shifted by U[-max, max] per episode (m)."""
    course_offset_z_m: float = ranged(0.0, ">= 0")
    """Course: every pivot's z is shifted by U[-max, max] per episode (m)."""
    course_models_in_order: bool = False
    """Course: gate k has model ``gate_models[k % len(gate_models)]`` in every episode (a fixed
    sequence of models; spacing, offsets and gate states still drawn) instead of a model drawn
    uniformly per gate and episode, so that each gate's predictor watches one model."""
    start_distance_m: tuple[float, float] | None = None
    """Short starts: the drone starts U[min, max] m in front of the first gate's rest centre
    along x, at drone_start_m's y and z, drawn per episode (None: at drone_start_m)."""
    privileged: bool = False
    """The controller is told what the level hides (SPEC section 10, the privileged
    reference): the MPC's model includes the current wind acceleration (constant over its
    horizon) and the episode's thrust factor. (The ``oracle`` predictor always reads the true
    gate state and model.)"""

    # --- MPC (SPEC section 4) ----------------------------------------------------------------
    horizon_steps: int = ranged(50, "> 0")
    """MPC horizon H (steps of dt_s)."""
    q_input: tuple[float, ...] = ranged(_diag(0.1, 0.1, 0.1, 0.1), ">= 0")
    """Q_u: input regularisation around hover [c, wx, wy, wz]."""
    q_follow: tuple[float, ...] = ranged(_diag(0, 100, 100, 0, 10, 10, 10, 10, 10, 10), ">= 0")
    """Q_f: gate-following weights on [p, v, q]."""
    q_pass: tuple[float, ...] = ranged(_diag(0, 100, 100, 0, 10, 10, 10, 10, 10, 10), ">= 0")
    """Q_p: gate-passing weights on [p, v, q]."""
    q_target: tuple[float, ...] = ranged(_diag(100, 100, 100, 10, 10, 10, 10, 10, 10, 10), ">= 0")
    """Q_g: terminal weights towards x_target on [p, v, q]."""
    temporal_spread_per_s2: float = ranged(10.0, "> 0")
    """eta in xi(t) = exp(-eta (t - t_ref)^2) (1/s^2)."""
    follow_time_s: float | None = ranged(None, ">= 0")
    """t_f of the following term; None means t_f = t_p."""
    cost_mode: CostMode = "hybrid"
    """'hybrid' (hyMPC, the action sets lambda and t_p) or 'standard' (baseline that tracks
    the predicted gate at every horizon step with uniform weight; the action is ignored)."""
    mpc_solver: SolverKind = "ilqr"
    """MPC solver, a name of :data:`hympc_env.registry.SOLVERS`: 'ilqr' (box-constrained iLQR
    compiled with numba, the fast default, checked against the CasADi reference), or the
    CasADi NLP with 'fatrop' (structure-exploiting interior point) or 'ipopt'."""
    mpc_tol: float = ranged(1e-5, "> 0")
    """iLQR stops when an iteration lowers the cost by less than this fraction of it."""
    mpc_plan_max_iter: int = ranged(30, "> 0")
    """iLQR iteration limit per planning candidate (the step's own solve uses mpc_max_iter);
    a candidate stopped early keeps its improved, feasible plan."""
    mpc_threads: int | None = ranged(None, "> 0")
    """numba threads the iLQR uses for a batch of planning candidates and for a vector env's
    step problems (None: all cores for the candidates; for the step problems one or all, as
    measured faster while the env runs, :mod:`hympc_env.thread_choice`). Parallel worker
    processes should use 1 each. Results do not depend on it. See ``step_threads`` and
    :mod:`hympc_env.threads`."""
    step_threads: int | None = ranged(1, "> 0")
    """Threads of numpy's BLAS and of torch inside every call of the env (reset, step, plan;
    set on entry, restored on return, so the process's own settings are untouched outside).
    1 (default): the predictor's products and learning are small, and more threads leave
    idle workers spinning on the cores the MPC's numba threads need (:mod:`hympc_env.threads`
    has the figures). None leaves both libraries as the process set them. Results do not
    depend on it."""
    mpc_plan_chains: int = ranged(2, "> 0")
    """The planning API splits a batch into this many warm-start chains (run in parallel
    threads); part of the solver's definition, so results depend on it."""
    mpc_plan_tol: float = ranged(1e-5, "> 0")
    """Relative tolerance of the iLQR on planning candidates (the step's solve uses ``mpc_tol``)."""
    mpc_warm_starts: int = ranged(3, ">= 0")
    """iLQR warm starts: besides the shifted plan and the chain predecessor, each candidate
    (and the step's solve) tries this many remembered solutions of this and the previous
    control step nearest in (lambda, passing instant) and starts from the one with the lowest
    objective (0: off). Part of the solver's definition: results depend on it."""
    mpc_objective_scale: float = ranged(1e-3, "> 0")
    """The MPC objective is multiplied by this before solving (conditioning)."""
    mpc_max_iter: int = ranged(100, "> 0")
    """Iteration limit of the step's MPC solve (the planning API's candidates use
    ``mpc_plan_max_iter``). 100 lets the iLQR converge (about 9 iterations a step from its
    warm start); a small cap (1-5) is a faster, real-time-iteration-like MPC that users may
    choose for RL training: docs/PERFORMANCE.md ("Iterations per step") measures its speed
    and what it does to success. The registered ids keep 100: another MPC is another
    benchmark."""

    # --- gate prediction (SPEC section 5) --------------------------------------------------------
    predictor: PredictorKind = "mlp"
    """Gate predictor, a name of :data:`hympc_env.registry.PREDICTORS`: 'mlp' (online-learned,
    hyMPC), 'oracle' (the true gate model), or 'constant_velocity'."""
    prediction_horizon_s: float = ranged(1.0, "> 0")
    """T_p: predictions and the t_p range cover [0, T_p] (s)."""
    predictor_hidden: int = ranged(256, "> 0")
    """Width of the two hidden ELU layers of the mlp predictor."""
    predictor_lr: float = ranged(1e-3, "> 0")
    """Adam learning rate of the mlp predictor."""
    predictor_updates_per_step: int = ranged(1, ">= 0")
    """Gradient steps on the newest transition per observed gate state."""
    predictor_replay: int = ranged(32, ">= 0")
    """Past transitions replayed with the newest one in each gradient step (0 = newest only)."""
    predictor_warmup_s: float = ranged(0.0, ">= 0")
    """At reset, the predictors watch the gate swing this long before the drone starts (the
    gate's initial condition is the one at the end of the warm-up); with ``cold_predictor``
    the untrained predictor learns from that watching alone before the flight."""
    predictor_seed: int = ranged(0, ">= 0")
    """Seed of the mlp predictor's initial weights and replay sampling (gate k uses seed + k)."""
    predictor_rollout: RolloutKind = "exact"
    """How the mlp predictor rolls its network out over the horizon: 'exact' (float64, the
    floats every recorded episode was flown with) or 'float32' (the products and the ELU in
    single precision, the recursion in double: about half the roll-out's time; not
    bit-identical, its agreement with 'exact' is in docs/PERFORMANCE.md). Learning is float64
    either way."""
    predictor_path: str | None = None
    """Load mlp predictor weights from this file at construction."""

    # --- R(Gamma) (SPEC section 6) --------------------------------------------------------------
    reward_spread_per_s2: float = ranged(10.0, "> 0")
    """varrho of psi_t in R(Gamma) (1/s^2)."""
    reward_success_radius_m: float = ranged(0.3, "> 0")
    """epsilon: predicted traversal error below this is a predicted success (m)."""
    reward_failure_penalty: float = 99999.0
    """Omega, the penalty of a predicted failed crossing."""

    # --- task reward of the env ------------------------------------------------------------------
    pass_bonus: float = 10.0
    """Reward for a successful gate, scaled by (1 - error / success_radius_m)."""
    miss_penalty: float = 5.0
    """Subtracted when a gate plane is crossed outside the success radius."""
    crash_penalty: float = 10.0
    """Subtracted when the drone leaves the flight box or its state is not finite."""
    time_cost_per_step: float = 0.01
    """Subtracted at every step."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "gate_params", _normalised_gate_params(self.gate_params))
        _validate(self)

    def gate_params_of(self, model: str) -> Any:
        """Gate model ``model``'s own parameters (its ``params`` dataclass) in this config."""
        from hympc_env.gate_models import GATE_MODELS, gate_keywords

        cls = GATE_MODELS[model].params
        if cls is None:
            raise ValueError(f"gate model {model!r} has no parameters of its own")
        keywords = gate_keywords()
        return cls(**{keywords[k][1].name: v for k, v in self.gate_params.items() if keywords[k][0] == model})

    def __getattr__(self, name: str) -> Any:
        """A gate model's parameter by its keyword (``cfg.gate_spring_per_s2``)."""
        if name.startswith("gate_") and name != "gate_params":
            from hympc_env.gate_models import gate_keywords

            found = gate_keywords().get(name)
            if found is not None:
                model, f = found
                return getattr(self.gate_params_of(model), f.name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def randomizes_layout(self) -> bool:
        """Whether the gates' models or pivots are drawn per episode (a course)."""
        return (
            len(self.gate_models) > 1
            or self.course_spacing_m is not None
            or self.course_offset_y_m > 0
            or self.course_offset_z_m > 0
        )

    @property
    def max_last_pivot_x_m(self) -> float:
        """The largest x the last pivot can have (m)."""
        spacing = self.gate_spacing_m if self.course_spacing_m is None else self.course_spacing_m[1]
        return self.gate_pivot_m[0] + (self.n_gates - 1) * spacing

    @property
    def prediction_steps(self) -> int:
        """Number of dt_s steps in T_p."""
        return int(round(self.prediction_horizon_s / self.dt_s))

    def gate_pivots(self) -> list[tuple[float, float, float]]:
        """Pivot of every gate without course randomisation (m)."""
        px, py, pz = self.gate_pivot_m
        return [(px + i * self.gate_spacing_m, py, pz) for i in range(self.n_gates)]

    def replace(self, **changes: Any) -> EnvConfig:
        """A copy with ``changes``; unknown names raise :class:`ConfigError`."""
        return make_config(self, **changes)


_FIELDS = {f.name: f for f in dataclasses.fields(EnvConfig)}
_HINTS = typing.get_type_hints(EnvConfig)


def make_config(base: EnvConfig | None = None, **kwargs: Any) -> EnvConfig:
    """Build an :class:`EnvConfig` from ``base`` (or the defaults) and keyword overrides: its
    fields and the gate models' parameters (``gate_<model>_<field>``, into ``gate_params``;
    a ``gate_params`` given replaces the base's, the keywords go on top)."""
    from hympc_env.gate_models import gate_keywords

    keywords = gate_keywords()
    unknown = sorted(set(kwargs) - set(_FIELDS) - set(keywords))
    if unknown:
        others = f" (and {', '.join(repr(u) for u in unknown[1:])})" if unknown[1:] else ""
        valid = sorted([*_FIELDS, *keywords])
        close = difflib.get_close_matches(unknown[0], valid, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise UnknownArgumentError(
            f"the environment got an unexpected keyword argument {unknown[0]!r}{others}{hint}; valid names "
            f"are the fields of hympc_env.EnvConfig and the gate models' parameters: {', '.join(valid)}",
            key=unknown[0],
        )
    values = dataclasses.asdict(base) if base is not None else {}
    values.update({k: coerce_value(_HINTS[k], v) for k, v in kwargs.items() if k in _FIELDS})
    own = {k: v for k, v in kwargs.items() if k in keywords}
    if own:
        values["gate_params"] = {**values.get("gate_params", {}), **own}
    return EnvConfig(**values)


def keyword_hints() -> dict[str, Any]:
    """The type of every env keyword: :class:`EnvConfig`'s fields and the registered gate
    models' parameters (for the trainer's config loader)."""
    from hympc_env.gate_models import gate_keywords

    hints = dict(_HINTS)
    for name, (model, f) in gate_keywords().items():
        hints[name] = _gate_hints(model)[f.name]
    return hints


def _gate_hints(model: str) -> dict[str, Any]:
    from hympc_env.gate_models import GATE_MODELS

    return typing.get_type_hints(GATE_MODELS[model].params)


def _normalised_gate_params(values: Any) -> dict[str, Any]:
    """``values`` (known keywords only) coerced to their types, without those equal to their
    defaults, sorted (so that equal worlds compare and hash equal); ranges are checked after."""
    from hympc_env.gate_models import gate_keywords

    if not isinstance(values, dict):
        raise field_error("gate_params", f"must be a mapping keyword -> value, got {values!r}")
    keywords = gate_keywords()
    unknown = sorted(set(map(str, values)) - set(keywords))
    if unknown:
        raise field_error(
            "gate_params", f"has unknown gate-model parameter(s) {unknown}; choose from {sorted(keywords)}"
        )
    out = {}
    for name in sorted(values):
        model, f = keywords[name]
        value = coerce_value(_gate_hints(model)[f.name], values[name])
        if value != f.default:
            out[name] = value
    return out


def _validate_gate_params(cfg: EnvConfig) -> None:
    """Every gate model's own parameters (normalised already): types and ranges, the model's checks."""
    from hympc_env.gate_models import GATE_MODELS

    for name, cls in GATE_MODELS.items():
        if cls.params is not None:
            params = cfg.gate_params_of(name)
            check_fields(params, "environment argument", prefix=f"gate_{name}_")
            cls.check_params(params)


def _validate(cfg: EnvConfig) -> None:
    check_fields(cfg, "environment argument")
    for name, registry in (("predictor", PREDICTORS), ("mpc_solver", SOLVERS)):
        if getattr(cfg, name) not in registry:
            names = ", ".join(repr(n) for n in registry.names())
            raise field_error(name, f"must be one of {names}, got {getattr(cfg, name)!r}")
    for name, size in (("q_input", 4), ("q_follow", 10), ("q_pass", 10), ("q_target", 10)):
        if len(getattr(cfg, name)) != size:
            raise field_error(name, f"needs {size} weights, got {getattr(cfg, name)!r}")
    if not 0 < cfg.thrust_min_mps2 < cfg.thrust_max_mps2:
        raise field_error("thrust_min_mps2", f"must be in (0, thrust_max_mps2), got {cfg.thrust_min_mps2!r}")
    if cfg.thrust_factor * cfg.thrust_max_mps2 <= cfg.thrust_min_mps2:
        raise field_error("thrust_factor", "times thrust_max_mps2 must exceed thrust_min_mps2")
    if not cfg.box_z_min_m < cfg.box_z_max_m:
        raise field_error("box_z_min_m", f"must be below box_z_max_m, got {cfg.box_z_min_m!r}")
    if cfg.prediction_steps > cfg.horizon_steps:
        raise field_error("prediction_horizon_s", "must not exceed horizon_steps * dt_s")
    if abs(cfg.prediction_steps * cfg.dt_s - cfg.prediction_horizon_s) > 1e-9:
        raise field_error("prediction_horizon_s", "must be a whole number of dt_s steps")
    _validate_levels(cfg)


def _validate_levels(cfg: EnvConfig) -> None:
    """The gate-model and stressor fields of SPEC section 10."""
    from hympc_env.gate_models import GATE_MODELS

    unknown = [m for m in cfg.gate_models if m not in GATE_MODELS]
    if unknown or not cfg.gate_models:
        raise field_error(
            "gate_models", f"has unknown or no gate model(s) {unknown}; choose from {list(GATE_MODELS)}"
        )
    if not 0 <= cfg.gate_theta_min_rad <= cfg.gate_theta_max_rad:
        raise field_error(
            "gate_theta_min_rad", f"must be in [0, gate_theta_max_rad], got {cfg.gate_theta_min_rad!r}"
        )
    _validate_gate_params(cfg)
    ranges = {
        "thrust_factor_range": cfg.thrust_factor_range,
        "course_spacing_m": cfg.course_spacing_m,
        "start_distance_m": cfg.start_distance_m,
    }
    for name, pair in ranges.items():
        if pair is None:
            continue
        lo, hi = pair
        if not 0 < lo <= hi:
            raise field_error(name, f"needs 0 < min <= max, got {pair!r}")
    if cfg.thrust_factor_range is not None and cfg.thrust_factor_range[0] * cfg.thrust_max_mps2 <= (
        cfg.thrust_min_mps2
    ):
        raise field_error("thrust_factor_range", "k_min * thrust_max_mps2 must exceed thrust_min_mps2")
    if cfg.cold_predictor and cfg.predictor_path is not None:
        raise field_error(
            "cold_predictor",
            "starts the predictor untrained every episode, so predictor_path cannot be loaded; "
            "drop one of them",
        )


def config_fields() -> dict[str, dataclasses.Field]:
    """The fields of :class:`EnvConfig` by name (for docs and the trainer's config loader)."""
    return dict(_FIELDS)


__all__ = [
    "ConfigError",
    "EnvConfig",
    "check_type",
    "coerce_value",
    "config_fields",
    "keyword_hints",
    "make_config",
]
