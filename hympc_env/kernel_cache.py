"""The numba kernels: where their compiled code is cached, and their one compile.

**Where.** numba caches a kernel beside its source by default (``__pycache__`` inside the
installed package). A cache there outlives the install: ``pip uninstall`` leaves the folder
behind, which then shadows an editable install of the same name as a namespace package. So
the kernels of this package are cached in the user's cache instead,
``<user cache>/hympc/numba`` (``~/.cache/hympc/numba`` on Linux; ``HYMPC_CACHE_DIR``
overrides it, and numba's own ``NUMBA_CACHE_DIR``, when set, wins over both). One
subfolder per source folder keeps an editable and a regular install apart; numba checks
each entry against its source file, so an upgrade recompiles what changed.

**Fork.** GNU OpenMP, numba's usual thread pool, does not survive ``fork``: a child that
starts a parallel kernel after its parent had used the pool aborts. So the warm-up compiles
the parallel kernels without running them, the kernels launch through :func:`run_parallel`,
which notes that the pool is in use, and in a child forked after that, :func:`max_threads`
is 1 and every kernel runs its serial version (the same floats: no kernel's result depends
on its threads). A forked ``AsyncVectorEnv`` worker, whose single env solves one problem at a
time, loses nothing.

**When.** Every kernel compiles (or loads from the cache) at one moment,
:func:`ensure_compiled`, which the env's constructor and the solvers' entry points call:
on the first use after an install it says so on stderr, once, and how long it took; later
processes load the cached code (a second or two) and say nothing. Each kernel module lists
its entry kernels (``KERNELS``) and runs them once on a tiny problem (``warm_up``), with the
argument types of its real calls, so that nothing compiles afterwards.
"""

from __future__ import annotations

import importlib
import os
import sys
import threading
import time
from pathlib import Path

import numba as nb
from numba.core import caching
from numba.misc.appdirs import AppDirs

PACKAGE_DIR = Path(__file__).resolve().parent

KERNEL_MODULES = (
    "hympc_env.fast_mpc",
    "hympc_env.ilqr_lanes",
    "hympc_env.mlp_kernels",
    "hympc_env.gate_models.pendulum",
    "hympc_env.gate_models.spherical",
)
"""The modules with numba kernels; each has ``KERNELS`` (its entry kernels) and ``warm_up()``."""


def cache_root() -> Path:
    """The folder the package's kernels are cached in (``HYMPC_CACHE_DIR`` or the user's cache)."""
    override = os.environ.get("HYMPC_CACHE_DIR")
    if override:
        return Path(override).expanduser() / "numba"
    return Path(AppDirs(appname="hympc", appauthor=False).user_cache_dir) / "numba"


class PackageCacheLocator(caching.UserWideCacheLocator):
    """numba's user-wide cache locator, rooted at :func:`cache_root`, for the functions whose
    source lies in this package (numba asks every locator in turn; for other code this one
    declines and numba's own rules apply)."""

    def __init__(self, py_func, py_file) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = str(cache_root() / self.get_suitable_cache_subpath(py_file))

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            inside = Path(py_file).resolve().is_relative_to(PACKAGE_DIR)
        except (OSError, ValueError):
            inside = False
        return super().from_function(py_func, py_file) if inside else None


def install_locator() -> None:
    """Put :class:`PackageCacheLocator` before numba's in-tree locator (after
    ``NUMBA_CACHE_DIR``'s). numba picks a kernel's cache folder when the kernel is defined,
    so this runs when this module is imported, which every kernel module does first."""
    locators = caching.CacheImpl._locator_classes
    if PackageCacheLocator not in locators:
        position = locators.index(caching.UserProvidedCacheLocator) + 1
        locators.insert(position, PackageCacheLocator)


_pool_in_use = False
_pool_lost = False


def max_threads() -> int:
    """The numba threads a kernel may use: numba's pool, or 1 in a child forked after this
    process had used the pool (see the module's docstring)."""
    return 1 if _pool_lost else nb.config.NUMBA_NUM_THREADS


def run_parallel(kernel, threads: int, *args):
    """Call a ``parallel=True`` kernel on ``threads`` numba threads (``threads`` <= :func:`max_threads`)."""
    global _pool_in_use
    nb.set_num_threads(threads)
    _pool_in_use = True
    return kernel(*args)


def _after_fork_in_child() -> None:
    global _pool_lost, _pool_in_use
    _pool_lost = _pool_lost or _pool_in_use
    _pool_in_use = False


os.register_at_fork(after_in_child=_after_fork_in_child)


def compile_like(kernel, signature: tuple) -> None:
    """Compile ``kernel`` (or load it from the cache) for argument types ``signature`` without
    running it: the warm-up of a parallel kernel, whose first run would start the thread pool."""
    if hasattr(kernel, "compile"):  # not under NUMBA_DISABLE_JIT
        kernel.compile(signature)


_lock = threading.RLock()
_done = False
_running = False


def _cached(kernel) -> bool:
    """Whether numba's cache holds an index for ``kernel`` (True when it caches nothing)."""
    cache_file = getattr(getattr(kernel, "_cache", None), "_cache_file", None)
    index = getattr(cache_file, "_index_path", None)
    return index is None or Path(index).exists()


def ensure_compiled() -> None:
    """Compile every kernel of :data:`KERNEL_MODULES` now (from the cache when it has them),
    once per process; the first compile after an install is announced on stderr with its
    time. Calls from inside the warm-up (its kernels' entry points call this) return at once."""
    global _done, _running
    if _done:
        return
    with _lock:
        if _done or _running:
            return
        _running = True
        try:
            modules = [importlib.import_module(name) for name in KERNEL_MODULES]
            cold = [k for m in modules for k in m.KERNELS if not _cached(k)]
            if cold:
                print(
                    "hympc: compiling the numba kernels (the MPC's iLQR, the gate predictor's and "
                    f"the gate models'), once per install: about two minutes; cached in {cache_root()}",
                    file=sys.stderr,
                    flush=True,
                )
            start = time.perf_counter()
            for module in modules:
                module.warm_up()
            took = time.perf_counter() - start
            if cold or took > 5.0:
                print(f"hympc: numba kernels ready in {took:.0f} s", file=sys.stderr, flush=True)
            _done = True
        finally:
            _running = False


install_locator()  # at import: each kernel module imports this module before it defines its kernels

__all__ = [
    "KERNEL_MODULES",
    "PackageCacheLocator",
    "cache_root",
    "compile_like",
    "ensure_compiled",
    "install_locator",
    "max_threads",
    "run_parallel",
]
