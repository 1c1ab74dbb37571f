"""Choose a call's threads by measuring: the parallel version where it is faster, the serial
one where it is not.

A parallel region pays off only while its threads run: when another process holds a core,
every region waits at its end for the thread that process descheduled. The mlp predictor's
roll-out (:class:`hympc_env.predictors.SharedMLP`) is a hundred short regions per step, 15 %
faster on two threads on an idle 2-core machine and twice as slow with one busy neighbour
(``benchmarks/throughput.py --neighbours``). No setting fixed in advance is right for both,
and a machine's load changes during a run, so :class:`ThreadChoice` measures.

It alternates the options for a few calls, keeps the one with the lower median time per unit
of work, uses it for ``period`` calls, then measures again. The batched iLQR of a vector
env's step chooses its threads the same way (:class:`hympc_env.fast_mpc.ILQRSolver`). The
results do not depend on the choice (every kernel gives the same floats on any number of
threads), only the speed does.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np


class ThreadChoice:
    """Pick between thread counts (``options``, e.g. ``(1, None)``: one thread, or all) for
    one call site by their measured wall time per unit of work.

    Each round measures every option ``trials`` times, interleaved (A B A B ...), then uses
    the fastest for ``period`` calls (the first option unless another is ``margin`` faster).
    One option only: it is always used.
    """

    def __init__(
        self, options: tuple[int | None, ...], trials: int = 4, period: int = 200, margin: float = 0.05
    ) -> None:
        self.options = tuple(dict.fromkeys(options))
        self.trials = trials
        self.period = period
        self.margin = margin
        """The first option is kept unless another is faster by this fraction (noise under a
        bursty load must not tip the choice to the option that suffers from it)."""
        self.chosen: int | None = self.options[0]
        """The option in use after the last round of measurements."""
        self._times: list[list[float]] = [[] for _ in self.options]
        self._calls = 0

    def _measuring(self) -> bool:
        return len(self.options) > 1 and self._calls < self.trials * len(self.options)

    def pick(self) -> int | None:
        """The thread count for the next call."""
        if self._measuring():
            return self.options[self._calls % len(self.options)]
        return self.chosen

    def record(self, seconds: float, work: float = 1.0) -> None:
        """Report the call's wall time and its amount of work (e.g. rows)."""
        if self._measuring():
            self._times[self._calls % len(self.options)].append(seconds / max(work, 1e-12))
            self._calls += 1
            if not self._measuring():
                medians = [
                    float(np.median(t)) * (1.0 if i == 0 else 1.0 + self.margin)
                    for i, t in enumerate(self._times)
                ]
                self.chosen = self.options[int(np.argmin(medians))]
            return
        self._calls += 1
        if self._calls >= self.trials * len(self.options) + self.period:
            self._calls = 0
            self._times = [[] for _ in self.options]

    @contextmanager
    def timed(self, work: float = 1.0) -> Iterator[int | None]:
        """``with choice.timed(rows) as threads: ...``: pick, run, record."""
        threads = self.pick()
        start = time.perf_counter()
        yield threads
        self.record(time.perf_counter() - start, work)

    def __getstate__(self) -> dict:
        """Copies and pickles start measuring afresh (the times belong to this process's machine)."""
        return {"options": self.options, "trials": self.trials, "period": self.period, "margin": self.margin}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["options"], state["trials"], state["period"], state["margin"])


__all__ = ["ThreadChoice"]
