"""The numba kernels: cached in the user's cache, compiled at one moment, nothing after it."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hympc_env import kernel_cache


def _kernels():
    return [k for name in kernel_cache.KERNEL_MODULES for k in importlib.import_module(name).KERNELS]


def test_kernels_are_cached_outside_the_package():
    kernel_cache.ensure_compiled()
    root = kernel_cache.cache_root()
    for kernel in _kernels():
        path = Path(kernel._cache._cache_path)
        assert path.is_relative_to(root), (kernel.__name__, path)
        assert not path.is_relative_to(kernel_cache.PACKAGE_DIR)


def test_cache_folder_follows_hympc_cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("HYMPC_CACHE_DIR", str(tmp_path))
    assert kernel_cache.cache_root() == tmp_path / "numba"


def test_a_cold_compile_is_announced_once_with_its_time(monkeypatch, capsys):
    monkeypatch.setattr(kernel_cache, "_done", False)
    monkeypatch.setattr(kernel_cache, "_cached", lambda kernel: kernel.__name__ != "welford_rows")
    kernel_cache.ensure_compiled()
    kernel_cache.ensure_compiled()
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2, err
    assert "compiling the numba kernels" in err[0] and str(kernel_cache.cache_root()) in err[0]
    assert err[1].startswith("hympc: numba kernels ready in ")


_WORKLOAD = """
import importlib, json, sys
import gymnasium as gym, numpy as np
import hympc_env
from hympc_env import kernel_cache
kernel_cache.ensure_compiled()
kernels = [k for n in kernel_cache.KERNEL_MODULES for k in importlib.import_module(n).KERNELS]
before = {k.__name__: len(k.signatures) for k in kernels}
for env_id in ("SwingingGate-v1", "SwingingGateCourse-v1", "SwingingGateWindy-v1"):
    env = gym.make(env_id, predictor_path=None)
    env.reset(seed=0)
    for _ in range(3):
        env.step(env.action_space.sample())
    for n in (2, 8):
        env.unwrapped.plan(np.linspace(0, 1, n), np.linspace(0.1, 1, n))
    for n in (2, 8):
        envs = gym.make_vec(env_id, n, predictor_path=None)
        envs.reset(seed=0)
        envs.step(envs.action_space.sample())
after = {k.__name__: len(k.signatures) for k in kernels}
misses = {k.__name__: sum(k.stats.cache_misses.values()) for k in kernels}
print(json.dumps({"before": before, "after": after, "misses": misses}))
"""


def test_a_second_process_compiles_nothing():
    """After this process compiled (or loaded) the kernels, a new process loads every one from
    the cache without a word, and flying every kind of call compiles no other version."""
    kernel_cache.ensure_compiled()
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_DISABLE_JIT"}
    out = subprocess.run(
        [sys.executable, "-c", _WORKLOAD], capture_output=True, text=True, env=env, timeout=600, check=False
    )
    assert out.returncode == 0, out.stderr[-3000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert "hympc: compiling" not in out.stderr and "numba kernels ready" not in out.stderr
    assert result["after"] == result["before"], "a kernel compiled another version after the warm-up"
    assert not any(result["misses"].values()), result["misses"]


@pytest.mark.parametrize("name", kernel_cache.KERNEL_MODULES)
def test_every_kernel_module_declares_its_kernels(name):
    module = importlib.import_module(name)
    assert module.KERNELS and callable(module.warm_up)
