"""The vector env's infos: Gymnasium's dict of arrays, built once per key.

Gymnasium's vector envs merge each env's info dict with ``VectorEnv._add_info``, one call per
env and key (a few hundred small numpy writes per step of 64 envs). :func:`merge_infos` builds
the same dict from all envs' infos at once: for every key an array of ``num_envs`` (its dtype
chosen from the first env's value, as ``_add_info`` does: a number's type, an array's dtype and
shape, else objects) and its boolean mask ``_key``; nested dicts recursively; ``final_obs`` as
an object array. ``tests/test_vector_env.py`` checks it against ``_add_info`` on real steps.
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
        elif type(first) in (int, float, bool) or issubclass(type(first), np.number):
            array = np.zeros(num_envs, dtype=type(first))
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


def _objects(num_envs: int, entries: list[tuple[int, Any]]) -> np.ndarray:
    array = np.full(num_envs, fill_value=None, dtype=object)
    for index, value in entries:
        array[index] = value
    return array


__all__ = ["merge_infos"]
