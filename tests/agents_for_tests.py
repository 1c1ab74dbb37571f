"""Entry-point agents for the tests (``agents_for_tests:make_constant_agent`` and friends)."""

from __future__ import annotations

import numpy as np


class ConstantAgent:
    """Always passes (lambda = 0) with t_p = 0.5 T_p: action (-1, 0)."""

    def predict(self, obs: np.ndarray) -> np.ndarray:
        assert obs.shape == (20,)
        return np.array([-1.0, 0.0], dtype=np.float32)


class NaNAgent:
    def predict(self, obs: np.ndarray) -> np.ndarray:
        return np.array([np.nan, 0.0])


def make_constant_agent() -> ConstantAgent:
    return ConstantAgent()


def make_nan_agent() -> NaNAgent:
    return NaNAgent()


def make_nothing() -> object:
    return object()
