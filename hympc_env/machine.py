"""What kind of machine this is, for the floats' sake: an episode is the same bit for bit only
on the same kind (numpy's transcendental functions take Intel's SVML where the CPU has AVX-512
and the C library's elsewhere, and BLAS and torch pick their kernels by CPU; see
``tests/reference/record_level0.py``). Long jobs record it, so that a result says where it was
computed (``hympc-train leaderboard`` writes it into each job's log and into a pack)."""

from __future__ import annotations

import platform
from pathlib import Path


def simd_level() -> str | None:
    """``"avx512_skx"`` where numpy uses SVML (AVX-512), ``"x86_v3"`` on AVX2 machines without
    AVX-512, None elsewhere (a kind with no recorded reference)."""
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_features__ as features
    if features.get("AVX512_SKX"):
        return "avx512_skx"
    if features.get("AVX2") and features.get("FMA3"):
        return "x86_v3"
    return None


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``; ``platform.processor()`` elsewhere)."""
    info = Path("/proc/cpuinfo")
    if info.is_file():
        for line in info.read_text(errors="replace").splitlines():
            if line.startswith("model name"):
                return line.partition(":")[2].strip()
    return platform.processor() or platform.machine()


def describe() -> str:
    """One line: the CPU and numpy's SIMD kind, e.g. ``Intel(R) Xeon(R) Processor, numpy SIMD
    avx512_skx``."""
    return f"{cpu_model()}, numpy SIMD {simd_level() or 'other'}"


__all__ = ["cpu_model", "describe", "simd_level"]
