"""Gate models (SPEC section 10): one interface, one module per model, one registry.

| name | module | motion |
| --- | --- | --- |
| ``planar`` | ``pendulum`` | the paper's pendulum, swinging in y-z (level 0) |
| ``axial`` | ``pendulum`` | the pendulum swinging in x-z: the plane comes, goes and pitches |
| ``spring`` | ``pendulum`` | the planar pendulum with a torsion spring: same swing, shorter period |
| ``spherical`` | ``spherical`` | a 2-DOF pendulum: orbits, the plane tilts |
| ``sliding`` | ``sliding`` | driven along its width; amplitude, frequency, phase drawn per episode |

Add a model: write a :class:`~hympc_env.gate_models.base.GateModel` subclass in a module of
its own and add it to :data:`GATE_MODELS`; ``EnvConfig.gate_models`` accepts its name.
"""

from __future__ import annotations

from hympc_env.gate_models.base import Gate, GateModel, body_axes, opening_corners, point_in_opening
from hympc_env.gate_models.pendulum import AxialGate, PlanarGate, SpringGate
from hympc_env.gate_models.sliding import SlidingGate
from hympc_env.gate_models.spherical import SphericalGate

GATE_MODELS: dict[str, type[GateModel]] = {
    cls.name: cls for cls in (PlanarGate, AxialGate, SpringGate, SphericalGate, SlidingGate)
}
"""Gate model classes by name."""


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
    "make_gate_model",
    "opening_corners",
    "point_in_opening",
]
