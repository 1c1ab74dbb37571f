"""Levels (SPEC section 10): presets of the world's stressors, one registered id each.

Level 0 is the paper's task (``SwingingGate-v1``, ``SwingingGates-v1``), unchanged. Each
level above it changes only the world and what the controller is not told; the MPC, its
solver and the baselines are the same everywhere. ``gym.make(level_id, **kwargs)`` starts
from the preset and applies ``kwargs`` on top (any :class:`~hympc_env.EnvConfig` field).

The presets were calibrated (docs/LEVELS_HISTORY.md, "How the levels were calibrated") toward
SPEC section 10's targets (the privileged reference passes at least 95 %, random actions at
most 40 %, the best constant decision at least 20 points below the privileged reference and
lower from level to level) and section 11's (the privileged decider, which scores the env's
own MPC candidates on the gate's true future, passes at least 80 % and at least 40 points more
than random actions, and the best constant is at least 20 points below it). Levels 2 and 4
and the course were recalibrated for section 11 (v1: the predictor watches the level's gates
through its noise before flying; level 4's wind and motor milder; the course of four gate
models in a fixed order, without the spherical gate and the wind, with level 2's noise);
their v0 worlds stay registered (:attr:`Level.previous_worlds`). docs/BENCHMARK.md says
which targets hold.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hympc_env.config import EnvConfig, make_config


@dataclass(frozen=True)
class Level:
    """One level: its number, registered id, a one-line summary and the preset."""

    number: int
    env_id: str
    summary: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """``EnvConfig`` fields that differ from the defaults (level 0)."""
    max_episode_steps: int = 250
    """Time limit of the registered id (steps of ``dt_s``)."""
    task_kwargs: dict[str, Any] = field(default_factory=dict)
    """What the registered id adds to the world to make it the protocol's task: the shipped
    watched predictor (``predictor_path="pretrained"``) where the protocol watches the gate
    before flying (:mod:`hympc_env.registration`)."""
    previous_ids: tuple[str, ...] = ()
    """Older versions of the id with the same world (only ``task_kwargs`` differ), still
    registered (:mod:`hympc_env.registration`)."""
    previous_worlds: tuple[Level, ...] = ()
    """Older versions of the id whose world was different: each is a :class:`Level` of its own
    (the same number, its old id and preset), still registered, with its shipped artefacts."""

    def config(self, **overrides: Any) -> EnvConfig:
        """The level's :class:`EnvConfig`, with ``overrides`` applied on top."""
        return make_config(**{**self.env_kwargs, **overrides})


_FAST_GATES = {
    "gate_models": ("spring", "sliding"),
    "gate_theta_min_rad": 0.6,
    "gate_sliding_amplitude_m": (1.0, 1.5),
    "gate_sliding_frequency_hz": (0.8, 1.5),
    "start_distance_m": (2.0, 6.0),
}
_NOISY = {"gate_noise_position_m": 0.05, "gate_noise_velocity_mps": 0.2}
_UNKNOWN = {"cold_predictor": True, **_NOISY}
"""Level 2 v0's stressors (and the course's): an untrained predictor every episode, noise."""
_WATCHED = {"predictor_path": "pretrained"}
"""The task of a level whose predictor watched that level's gates before flying (60 s,
through the level's own sensing noise; shipped in :mod:`hympc_env.pretrained`)."""
_WINDY = {
    "wind_mean_mps2": 2.0,
    "wind_gust_mps2": 1.5,
    "thrust_factor_range": (0.75, 0.95),
    "gate_noise_position_m": 0.1,
    "gate_noise_velocity_mps": 0.4,
}
_GUSTY = {
    "wind_mean_mps2": 1.5,
    "wind_gust_mps2": 1.0,
    "thrust_factor_range": (0.9, 1.0),
    "gate_noise_position_m": 0.1,
    "gate_noise_velocity_mps": 0.4,
}
"""Level 4 v1's stressors: level 4 v0's wind and motor, milder (calibration, docs/BENCHMARK.md)."""
_COURSE = {
    "n_gates": 5,
    "gate_models": ("planar", "axial", "spring", "spherical", "sliding"),
    "gate_theta_min_rad": 0.3,
    "gate_spring_per_s2": 35.0,
    "gate_spherical_tilt_max_rad": 0.4,
    "gate_sliding_amplitude_m": (0.8, 1.2),
    "gate_sliding_frequency_hz": (0.5, 1.0),
    "thrust_factor_range": None,
    "course_spacing_m": (5.0, 6.5),
    "course_offset_y_m": 0.5,
    "course_offset_z_m": 0.3,
}

