"""The gate-model interface (SPEC section 10) and the geometry every gate shares.

A gate model owns its physics: an internal state vector (float64, ``state_dim`` entries, e.g.
``[theta, theta']`` for a pendulum), an initial-state sampler, a step (RK4 with the
simulator's sub-steps) and the gate *pose* the state implies. A pose uses the drone's
10-vector layout, world frame: ``[centre position (3, m), centre velocity (3, m/s),
orientation quaternion (w, x, y, z), gate body to world]``. The gate's body axes are:
x = the plane's normal (the drone crosses from -x to +x), y = the opening's width, z = its
height. Everything else (predictors, the oracle, traversal, rendering, the MPC references,
prediction accuracy) reads poses and the methods below, never a model's internals.

Adding a model is one module with a :class:`GateModel` subclass and one entry in
:data:`hympc_env.gate_models.GATE_MODELS`. A model with parameters of its own declares them
in a frozen dataclass (:attr:`GateModel.params`: defaults, ranges beside the fields with
:func:`~hympc_env.validation.ranged`, units in the names) and reads them in
:meth:`GateModel.from_config` with ``cfg.gate_params_of(name)``; field ``f`` of model
``name`` is then the env keyword ``gate_<name>_<f>`` of ``gym.make`` and of a config's
``env`` section, checked against its range with a one-line error naming that keyword.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

POSE_DIM = 10
E_X = np.array([1.0, 0.0, 0.0])


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (..., 3) by unit quaternions ``q`` (..., 4) (w, x, y, z)."""
    q = np.asarray(q, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def body_axes(poses: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The gate's body axes in the world frame for poses (..., 10): (normal, width axis,
    height axis), each (..., 3). Quaternions are normalised first (predicted poses may drift)."""
    q = np.asarray(poses, dtype=np.float64)[..., 6:10]
    q = q / np.maximum(np.linalg.norm(q, axis=-1, keepdims=True), 1e-12)
    eye = np.eye(3)
    return tuple(quat_rotate(q, np.broadcast_to(eye[i], q.shape[:-1] + (3,))) for i in range(3))


def opening_corners(pose: np.ndarray, width_m: float, height_m: float) -> np.ndarray:
    """World coordinates (5, 3) of the opening's corners (closed loop) for drawing.

    The opening spans ``width_m`` along the gate's own y axis and ``height_m`` along its z.
    """
    _, axis_y, axis_z = body_axes(pose)
    hw, hh = 0.5 * width_m, 0.5 * height_m
    offsets = [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh), (-hw, -hh)]
    return np.array([pose[:3] + a * axis_y + b * axis_z for a, b in offsets])


def point_in_opening(point: np.ndarray, pose: np.ndarray, width_m: float, height_m: float) -> bool:
    """Whether a world ``point`` on the gate plane lies inside the rectangular opening
    (measured along the gate's own width and height axes)."""
    _, axis_y, axis_z = body_axes(pose)
    rel = np.asarray(point, dtype=np.float64) - pose[:3]
    return bool(abs(rel @ axis_y) <= 0.5 * width_m and abs(rel @ axis_z) <= 0.5 * height_m)


class GateModel(ABC):
    """One gate's physics and geometry (frozen dataclasses in the subclasses).

    Subclasses set :attr:`name` and :attr:`state_dim` and implement :meth:`sample_initial`,
    :meth:`step` and :meth:`pose`; the rest has defaults.
    """

    name: ClassVar[str]
    state_dim: ClassVar[int]
    fixed_normal: ClassVar[bool] = False
    """True when the model never tilts its plane: the normal is +x for every pose (the
    controller is told the gate's geometry, not its dynamics)."""
    params: ClassVar[type | None] = None
    """The model's own parameters (a frozen dataclass), or None: field ``f`` is the env
    keyword ``gate_<name>_<f>`` (:meth:`hympc_env.config.EnvConfig.gate_params_of`)."""

    @classmethod
    def check_params(cls, params) -> None:
        """Checks across the fields of :attr:`params` beyond each field's range (raise
        :func:`~hympc_env.validation.field_error` naming the keyword, :meth:`keyword`); none
        by default."""
        return None

    @classmethod
    def keyword(cls, field: str) -> str:
        """The env keyword of parameter ``field``: ``gate_<name>_<field>``."""
        return f"gate_{cls.name}_{field}"

    @property
    @abstractmethod
    def anchor_m(self) -> tuple[float, float, float]:
        """The centre of the gate at rest (m, world frame)."""

    @property
    def mount_m(self) -> tuple[float, float, float] | None:
        """Where the gate hangs from (a pendulum's pivot), for drawing; None if it has none."""
        return None

    @abstractmethod
    def sample_initial(self, rng: np.random.Generator, count: int = 1) -> np.ndarray:
        """``count`` initial states (count, state_dim) drawn from ``rng``."""

    @abstractmethod
    def step(self, state: np.ndarray, dt: float, substeps: int) -> np.ndarray:
        """The state ``dt`` seconds later (a new array)."""

    @abstractmethod
    def pose(self, state: np.ndarray) -> np.ndarray:
        """Pose (10,) of a state (state_dim,), or poses (..., 10) of states (..., state_dim)."""

    @classmethod
    @abstractmethod
    def from_config(cls, cfg, pivot_m: tuple[float, float, float]) -> GateModel:
        """The model with the parameters of an :class:`~hympc_env.config.EnvConfig` for a
        gate hung at (or, for a gate with no pivot, resting ``gate_arm_length_m`` below)
        ``pivot_m``."""

    def apply_reset_options(self, state: np.ndarray, options: dict[str, float]) -> np.ndarray:
        """``state`` with the parts set by ``reset(options=...)`` replaced (pendulums:
        ``gate_theta_rad``, ``gate_theta_dot_radps``); other models take none."""
        raise ValueError(
            f"gate model {self.name!r} takes no initial-condition reset options {sorted(options)}"
        )

    def rollout_states(self, state: np.ndarray, dt: float, n_steps: int, substeps: int) -> np.ndarray:
        """States at ``0, dt, ..., n_steps dt`` from ``state``: (n_steps + 1, state_dim)."""
        states = [np.asarray(state, dtype=np.float64)]
        for _ in range(n_steps):
            states.append(self.step(states[-1], dt, substeps))
        return np.stack(states)

    def rollout(self, state: np.ndarray, dt: float, n_steps: int, substeps: int) -> np.ndarray:
        """Poses at ``0, dt, ..., n_steps dt`` from ``state``: (n_steps + 1, 10)."""
        return self.pose(self.rollout_states(state, dt, n_steps, substeps))

    def rest_pose(self) -> np.ndarray:
        """The pose at rest: centre at :attr:`anchor_m`, still, level."""
        pose = np.zeros(POSE_DIM)
        pose[:3] = self.anchor_m
        pose[6] = 1.0
        return pose

    def normals(self, poses: np.ndarray) -> np.ndarray:
        """Plane normals (..., 3) of poses (..., 10): the gate's body x axis (+x exactly for
        a model with :attr:`fixed_normal`)."""
        poses = np.asarray(poses, dtype=np.float64)
        if self.fixed_normal:
            return np.broadcast_to(E_X, poses.shape[:-1] + (3,))
        return body_axes(poses)[0]

    def state_from_pose(self, pose: np.ndarray) -> np.ndarray | None:
        """The state a pose implies, or None when a pose does not determine it."""
        return None

    def oracle_state(self, state: np.ndarray, pose: np.ndarray) -> np.ndarray:
        """The state the oracle predictor integrates from, given the true ``state`` and its
        ``pose``: the state itself (models whose pose determines it may read it off the pose)."""
        return np.asarray(state, dtype=np.float64)


class HangingGate(GateModel):
    """A gate on an arm of ``arm_length_m`` from a pivot ``pivot_m`` (subclasses define both):
    it rests straight below the pivot."""

    pivot_m: tuple[float, float, float]
    arm_length_m: float

    @property
    def anchor_m(self) -> tuple[float, float, float]:
        px, py, pz = self.pivot_m
        return (px, py, pz - self.arm_length_m)

    @property
    def mount_m(self) -> tuple[float, float, float]:
        return self.pivot_m


@dataclass
class Gate:
    """A gate in the world: its model and its current internal state (mutable)."""

    model: GateModel
    state: np.ndarray

    def pose(self) -> np.ndarray:
        return self.model.pose(self.state)

    def advance(self, dt: float, substeps: int) -> None:
        self.state = self.model.step(self.state, dt, substeps)
