"""A minimal outside agent for ``hympc-train eval --agent examples/constant_agent.py:make_agent``.

Any object with ``predict(obs) -> action`` works: ``obs`` is the env's 20-vector, the
action is in [-1, 1]^2 and maps affinely to ``lambda in [0, 1]`` and ``t_p in [0, 1] s``.
This one always asks for pure passing (lambda = 0) at t_p = 0.6 s from now.
"""

from __future__ import annotations

import numpy as np


class ConstantAgent:
    def __init__(self, lam: float = 0.0, t_p_s: float = 0.6, horizon_s: float = 1.0) -> None:
        self.action = np.array([2 * lam - 1, 2 * t_p_s / horizon_s - 1], dtype=np.float32)

    def predict(self, obs: np.ndarray) -> np.ndarray:
        return self.action


def make_agent() -> ConstantAgent:
    return ConstantAgent()
