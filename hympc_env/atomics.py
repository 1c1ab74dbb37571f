"""An atomic counter for numba kernels: threads that take work from one shared queue.

numba's parallel loops (``prange``) split their iterations over the threads before they start
(a static schedule): when another process takes a core, the thread it descheduled holds its
share while the others wait for it at the end of the loop. A kernel that lets each thread take
its next item from a shared counter instead finishes when the last item does, whichever thread
runs it (:mod:`hympc_env.ilqr_lanes` solves the step's problems this way).

:func:`fetch_add` is LLVM's ``atomicrmw add`` (sequentially consistent) on one element of an
int64 array: it adds and returns the value before, as one indivisible operation.
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def fetch_add(typingctx, counters, index, value):
    """``old = counters[index]; counters[index] += value; return old``, atomically
    (``counters`` a C-contiguous int64 array shared by the threads; no bounds check)."""
    if not (
        isinstance(counters, types.Array)
        and counters.dtype == types.int64
        and counters.layout == "C"
        and isinstance(index, types.Integer)
        and isinstance(value, types.Integer)
    ):
        return None

    def codegen(context, builder, sig, args):
        array = context.make_array(sig.args[0])(context, builder, args[0])
        pointer = cgutils.get_item_pointer(context, builder, sig.args[0], array, [args[1]])
        amount = context.cast(builder, args[2], sig.args[2], types.int64)
        return builder.atomic_rmw("add", pointer, amount, "seq_cst")

    return types.int64(counters, index, value), codegen


__all__ = ["fetch_add"]
