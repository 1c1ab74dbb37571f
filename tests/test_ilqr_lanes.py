"""The iLQR laid out over problems (hympc_env/ilqr_lanes.py) gives every problem the scalar
kernel's results bit for bit, and the vector type under it computes the scalar operations."""

from __future__ import annotations

import gymnasium as gym
import numba as nb
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hympc_env  # noqa: F401
from hympc_env import fast_mpc, ilqr_lanes
from hympc_env.simd import vload, vmax, vmin, vsqrt, vstore

OUTPUTS = ("states", "inputs", "cost", "iterations", "converged")


def captured_problems(env_id: str, n: int, seed: int, steps: int = 3) -> dict:
    """The keyword arguments of the batched solve at step ``steps`` of a vector env of ``n``."""
    envs = gym.make_vec(env_id, num_envs=n, predictor="oracle", mpc_threads=1)
    rng = np.random.default_rng(seed)
    envs.reset(seed=seed)
    captured = {}
    inner = fast_mpc.solve_problems

    def spy(*args, **kwargs):
        names = (
            "x0", "reference", "weight", "target", "terminal_weight", "inputs_guess", "q_input", "u_hover",
            "u_low", "u_high", "external_acceleration", "dt",
        )  # fmt: skip
        captured.clear()
        captured.update(dict(zip(names, args, strict=True)), **kwargs)
        return inner(*args, **kwargs)

    fast_mpc.solve_problems = spy
    try:
        for _ in range(steps):
            envs.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
    finally:
        fast_mpc.solve_problems = inner
        envs.close()
    return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in captured.items()}


def solve(problems: dict, kernel: str, **overrides) -> dict:
    out = fast_mpc.solve_problems(**{**problems, **overrides, "kernel": kernel})
    return dict(zip(OUTPUTS, out, strict=True))


def assert_bitwise_equal(a: dict, b: dict) -> None:
    for name in OUTPUTS:
        x, y = np.asarray(a[name]), np.asarray(b[name])
        assert x.shape == y.shape, name
        if x.dtype == np.float64:
            assert np.array_equal(x.view(np.int64), y.view(np.int64)), name
        else:
            assert np.array_equal(x, y), name


@pytest.mark.parametrize(
    ("env_id", "n", "seed"),
    [("SwingingGate-v0", 9, 0), ("SwingingGateAgile-v1", 11, 1), ("SwingingGateCourse-v1", 6, 2)],
)
def test_lanes_equal_the_scalar_kernel_on_step_problems(env_id, n, seed):
    """Step problems of a running vector env (warm-start pools, privileged thrust limits on some
    levels), with block sizes that leave lanes to refill and a last block part empty."""
    problems = captured_problems(env_id, n, seed)
    reference = solve(problems, "scalar")
    assert reference["iterations"].sum() > n  # real solves, not already converged guesses
    assert_bitwise_equal(solve(problems, "lanes"), reference)
    assert_bitwise_equal(solve(problems, "lanes", threads=2), reference)


def test_lanes_equal_the_scalar_kernel_with_caps_failures_and_one_problem():
    problems = captured_problems("SwingingGateAgile-v1", 6, 3)
    for max_iter in (0, 1, 2):
        assert_bitwise_equal(
            solve(problems, "lanes", max_iter=max_iter), solve(problems, "scalar", max_iter=max_iter)
        )
    single = {
        k: (v[:1] if isinstance(v, np.ndarray) and v.ndim and v.shape[0] == 6 else v)
        for k, v in problems.items()
    }
    single.pop("pool", None), single.pop("options", None)
    assert_bitwise_equal(solve(single, "lanes"), solve(single, "scalar"))
    broken = {**problems, "x0": problems["x0"].copy()}
    broken["x0"][2, 0] = 1e200  # an overflowing roll-out: the scalar (J, 0, False) path
    assert_bitwise_equal(solve(broken, "lanes"), solve(broken, "scalar"))


