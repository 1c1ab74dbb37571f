"""Compiled element-wise kernels of the mlp gate predictor (:mod:`hympc_env.predictors`).

Each kernel computes exactly the floats of the numpy expression it replaces (the same
IEEE operations in the same order, the same libm ``expm1``; ``tests/test_predictors.py``
checks them bit for bit), so the predictor's results do not change, only its speed:

- :func:`bias_elu`: ``h + b`` then ELU, ``where(z > 0, z, expm1(minimum(z, 0)))``, in place,
  over the rows in parallel (the 256-wide hidden layers of a vector env's roll-out: the
  ``expm1`` of half a million pre-activations per step was half of the roll-out's time);
- :func:`welford_rows`: the running mean and squared deviations updated by Q rows in turn.

The matrix products stay with numpy's BLAS, whose floats depend on the product's shape.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np


@nb.njit(cache=True, nogil=True, inline="always")
def _elu(z: float) -> float:
    # numpy: where(z > 0, z, expm1(minimum(z, 0.0))); minimum(-0.0, 0.0) is 0.0, NaN stays NaN
    if z > 0.0:
        return z
    return math.expm1(z if (z < 0.0 or z != z) else 0.0)


@nb.njit(cache=True, nogil=True)
def _bias_elu_rows(h: np.ndarray, b: np.ndarray, lo: int, hi: int) -> None:
    for r in range(lo, hi):
        for j in range(h.shape[1]):
            h[r, j] = _elu(h[r, j] + b[j])


@nb.njit(cache=True, nogil=True)
def _bias_elu_serial(h: np.ndarray, b: np.ndarray) -> None:
    _bias_elu_rows(h, b, 0, h.shape[0])


@nb.njit(cache=True, nogil=True, parallel=True)
def _bias_elu_parallel(h: np.ndarray, b: np.ndarray, chunks: int) -> None:
    n = h.shape[0]
    for c in nb.prange(chunks):
        _bias_elu_rows(h, b, c * n // chunks, (c + 1) * n // chunks)


PARALLEL_ROWS = 32
"""Row count from which :func:`bias_elu` runs on several threads (below it, one)."""


def bias_elu(h: np.ndarray, b: np.ndarray, threads: int | None = 1) -> np.ndarray:
    """``ELU(h + b)`` in place (h (N, W) C-contiguous float64, b (W,)); returns ``h``. With
    ``threads > 1`` (None: all of numba's) and at least :data:`PARALLEL_ROWS` rows, the rows
    are split over up to ``threads`` numba threads (each element's floats are the same)."""
    threads = nb.config.NUMBA_NUM_THREADS if threads is None else int(threads)
    threads = min(threads, nb.config.NUMBA_NUM_THREADS, h.shape[0] // (PARALLEL_ROWS // 2) or 1)
    if threads > 1 and h.shape[0] >= PARALLEL_ROWS:
        nb.set_num_threads(threads)
        _bias_elu_parallel(h, b, threads)
    else:
        _bias_elu_serial(h, b)
    return h


@nb.njit(cache=True, nogil=True)
def welford_rows(count: int, mean: np.ndarray, m2: np.ndarray, rows: np.ndarray) -> int:
    """Welford's update by each row of ``rows`` (Q, D) in turn, in place; returns the new
    count. Row by row it is ``delta = x - mean; mean += delta / count; m2 += delta * (x - mean)``."""
    for r in range(rows.shape[0]):
        count += 1
        for d in range(mean.shape[0]):
            delta = rows[r, d] - mean[d]
            mean[d] += delta / count
            m2[d] += delta * (rows[r, d] - mean[d])
    return count


__all__ = ["PARALLEL_ROWS", "bias_elu", "welford_rows"]
