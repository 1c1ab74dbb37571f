"""The mlp gate predictor's compiled kernels and memory give exactly the floats of the numpy
code they replaced; the float32 roll-out agrees with the exact one."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hympc_env.mlp_kernels import bias_elu, welford_rows
from hympc_env.predictors import MLPPredictor, _ReplayMemory
from hympc_env.threads import limited


def _numpy_elu(z: np.ndarray) -> np.ndarray:
    return np.where(z > 0, z, np.expm1(np.minimum(z, 0.0)))


def _numpy_rollout(p: MLPPredictor, previous: np.ndarray, current: np.ndarray, n_steps: int) -> np.ndarray:
    """The roll-out as it was written in numpy before the compiled ELU (the reference)."""
    out = np.empty((current.shape[0], n_steps + 1, 10))
    out[:, 0] = current
    for k in range(n_steps):
        h = (np.concatenate([previous, current], axis=1) - p._in_mean) / p._in_std
        for i, (w, b) in enumerate(p._weights):
            h = h @ w.T + b
            if i < len(p._weights) - 1:
                h = _numpy_elu(h)
        nxt = current + (h * p._out_std + p._out_mean)
        q = nxt[:, 6:10]
        nxt[:, 6:10] = q / np.maximum(np.linalg.norm(q, axis=-1, keepdims=True), 1e-12)
        out[:, k + 1] = nxt
        previous, current = current, nxt
    return out


def _trained(rollout: str = "exact", hidden: int = 64, seed: int = 0) -> MLPPredictor:
    p = MLPPredictor(0.02, hidden=hidden, seed=seed, rollout=rollout, memory=500)
    rng = np.random.default_rng(seed)
    for _ in range(40):
        q = int(rng.integers(1, 40))
        p.learn_batch(rng.normal(size=(q, 20)), 0.05 * rng.normal(size=(q, 10)))
    return p


@pytest.mark.parametrize("scale", [1e-300, 1e-8, 0.05, 1.0, 30.0, 800.0])
@pytest.mark.parametrize("threads", [1, 2])
def test_bias_elu_is_numpys_expression_bit_for_bit(scale, threads):
    rng = np.random.default_rng(1)
    z = rng.normal(size=(70, 33)) * scale
    z[0, :9] = [0.0, -0.0, np.nan, np.inf, -np.inf, 5e-324, -5e-324, -745.2, -1e308]
    b = rng.normal(size=33) * scale
    b[:9] = 0.0
    expected = _numpy_elu(z + b)
    got = bias_elu(z.copy(), b, threads)
    assert np.array_equal(got.view(np.int64), expected.view(np.int64))  # signs of zeros, NaN bits


def test_bias_elu_falls_back_to_numpy_where_the_c_library_differs(monkeypatch):
    from hympc_env import mlp_kernels

    assert mlp_kernels.compiled_elu_matches_numpy() in (True, False)
    monkeypatch.setattr(mlp_kernels, "compiled_elu_matches_numpy", lambda: False)
    rng = np.random.default_rng(4)
    z, b = rng.normal(size=(40, 17)), rng.normal(size=17)
    expected = _numpy_elu(z + b)
    assert np.array_equal(bias_elu(z, b, 2), expected)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(1, 9), min_size=1, max_size=8), st.integers(0, 2**31))
def test_welford_rows_is_the_row_by_row_update(sizes, seed):
    rng = np.random.default_rng(seed)
    count, mean, m2 = 0, np.zeros(5), np.zeros(5)
    ref_count, ref_mean, ref_m2 = 0, np.zeros(5), np.zeros(5)
    for q in sizes:
        rows = rng.normal(size=(q, 5)) * rng.uniform(0.1, 100)
        count = welford_rows(count, mean, m2, rows)
        for x in rows:
            ref_count += 1
            delta = x - ref_mean
            ref_mean += delta / ref_count
            ref_m2 += delta * (x - ref_mean)
    assert count == ref_count and np.array_equal(mean, ref_mean) and np.array_equal(m2, ref_m2)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 12), st.lists(st.integers(1, 30), min_size=1, max_size=25))
def test_replay_memory_keeps_the_newest_in_order(capacity, batches):
    memory, reference = _ReplayMemory(capacity), []
    value = 0
    for q in batches:
        rows = np.arange(value, value + q, dtype=np.float64)
        value += q
        memory.extend(np.repeat(rows[:, None], 20, axis=1), np.repeat(rows[:, None], 10, axis=1))
        reference = (reference + list(rows))[-capacity:]
        inputs, targets = memory.arrays()
        assert list(inputs[:, 0]) == reference and list(targets[:, 3]) == reference
        idx = np.arange(len(reference))[::-1]
        assert list(memory.rows(idx)[0][:, 7]) == reference[::-1]


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 12), st.lists(st.integers(1, 30), min_size=1, max_size=12), st.integers(0, 11))
def test_a_pickled_replay_memory_holds_only_its_rows_and_goes_on_the_same(capacity, batches, cut):
    """A resume point pickles one memory per gate: only the kept rows, not the arrays
    allocated for 2 capacity + 64; the copy and the original then keep the same rows."""
    import pickle

    memory, value = _ReplayMemory(capacity), 0

    def extend(m: _ReplayMemory, q: int, start: int) -> None:
        rows = np.arange(start, start + q, dtype=np.float64)
        m.extend(np.repeat(rows[:, None], 20, axis=1), np.repeat(rows[:, None], 10, axis=1))

    cut = min(cut, len(batches))
    for q in batches[:cut]:
        extend(memory, q, value)
        value += q
    copy_ = pickle.loads(pickle.dumps(memory))
    old = _ReplayMemory.__new__(_ReplayMemory)
    old.__setstate__(dict(memory.__dict__))  # a pickle written before __getstate__
    assert len(pickle.dumps(memory)) < 8 * 31 * len(memory) + 2000
    for q in batches[cut:]:
        for m in (memory, copy_, old):
            extend(m, q, value)
        value += q
    for m in (copy_, old):
        assert len(m) == len(memory) and all(
            np.array_equal(a, b) for a, b in zip(m.arrays(), memory.arrays(), strict=True)
        )
        idx = np.arange(len(memory))[::-1]
        assert np.array_equal(m.rows(idx)[1], memory.rows(idx)[1])


@pytest.mark.parametrize("n", [1, 7, 64])
@pytest.mark.parametrize("threads", [1, 2])
def test_exact_rollout_is_the_numpy_rollout(n, threads):
    p = _trained()
    rng = np.random.default_rng(n)
    previous, current = rng.normal(size=(n, 10)), rng.normal(size=(n, 10))
    with limited(1):
        assert np.array_equal(
            p.predict_batch(previous, current, 50, threads), _numpy_rollout(p, previous, current, 50)
        )
        p.reset(current[0])
        p.observe(current[0] + 0.01)
        single = p.predict(30)
        assert np.array_equal(single, _numpy_rollout(p, current[:1], current[:1] + 0.01, 30)[0])


def test_state_dict_round_trip_continues_identically():
    p = _trained()
    q = MLPPredictor(0.02, hidden=64, seed=5, memory=500)
    q.load_state_dict(copy.deepcopy(p.state_dict()))
    rng = np.random.default_rng(2)
    x, y = rng.normal(size=(9, 20)), rng.normal(size=(9, 10))
    p.learn_batch(x, y)
    q.learn_batch(x, y)
    for (wp, bp), (wq, bq) in zip(p._weights, q._weights, strict=True):
        assert np.array_equal(wp, wq) and np.array_equal(bp, bq)
    assert np.array_equal(p.state_dict()["inputs"], q.state_dict()["inputs"])
    empty = MLPPredictor(0.02, hidden=8).state_dict()
    assert empty["inputs"].shape == (0,) and empty["targets"].shape == (0,)  # the saved format


def test_float32_rollout_agrees_and_is_deterministic():
    exact, fast = _trained("exact"), _trained("float32")
    assert all(np.array_equal(a, b) for (a, _), (b, _) in zip(exact._weights, fast._weights, strict=True))
    rng = np.random.default_rng(3)
    previous = rng.normal(size=(40, 10)) * 0.3
    current = previous + 0.01 * rng.normal(size=(40, 10))
    with limited(1):
        reference = exact.predict_batch(previous, current, 50)
        got = fast.predict_batch(previous, current, 50)
        assert np.array_equal(got, fast.predict_batch(previous, current, 50))
    assert got.dtype == np.float64
    assert np.max(np.abs(got - reference)) < 1e-4
    assert not np.array_equal(got, reference)
    with pytest.raises(ValueError, match="rollout"):
        MLPPredictor(0.02, rollout="float16")