def test_auto_uses_the_lanes_from_three_problems_and_rejects_unknown_kernels():
    problems = captured_problems("SwingingGate-v0", 4, 4)
    assert_bitwise_equal(solve(problems, "auto"), solve(problems, "lanes"))
    with pytest.raises(ValueError, match="kernel"):
        solve(problems, "simd")
    assert fast_mpc.LANES_FROM >= 2


@nb.njit
def _vector_ops(a, b, out):
    x = vload(a, 0)
    y = vload(b, 0)
    vstore(out, 0, x + y)
    vstore(out, 4, x - 2.0 * y)
    vstore(out, 8, x * y / 3.0)
    vstore(out, 12, vmin(vmax(x, y), 0.5 + y))
    vstore(out, 16, vsqrt(x * x + y))
    vstore(out, 20, -x)


@nb.njit
def _scalar_ops(a, b, out):
    for p in range(4):
        x, y = a[p], b[p]
        out[p] = x + y
        out[4 + p] = x - 2.0 * y
        out[8 + p] = x * y / 3.0
        out[12 + p] = min(max(x, y), 0.5 + y)
        out[16 + p] = np.sqrt(x * x + y)
        out[20 + p] = -x


floats = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(max_examples=200, deadline=None)
@given(st.lists(floats, min_size=8, max_size=8))
def test_vector_operations_are_the_scalar_operations_bit_for_bit(values):
    a, b = np.array(values[:4]), np.array(values[4:])
    vec, sca = np.empty(24), np.empty(24)
    _vector_ops(a, b, vec)
    _scalar_ops(a, b, sca)
    assert np.array_equal(vec.view(np.int64), sca.view(np.int64)) or np.array_equal(vec, sca, equal_nan=True)


def test_lane_layout_constants():
    assert ilqr_lanes.LW == 4 and ilqr_lanes.NX == 10 and ilqr_lanes.NU == 4


def captured_planning_call() -> tuple[tuple, dict]:
    """The arguments of the planning API's batched solve of Algorithm 1's 255 candidates."""
    env = gym.make("SwingingGate-v0", predictor="oracle")
    env.reset(seed=0)
    for _ in range(4):
        env.step(np.zeros(2, np.float32))
    captured = {}
    inner = fast_mpc.solve_batch

    def spy(*args, **kwargs):
        captured["call"] = (args, kwargs)
        return inner(*args, **kwargs)

    fast_mpc.solve_batch = spy
    try:
        env.unwrapped.plan(np.repeat(np.linspace(0, 1, 5), 51), np.tile(np.linspace(0, 1, 51), 5))
    finally:
        fast_mpc.solve_batch = inner
        env.close()
    return captured["call"]


@pytest.mark.parametrize("n_chains", [2, 5, 8])
def test_chains_in_lanes_equal_the_scalar_chains(n_chains):
    """Each lane solves one chain in order, each candidate also trying its predecessor's
    solution: the same floats as the scalar chains, on one thread or two."""
    args, kwargs = captured_planning_call()
    assert kwargs.get("pool") is not None  # the planning API's warm starts are in play
    call = {**kwargs, "n_chains": n_chains, "max_iter": 8}
    reference = dict(
        zip(OUTPUTS, fast_mpc.solve_batch(*args, **{**call, "kernel": "scalar", "threads": 1}), strict=True)
    )
    for threads in (1, 2):
        out = fast_mpc.solve_batch(*args, **{**call, "kernel": "lanes", "threads": threads})
        assert_bitwise_equal(dict(zip(OUTPUTS, out, strict=True)), reference)


def test_chain_blocks_split_the_order_as_the_scalar_chains():
    order = np.arange(10)[::-1].copy()
    blocks = ilqr_lanes.chain_blocks(order, 5)
    assert blocks.shape == (2, 4, 2)
    assert blocks[0, 0].tolist() == [9, 8] and blocks[1, 0].tolist() == [1, 0]
    assert (blocks[1, 1:] == -1).all()
