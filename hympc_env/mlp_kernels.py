"""Compiled element-wise kernels of the mlp gate predictor (:mod:`hympc_env.predictors`).

Each kernel computes exactly the floats of the numpy expression it replaces (the same
IEEE operations in the same order; ``tests/test_mlp_predictor.py`` checks them bit for bit),
so the predictor's results do not change, only its speed:

- :func:`bias_elu`: ``h + b`` then ELU, ``where(z > 0, z, expm1(minimum(z, 0)))``, in place,
  over the rows in parallel (the 256-wide hidden layers of a vector env's roll-out: the
  ``expm1`` of half a million pre-activations per step was half of the roll-out's time). The
  compiled kernel calls the C library's ``expm1``, which is numpy's own on most machines; where
  numpy has a faster one of its own (Intel's SVML, on CPUs with AVX-512), whose last bits
  differ, a check at first use sees it and numpy's expression is used instead
  (:func:`compiled_elu_matches_numpy`);
- :func:`welford_rows`: the running mean and squared deviations updated by Q rows in turn.

The matrix products stay with numpy's BLAS, whose floats depend on the product's shape.
"""

from __future__ import annotations

import functools
import math

import numba as nb
import numpy as np

from hympc_env.kernel_cache import compile_like, max_threads, run_parallel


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


def _numpy_elu(z: np.ndarray) -> np.ndarray:
    return np.where(z > 0, z, np.expm1(np.minimum(z, 0.0)))


@functools.cache
def compiled_elu_matches_numpy() -> bool:
    """Whether the compiled ELU gives numpy's floats on this machine, bit for bit, on a
    sample of 20,000 values over 600 orders of magnitude and the special ones (numpy's
    ``expm1`` is the C library's unless numpy was built with a vectorised one for this CPU)."""
    rng = np.random.default_rng(20261217)
    sample = np.concatenate(
        [
            -np.exp(rng.uniform(-690.0, 6.6, 10_000)),
            rng.normal(size=10_000),
            [0.0, -0.0, np.nan, np.inf, -np.inf, 5e-324, -5e-324, -745.2, -1e308, 1e-300],
        ]
    )[None]
    expected = _numpy_elu(sample)
    got = sample.copy()
    _bias_elu_serial(got, np.zeros(sample.shape[1]))
    return bool(np.array_equal(got.view(np.int64), expected.view(np.int64)))


def bias_elu(h: np.ndarray, b: np.ndarray, threads: int | None = 1) -> np.ndarray:
    """``ELU(h + b)`` in place (h (N, W) C-contiguous float64, b (W,)); returns ``h``. With
    ``threads > 1`` (None: all of numba's) and at least :data:`PARALLEL_ROWS` rows, the rows
    are split over up to ``threads`` numba threads (each element's floats are the same).
    Where the compiled kernel would not give numpy's floats (:func:`compiled_elu_matches_numpy`)
    numpy's expression computes it."""
    if not compiled_elu_matches_numpy():
        h += b
        h[...] = _numpy_elu(h)
        return h
    threads = max_threads() if threads is None else int(threads)
    threads = min(threads, max_threads(), h.shape[0] // (PARALLEL_ROWS // 2) or 1)
    if threads > 1 and h.shape[0] >= PARALLEL_ROWS:
        run_parallel(_bias_elu_parallel, threads, h, b, threads)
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


__all__ = ["PARALLEL_ROWS", "bias_elu", "compiled_elu_matches_numpy", "welford_rows"]


KERNELS = (_bias_elu_serial, _bias_elu_parallel, welford_rows)
"""The kernels called from Python (:func:`hympc_env.kernel_cache.ensure_compiled`)."""


def warm_up() -> None:
    """Compile every kernel of :data:`KERNELS`: the serial ones by running them once on a small
    array, the parallel one for the same types without running it (no thread pool before a fork)."""
    compiled_elu_matches_numpy()
    rows = np.zeros((PARALLEL_ROWS, 4))
    bias_elu(rows, np.zeros(4), 1)
    compile_like(_bias_elu_parallel, (*_bias_elu_serial.signatures[0], nb.types.int64))
    welford_rows(0, np.zeros(4), np.zeros(4), rows)
