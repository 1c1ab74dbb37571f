"""Gate models (SPEC section 10): one interface, one module per model, one registry.

| name | module | motion |
| --- | --- | --- |
| ``planar`` | ``pendulum`` | the paper's pendulum, swinging in y-z (level 0) |
| ``axial`` | ``pendulum`` | the pendulum swinging in x-z: the plane comes, goes and pitches |
| ``spring`` | ``pendulum`` | the planar pendulum with a torsion spring: same swing, shorter period |
| ``spherical`` | ``spherical`` | a 2-DOF pendulum: orbits, the plane tilts |
| ``sliding`` | ``sliding`` | driven along its width; amplitude, frequency, phase drawn per episode |

Add a model: write a :class:`~hympc_env.gate_models.base.GateModel` subclass in a module of
its own and add it to :data:`GATE_MODELS`; ``EnvConfig.gate_models`` accepts its name. Its
own parameters (``params``, a dataclass) become the env keywords ``gate_<name>_<field>``
(:func:`gate_keywords`); ``tests/test_gate_model_added.py`` adds a model with a parameter
from its own file. Model names are identifiers (they are part of keywords).

| model | its own parameters (keywords) |
| --- | --- |
| ``spring`` | ``gate_spring_per_s2`` |
| ``spherical`` | ``gate_spherical_rate_max_radps``, ``gate_spherical_tilt_max_rad`` |
| ``sliding`` | ``gate_sliding_amplitude_m``, ``gate_sliding_frequency_hz``, ``gate_sliding_vertical_m`` |

The pendulums' shared geometry (arm length, damping, initial angles) is the env's
``gate_arm_length_m``, ``gate_damping_per_s``, ``gate_theta_*`` (every hanging gate reads it).
"""

from __future__ import annotations

import dataclasses

from hympc_env.gate_models.base import Gate, GateModel, body_axes, opening_corners, point_in_opening
from hympc_env.gate_models.pendulum import AxialGate, PlanarGate, SpringGate
from hympc_env.gate_models.sliding import SlidingGate
from hympc_env.gate_models.spherical import SphericalGate

GATE_MODELS: dict[str, type[GateModel]] = {
    cls.name: cls for cls in (PlanarGate, AxialGate, SpringGate, SphericalGate, SlidingGate)
}
"""Gate model classes by name."""


def gate_keywords() -> dict[str, tuple[str, dataclasses.Field]]:
    """Every registered model's own parameter by env keyword ``gate_<model>_<field>``:
    ``(model name, the params dataclass's field)``."""
    return {
        cls.keyword(f.name): (name, f)
        for name, cls in GATE_MODELS.items()
        if cls.params is not None
        for f in dataclasses.fields(cls.params)
    }


def make_gate_model(name: str, cfg, pivot_m: tuple[float, float, float]) -> GateModel:
    """The model ``name`` with ``cfg``'s parameters for the gate at ``pivot_m``."""
    if name not in GATE_MODELS:
        raise ValueError(f"unknown gate model {name!r}; choose one of {', '.join(GATE_MODELS)}")
    return GATE_MODELS[name].from_config(cfg, pivot_m)


__all__ = [
    "GATE_MODELS",
    "AxialGate",
    "Gate",
    "GateModel",
    "PlanarGate",
    "SlidingGate",
    "SphericalGate",
    "SpringGate",
    "body_axes",
    "gate_keywords",
    "make_gate_model",
    "opening_corners",
    "point_in_opening",
]