_COURSE_V1 = {
    **{k: v for k, v in _COURSE.items() if k != "gate_spherical_tilt_max_rad"},
    "gate_models": ("planar", "axial", "spring", "sliding"),
    "course_models_in_order": True,
    "course_spacing_m": (6.5, 8.0),
    "gate_sliding_amplitude_m": (0.5, 0.8),
    "gate_sliding_frequency_hz": (0.4, 0.8),
}
"""The course of v1 (calibration, docs/BENCHMARK.md): four gate models in a fixed order
(planar, axial, spring, sliding, planar), so that each gate's predictor watches one model;
no spherical gate; the gates 6.5-8 m apart and the slide gentler (0.5-0.8 m, 0.4-0.8 Hz)."""

LEVELS: tuple[Level, ...] = (
    Level(
        0,
        "SwingingGate-v1",
        "the paper's task: one planar pendulum gate, pre-trained predictor",
        task_kwargs={"predictor_path": "pretrained"},
        previous_ids=("SwingingGate-v0",),
    ),
    Level(
        1,
        "SwingingGateAgile-v1",
        "gates too fast to follow (a spring pendulum at 1.4 Hz, a driven slide) and short starts",
        dict(_FAST_GATES),
        task_kwargs={"predictor_path": "pretrained"},
        previous_ids=("SwingingGateAgile-v0",),
    ),
    Level(
        2,
        "SwingingGateUnknown-v1",
        "level 1 seen through noisy sensors (gate position 0.05 m, velocity 0.2 m/s): the "
        "predictor watched this level's gates through the same noise, and every gate state the "
        "predictor, the MPC and the agent get is noisy",
        {**_FAST_GATES, **_NOISY},
        task_kwargs=dict(_WATCHED),
        previous_worlds=(
            Level(
                2,
                "SwingingGateUnknown-v0",
                "level 1 with an unknown gate: the predictor starts every episode untrained, the "
                "gate is seen with noise",
                {**_FAST_GATES, **_UNKNOWN},
            ),
        ),
    ),
    Level(
        3,
        "SwingingGateCourse-v1",
        "a 5-gate course of four gate models in a fixed order (planar, axial, spring, sliding, "
        "planar; the fast ones slower) 6.5-8 m apart with random offsets, level 2's sensing "
        "noise, no wind, full thrust: each gate's predictor watched that gate's model through "
        "the noise",
        {**_FAST_GATES, **_NOISY, **_COURSE_V1},
        max_episode_steps=500,
        task_kwargs=dict(_WATCHED),
        previous_worlds=(
            Level(
                3,
                "SwingingGateCourse-v0",
                "a 5-gate course of every gate model (planar, axial, spring, spherical, sliding; "
                "the fast ones somewhat slower, the spherical one tilted less), each drawn per "
                "gate, at random spacing and offsets, with level 2's untrained predictor, level "
                "4's wind and noise, full thrust",
                {**_FAST_GATES, **_UNKNOWN, **_WINDY, **_COURSE},
                max_episode_steps=500,
            ),
        ),
    ),
    Level(
        4,
        "SwingingGateWindy-v1",
        "level 2 with wind (a mean of up to 1.5 m/s^2 and 1.0 m/s^2 gusts), a weaker motor "
        "(thrust factor 0.9-1.0) and twice the sensing noise (the predictor watched through it)",
        {**_FAST_GATES, **_GUSTY},
        task_kwargs=dict(_WATCHED),
        previous_worlds=(
            Level(
                4,
                "SwingingGateWindy-v0",
                "level 2 v0 with wind (a mean of 2 m/s^2 and 1.5 m/s^2 gusts), a weaker motor "
                "(thrust factor 0.75-0.95) and twice the sensing noise",
                {**_FAST_GATES, **_UNKNOWN, **_WINDY},
            ),
        ),
    ),
)
"""Every level, by number."""

LEVEL_IDS = {
    **{env_id: level for level in LEVELS for env_id in (level.env_id, *level.previous_ids)},
    **{old.env_id: old for level in LEVELS for old in level.previous_worlds},
}
"""Every id of a level, its previous versions included, -> the level (a previous version
with another world -> that version's own :class:`Level`)."""


def get_level(name: str | int) -> Level:
    """The level with this number or id (``3``, ``"3"``, ``"SwingingGateWindy-v1"``, or with
    the ``hympc_env:`` prefix). A number is the current version; a previous version's id
    names its level, or, where that version's world was different, that version
    (:attr:`Level.previous_worlds`)."""
    key = str(name).removeprefix("hympc_env:")
    if key.isdigit() and int(key) < len(LEVELS):
        return LEVELS[int(key)]
    if key in LEVEL_IDS:
        return LEVEL_IDS[key]
    valid = ", ".join(f"{lv.number} ({lv.env_id})" for lv in LEVELS)
    raise ValueError(f"unknown level {name!r}; choose one of {valid}")


__all__ = ["LEVELS", "LEVEL_IDS", "Level", "get_level"]
