"""The generic checks of every configuration section of both packages: types (the subset of
``typing`` that configs use), ranges beside their fields (:func:`ranged`: ``"> 0"``,
``"[0, 1)"``...), coercion of YAML/CLI values, and :class:`ConfigError`, whose message names
the offending key. :mod:`hympc_env.config` and :mod:`hympc_train.config` check their fields
with :func:`check_fields`.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
import types
import typing
from typing import Any, Literal

import numpy as np


class ConfigError(ValueError):
    """A configuration key or value is not valid; the message names it.

    ``key`` is the offending field (None for a whole-config problem) and ``reason`` the message
    without the field's name, so that a loader can say where the value came from
    (``configs/x.yaml:12: env.dt_s: must be > 0, got 0``).
    """

    def __init__(self, message: str, key: str | None = None, reason: str | None = None) -> None:
        super().__init__(message)
        self.key = key
        self.reason = message if reason is None else reason


class UnknownArgumentError(ConfigError, TypeError):
    """Keyword arguments that no configuration field has: a :class:`ConfigError` that is also
    a ``TypeError`` worded as Python words it ("got an unexpected keyword argument 'x'"), as
    any function reports an unknown keyword. Libraries that try a keyword and drop it when the
    env does not take it (torchrl's ``GymEnv`` passes ``frameskip``) recognise it so."""


def first_line(exc: BaseException) -> str:
    """The first line of an exception's message (its type's name if it has none)."""
    return (str(exc).strip().splitlines() or [type(exc).__name__])[0]


def field_error(name: str, reason: str, what: str = "environment argument") -> ConfigError:
    """``ConfigError("<what> 'name' <reason>")`` with its key and reason."""
    return ConfigError(f"{what} {name!r} {reason}", key=name, reason=reason)


def describe_type(hint: Any) -> str:
    """The values a type hint allows, in words (for error messages)."""
    origin = typing.get_origin(hint)
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(hint))
    if origin in _UNION_TYPES:
        args = typing.get_args(hint)
        words = [describe_type(a) for a in args if a is not type(None)]
        return " or ".join(words) + (" or null" if type(None) in args else "")
    if origin is tuple:
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_plural(args[0])}"
        if len(set(args)) == 1:
            return f"a list of {len(args)} {_plural(args[0])}"
        return "a list [" + ", ".join(describe_type(a) for a in args) + "]"
    return {float: "a number", int: "an integer", bool: "true or false", str: "a string"}.get(
        hint, getattr(hint, "__name__", str(hint))
    )


def _plural(hint: Any) -> str:
    return {float: "numbers", int: "integers", str: "strings"}.get(hint, describe_type(hint))


_RANGE = re.compile(r"\s*(?:(>=|>|<=|<)\s*(\S+)|([\[(])\s*(\S+)\s*,\s*(\S+)\s*([\])]))\s*")


def check_range(value: Any, spec: str) -> bool:
    """Whether the number ``value`` (every entry of a tuple) satisfies ``spec``: ``"> 0"``,
    ``">= 1"``, ``"<= 1"``, ``"[0, 1)"``, ``"(0, 1]"``...; None always does (types say
    whether None is allowed)."""
    if value is None:
        return True
    if isinstance(value, tuple):
        return all(check_range(v, spec) for v in value)
    m = _RANGE.fullmatch(spec)
    if m is None:
        raise ValueError(f"bad range spec {spec!r}")
    if m.group(1):
        bound = float(m.group(2))
        return {">=": value >= bound, ">": value > bound, "<=": value <= bound, "<": value < bound}[
            m.group(1)
        ]
    lo, hi = float(m.group(4)), float(m.group(5))
    above = value >= lo if m.group(3) == "[" else value > lo
    below = value <= hi if m.group(6) == "]" else value < hi
    return above and below


def ranged(default: Any, spec: str) -> Any:
    """A dataclass field with ``default`` and its range ``spec`` beside it (a :func:`check_range`
    spec, ``"> 0"``, ``"[0, 1)"``...), which :func:`check_fields` checks."""
    if _RANGE.fullmatch(spec) is None:
        raise ValueError(f"bad range spec {spec!r}")
    return dataclasses.field(default=default, metadata={"range": spec})


