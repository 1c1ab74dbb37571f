"""The vector env's infos: Gymnasium's dict of arrays, built once per key.

Gymnasium's vector envs merge each env's info dict with ``VectorEnv._add_info``, one call per
env and key (a few hundred small numpy writes per step of 64 envs). :func:`merge_infos` builds
the same dict from all envs' infos at once: for every key an array of ``num_envs`` (its dtype
chosen from the first env's value, as ``_add_info`` does: a number's dtype, an array's dtype and
shape, else objects) and its boolean mask ``_key``; nested dicts recursively; ``final_obs`` as
an object array. One difference: a numpy boolean (the single env's info flags are numpy
scalars) makes a bool array, where ``_add_info`` makes an object array of them.
``tests/test_vector_env.py`` checks it against ``_add_info`` on real steps.

:func:`flat_infos` keeps only numeric and boolean arrays, what RL libraries that read infos
as tensors need (torchrl's ``GymWrapper``, skrl, tianshou): a nested dict's entries become
``key/name``, string entries are left out. It is the native vector env's default.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def merge_infos(num_envs: int, items: list[tuple[int, dict[str, Any]]]) -> dict[str, Any]:
    """The vector infos of ``(env index, info)`` pairs, as ``_add_info`` applied in order."""
    by_key: dict[str, list[tuple[int, Any]]] = {}
    for index, info in items:
        for key, value in info.items():
            by_key.setdefault(key, []).append((index, value))
    out: dict[str, Any] = {}
    for key, entries in by_key.items():
        indices = np.fromiter((i for i, _ in entries), dtype=np.int64, count=len(entries))
        first = entries[0][1]
        if key == "final_obs":
            array = _objects(num_envs, entries)
        elif isinstance(first, dict):
            array = merge_infos(num_envs, entries)
        elif isinstance(first, int | float | bool | np.bool_ | np.number):
            array = np.zeros(num_envs, dtype=np.asarray(first).dtype)
            array[indices] = [v for _, v in entries]
        elif isinstance(first, np.ndarray):
            array = np.zeros((num_envs, *first.shape), dtype=first.dtype)
            array[indices] = np.stack([v for _, v in entries])
        else:
            array = _objects(num_envs, entries)
        mask = np.zeros(num_envs, dtype=np.bool_)
        mask[indices] = True
        out[key], out[f"_{key}"] = array, mask
    return out


def flat_infos(infos: dict[str, Any]) -> dict[str, Any]:
    """``infos`` (from :func:`merge_infos`) with only numeric and boolean arrays: the entries of
    a nested dict become ``key/name`` (masks ``_key/name``), string and object entries are left
    out (``mpc_status``: ``mpc_ok`` and ``mpc_iterations`` say it in numbers). Gymnasium's own
    entries stay as its convention has them: ``final_obs`` an object array of observations,
    ``final_info`` a dict, flattened within."""
    out: dict[str, Any] = {}
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        mask = infos[f"_{key}"]
        if key == "final_info":
            out[key], out[f"_{key}"] = flat_infos(value), mask
        elif key == "final_obs":
            out[key], out[f"_{key}"] = value, mask
        elif isinstance(value, dict):
            for name, entry in flat_infos(value).items():
                out[f"_{key}/{name[1:]}" if name.startswith("_") else f"{key}/{name}"] = entry
        elif value.dtype != object and value.dtype.kind not in "USV":
            out[key], out[f"_{key}"] = value, mask
    return out


def _objects(num_envs: int, entries: list[tuple[int, Any]]) -> np.ndarray:
    array = np.full(num_envs, fill_value=None, dtype=object)
    for index, value in entries:
        array[index] = value
    return array


__all__ = ["flat_infos", "merge_infos"]
