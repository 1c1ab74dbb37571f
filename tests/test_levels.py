"""Stressors and levels of SPEC section 10: wind, sensing noise, thrust loss, cold predictor,
courses; every level id against Gymnasium's and SB3's checkers and in subprocess vector envs."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hympc_env
from hympc_env import LEVELS, ConfigError, get_level
from hympc_env.disturbances import OrnsteinUhlenbeck, Wind, uniform_in_disc

LEVEL_IDS = [lv.env_id for lv in LEVELS[1:]]
SMALL = {"predictor_hidden": 16, "predictor_replay": 2, "mpc_threads": 1, "predictor_path": None}


# --- wind ----------------------------------------------------------------------------------------


def test_ornstein_uhlenbeck_stationary_mean_variance_and_autocorrelation():
    sigma, tau, dt = 2.0, 0.5, 0.02
    ou = OrnsteinUhlenbeck(sigma, tau, dt, size=3)
    rng = np.random.default_rng(0)
    ou.reset(rng)
    samples = np.array([ou.step(rng) for _ in range(200_000)])  # 4000 s, 8000 correlation times
    # the mean's standard error is about sigma sqrt(2 tau / T) = 0.03
    np.testing.assert_allclose(samples.mean(axis=0), 0.0, atol=0.1)
    np.testing.assert_allclose(samples.std(axis=0), sigma, rtol=0.03)
    for lag_s in (0.1, 0.5, 1.0):
        lag = int(round(lag_s / dt))
        x = samples[:-lag, 0]
        y = samples[lag:, 0]
        assert np.corrcoef(x, y)[0, 1] == pytest.approx(math.exp(-lag_s / tau), abs=0.03)


def test_ou_starts_from_its_stationary_distribution():
    ou = OrnsteinUhlenbeck(1.5, 1.0, 0.02, size=1)
    starts = np.array([ou.reset(np.random.default_rng(k))[0] for k in range(4000)])
    assert starts.std() == pytest.approx(1.5, rel=0.05)


def test_wind_mean_is_uniform_in_the_horizontal_disc():
    rng = np.random.default_rng(1)
    points = np.array([uniform_in_disc(rng, 3.0) for _ in range(20_000)])
    radius = np.linalg.norm(points[:, :2], axis=1)
    assert np.all(points[:, 2] == 0.0) and radius.max() <= 3.0
    # uniform in area: P(r < R/2) = 1/4
    assert np.mean(radius < 1.5) == pytest.approx(0.25, abs=0.015)
    wind = Wind(3.0, 0.0, 1.0, 0.02)
    a0 = wind.reset(rng)
    np.testing.assert_array_equal(wind.step(rng), a0)  # no gusts: constant


def test_wind_pushes_the_drone_but_the_mpc_model_does_not_know_it():
    calm = gym.make("SwingingGate-v0", predictor="oracle", mpc_threads=1).unwrapped
    windy = gym.make("SwingingGate-v0", predictor="oracle", wind_mean_mps2=4.0, mpc_threads=1).unwrapped
    calm.reset(seed=3)
    windy.reset(seed=3)
    windy.copy_flight_state(calm)  # same drone and gates, wind kept (the copy sets the wind)
    windy.wind.mean = windy.wind.acceleration = np.array([4.0, 0.0, 0.0])
    assert not np.any(windy.mpc_model()[0])
    action = np.array([-1.0, 0.2], np.float32)
    _, _, _, _, info_calm = calm.step(action)
    _, _, _, _, info_windy = windy.step(action)
    assert not np.any(windy.mpc_model()[0])  # unprivileged: the model stays the SPEC's
    assert windy.mpc_model()[1] == windy.cfg.thrust_max_mps2
    np.testing.assert_allclose(windy.planned_states, calm.planned_states, rtol=0, atol=1e-12)
    dv = windy.drone_state[3:6] - calm.drone_state[3:6]
    np.testing.assert_allclose(dv, [4.0 * 0.02, 0.0, 0.0], atol=1e-9)  # a = 4 m/s^2 for one step
    np.testing.assert_allclose(info_windy["wind_mps2"], [4.0, 0.0, 0.0])


def test_privileged_mpc_is_told_the_wind_and_the_thrust_factor():
    env = gym.make(
        "SwingingGate-v0",
        predictor="oracle",
        privileged=True,
        wind_mean_mps2=3.0,
        wind_gust_mps2=1.0,
        thrust_factor_range=(0.7, 0.8),
        mpc_threads=1,
    ).unwrapped
    env.reset(seed=0)
    told = []  # the model every solve of the step and of the planning API is given
    inner_steps, inner_plan = env.mpc.solve_steps, env.mpc.plan_candidates

    def spy_steps(batch):
        told.append(("step", batch.extra_acceleration[0].copy(), float(batch.thrust_max[0])))
        return inner_steps(batch)

    def spy_plan(*args):
        told.append(("plan", np.array(args[7]), float(args[8])))
        return inner_plan(*args)

    env.mpc.solve_steps, env.mpc.plan_candidates = spy_steps, spy_plan
    wind_now = env.wind.acceleration.copy()
    env.plan(0.0, [0.2, 0.4])  # planning is told the wind of this step too
    env.step(np.zeros(2, np.float32))
    env.plan(0.0, [0.2, 0.4])
    assert [t[0] for t in told] == ["plan", "step", "plan"]
    np.testing.assert_array_equal(told[0][1], wind_now)
    np.testing.assert_array_equal(told[1][1], wind_now)
    np.testing.assert_array_equal(told[2][1], env.wind.acceleration)
    assert not np.array_equal(env.wind.acceleration, wind_now)  # the gust moved on
    assert 0.7 <= env.thrust_factor <= 0.8
    assert all(t[2] == pytest.approx(env.thrust_factor * env.cfg.thrust_max_mps2) for t in told)
    assert env.sim.u_high[0] == pytest.approx(env.thrust_factor * env.cfg.thrust_max_mps2)
    # the iLQR's model with the known wind is the simulator's with that wind
    from hympc_env.fast_mpc import rk4_step
    from hympc_env.quadrotor import QuadrotorSimulator

    x = env.drone_state
    u = np.array([11.0, 0.3, -0.2, 0.1])
    sim = QuadrotorSimulator(9.81, 0.02, 1, 2.0, 20.0, 6.0)
    np.testing.assert_allclose(rk4_step(x, u, 9.81, 0.02, wind_now), sim.step(x, u, wind_now), atol=1e-6)


# --- sensing noise -----------------------------------------------------------------------------------


def test_noise_reaches_the_observation_and_the_predictor_but_not_traversal():
    kw = {**SMALL, "predictor": "constant_velocity"}
    clean = gym.make("SwingingGate-v0", **kw).unwrapped
    noisy = gym.make(
        "SwingingGate-v0", gate_noise_position_m=0.2, gate_noise_velocity_mps=0.5, **kw
    ).unwrapped
    obs_c, _ = clean.reset(seed=4)
    obs_n, _ = noisy.reset(seed=4)
    np.testing.assert_array_equal(noisy.gate_states(), clean.gate_states())  # the truth is the same
    seen = noisy.observed_gate_states()[0]
    truth = noisy.gate_states()[0]
    assert np.linalg.norm(seen[:3] - truth[:3]) > 1e-3 and np.linalg.norm(seen[3:6] - truth[3:6]) > 1e-3
    np.testing.assert_array_equal(seen[6:], truth[6:])  # orientation is not perturbed
    np.testing.assert_allclose(obs_n[:10], (seen - noisy.drone_state).astype(np.float32))
    np.testing.assert_allclose(noisy.gate_prediction()[0], seen)  # the predictor starts from what it sees
    residuals = []
    for _ in range(60):
        noisy.step(np.zeros(2, np.float32))
        residuals.append(noisy.observed_gate_states()[0, :3] - noisy.gate_states()[0, :3])
    assert np.std(residuals) == pytest.approx(0.2, rel=0.15)
    # traversal on the truth: judging the flown path against the true gate gives the env's error
    env = gym.make("SwingingGate-v0", gate_noise_position_m=0.3, **kw)
    env.reset(seed=5)
    core = env.unwrapped
    path, gates = [core.drone_state], [core.gate_states()[0]]
    while True:
        _, _, term, trunc, info = env.step(np.array([-1.0, 0.0], np.float32))
        path.append(core.drone_state)
        gates.append(core.gate_states()[0])
        if term or trunc:
            break
    from hympc_env.traversal import find_crossings

    crossing = find_crossings(np.array(path)[:, :3], np.array(gates)[:, :3], 0.02)
    assert info["gate_errors_m"][0] == pytest.approx(float(crossing.error_m), abs=1e-12)


def test_the_oracle_reads_the_true_gate_through_the_noise():
    env = gym.make("SwingingGate-v0", predictor="oracle", gate_noise_position_m=0.5).unwrapped
    env.reset(seed=1)
    np.testing.assert_array_equal(env.gate_prediction()[0], env.gate_states()[0])


# --- thrust, cold predictor, course, starts ---------------------------------------------------------


def test_thrust_factor_is_drawn_per_episode_in_its_range():
    env = gym.make("SwingingGate-v0", predictor="oracle", thrust_factor_range=(0.6, 0.9)).unwrapped
    factors = []
    for seed in range(30):
        env.reset(seed=seed)
        factors.append(env.thrust_factor)
        assert env.sim.u_high[0] == pytest.approx(env.thrust_factor * 20.0)
        assert env.mpc.u_high[0] == 20.0  # the MPC still plans with full thrust
    assert min(factors) >= 0.6 and max(factors) <= 0.9 and np.std(factors) > 0.05


def test_cold_predictor_starts_every_episode_untrained():
    env = gym.make("SwingingGate-v0", cold_predictor=True, **SMALL).unwrapped
    initial = env.predictors[0].state_dict()["updates"]
    env.reset(seed=0)
    for _ in range(20):
        env.step(np.zeros(2, np.float32))
    assert env.predictors[0].updates > initial
    env.reset()  # no seed: a warm predictor would keep learning, a cold one forgets
    assert env.predictors[0].updates == initial
    with pytest.raises(ValueError, match="cold_predictor"):
        env.watch_gates(1.0, seed=0)


def test_course_draws_spacing_offsets_and_models_per_episode():
    models = ("planar", "axial", "spring", "spherical", "sliding")
    env = gym.make(
        "SwingingGate-v0",
        n_gates=5,
        gate_models=models,
        course_spacing_m=(3.0, 5.0),
        course_offset_y_m=0.5,
        course_offset_z_m=0.3,
        predictor="oracle",
    ).unwrapped
    seen = set()
    layouts = []
    for seed in range(6):
        env.reset(seed=seed)
        anchors = np.array([g.model.anchor_m for g in env.gates])
        gaps = np.diff(anchors[:, 0])
        assert np.all((gaps >= 3.0) & (gaps <= 5.0))
        assert np.all(np.abs(anchors[:, 1]) <= 0.5) and np.all(np.abs(anchors[:, 2] - 1.0) <= 0.3)
        assert anchors[0, 0] == 2.0
        seen |= {g.model.name for g in env.gates}
        layouts.append(anchors)
        target = env.target_state(0)
        assert target[0] == pytest.approx(anchors[0, 0] + 2.0)
    assert seen == set(models)
    assert not np.allclose(layouts[0], layouts[1])
    env.reset(seed=2)
    again = np.array([g.model.anchor_m for g in env.gates])
    np.testing.assert_array_equal(again, layouts[2])  # same seed, same course


def test_a_course_in_order_has_the_same_models_at_every_gate_while_watching_and_flying():
    models = ("planar", "axial", "spring", "sliding")
    env = gym.make(
        "SwingingGate-v0",
        n_gates=5,
        gate_models=models,
        course_models_in_order=True,
        course_spacing_m=(5.0, 6.5),
        predictor="oracle",
    ).unwrapped
    layouts = []
    for seed in range(4):
        env.reset(seed=seed)
        assert [g.model.name for g in env.gates] == ["planar", "axial", "spring", "sliding", "planar"]
        layouts.append(np.array([g.model.anchor_m for g in env.gates]))
    assert not np.allclose(layouts[0], layouts[1])  # spacing and offsets are still drawn
    # the level's course (level 3 v1) is this course
    course = gym.make("SwingingGateCourse-v1", predictor="oracle").unwrapped
    course.reset(seed=0)
    assert [g.model.name for g in course.gates] == ["planar", "axial", "spring", "sliding", "planar"]


def test_short_starts_are_drawn_in_front_of_the_first_gate():
    env = gym.make("SwingingGate-v0", predictor="oracle", start_distance_m=(2.0, 4.0)).unwrapped
    xs = []
    for seed in range(20):
        env.reset(seed=seed)
        xs.append(env.drone_state[0])
    distances = 2.0 - np.array(xs)
    assert distances.min() >= 2.0 and distances.max() <= 4.0 and np.std(distances) > 0.3


def test_stressors_leave_level_0_draws_alone():
    """A stressor-free env draws exactly what v0 drew (the reference test checks whole episodes)."""
    a = gym.make("SwingingGate-v0", predictor="oracle").unwrapped
    b = gym.make(
        "SwingingGate-v0", predictor="oracle", wind_gust_mps2=0.0, gate_noise_position_m=0.0
    ).unwrapped
    a.reset(seed=9)
    b.reset(seed=9)
    np.testing.assert_array_equal(a.gates[0].state, b.gates[0].state)
    assert a.np_random.uniform() == b.np_random.uniform()


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"wind_gust_mps2": -1.0}, "wind_gust_mps2"),
        ({"gate_spherical_tilt_max_rad": -0.1}, "gate_spherical_tilt_max_rad"),
        ({"gate_noise_position_m": -0.1}, "gate_noise_position_m"),
        ({"thrust_factor_range": (0.9, 0.7)}, "thrust_factor_range"),
        ({"thrust_factor_range": (0.05, 0.7)}, "thrust_factor_range"),
        ({"gate_models": ("planar", "hoop")}, "gate_models"),
        ({"gate_models": ()}, "gate_models"),
        ({"course_spacing_m": (5.0, 3.0)}, "course_spacing_m"),
        ({"wind_gust_time_s": 0.0}, "wind_gust_time_s"),
        ({"gate_sliding_frequency_hz": (0.0, 1.0)}, "gate_sliding_frequency_hz"),
        ({"start_distance_m": (-1.0, 2.0)}, "start_distance_m"),
    ],
)
def test_bad_level_parameter_is_a_one_line_error_naming_the_field(kwargs, field):
    with pytest.raises(ConfigError) as err:
        gym.make("SwingingGate-v0", **kwargs)
    message = str(err.value)
    assert f"'{field}'" in message and "\n" not in message


def test_gate_options_of_reset_need_a_pendulum():
    env = gym.make("SwingingGate-v0", gate_models=("sliding",), predictor="oracle")
    with pytest.raises(ValueError, match="sliding"):
        env.reset(seed=0, options={"gate_theta_rad": 0.1})
    env = gym.make("SwingingGate-v0", gate_models=("axial",), predictor="oracle")
    env.reset(seed=0, options={"gate_theta_rad": 0.3, "gate_theta_dot_radps": 0.0})
    assert env.unwrapped.gates[0].state[0] == 0.3


# --- the registered levels ----------------------------------------------------------------------------


def test_levels_are_registered_with_their_presets():
    assert [lv.number for lv in LEVELS] == list(range(len(LEVELS)))
    assert LEVELS[0].env_id == "SwingingGate-v1" and LEVELS[0].env_kwargs == {}
    for level in LEVELS[1:]:
        env = gym.make(level.env_id)
        assert env.spec.max_episode_steps == level.max_episode_steps
        shipped = level.task_kwargs.get("predictor_path") == "pretrained"
        assert env.unwrapped.cfg.replace(predictor_path=None) == level.config()
        assert (env.unwrapped.cfg.predictor_path is not None) == shipped
        for old in level.previous_ids:  # the old version: the world without the shipped predictor
            assert gym.make(old).unwrapped.cfg == level.config() and get_level(old) is level
        assert get_level(level.number) is level and get_level(f"hympc_env:{level.env_id}") is level
        assert gym.make(level.env_id, **SMALL).unwrapped.cfg.predictor_hidden == 16  # kwargs on top
    with pytest.raises(ValueError, match="unknown level"):
        get_level("SwingingGateHard-v9")


@pytest.mark.parametrize("env_id", LEVEL_IDS)
def test_level_passes_gymnasium_check_env_without_warnings(env_id):
    env = gym.make(env_id, **SMALL)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", LEVEL_IDS)
def test_level_passes_sb3_check_env_without_warnings(env_id):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(env_id, **SMALL)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_checker.check_env(env, warn=True)
    assert [str(w.message) for w in caught] == []


def test_levels_are_deterministic():
    for env_id in LEVEL_IDS:
        env = gym.make(env_id, **SMALL)
        runs = []
        for _ in range(2):
            obs, _ = env.reset(seed=11)
            trace = [obs]
            for _ in range(15):
                obs, reward, term, trunc, _ = env.step(np.array([0.2, -0.4], np.float32))
                trace.append(np.append(obs, reward))
                if term or trunc:
                    break
            runs.append(np.concatenate(trace))
        np.testing.assert_array_equal(runs[0], runs[1])


def test_level_ids_work_in_async_vector_envs():
    envs = gym.make_vec(
        "hympc_env:SwingingGateWindy-v0",
        num_envs=2,
        vectorization_mode="async",
        vector_kwargs={"context": "spawn"},
        predictor="oracle",  # the id resolving in a spawned worker is the point, not torch's start-up
    )
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 20)
    obs, reward, term, trunc, info = envs.step(np.zeros((2, 2), np.float32))
    assert reward.shape == (2,) and np.all(np.isfinite(obs))
    envs.close()


def test_level_ids_work_in_sb3_subproc_vec_env():
    vec = pytest.importorskip("stable_baselines3.common.vec_env")
    venv = vec.SubprocVecEnv(
        [lambda: gym.make("hympc_env:SwingingGateCourse-v0", predictor="oracle") for _ in range(2)],
        start_method="spawn",
    )
    obs = venv.reset()
    assert obs.shape == (2, 20)
    obs, reward, done, info = venv.step(np.zeros((2, 2), np.float32))
    assert reward.shape == (2,) and np.all(np.isfinite(obs))
    venv.close()


def test_package_registers_every_level():
    for level in LEVELS:
        assert level.env_id in gym.registry
    assert hympc_env.MAX_EPISODE_STEPS == 250


def test_cold_predictors_of_crossed_gates_stop_learning_without_changing_the_episode():
    kw = {**SMALL, "n_gates": 2, "cold_predictor": True, "gate_models": ("spring",), "gate_spacing_m": 3.0}

    def fly(skip):
        env = gym.make("SwingingGates-v0", **kw)
        env.unwrapped._skip_crossed_predictors = skip
        obs, _ = env.reset(seed=2)
        trace = [obs]
        while True:
            obs, reward, term, trunc, info = env.step(np.array([-1.0, -0.2], np.float32))
            trace.append(np.append(obs, reward))
            if term or trunc:
                return np.concatenate(trace), env.unwrapped, info

    fast, core, info = fly(True)
    slow, reference, _ = fly(False)
    assert info["gate_index"] >= 1  # the first gate was crossed
    assert core.predictors[0].updates < reference.predictors[0].updates  # it stopped learning there
    np.testing.assert_array_equal(fast, slow)


@pytest.mark.parametrize("number", [2, 3, 4])
def test_a_recalibrated_level_is_a_new_version_and_the_old_world_stays(number):
    """Issue 23: levels 2, 3 and 4 changed their world (v1); v0 is still registered as it was."""
    from hympc_env.levels import get_level
    from hympc_env.registration import PREVIOUS_IDS, registered_kwargs
    from hympc_train.config import load_config

    current = LEVELS[number]
    (old,) = current.previous_worlds
    assert current.env_id.endswith("-v1") and old.env_id == current.env_id.replace("-v1", "-v0")
    assert old.env_id in PREVIOUS_IDS and get_level(old.env_id) is old and get_level(number) is current
    assert registered_kwargs(old.env_id) == old.env_kwargs and old.env_kwargs["cold_predictor"]
    assert "cold_predictor" not in current.env_kwargs
    assert registered_kwargs(current.env_id)["predictor_path"] == "pretrained"
    # a config naming the old version flies the old world
    cfg = load_config(None, [f"level={old.env_id}"])
    assert cfg.level == old.env_id and cfg.env == old.config() and cfg.env.cold_predictor
    assert gym.make(old.env_id).unwrapped.cfg.cold_predictor
    assert not gym.make(current.env_id).unwrapped.cfg.cold_predictor
