"""Levels 1-4 stay exactly as recorded before the batched step (issue 21): replay them.

``tests/reference/levels_episodes_<kind>.npz`` was written by
``tests/reference/record_levels.py`` (single envs with random actions and with the planning
API, native vector envs of 4 across autoresets); every observation, reward, end and
traversal figure must come out bit for bit the same. One recording per kind of CPU (numpy's
SIMD level, see ``record_level0.py``); elsewhere the test is skipped.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

REFERENCE = Path(__file__).parent / "reference"
_spec = importlib.util.spec_from_file_location("record_levels", REFERENCE / "record_levels.py")
record = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(record)
FILE = record.reference_file()
STORED = np.load(FILE) if FILE is not None and FILE.is_file() else None


def _skip_without_recording() -> None:
    if STORED is None:
        pytest.skip("no levels recording for this kind of CPU (numpy's SIMD level)")


@pytest.mark.parametrize("case", record.CASES, ids=[c[0] for c in record.CASES])
def test_level_episode_is_bit_for_bit_unchanged(case):
    _skip_without_recording()
    name, env_id, kwargs, seed, options, mode = case
    episode = record.level0.fly(env_id, kwargs, seed, options, mode)
    assert episode and record.level0.mismatches(STORED, name, episode) == []


@pytest.mark.parametrize("case", record.VECTOR_CASES, ids=[c[0] for c in record.VECTOR_CASES])
def test_level_vector_env_is_bit_for_bit_unchanged(case):
    _skip_without_recording()
    name, env_id, kwargs, seed = case
    episode = record.fly_vector(env_id, kwargs, seed)
    assert episode and record.level0.mismatches(STORED, name, episode) == []
