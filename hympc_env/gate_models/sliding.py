"""``sliding``: a driven gate that slides along its own width (SPEC section 10).

    y(t) = A sin(phi(t)),   z(t) = A_z cos(phi(t)),   phi(t) = 2 pi f t + phi_0

about its anchor (the centre at rest), with the amplitude ``A ~ U[A_min, A_max]`` (m), the
frequency ``f ~ U[f_min, f_max]`` (Hz), the phase ``phi_0 ~ U[0, 2 pi)`` and the vertical
amplitude ``A_z ~ U[-A_z,max, A_z,max]`` (m; 0 by default: a purely lateral slide) drawn per
episode and never shown to the controller. The opening stays upright (normal +x).

State ``[phi (rad), omega = 2 pi f (rad/s), A (m), A_z (m)]``. The phase advances exactly
(``phi' = omega`` is what RK4 integrates without error, so no sub-steps are needed). A pose
does not reveal ``A``, ``f`` or ``A_z``: the oracle is told the state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from hympc_env.gate_models.base import GateModel
from hympc_env.validation import field_error, ranged


@dataclass(frozen=True)
class SlidingParams:
    """The ``sliding`` gate's own parameters (keywords ``gate_sliding_<field>``)."""

    amplitude_m: tuple[float, float] = (0.5, 1.0)
    """Lateral amplitude A ~ U[min, max] per episode (m; 0 <= min <= max)."""
    frequency_hz: tuple[float, float] = (0.5, 1.0)
    """Frequency f ~ U[min, max] per episode (Hz; 0 < min <= max)."""
    vertical_m: float = ranged(0.0, ">= 0")
    """Vertical amplitude A_z ~ U[-max, max] per episode (m; 0 = lateral only)."""


@dataclass(frozen=True)
class SlidingGate(GateModel):
    """anchor: centre at rest (m); amplitude_m, frequency_hz: (min, max) ranges;
    vertical_m: largest |A_z| (m)."""

    anchor: tuple[float, float, float]
    amplitude_m: tuple[float, float] = (0.5, 1.0)
    frequency_hz: tuple[float, float] = (0.5, 1.0)
    vertical_m: float = 0.0

    name: ClassVar[str] = "sliding"
    state_dim: ClassVar[int] = 4
    fixed_normal: ClassVar[bool] = True
    params: ClassVar[type] = SlidingParams

    @classmethod
    def check_params(cls, params: SlidingParams) -> None:
        for name, low in (("amplitude_m", 0.0), ("frequency_hz", None)):
            lo, hi = getattr(params, name)
            if not (lo > 0 if low is None else lo >= low) or not lo <= hi:
                need = "0 < min <= max" if low is None else "0 <= min <= max"
                raise field_error(cls.keyword(name), f"needs {need}, got {getattr(params, name)!r}")

    @classmethod
    def from_config(cls, cfg, pivot_m):
        px, py, pz = pivot_m
        own = cfg.gate_params_of(cls.name)
        return cls((px, py, pz - cfg.gate_arm_length_m), own.amplitude_m, own.frequency_hz, own.vertical_m)

    @property
    def anchor_m(self) -> tuple[float, float, float]:
        return self.anchor

    def sample_initial(self, rng: np.random.Generator, count: int = 1) -> np.ndarray:
        amplitude = rng.uniform(*self.amplitude_m, size=count)
        omega = 2.0 * math.pi * rng.uniform(*self.frequency_hz, size=count)
        phase = rng.uniform(0.0, 2.0 * math.pi, size=count)
        vertical = rng.uniform(-self.vertical_m, self.vertical_m, size=count)
        return np.stack([phase, omega, amplitude, vertical], axis=1)

    def step(self, state: np.ndarray, dt: float, substeps: int) -> np.ndarray:
        out = np.array(state, dtype=np.float64)
        out[0] = state[0] + state[1] * dt
        return out

    def rollout_states(self, state: np.ndarray, dt: float, n_steps: int, substeps: int) -> np.ndarray:
        states = np.tile(np.asarray(state, dtype=np.float64), (n_steps + 1, 1))
        states[:, 0] = state[0] + state[1] * dt * np.arange(n_steps + 1)
        return states

    def pose(self, state: np.ndarray) -> np.ndarray:
        state = np.asarray(state, dtype=np.float64)
        phase, omega, amplitude, vertical = (state[..., i] for i in range(4))
        s, c = np.sin(phase), np.cos(phase)
        out = np.zeros(state.shape[:-1] + (10,))
        out[..., 0] = self.anchor[0]
        out[..., 1] = self.anchor[1] + amplitude * s
        out[..., 2] = self.anchor[2] + vertical * c
        out[..., 4] = amplitude * omega * c
        out[..., 5] = -vertical * omega * s
        out[..., 6] = 1.0
        return out
