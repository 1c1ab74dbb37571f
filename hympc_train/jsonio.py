"""Standard JSON out of every file the project writes: no bare ``NaN`` or ``Infinity``.

Python's ``json`` writes non-finite floats as ``NaN`` / ``Infinity``, which strict JSON
readers (JavaScript, jq, ``json.loads(..., parse_constant=...)`` that raises) reject. Every
summary and episode log goes through :func:`dumps` instead: a non-finite float is written as
``null``, which means *missing*: a gate never crossed (its error and time are ``inf`` in the
env's info), or a mean over no values (no successful episode: ``time_mean_s``). Readers of
the project's own logs turn ``null`` back with :func:`number` (``inf`` for a gate's error and
time, which keeps ``error < radius`` the success test).
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np


def finite(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by None (recursively through dicts,
    lists, tuples and numpy arrays and scalars, which become Python values)."""
    if isinstance(obj, dict):
        return {k: finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [finite(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return finite(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def dumps(obj: Any, **kwargs: Any) -> str:
    """``json.dumps`` of :func:`finite` ``(obj)``, refusing any non-finite float left."""
    return json.dumps(finite(obj), allow_nan=False, **kwargs)


def number(value: Any, missing: float = math.nan) -> float:
    """A float read back from :func:`dumps`' output: ``null`` (None) is ``missing``."""
    return missing if value is None else float(value)


def strict_loads(text: str) -> Any:
    """``json.loads`` that raises ``ValueError`` on ``NaN``, ``Infinity`` and ``-Infinity``
    (what a strict JSON reader does; the tests read every output file with it)."""

    def refuse(constant: str) -> Any:
        raise ValueError(f"not standard JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


__all__ = ["dumps", "finite", "number", "strict_loads"]