def field_ranges(cls: type) -> dict[str, str]:
    """The ranges of a dataclass's fields (:func:`ranged`), by name."""
    return {f.name: f.metadata["range"] for f in dataclasses.fields(cls) if "range" in f.metadata}


def check_fields(obj: Any, what: str, prefix: str = "") -> None:
    """The one field check of every config section: each field's type (finite numbers), and
    the range beside it (:func:`ranged`); raises :func:`field_error` naming ``what`` and the
    field (as ``prefix + name``: a gate model's parameter is named by its env keyword)."""
    hints = typing.get_type_hints(type(obj))
    ranges = field_ranges(type(obj))
    for name, hint in hints.items():
        if name.isupper() or typing.get_origin(hint) is typing.ClassVar:
            continue
        value = getattr(obj, name)
        key = prefix + name
        if not _type_ok(value, hint):
            raise field_error(key, f"must be {describe_type(hint)}, got {value!r}", what)
        numbers_in = value if isinstance(value, tuple) else (value,)
        if any(isinstance(v, float) and not math.isfinite(v) for v in numbers_in):
            raise field_error(key, f"must be finite, got {value!r}", what)
        if name in ranges and not check_range(value, ranges[name]):
            each = " (each entry)" if isinstance(value, tuple) else ""
            raise field_error(key, f"must be {ranges[name]}{each}, got {value!r}", what)


_UNION_TYPES = (typing.Union, types.UnionType)


def coerce_value(hint: Any, value: Any) -> Any:
    """Convert YAML/CLI-friendly values (lists, ints or numpy scalars for floats) to the
    type ``hint``; anything else is left for validation to reject."""
    origin = typing.get_origin(hint)
    if origin in _UNION_TYPES and isinstance(value, list | tuple | np.ndarray):
        tuples = [a for a in typing.get_args(hint) if typing.get_origin(a) is tuple]
        if tuples:
            return coerce_value(tuples[0], value)
    if origin is tuple and isinstance(value, list | tuple | np.ndarray):
        args = typing.get_args(hint)
        return tuple(_to_number(v, float in args) for v in value)
    wants_float = hint is float or (origin in _UNION_TYPES and float in typing.get_args(hint))
    wants_int = hint is int or (origin in _UNION_TYPES and int in typing.get_args(hint))
    if wants_float or wants_int:
        return _to_number(value, wants_float)
    return value


_EXPONENT_FLOAT = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)[eE][+-]?\d+")
"""``1e-5``: a float in YAML 1.2 and Python, a string to PyYAML (YAML 1.1 wants ``1.0e-5``)."""


def _to_number(value: Any, as_float: bool) -> Any:
    if isinstance(value, bool | np.bool_):
        return value
    if as_float and isinstance(value, str) and _EXPONENT_FLOAT.fullmatch(value.strip()):
        return float(value)
    if as_float and isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    return value


def check_type(value: Any, hint: Any) -> bool:
    """Whether ``value`` fits the type hint ``hint`` (the subset of typing used in configs)."""
    return _type_ok(value, hint)


def _type_ok(value: Any, hint: Any) -> bool:
    origin = typing.get_origin(hint)
    if origin is Literal:
        return value in typing.get_args(hint)
    if origin in _UNION_TYPES:
        return any(_type_ok(value, arg) for arg in typing.get_args(hint))
    if hint is type(None):
        return value is None
    if hint is Any:
        return True
    if origin is dict:
        key, item = typing.get_args(hint) or (Any, Any)
        return isinstance(value, dict) and all(
            _type_ok(k, key) and _type_ok(v, item) for k, v in value.items()
        )
    if origin is tuple:
        args = typing.get_args(hint)
        if not isinstance(value, tuple):
            return False
        if len(args) == 2 and args[1] is Ellipsis:
            return all(_type_ok(v, args[0]) for v in value)
        return len(value) == len(args) and all(_type_ok(v, a) for v, a in zip(value, args, strict=True))
    if hint is float:
        return isinstance(value, float | int) and not isinstance(value, bool)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if hint is bool:
        return isinstance(value, bool)
    if hint is str:
        return isinstance(value, str)
    return isinstance(value, hint)


__all__ = [
    "ConfigError",
    "check_fields",
    "check_range",
    "check_type",
    "coerce_value",
    "describe_type",
    "field_error",
    "field_ranges",
    "first_line",
    "ranged",
]
