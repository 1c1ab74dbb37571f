"""The swinging-gate environments: ``SwingingGate-v1`` (one gate) and ``SwingingGates-v1``
(their previous versions ``-v0``: :mod:`hympc_env.registration`)."""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from hympc_env import pretrained
from hympc_env.config import ConfigError, EnvConfig, make_config
from hympc_env.disturbances import Wind, noisy_poses
from hympc_env.envs.step import PredictorBank, step_envs
from hympc_env.gate_models import Gate, make_gate_model, point_in_opening
from hympc_env.kernel_cache import ensure_compiled
from hympc_env.mpc_cost import CostTerms, hybrid_cost_terms, standard_cost_terms
from hympc_env.mpc_problem import MPCSolution, StepSolver
from hympc_env.predictors import GatePredictor, MLPPredictor, OraclePredictor, predictor_file
from hympc_env.quadrotor import QuadrotorSimulator, hover_state
from hympc_env.registry import PREDICTORS, SOLVERS, learns
from hympc_env.rewards import TrajectoryRewardParams, trajectory_reward
from hympc_env.threads import env_call
from hympc_env.timing import WallTime
from hympc_env.traversal import find_crossings

OBS_DIM = 20
OBS_BOUND = np.array([1e3] * 6 + [2.0] * 4 + [1e3] * 6 + [1.0] * 4, dtype=np.float32)
"""Observation bounds: positions (m) and velocities (m/s) +-1000 (the flight box ends the
episode long before), quaternion differences +-2, the drone's quaternion +-1."""


