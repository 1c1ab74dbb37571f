"""Level 0 stays exactly as it was (SPEC section 10): replay the recorded reference episodes.

``tests/reference/level0_episodes.npz`` was written by ``tests/reference/record_level0.py``
before the gate models, stressors and levels existed. Every observation, reward, action and
per-gate traversal figure (and, for the planning cases, every candidate's ``R(Gamma)``) must
come out bit for bit the same. numpy's transcendental functions round differently with and
without AVX-512, so each kind of machine has its own recording (``reference_file`` there);
on a machine of neither kind the test is skipped.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

REFERENCE = Path(__file__).parent / "reference"
_spec = importlib.util.spec_from_file_location("record_level0", REFERENCE / "record_level0.py")
record = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(record)
FILE = record.reference_file()
STORED = np.load(FILE) if FILE is not None else None


@pytest.mark.parametrize("case", record.CASES, ids=[c[0] for c in record.CASES])
def test_level0_episode_is_bit_for_bit_unchanged(case):
    if STORED is None:
        pytest.skip("no level-0 recording for this kind of CPU (numpy's SIMD level)")
    name, env_id, kwargs, seed, options, mode = case
    episode = record.fly(env_id, kwargs, seed, options, mode)
    assert episode and record.mismatches(STORED, name, episode) == []
