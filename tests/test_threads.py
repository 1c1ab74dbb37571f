"""Thread discipline (hympc_env.threads): inside the env's calls BLAS and torch run on
``step_threads``; outside, the process's own settings are untouched."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from threadpoolctl import ThreadpoolController

import hympc_env  # noqa: F401
from hympc_env import threads


def _blas_threads() -> list[int]:
    return [lib.num_threads for lib in ThreadpoolController().lib_controllers if lib.user_api == "blas"]


@pytest.fixture
def user_threads():
    """The process set 2 BLAS threads and 2 torch threads (as a user's learner might)."""
    controller = ThreadpoolController()
    before_torch = torch.get_num_threads()
    with controller.limit(limits=2, user_api="blas"):
        torch.set_num_threads(2)
        try:
            yield
        finally:
            torch.set_num_threads(before_torch)


def _spy_on_solver(env, seen: list) -> None:
    """Record the BLAS and torch thread counts while the env's MPC is solved (inside a step)."""
    solver = env.unwrapped.mpc if hasattr(env.unwrapped, "mpc") else env.mpc
    inner = solver.solve_steps

    def spy(problems):
        seen.append((_blas_threads(), torch.get_num_threads()))
        return inner(problems)

    solver.solve_steps = spy


@pytest.mark.parametrize("vector", [False, True])
def test_step_runs_on_step_threads_and_restores(user_threads, vector):
    if not _blas_threads():
        pytest.skip("no BLAS library visible to threadpoolctl")
    seen: list = []
    if vector:
        env = gym.make_vec("SwingingGate-v0", num_envs=2, predictor="mlp", predictor_hidden=16)
        actions = np.zeros((2, 2), dtype=np.float32)
    else:
        env = gym.make("SwingingGate-v0", predictor="mlp", predictor_hidden=16)
        actions = np.zeros(2, dtype=np.float32)
    _spy_on_solver(env, seen)
    env.reset(seed=0)
    assert _blas_threads() == [2] * len(_blas_threads()) and torch.get_num_threads() == 2
    for _ in range(3):
        env.step(actions)
        assert _blas_threads() == [2] * len(_blas_threads()), "BLAS threads not restored after step"
        assert torch.get_num_threads() == 2, "torch threads not restored after step"
    assert seen and all(b == [1] * len(b) and t == 1 for b, t in seen), seen
    env.close()


def test_step_threads_none_leaves_the_libraries_alone(user_threads):
    if not _blas_threads():
        pytest.skip("no BLAS library visible to threadpoolctl")
    seen: list = []
    env = gym.make("SwingingGate-v0", predictor="oracle", step_threads=None)
    _spy_on_solver(env, seen)
    env.reset(seed=0)
    env.step(np.zeros(2, dtype=np.float32))
    assert seen and all(b == [2] * len(b) and t == 2 for b, t in seen)


def test_limited_nests_and_restores_after_an_exception(user_threads):
    if not _blas_threads():
        pytest.skip("no BLAS library visible to threadpoolctl")
    with pytest.raises(RuntimeError, match="inner"):
        with threads.limited(1):
            with threads.limited(1):
                assert torch.get_num_threads() == 1
                raise RuntimeError("inner")
    assert torch.get_num_threads() == 2
    assert _blas_threads() == [2] * len(_blas_threads())
    with threads.limited(3):
        with threads.limited(1):  # the outermost call decides
            assert torch.get_num_threads() == 3
    assert torch.get_num_threads() == 2


def test_step_threads_does_not_change_results():
    def fly(step_threads):
        env = gym.make("SwingingGate-v0", predictor="mlp", predictor_hidden=32, step_threads=step_threads)
        obs, _ = env.reset(seed=3)
        rng = np.random.default_rng(0)
        out = [obs]
        for _ in range(15):
            obs, *_ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
            out.append(obs)
        return np.stack(out)

    assert np.array_equal(fly(1), fly(2))