def actions_to_decisions(actions: np.ndarray, prediction_horizon_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Map actions (N, 2), clipped to [-1, 1], to ``(lambda in [0, 1], t_p in [0, T_p] s)``,
    each (N,): the one decision mapping of the single and the vector env."""
    a = np.clip(np.asarray(actions, dtype=np.float64).reshape(-1, 2), -1.0, 1.0)
    return 0.5 * (a[:, 0] + 1.0), 0.5 * (a[:, 1] + 1.0) * prediction_horizon_s


def action_to_decision(action: np.ndarray, prediction_horizon_s: float) -> tuple[float, float]:
    """Map an action in [-1, 1]^2 to ``(lambda in [0, 1], t_p in [0, T_p] seconds)``
    (:func:`actions_to_decisions` of one action)."""
    lam, t_p = actions_to_decisions(np.asarray(action, dtype=np.float64).reshape(2), prediction_horizon_s)
    return float(lam[0]), float(t_p[0])


def decision_to_action(lam: float, passing_time_s: float, prediction_horizon_s: float) -> np.ndarray:
    """Inverse of :func:`action_to_decision` (float32 action, clipped to [-1, 1])."""
    a = np.array([2.0 * lam - 1.0, 2.0 * passing_time_s / prediction_horizon_s - 1.0])
    return np.clip(a, -1.0, 1.0).astype(np.float32)


@dataclass(frozen=True)
class PlanResult:
    """Output of :meth:`SwingingGateEnv.plan` for B candidate decisions (original order).

    lambdas, passing_times_s: (B,) the decisions (natural units).
    states: (B, H+1, 10) predicted drone trajectories; inputs: (B, H, 4) planned inputs.
    reward: (B,) R(Gamma); crossed: (B,) whether the prediction crosses the gate plane;
    predicted_error_m: (B,) predicted traversal error (NaN if not crossed).
    ok: (B,) solver success; solve_time_s: (B,) wall time per solve.
    gate_prediction: (H+1, 10) the gate trajectory the candidates were scored on (the env's
    prediction, or ``plan``'s ``score_on``).
    """

    lambdas: np.ndarray
    passing_times_s: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    reward: np.ndarray
    crossed: np.ndarray
    predicted_error_m: np.ndarray
    ok: np.ndarray
    solve_time_s: np.ndarray
    gate_prediction: np.ndarray

    def best(self) -> int:
        """Index of the candidate with the highest reward (first one on ties)."""
        return int(np.argmax(self.reward))


class SwingingGateEnv(gym.Env):
    r"""## Description

    A quadrotor starts at rest in front of a gate that swings like a pendulum in the y-z plane
    (SPEC sections 3-6; paper "Learning Hybrid Policies for MPC ..."). The drone is flown by an
    MPC (the compiled iLQR, or CasADi with ``mpc_solver``) that runs inside :meth:`step` at
    50 Hz; the agent does not command motors but chooses the MPC's high-level decision: the
    weight ``lambda`` between *following* the gate's
    current state (``lambda = 1``) and *passing* its predicted state at time ``t_p`` from now
    (``lambda = 0``). The gate's dynamics are unknown to the controller: a gate predictor
    (``predictor="mlp"`` learns them online; ``"oracle"`` knows them; ``"constant_velocity"``)
    supplies the predicted gate states. ``SwingingGates-v1`` has three gates 4 m apart; the
    MPC always targets the next gate not yet crossed.

    World frame: x forward (towards the gates), y left, z up, metres and seconds.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``, mapped affinely (:func:`action_to_decision`):

    | index | meaning | min | max | unit |
    | --- | --- | --- | --- | --- |
    | 0 | ``lambda = (a0 + 1) / 2``, hybrid-cost weight (1 follow, 0 pass) | 0 | 1 | - |
    | 1 | ``t_p = (a1 + 1) / 2 * T_p``, passing time from now | 0 | ``T_p`` = 1 | s |

    Out-of-range actions are clipped (``info["action_clipped"] = True``); a NaN or infinite
    action raises ``ValueError``. With ``cost_mode="standard"`` the action is ignored.

    ## Observation Space

    ``Box(-OBS_BOUND, OBS_BOUND, (20,), float32)``:

    | index | meaning | min | max | unit |
    | --- | --- | --- | --- | --- |
    | 0-2 | next gate centre minus drone position, ``p^g - p^q`` | -1000 | 1000 | m |
    | 3-5 | gate velocity minus drone velocity | -1000 | 1000 | m/s |
    | 6-9 | gate quaternion minus drone quaternion (w, x, y, z) | -2 | 2 | - |
    | 10-12 | drone position ``p^q`` | -1000 | 1000 | m |
    | 13-15 | drone velocity ``v^q`` | -1000 | 1000 | m/s |
    | 16-19 | drone attitude quaternion (w, x, y, z), body to world | -1 | 1 | - |

    Indices 0-9 are the paper's ``o_t = x^g_t - x^q_t``.

    ## Rewards

    Per step: ``-time_cost_per_step`` (0.01); when a gate plane is crossed with traversal
    error ``e < success_radius_m`` (0.4 m): ``+pass_bonus * (1 - e / success_radius_m)``
    (up to 10); a crossing with a larger error (a miss): ``-miss_penalty`` (5); leaving the
    flight box or a non-finite state (a crash): ``-crash_penalty`` (10). The terms are in
    ``info["reward_terms"]``.

    ## Starting State

    Drone at ``drone_start_m`` = [-5, 0, 1.5] m, at rest and level. Each gate's angle
    ``theta ~ U[-pi/4, pi/4]`` rad and rate ``theta' ~ U[-pi/20, pi/20]`` rad/s from the
    env's ``np_random``. ``reset(options=...)`` accepts ``start_position_m`` ([x, y, z]),
    ``axial_distance_m`` (start this far in front of the first gate plane, at the default y, z),
    ``gate_theta_rad`` and ``gate_theta_dot_radps`` (a number, or one per gate; pendulum gates
    only). With ``predictor_warmup_s > 0`` the gates swing that long from the drawn initial
    condition while the predictor watches, then the drone starts.

    On the levels (below) the gate models draw their own initial states
    (:mod:`hympc_env.gate_models`) and the stressors draw theirs from generators spawned from
    ``np_random`` (after the gate states, so a seed gives the same gates with or without them;
    a course draws its layout first): the wind's mean and gust, the thrust factor, the start
    distance, the sensing noise of every step.

    The mlp predictor learns online and keeps what it learned across episodes when
    ``reset()`` is called without a seed (or with ``options={"keep_predictor": True}``);
    ``reset(seed=...)`` returns it to its state at construction, so that the same seed gives
    the same episode (Gymnasium's contract). Seed once, then reset without a seed, to let
    it learn over many episodes.

    ## Episode End

    Terminated when the drone crosses the last gate's plane, when it leaves the flight box
    (``z < 0``, ``z > 8``, ``|y| > 5``, more than 10 m behind its start or 6 m past the last
    gate), when its state is not finite, or (``terminate_on_miss=True``) at the first miss.
    Truncated after ``max_episode_steps = 250`` steps (5 s) by the registered time limit.

    ## Info

    Values are numpy scalars and arrays (each with a dtype, as torchrl and skrl read them);
    ``reward_terms`` is a dict of them and ``mpc_status`` a ``numpy.str_``.

    Every step: ``crossed_gate`` (index of the gate crossed during this step, -1 if none),
    ``gate_index`` (next gate), ``gates_passed``, ``gate_errors_m`` and ``gate_times_s``
    (per gate; ``inf`` until crossed, so ``error < success_radius_m`` is the success test),
    ``is_success`` (every gate crossed within ``success_radius_m``: False until the step that
    ends a successful episode, so it is the episode's success on its last step, where SB3's
    ``EvalCallback`` and rl-zoo3 read it; also in the reset info, False),
    ``mpc_ok``, ``mpc_status``, ``mpc_solve_time_s`` (a :class:`~hympc_env.timing.WallTime`:
    wall times compare equal to each other so that determinism checks ignore them),
    ``mpc_iterations``, ``mpc_failures`` (this episode), ``lambda`` and ``t_p_s`` applied
    (natural units), ``action_clipped``, ``crash``, ``reward_terms`` (``time``, ``pass``,
    ``miss``, ``crash``) and ``time_s``. On the step a gate is crossed, also
    ``traversal_error_m``, ``success``, ``traversal_time_s`` (from the episode start) and
    ``crossed_inside_opening``. Also every step: ``wind_mps2`` (the wind acceleration of the
    step, zero without wind) and ``thrust_factor`` (this episode's ``k``).

    ## Levels (SPEC section 10)

    ``SwingingGate-v1`` is level 0. Levels 1-4 are presets of :class:`~hympc_env.EnvConfig`
    fields registered as ids of this class (:mod:`hympc_env.levels`; the README and
    docs/BENCHMARK.md give every number), ordered by how well the best constant decision does:

    | level | id | the world | time limit |
    | --- | --- | --- | --- |
    | 1 | ``SwingingGateAgile-v1`` | spring gate (1.41 Hz) or slide (1-1.5 m, 0.8-1.5 Hz), 2-6 m out | 250 |
    | 2 | ``SwingingGateUnknown-v1`` | + noise 0.05 m / 0.2 m/s, the predictor watched through it | 250 |
    | 3 | ``SwingingGateCourse-v1`` | 5 gates: planar, axial, spring, sliding, planar; 6.5-8 m apart | 500 |
    | 4 | ``SwingingGateWindy-v1`` | level 2 + wind 1.5 + 1.0 m/s^2, k 0.9-1.0, noise x2 | 250 |

    They change only the world:

    * gate models (``gate_models``): ``planar``, ``axial`` (swings along x, the plane pitches),
      ``spherical`` (2-DOF), ``spring`` (same swing, shorter period), ``sliding`` (driven,
      amplitude/frequency/phase drawn per episode). A gate crossing is judged against the
      gate's own moving, tilted plane (normal = its body x axis), interpolated linearly in
      the signed distance;
    * wind (``wind_*``): a per-episode mean plus Ornstein-Uhlenbeck gusts, an acceleration
      on the drone that the MPC's model does not include;
    * sensing noise (``gate_noise_*``): the observation, the predictor and the MPC references
      see the gate with Gaussian noise; traversal is judged on the truth;
    * ``thrust_factor_range``: the simulated maximum thrust drawn per episode (the MPC plans
      with the full thrust); ``cold_predictor``: the mlp predictor starts every episode
      untrained; ``course_*``: gates at random spacing and offsets, models drawn per gate;
      ``start_distance_m``: short starts.

    ``privileged=True`` (with ``predictor="oracle"``, the ``privileged`` policy of
    ``hympc-train``) tells the MPC the current wind (held constant over its horizon) and the
    thrust factor; the oracle predictor is always told the true gate model and state.

    ## Arguments

    Every field of :class:`hympc_env.EnvConfig` is a keyword argument; unknown names raise::

        gym.make("SwingingGate-v1", predictor="oracle", thrust_factor=0.8, render_mode="rgb_array")

    ## Vector env

    ``gym.make_vec(id, num_envs=N)`` returns :class:`~hympc_env.envs.vector.SwingingGateVectorEnv`:
    N of these envs stepped together, their MPCs solved in one batched call. This env's
    :meth:`step` is the same code with N = 1 (:func:`hympc_env.envs.step.step_envs`): predict,
    cost terms, solve (the solver keeps each problem's warm starts, :mod:`hympc_env.mpc_problem`),
    simulate, then :meth:`advance`: gates and wind, task, observation.

    ## Planning API

    ``env.unwrapped.plan(lambdas, passing_times_s)`` solves the MPC from the current state for
    a batch of decisions and returns their predicted trajectories and ``R(Gamma)``
    (:class:`PlanResult`) without advancing time.

    ## Version History

    Any change to the dynamics, observation, reward, episode end or default task bumps the id;
    the previous version stays registered (:mod:`hympc_env.registration`).

    * v1 of levels 2, 3 and 4 (``SwingingGateUnknown-v1``, ``SwingingGateCourse-v1``,
      ``SwingingGateWindy-v1``, issue 23): new worlds calibrated against the privileged
      decider (:mod:`hympc_env.registration` says what changed); their v0 worlds stay.
    * v1 (``SwingingGate-v1``, ``SwingingGates-v1``, ``SwingingGateAgile-v1``): the id is the
      task that ``hympc-train eval``, ``bench`` and the leaderboard score: the mlp gate
      predictor is the shipped one, watched for 60 s (seed 0), by default
      (``predictor_path="pretrained"``; three gates: one predictor watched at each gate).
      Same world, observation, reward and episode end as v0. All versions gained
      ``info["is_success"]``.
    * v0: initial version; its mlp predictor starts untrained (0 updates) by default. The
      levels (SPEC section 10) are new ids; ``SwingingGate-v0`` and ``SwingingGates-v0``
      reproduce their recorded episodes bit for bit (``tests/test_level0_reference.py``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(
        self,
        render_mode: str | None = None,
        config: EnvConfig | None = None,
        env_id: str | None = None,
        *,
        mpc: StepSolver | None = None,
        slot: int = 0,
        predictors: list[GatePredictor] | None = None,
        bank: PredictorBank | None = None,
        **kwargs: Any,
    ) -> None:
        """``env_id``: the registered id (the registration passes it), which names the shipped
        predictor that ``predictor_path="pretrained"`` loads (:mod:`hympc_env.pretrained`).

        ``mpc``, ``slot``, ``predictors``, ``bank``: for a
        :class:`~hympc_env.envs.vector.SwingingGateVectorEnv`, whose envs share one solver (this
        env is its problem ``slot``), gate predictors and the bank that predicts for all of
        them (:class:`~hympc_env.envs.step.PredictorBank`)."""
        super().__init__()
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None")
        self.render_mode = render_mode
        self.cfg = make_config(config, **kwargs)
        ensure_compiled()  # every numba kernel now, once per process (hympc_env.kernel_cache)
        self._build(env_id, mpc, slot, predictors, bank)

    @env_call
    def _build(
        self,
        env_id: str | None,
        mpc: StepSolver | None,
        slot: int,
        predictors: list[GatePredictor] | None,
        bank: PredictorBank | None,
    ) -> None:
        """Everything of the constructor after the config: in the env's threads and grad mode
        (the predictors' networks are made here)."""
        self._shared_predictor_file = False
        self._shipped_predictor = self.cfg.predictor_path == "pretrained"
        if self.cfg.predictor_path == "pretrained" and not learns(self.cfg.predictor):
            self.cfg = self.cfg.replace(predictor_path=None)  # only a learning predictor loads a file
        if self.cfg.predictor_path == "pretrained":
            self.cfg = self.cfg.replace(predictor_path=_pretrained_predictor(env_id))
            self._shared_predictor_file = not pretrained.is_per_gate(self.cfg.predictor_path)
        cfg = self.cfg
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = gym.spaces.Box(-OBS_BOUND, OBS_BOUND, dtype=np.float32)
        self.sim = QuadrotorSimulator(
            cfg.gravity_mps2,
            cfg.dt_s,
            cfg.sim_substeps,
            cfg.thrust_min_mps2,
            cfg.thrust_max_mps2,
            cfg.body_rate_max_radps,
            cfg.thrust_factor,
        )
        self.gates: list[Gate] = [
            Gate(make_gate_model(cfg.gate_models[0], cfg, pivot), np.zeros(0)) for pivot in cfg.gate_pivots()
        ]
        """The gates (model and true internal state); their models and pivots change per
        episode on a course (``cfg.randomizes_layout``)."""
        self._set_layout([g.model for g in self.gates])
        self.mpc = make_solver(cfg) if mpc is None else mpc
        self._slot = int(slot)
        self.wind = Wind(cfg.wind_mean_mps2, cfg.wind_gust_mps2, cfg.wind_gust_time_s, cfg.dt_s)
        self.thrust_factor = cfg.thrust_factor
        """Simulated maximum-thrust factor k of this episode."""
        self._has_wind = cfg.wind_mean_mps2 > 0 or cfg.wind_gust_mps2 > 0
        self._has_noise = cfg.gate_noise_position_m > 0 or cfg.gate_noise_velocity_mps > 0
        self._has_stressors = (
            self._has_wind
            or self._has_noise
            or cfg.thrust_factor_range is not None
            or cfg.start_distance_m is not None
        )
        self._streams: dict[str, np.random.Generator] = {}
        self._skip_crossed_predictors = cfg.cold_predictor
        self.predictors: list[GatePredictor] = (
            [self._make_predictor(i) for i in range(cfg.n_gates)] if predictors is None else list(predictors)
        )
        self._predictor_initial = [
            copy.deepcopy(p.state_dict()) if isinstance(p, MLPPredictor) else None for p in self.predictors
        ]
        self.reward_params = TrajectoryRewardParams(
            cfg.reward_spread_per_s2, cfg.reward_success_radius_m, cfg.reward_failure_penalty
        )
        self.n_predict = max(cfg.horizon_steps, cfg.prediction_steps)
        self._drone: np.ndarray | None = None
        self.bank = PredictorBank() if bank is None else bank
        """Predicts (and caches per step) this env's next gate (:mod:`hympc_env.envs.step`)."""
        self.total_mpc_failures = 0

    # --- construction helpers --------------------------------------------------------------------
    def _make_predictor(self, index: int) -> GatePredictor:
        """Gate ``index``'s predictor from the registry (:data:`hympc_env.registry.PREDICTORS`);
        one that learns loads ``predictor_path`` when it is set."""
        cfg = self.cfg
        entry = PREDICTORS.get(cfg.predictor)
        predictor = entry.load()(cfg, self.gates[index].model, index)
        if entry.learns and cfg.predictor_path is not None:
            n_files = 1 if self._shared_predictor_file else cfg.n_gates
            file = predictor_file(cfg.predictor_path, index, n_files)
            shipped = self._shipped_predictor
            try:
                predictor.load(file)
            except RuntimeError as exc:  # torch: the saved network's shapes are not this config's
                hint = (
                    " (the id loads its shipped predictor by default: pass predictor_path=None for "
                    "an untrained one with other predictor settings)"
                    if shipped
                    else ""
                )
                first = str(exc).splitlines()[0]
                raise ConfigError(
                    f"environment argument 'predictor_path': {file} does not fit this env's mlp "
                    f"(predictor_hidden={cfg.predictor_hidden}): {first}{hint}",
                    key="predictor_path",
                ) from None
        return predictor

    @env_call
    def copy_flight_state(self, other: SwingingGateEnv) -> None:
        """Put this env at ``other``'s flight state: drone, gates, time, next gate, current plan.

        For comparing solvers on the same states (benchmarks, tests). The predictors restart
        from the current gate states (exact for ``oracle`` and ``constant_velocity``; an mlp
        predictor keeps its weights but forgets the previous gate state); the iLQR's
        warm-start memory is cleared.
        """
        if other._drone is None:
            raise RuntimeError("the source env has not been reset")
        if other.cfg.n_gates != self.cfg.n_gates:
            raise ValueError("both envs need the same number of gates")
        if self._drone is None:
            self.reset(seed=0)
        self._drone = other._drone.copy()
        for mine, theirs in zip(self.gates, other.gates, strict=True):
            mine.model, mine.state = theirs.model, theirs.state.copy()
        self._observed = other._observed.copy()
        self._set_layout([g.model for g in self.gates])
        self.wind.mean, self.wind.acceleration = other.wind.mean.copy(), other.wind.acceleration.copy()
        self._set_thrust_factor(other.thrust_factor)
        self.steps, self.time_s, self.gate_index = other.steps, other.time_s, other.gate_index
        plan = other._plan
        self.mpc.set_plan(self._slot, None if plan is None else (plan[0].copy(), plan[1].copy()))
        self.bank.forget(self)
        self._reset_predictors_at_current_gates()

    @env_call
    def use_predictors(self, predictors: list[GatePredictor]) -> None:
        """Fly with these gate predictors (one per gate), e.g. a vector env's views of its
        shared ones; a learning one returns on a seeded reset to its state now, others are
        the caller's to reset."""
        self.predictors = list(predictors)
        self._predictor_initial = [
            copy.deepcopy(p.state_dict()) if isinstance(p, MLPPredictor) else None for p in self.predictors
        ]
        self.bank.forget(self)

    @property
    def started(self) -> bool:
        """Whether the env has been reset (an episode began)."""
        return self._drone is not None

    @property
    def ended(self) -> bool:
        """Whether the current episode has ended (terminated; :meth:`reset` to fly again)."""
        return self._terminated

    @env_call
    def reset_predictors(self) -> None:
        """Return learned predictors to their state at construction (initial or loaded)."""
        for predictor, initial in zip(self.predictors, self._predictor_initial, strict=True):
            if initial is not None:
                predictor.load_state_dict(copy.deepcopy(initial))

    @env_call
    def watch_gates(self, seconds: float, seed: int, swing_s: float = 5.0) -> int:
        """Let the predictors watch the gates swing before any flight (online learning only).

        The gates start from fresh random initial conditions (drawn as at reset, from a
        generator seeded with ``seed``) every ``swing_s`` seconds. The flight state is not
        touched, and the learned predictor becomes the one that ``reset(seed=...)`` returns
        to. Returns the number of gate states observed per gate.
        """
        cfg = self.cfg
        if cfg.cold_predictor:
            raise ValueError(
                "cold_predictor=True: the predictor starts every episode untrained, watching is moot"
            )
        rng = np.random.default_rng(seed)
        n_total = int(round(seconds / cfg.dt_s))
        per_swing = max(1, int(round(swing_s / cfg.dt_s)))
        saved = self._save_world()
        course = self._spawn_stream(rng) if cfg.randomizes_layout else None
        if self._has_stressors:
            self._streams = self._spawn_streams(rng)
        done = 0
        while done < n_total:
            if course is not None:
                self._draw_layout(course)
            self._draw_gate_states(rng)
            self._observed = self._observe(self.gate_states())
            self._reset_predictors_at_current_gates()
            for _ in range(min(per_swing, n_total - done)):
                self._advance_gates()
                done += 1
        self._restore_world(saved)
        self.bank.forget(self)
        self._predictor_initial = [
            copy.deepcopy(p.state_dict()) if isinstance(p, MLPPredictor) else None for p in self.predictors
        ]
        return done

    def save_predictor(self, path: str) -> list[str]:
        """Save the mlp predictor(s) (one file per gate, ``name.gK.pt`` for several gates)."""
        if not learns(self.cfg.predictor):
            raise ValueError(
                f"predictor {self.cfg.predictor!r} has nothing to save; use one that learns "
                f"({PREDICTORS.choices(learns=True)})"
            )
        paths = []
        for i, predictor in enumerate(self.predictors):
            target = predictor_file(path, i, self.cfg.n_gates)
            predictor.save(target)
            paths.append(target)
        return paths

    # --- decisions -----------------------------------------------------------------------------------
    def action_to_decision(self, action: np.ndarray) -> tuple[float, float]:
        """``(lambda, t_p)`` of an action in [-1, 1]^2."""
        return action_to_decision(action, self.cfg.prediction_horizon_s)

    def decision_to_action(self, lam: float, passing_time_s: float) -> np.ndarray:
        """Action in [-1, 1]^2 of ``(lambda, t_p)``."""
        return decision_to_action(lam, passing_time_s, self.cfg.prediction_horizon_s)

    def passing_time_grid(self, step_s: float | None = None) -> np.ndarray:
        """The t_p candidates ``0, step, ..., T_p`` (default step ``dt_s``: 51 values)."""
        step = self.cfg.dt_s if step_s is None else step_s
        n = int(round(self.cfg.prediction_horizon_s / step))
        return step * np.arange(n + 1)

    # --- Gymnasium API -------------------------------------------------------------------------------
    @env_call
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        cfg = self.cfg
        options = dict(options or {})
        known = {
            "start_position_m",
            "axial_distance_m",
            "gate_theta_rad",
            "gate_theta_dot_radps",
            "keep_predictor",
        }
        unknown = sorted(set(options) - known)
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; known: {sorted(known)}")
        if cfg.cold_predictor or (seed is not None and not options.get("keep_predictor", False)):
            self.reset_predictors()
        n = cfg.n_gates
        # Level 0 draws only the gate states from np_random: its episodes stay those of v0. A
        # course draws its layout first; the other stressors draw after the gate states, so a
        # seed gives the same gates with or without them.
        if cfg.randomizes_layout:
            self._draw_layout(self._spawn_stream(self.np_random))
        self._draw_gate_states(self.np_random)
        if self._has_stressors:
            self._streams = self._spawn_streams(self.np_random)
        angles = {
            k: _per_gate(options[k], n, k) for k in ("gate_theta_rad", "gate_theta_dot_radps") if k in options
        }
        for i, gate in enumerate(self.gates):
            if angles:
                gate.state = gate.model.apply_reset_options(gate.state, {k: v[i] for k, v in angles.items()})
        self._set_thrust_factor(
            self._streams["thrust"].uniform(*cfg.thrust_factor_range)
            if cfg.thrust_factor_range is not None
            else cfg.thrust_factor
        )
        if self._has_wind:
            self.wind.reset(self._streams["wind"])
        self._observed = self._observe(self.gate_states())
        self._reset_predictors_at_current_gates()
        for _ in range(int(round(cfg.predictor_warmup_s / cfg.dt_s))):
            self._advance_gates()
        gates = self.gate_states()

        start = np.asarray(cfg.drone_start_m, dtype=np.float64)
        if cfg.start_distance_m is not None:
            start = start.copy()
            start[0] = self.gates[0].model.anchor_m[0] - self._streams["start"].uniform(*cfg.start_distance_m)
        if "start_position_m" in options:
            start = np.asarray(options["start_position_m"], dtype=np.float64).reshape(3)
        if "axial_distance_m" in options:
            start = start.copy()
            start[0] = self.gates[0].model.anchor_m[0] - float(options["axial_distance_m"])
        if not np.all(np.isfinite(start)):
            raise ValueError(f"start position must be finite, got {start}")
        self._start = start
        self._drone = hover_state(start)
        self.mpc.reset_problem(self._slot)
        self._last_solution: MPCSolution | None = None
        self.bank.forget(self)
        self.gate_index = 0
        self.steps = 0
        self.time_s = 0.0
        self.mpc_failures = 0
        self.gate_errors_m = np.full(n, np.inf)
        self.gate_times_s = np.full(n, np.inf)
        self.gate_success = np.zeros(n, dtype=bool)
        self.history: dict[str, list] = {"drone": [self._drone.copy()], "gates": [gates.copy()]}
        self._last_decision = (np.nan, np.nan)  # for rendering only
        self._done = False
        return self._observation(), self._info_base()

    @env_call
    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._drone is None:
            raise RuntimeError("call reset() before step()")
        if self._terminated:
            raise RuntimeError("the episode has ended; call reset()")
        raw = np.asarray(action, dtype=np.float64)
        if raw.shape not in ((2,), (1, 2)):
            raise ValueError(f"action must have shape (2,), got {raw.shape}: {action!r}")
        raw = raw.reshape(2)
        if not np.all(np.isfinite(raw)):
            raise ValueError(f"action must be finite, got {raw.tolist()} (NaN or infinite entry)")
        clipped = bool(np.any(np.abs(raw) > 1.0))
        lam, t_p = self.action_to_decision(raw)
        return self._step_decision(lam, t_p, clipped)

    def step_decision(
        self, lam: float, passing_time_s: float
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """:meth:`step` with ``(lambda, t_p)`` in natural units (validated like an action)."""
        return self.step(self.decision_to_action(lam, passing_time_s))

    # --- read-only views (for rendering, logging and tests) ---
    @property
    def drone_state(self) -> np.ndarray:
        """Current drone state [p, v, q] (10,), a copy."""
        if self._drone is None:
            raise RuntimeError("call reset() first")
        return self._drone.copy()

    @property
    def planned_states(self) -> np.ndarray | None:
        """Predicted drone states (H+1, 10) of the plan applied last, or None."""
        plan = self._plan
        return None if plan is None else plan[0].copy()

    @property
    def _plan(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The plan applied last (the solver keeps it, per problem)."""
        return self.mpc.plan_of(self._slot) if self._drone is not None else None

    @property
    def last_decision(self) -> tuple[float, float]:
        """``(lambda, t_p)`` applied at the last step (NaN before the first step)."""
        return getattr(self, "_last_decision", (np.nan, np.nan))

    # --- internals -------------------------------------------------------------------------------------
    @property
    def _terminated(self) -> bool:
        return getattr(self, "_done", False)

    def gate_states(self) -> np.ndarray:
        """True poses (n_gates, 10) of all gates (what traversal and rendering use), read-only.

        Computed once per change of the gates (a gate's state array or model is replaced
        whenever it changes, so their identities say whether the poses are current)."""
        key = tuple((gate.model, gate.state) for gate in self.gates)
        cached = getattr(self, "_poses_cache", None)
        if cached is None or any(
            m is not cm or st is not cst for (m, st), (cm, cst) in zip(key, cached[0], strict=True)
        ):
            poses = np.stack([gate.pose() for gate in self.gates])
            poses.flags.writeable = False
            cached = self._poses_cache = (key, poses)
        return cached[1]

    @property
    def slot(self) -> int:
        """This env's problem in its solver (its index in a vector env, 0 alone)."""
        return self._slot

    def gate_now(self) -> np.ndarray:
        """The next gate's pose (10,) the MPC's references start from: observed (with the
        level's sensing noise), or the truth for a predictor that is told it (the oracle)."""
        return self._seen_pose(min(self.gate_index, self.cfg.n_gates - 1))

    def observed_gate_states(self) -> np.ndarray:
        """Poses (n_gates, 10) the controller sees: the truth plus sensing noise (SPEC section 10)."""
        return self._observed.copy()

    def _seen_pose(self, index: int) -> np.ndarray:
        """The pose gate ``index``'s predictor and the MPC references start from."""
        return self.gate_states()[index] if self.predictors[index].knows_truth else self._observed[index]

    def _observe(self, poses: np.ndarray) -> np.ndarray:
        if not self._has_noise:
            return poses
        cfg = self.cfg
        return noisy_poses(
            poses, self._streams["noise"], cfg.gate_noise_position_m, cfg.gate_noise_velocity_mps
        )

    def _advance_gates(self) -> np.ndarray:
        """Step every gate; the predictors observe the new poses. Returns the true poses."""
        cfg = self.cfg
        for gate in self.gates:
            gate.advance(cfg.dt_s, cfg.sim_substeps)
        gates = self.gate_states()
        self._observed = self._observe(gates)
        # A cold predictor of a gate already crossed is never used again (it starts the next
        # episode untrained): it stops learning, which saves time and changes nothing.
        passed = getattr(self, "gate_index", 0) if self._skip_crossed_predictors else 0
        for index, (predictor, gate, true_pose, seen) in enumerate(
            zip(self.predictors, self.gates, gates, self._observed, strict=True)
        ):
            if index < passed:
                continue
            if predictor.knows_truth:
                predictor.observe(true_pose, gate.state)
            else:
                predictor.observe(seen)
        self.bank.forget(self)
        return gates

    def _reset_predictors_at_current_gates(self) -> None:
        poses = self.gate_states()
        for predictor, gate, true_pose, seen in zip(
            self.predictors, self.gates, poses, self._observed, strict=True
        ):
            if predictor.knows_truth:
                predictor.model = gate.model
                predictor.reset(true_pose, gate.state)
            else:
                predictor.reset(seen)

    # --- the world of the episode: layout, gate states, stressors ---------------------------------------
    @staticmethod
    def _spawn_stream(rng: np.random.Generator) -> np.random.Generator:
        """A generator of its own, seeded from ``rng`` (one draw)."""
        return np.random.default_rng(np.random.SeedSequence(int(rng.integers(0, 2**63 - 1))))

    @staticmethod
    def _spawn_streams(rng: np.random.Generator) -> dict[str, np.random.Generator]:
        """Independent generators of the stressors, seeded from ``rng`` (one draw)."""
        root = np.random.SeedSequence(int(rng.integers(0, 2**63 - 1)))
        names = ("wind", "noise", "thrust", "start")
        return {
            name: np.random.default_rng(child)
            for name, child in zip(names, root.spawn(len(names)), strict=True)
        }

    def _draw_layout(self, rng: np.random.Generator) -> None:
        """A course: pivots spaced ``course_spacing_m`` apart with y/z offsets, models drawn (or
        in order, ``course_models_in_order``)."""
        cfg = self.cfg
        px, py, pz = cfg.gate_pivot_m
        n = cfg.n_gates
        if cfg.course_spacing_m is None:
            xs = px + cfg.gate_spacing_m * np.arange(n)
        else:
            xs = px + np.concatenate([[0.0], np.cumsum(rng.uniform(*cfg.course_spacing_m, size=n - 1))])
        ys = py + rng.uniform(-cfg.course_offset_y_m, cfg.course_offset_y_m, size=n)
        zs = pz + rng.uniform(-cfg.course_offset_z_m, cfg.course_offset_z_m, size=n)
        if cfg.course_models_in_order:
            names = [cfg.gate_models[k % len(cfg.gate_models)] for k in range(n)]
        else:
            names = [cfg.gate_models[k] for k in rng.integers(0, len(cfg.gate_models), size=n)]
        self._set_layout(
            [
                make_gate_model(m, cfg, (float(x), float(y), float(z)))
                for m, x, y, z in zip(names, xs, ys, zs, strict=True)
            ]
        )

    def _set_layout(self, models) -> None:
        for gate, model in zip(self.gates, models, strict=True):
            gate.model = model
        self._last_anchor_x = float(self.gates[-1].model.anchor_m[0])

    def _draw_gate_states(self, rng: np.random.Generator) -> None:
        """Initial states of every gate from ``rng``. Gates that all have the same model are
        drawn in one call of its sampler (angles of every gate first, then rates: the draws of v0)."""
        models = [gate.model for gate in self.gates]
        if all(m.name == models[0].name for m in models):
            states = list(models[0].sample_initial(rng, len(models)))
        else:
            states = [m.sample_initial(rng, 1)[0] for m in models]
        for gate, state in zip(self.gates, states, strict=True):
            gate.state = np.asarray(state, dtype=np.float64)

    def _set_thrust_factor(self, k: float) -> None:
        cfg = self.cfg
        self.thrust_factor = float(k)
        if self.thrust_factor != self.sim.u_high[0] / cfg.thrust_max_mps2:
            self.sim.set_thrust_factor(self.thrust_factor, cfg.thrust_max_mps2)

    def _save_world(self):
        return (
            [(g.model, g.state.copy()) for g in self.gates],
            getattr(self, "_observed", None),
            dict(self._streams),
        )

    def _restore_world(self, saved) -> None:
        gates, observed, streams = saved
        for gate, (model, state) in zip(self.gates, gates, strict=True):
            gate.model, gate.state = model, state
        self._set_layout([g.model for g in self.gates])
        self._observed, self._streams = observed, streams

    def target_state(self, index: int | None = None) -> np.ndarray:
        """x_target: ``target_behind_gate_m`` behind gate ``index`` along its normal at rest,
        at its rest height, at rest, level."""
        i = min(self.gate_index if index is None else index, self.cfg.n_gates - 1)
        model = self.gates[i].model
        cached = getattr(self, "_target_cache", None)
        if cached is None or cached[0] is not model:
            rest = model.rest_pose()
            cached = self._target_cache = (
                model,
                hover_state(rest[:3] + self.cfg.target_behind_gate_m * model.normals(rest)),
            )
        return cached[1].copy()

    def gate_prediction(self) -> np.ndarray:
        """Predicted states (max(H, P)+1, 10) of the next gate from now (cached per step)."""
        return self.bank.prediction(self)

    def true_gate_future(self) -> np.ndarray:
        """Privileged: the true future poses (max(H, P)+1, 10) of the next gate from now (world
        frame), the oracle's roll-out of its true model from its true state (what the gate
        will do; no noise). The decider of SPEC section 11 scores its candidates on it; with
        the oracle predictor it equals :meth:`gate_prediction`. Cached per step."""
        if self._drone is None:
            raise RuntimeError("call reset() before true_gate_future()")
        index = min(self.gate_index, self.cfg.n_gates - 1)
        gate = self.gates[index]
        # a gate's state array is replaced whenever it moves, so its identity says whether the
        # cached future is current (as for gate_states)
        cached = getattr(self, "_truth_cache", None)
        if cached is None or cached[0] != index or cached[1] is not gate.state:
            oracle = OraclePredictor(gate.model, self.cfg.dt_s, self.cfg.sim_substeps)
            oracle.reset(self.gate_states()[index], gate.state)
            future = oracle.predict(self.n_predict)
            future.flags.writeable = False
            cached = self._truth_cache = (index, gate.state, future)
        return cached[2]

    def cost_terms(self, lambdas: np.ndarray, passing_times_s: np.ndarray) -> CostTerms:
        """MPC cost numbers for B decisions from the current state (hybrid or standard)."""
        lambdas = np.asarray(lambdas, dtype=np.float64).reshape(-1)
        prediction = self.gate_prediction()
        if self.cfg.cost_mode == "standard":
            return standard_cost_terms(self.cfg, prediction, batch=lambdas.size)
        return hybrid_cost_terms(self.cfg, lambdas, passing_times_s, self.gate_now(), prediction)

    @env_call
    def plan(self, lambdas: Any, passing_times_s: Any, score_on: np.ndarray | None = None) -> PlanResult:
        """Solve the MPC for B decisions from the current state without advancing time.

        ``lambdas`` and ``passing_times_s`` broadcast to (B,) (natural units, clipped to their
        ranges). Candidates are solved in order of (lambda, t_p), each warm-started from its
        neighbour's solution (the first from the shifted current plan); results come back
        in the order given. The MPC always plans with the env's own gate prediction; the
        candidates are scored with ``R(Gamma)`` against ``score_on``, a gate trajectory
        (>= H+1, 10) from now (world frame, ``dt_s`` apart), by default that same predicted
        trajectory. ``score_on=env.true_gate_future()`` is the privileged decider's scoring
        (SPEC section 11): the same candidates, judged against what the gate will really do.
        """
        if self._drone is None:
            raise RuntimeError("call reset() before plan()")
        lam, t_p = np.broadcast_arrays(
            np.asarray(lambdas, dtype=np.float64), np.asarray(passing_times_s, dtype=np.float64)
        )
        lam = np.clip(lam.reshape(-1), 0.0, 1.0)
        t_p = np.clip(t_p.reshape(-1), 0.0, self.cfg.prediction_horizon_s)
        if not (np.all(np.isfinite(lam)) and np.all(np.isfinite(t_p))):
            raise ValueError("plan() needs finite lambdas and passing times")
        terms = self.cost_terms(lam, t_p)
        horizon = self.cfg.horizon_steps
        solutions = self.mpc.plan_candidates(
            self._slot, self.steps, self._drone, terms, self.target_state(), lam, t_p, *self.mpc_model()
        )
        states = np.stack([solution.states for solution in solutions])
        inputs = np.stack([solution.inputs for solution in solutions])
        ok = np.array([solution.ok for solution in solutions], dtype=bool)
        times = np.array([solution.solve_time_s for solution in solutions])
        scored = self.gate_prediction() if score_on is None else np.asarray(score_on, dtype=np.float64)
        if scored.ndim != 2 or scored.shape[0] < horizon + 1 or scored.shape[1] != 10:
            raise ValueError(
                f"score_on must be a gate trajectory ({horizon + 1} or more, 10), got {scored.shape}"
            )
        scored = scored[: horizon + 1]
        normals = self.gates[min(self.gate_index, self.cfg.n_gates - 1)].model.normals(scored)
        reward, crossed, error = trajectory_reward(
            states, scored, t_p, self.cfg.dt_s, self.reward_params, normals=normals
        )
        return PlanResult(lam, t_p, states, inputs, reward, crossed, error, ok, times, scored)

    def mpc_model(self) -> tuple[np.ndarray, float]:
        """What the MPC's model is told at this step: a known extra acceleration (3,) m/s^2 in
        the world frame and the maximum collective thrust (m/s^2). The SPEC's model knows
        neither wind nor a weaker motor; a privileged MPC (SPEC section 10) is told the current
        wind (held constant over its horizon) and the episode's thrust factor."""
        cfg = self.cfg
        if cfg.privileged:
            extra = self.wind.acceleration.copy() if self._has_wind else np.zeros(3)
            return extra, self.thrust_factor * cfg.thrust_max_mps2
        return np.zeros(3), cfg.thrust_max_mps2

    def _step_decision(
        self, lam: float, t_p: float, clipped: bool
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        (result,) = step_envs(
            [self], self.mpc, self.bank, np.array([lam]), np.array([t_p]), np.array([clipped])
        )
        return result

    @property
    def has_wind(self) -> bool:
        """Whether this level blows wind on the drone."""
        return self._has_wind

    def advance(
        self,
        solution: MPCSolution,
        u: np.ndarray,
        lam: float,
        t_p: float,
        clipped: bool,
        drone_after: np.ndarray,
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """The phases of a step after the solve and the simulation
        (:func:`~hympc_env.envs.step.step_envs`): the drone moves to ``drone_after`` (what
        ``u``, the MPC's applied input, did), the gates and the wind move, then the crossing,
        the reward, the end and the observation; ``(obs, reward, terminated, truncated, info)``."""
        cfg = self.cfg
        if not solution.ok:
            self.mpc_failures += 1
            self.total_mpc_failures += 1
        self._last_solution = solution
        self._last_decision = (lam, t_p)

        drone_before = self._drone
        gates_before = self.gate_states()
        gates_after = self._advance_gates()
        if self._has_wind:
            self.wind.step(self._streams["wind"])
        self.steps += 1
        self.time_s = self.steps * cfg.dt_s
        self.history["drone"].append(drone_after.copy())
        self.history["gates"].append(gates_after.copy())

        terms_r = {"time": -cfg.time_cost_per_step, "pass": 0.0, "miss": 0.0, "crash": 0.0}
        crossed_gate, error, success, crossing_time = -1, np.inf, False, np.inf
        finite = bool(np.all(np.isfinite(drone_after)))
        terminated = False
        if finite and self.gate_index < cfg.n_gates:
            i = self.gate_index
            normals = self.gates[i].model.normals(np.stack([gates_before[i], gates_after[i]]))
            s_before = float((drone_before[:3] - gates_before[i, :3]) @ normals[0])
            s_after = float((drone_after[:3] - gates_after[i, :3]) @ normals[1])
            crossing = None
            if s_before < 0.0 <= s_after:  # the plane is crossed: interpolate (find_crossings)
                crossing = find_crossings(
                    np.stack([drone_before[:3], drone_after[:3]]),
                    np.stack([gates_before[i, :3], gates_after[i, :3]]),
                    cfg.dt_s,
                    normals,
                )
            if crossing is not None and bool(crossing.crossed):
                crossed_gate, error = i, float(crossing.error_m)
                crossing_time = (self.steps - 1) * cfg.dt_s + float(crossing.time_s)
                success = error < cfg.success_radius_m
                self.gate_errors_m[i], self.gate_times_s[i] = error, crossing_time
                self.gate_success[i] = success
                if success:
                    terms_r["pass"] = cfg.pass_bonus * (1.0 - error / cfg.success_radius_m)
                else:
                    terms_r["miss"] = -cfg.miss_penalty
                self.gate_index += 1
                if self.gate_index >= cfg.n_gates or (cfg.terminate_on_miss and not success):
                    terminated = True
        self._drone = drone_after if finite else drone_before
        crash = not finite or self._out_of_box(drone_after)
        if crash:
            terms_r["crash"] = -cfg.crash_penalty
            terminated = True
        self._done = terminated
        reward = float(sum(terms_r.values()))
        info = self._info_base()
        info.update(
            crossed_gate=np.int64(crossed_gate),
            mpc_ok=np.bool_(solution.ok),
            mpc_status=np.str_(solution.status),
            mpc_solve_time_s=WallTime(solution.solve_time_s),
            mpc_iterations=np.int64(solution.iterations),
            action_clipped=np.bool_(clipped),
            crash=np.bool_(crash),
            reward_terms={name: np.float64(value) for name, value in terms_r.items()},
            **{"lambda": np.float64(lam), "t_p_s": np.float64(t_p)},
        )
        if crossed_gate >= 0:
            inside = point_in_opening(
                crossing.point_m, gates_after[crossed_gate], cfg.gate_width_m, cfg.gate_height_m
            )
            info.update(
                traversal_error_m=np.float64(error),
                success=np.bool_(success),
                traversal_time_s=np.float64(crossing_time),
                crossed_inside_opening=np.bool_(inside),
            )
        return self._observation(), reward, terminated, False, info

    def _out_of_box(self, x: np.ndarray) -> bool:
        cfg = self.cfg
        last_gate_x = self._last_anchor_x
        return bool(
            x[2] < cfg.box_z_min_m
            or x[2] > cfg.box_z_max_m
            or abs(x[1]) > cfg.box_y_abs_max_m
            or x[0] < self._start[0] - cfg.box_behind_start_m
            or x[0] > last_gate_x + cfg.box_past_last_gate_m
        )

    def _observation(self) -> np.ndarray:
        gate = self._observed[min(self.gate_index, self.cfg.n_gates - 1)]
        return np.concatenate([gate - self._drone, self._drone]).astype(np.float32)

    def _info_base(self) -> dict[str, Any]:
        return {  # numpy scalars and arrays: every value has a dtype (torchrl, skrl read them so)
            "time_s": np.float64(self.time_s),
            "gate_index": np.int64(self.gate_index),
            "gates_passed": np.int64(self.gate_success.sum()),
            "is_success": np.bool_(self.gate_success.all()),
            "gate_errors_m": self.gate_errors_m.copy(),
            "gate_times_s": self.gate_times_s.copy(),
            "mpc_failures": np.int64(self.mpc_failures),
            "wind_mps2": self.wind.acceleration.copy(),
            "thrust_factor": np.float64(self.thrust_factor),
        }

    # --- rendering ---------------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array'")
            return None
        if self._drone is None:
            raise RuntimeError("call reset() before render()")
        from hympc_env.rendering import render_frame

        return render_frame(self)

    def close(self) -> None:
        from hympc_env import rendering

        rendering.close(self)
        super().close()


def make_solver(cfg: EnvConfig, problems: int = 1) -> StepSolver:
    """The MPC solver named by ``cfg.mpc_solver`` (:data:`hympc_env.registry.SOLVERS`: the
    numba iLQR or a CasADi NLP solver, whose module is imported only now) for ``problems`` envs
    (a vector env's; each keeps its own warm starts)."""
    return SOLVERS.get(cfg.mpc_solver).load()(cfg, problems=problems)


def _per_gate(value: Any, n: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64).reshape(-1)
    if arr.size == 1:
        arr = np.full(n, arr[0])
    if arr.size != n or not np.all(np.isfinite(arr)):
        raise ValueError(f"reset option {name!r} needs one finite number or {n}, got {value!r}")
    return arr


def _pretrained_predictor(env_id: str | None) -> str:
    """The shipped gate predictor of ``env_id`` (``predictor_path="pretrained"``)."""
    if env_id is None:
        raise ConfigError(
            "predictor_path='pretrained' needs the registered id: make the env with gym.make(id, ...)"
        )
    try:
        return str(pretrained.require(env_id, "gate_predictor"))
    except FileNotFoundError as exc:
        raise ConfigError(f"environment argument 'predictor_path': {exc}", key="predictor_path") from None


class SwingingGatesEnv(SwingingGateEnv):
    """Three swinging gates 4 m apart (``SwingingGates-v1``, ``-v0``); see :class:`SwingingGateEnv`.

    Same contract as the single-gate env with ``n_gates=3``: the observation's relative part
    refers to the next gate not yet crossed, and every gate is scored (a miss does not end
    the flight unless ``terminate_on_miss=True``).
    """

    def __init__(self, render_mode: str | None = None, config: EnvConfig | None = None, **kwargs: Any):
        kwargs.setdefault("n_gates", 3)
        super().__init__(render_mode=render_mode, config=config, **kwargs)


__all__ = [
    "PlanResult",
    "SwingingGateEnv",
    "SwingingGatesEnv",
    "action_to_decision",
    "decision_to_action",
]
