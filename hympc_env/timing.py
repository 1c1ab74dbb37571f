"""Wall-clock measurements that travel in ``info`` without breaking determinism checks."""

from __future__ import annotations

import numpy as np


class WallTime(np.float64):
    """A duration in seconds measured by the wall clock (a ``numpy.float64``: it has a dtype,
    as every info value, and batches into float64 arrays).

    Wall times differ between two otherwise identical runs, so they are not part of the
    environment's state: any two ``WallTime`` values compare equal, which keeps
    Gymnasium's determinism checks (``check_env``) and episode comparisons meaningful.
    Use ``float(t)`` to compare the measured values themselves.
    """

    __slots__ = ()

    def __eq__(self, other: object) -> bool:
        if isinstance(other, WallTime):
            return True
        return float(self) == other

    def __ne__(self, other: object) -> bool:
        return not self.__eq__(other)

    def __hash__(self) -> int:
        return hash(WallTime)

    def __repr__(self) -> str:
        return f"WallTime({float(self)!r})"

    def __reduce__(self):
        return (WallTime, (float(self),))
