"""rgb_array rendering of the swinging-gate envs (hympc_env.rendering)."""

from __future__ import annotations

import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.passive_env_checker import env_render_passive_checker

import hympc_env  # noqa: F401  (registers the envs)
from hympc_env import rendering

ZERO_ACTION = np.zeros(2, np.float32)


def _assert_frame(frame) -> None:
    assert isinstance(frame, np.ndarray)
    assert frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape[:2] == (rendering.FRAME_HEIGHT_PX, rendering.FRAME_WIDTH_PX)
    assert frame.dtype == np.uint8
    assert frame.min() < frame.max(), "constant image"


@pytest.fixture(scope="module")
def env():
    env = gym.make("SwingingGate-v0", render_mode="rgb_array", predictor="oracle")
    yield env
    env.close()


def test_frames_change_as_the_drone_flies(env):
    env.reset(seed=0)
    first = env.render()
    _assert_frame(first)
    for _ in range(5):
        env.step(ZERO_ACTION)
    second = env.render()
    _assert_frame(second)
    assert np.any(first != second)
    assert env.unwrapped._render_cache is not None  # one figure, reused


def test_reused_figure_matches_a_fresh_one(env):
    """Blitting onto the cached background leaves no stale pixels of earlier frames."""
    env.reset(seed=1)
    env.render()
    for _ in range(3):
        env.step(ZERO_ACTION)
    reused = env.render()
    rendering.close(env.unwrapped)
    fresh = env.render()
    np.testing.assert_array_equal(reused, fresh)

    # A new start position changes the fixed x limits: the background is rebuilt.
    env.reset(seed=1, options={"start_position_m": [-3.0, 0.5, 2.0]})
    moved = env.render()
    rendering.close(env.unwrapped)
    np.testing.assert_array_equal(moved, env.render())


def test_three_gates_render_and_close_twice():
    env = gym.make("SwingingGates-v0", render_mode="rgb_array", predictor="oracle")
    env.reset(seed=0)
    assert env.unwrapped.cfg.n_gates == 3
    _assert_frame(env.render())
    env.step(ZERO_ACTION)
    cache = env.unwrapped._render_cache
    assert len(cache.gate_lines) == 3 and all(line.get_visible() for line in cache.gate_lines)
    _assert_frame(env.render())
    env.close()
    assert getattr(env.unwrapped, "_render_cache", None) is None
    env.close()


def test_all_gates_crossed_hides_the_gate_prediction(env):
    env.reset(seed=0)
    env.step(ZERO_ACTION)
    env.unwrapped.gate_index = env.unwrapped.cfg.n_gates  # as after crossing the last gate
    _assert_frame(env.render())
    cache = env.unwrapped._render_cache
    assert not cache.prediction.get_visible()
    assert "all gates crossed" in cache.title.get_text()
    env.reset(seed=0)


def test_no_render_mode_returns_none_and_warns():
    env = gym.make("SwingingGate-v0", predictor="oracle")
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None
    env.close()
    env.close()


def test_close_without_rendering_is_safe():
    class Bare:
        pass

    bare = Bare()
    rendering.close(bare)
    rendering.close(bare)
    assert getattr(bare, "_render_cache", None) is None


def test_missing_matplotlib_hint(env, monkeypatch):
    env.reset(seed=0)
    rendering.close(env.unwrapped)
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    with pytest.raises(ImportError, match="pip install matplotlib"):
        env.render()
    assert getattr(env.unwrapped, "_render_cache", None) is None


def test_drone_cross_follows_the_attitude():
    level = np.zeros(10)
    level[6] = 1.0
    arms = rendering.drone_segments(level, 0.3)
    np.testing.assert_allclose(arms[0], [[-0.3, 0, 0], [0.3, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(arms[2][1], [0, 0, 0.24], atol=1e-12)
    rolled = level.copy()
    rolled[6:10] = [np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0]  # +90 deg about world x
    arms = rendering.drone_segments(rolled, 0.3)
    np.testing.assert_allclose(arms[1][1], [0, 0, 0.3], atol=1e-12)  # body y points up
    np.testing.assert_allclose(arms[2][1], [0, -0.24, 0], atol=1e-12)  # thrust points to -y


def test_gymnasium_render_checker_zero_warnings(env):
    env.reset(seed=0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env_render_passive_checker(env.unwrapped)
    assert [str(w.message) for w in caught] == []
