"""Thread discipline inside the env's calls: who may use the cores while a step runs.

Three libraries start thread pools in this process: numba (the iLQR's parallel solves, on an
OpenMP or workqueue pool), the BLAS under numpy (OpenBLAS: the mlp gate predictor's roll-out)
and torch (its learning step). Left alone, each takes every core, and their idle threads
busy-wait for a while after each call (OpenBLAS about 0.1 s) on the cores the next library
wants: measured on a 2-core machine, the native vector env of 64 ran about as fast as one env
until the pools were pinned (``benchmarks/throughput.py`` prints both in one run).

So inside every call of the env (its construction, ``reset``, ``step``, ``plan``,
``watch_gates``, and the vector env's: :func:`env_call`), the env decides
(:class:`~hympc_env.EnvConfig`):

- ``mpc_threads`` numba threads for the batched MPC solves (default all cores): the one
  place where a step has enough independent work for every core. The threads take the
  problems from one shared queue (:mod:`hympc_env.ilqr_lanes`), so a thread that another
  process holds off its core delays only the problem it has; the shared mlp predictor's
  roll-out measures one thread against all and uses the faster
  (:mod:`hympc_env.thread_choice`);
- ``step_threads`` threads for numpy's BLAS and for torch (default 1): their work here is
  small (64-row products, a 2 x 256 network) and runs as fast on one thread, and with one
  thread they leave no spinning workers behind.

One torch thread also keeps the env working in a child forked from a process whose torch had
used its OpenMP pool (an ``AsyncVectorEnv`` with ``fork``): that pool does not survive the
fork, and torch with one thread never enters it.

On return, the BLAS and torch settings are put back as they were, so the caller's own code
(an RL learner's torch, say) runs with whatever the process chose; nested calls (a vector env
stepping its envs) set and restore once. ``step_threads=None`` leaves both libraries alone.
BLAS libraries are found with ``threadpoolctl`` (re-scanned when new modules were imported).
"""

from __future__ import annotations

import functools
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

from hympc_env.grad_mode import own_grad_mode

_lock = threading.Lock()
_depth = 0
_saved: list[tuple[Any, int]] = []
_saved_torch: int | None = None
_blas: list[Any] = []
_blas_scanned_at = -1

F = TypeVar("F", bound=Callable[..., Any])


def _blas_libraries() -> list[Any]:
    """threadpoolctl's controllers of the BLAS libraries loaded now (cached; scanned again
    when the number of imported modules changed, since an import may load another BLAS)."""
    global _blas, _blas_scanned_at
    if len(sys.modules) != _blas_scanned_at:
        from threadpoolctl import ThreadpoolController

        _blas = [lib for lib in ThreadpoolController().lib_controllers if lib.user_api == "blas"]
        _blas_scanned_at = len(sys.modules)
    return _blas


@contextmanager
def limited(threads: int | None) -> Iterator[None]:
    """Run the block with ``threads`` BLAS and torch threads (None: as they are), restoring
    the previous settings after; re-entrant (the outermost call sets and restores)."""
    global _depth, _saved_torch
    if threads is None:
        yield
        return
    with _lock:
        _depth += 1
        if _depth == 1:
            _saved.clear()
            for lib in _blas_libraries():
                old = lib.get_num_threads()
                if old is not None and old != threads:
                    _saved.append((lib, old))
                    lib.set_num_threads(threads)
            torch = sys.modules.get("torch")
            _saved_torch = None
            if torch is not None:
                old = torch.get_num_threads()
                if old != threads:
                    _saved_torch = old
                    torch.set_num_threads(threads)
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0:
                for lib, old in _saved:
                    lib.set_num_threads(old)
                _saved.clear()
                torch = sys.modules.get("torch")
                if _saved_torch is not None and torch is not None:
                    torch.set_num_threads(_saved_torch)
                _saved_torch = None


def env_call(method: F) -> F:
    """Decorate an env method: it runs with :func:`limited` to ``self.cfg.step_threads`` and
    in the env's own torch grad mode (:func:`hympc_env.grad_mode.own_grad_mode`)."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        with limited(self.cfg.step_threads), own_grad_mode():
            return method(self, *args, **kwargs)

    return wrapper  # type: ignore[return-value]


__all__ = ["env_call", "limited"]
