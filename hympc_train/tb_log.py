"""TensorBoard event files next to the CSV files (extra ``[log]``: ``pip install 'hympc[log]'``).

``search`` writes each episode's outcome, ``distill`` its losses per epoch and ``bench`` SB3's
training curves and the periodic evaluation on the protocol's seeds, all under ``<run>/tb/``:
``tensorboard --logdir runs``. Without the ``tensorboard`` package the CSV files are all there
is, and the run says so once.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any


def tensorboard_available() -> bool:
    """Whether the ``tensorboard`` package (which torch's and SB3's writers need) is installed."""
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return False
    return True


class EventLog:
    """Scalars to ``<run_dir>/tb/<name>``; does nothing without ``tensorboard``."""

    def __init__(self, run_dir: Path, name: str) -> None:
        self.writer: Any = None
        if tensorboard_available():
            from torch.utils.tensorboard import SummaryWriter

            self.writer = SummaryWriter(log_dir=str(Path(run_dir) / "tb" / name))
        else:
            print("TensorBoard: not installed (pip install 'hympc[log]'); the CSV files hold the curves")

    def scalars(self, step: int, values: dict[str, float]) -> None:
        """Log ``values`` (tag -> number) at ``step``; non-numbers are skipped."""
        if self.writer is None:
            return
        for tag, value in values.items():
            if isinstance(value, bool | int | float):
                self.writer.add_scalar(tag, float(value), step)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()

    def __enter__(self) -> EventLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
