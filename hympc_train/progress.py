"""Rich progress bars with rate and ETA (or a silent stand-in)."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskProgressColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)


class _Silent:
    def add_task(self, *args, **kwargs) -> int:
        return 0

    def update(self, *args, **kwargs) -> None:
        pass

    def advance(self, *args, **kwargs) -> None:
        pass


@contextlib.contextmanager
def progress_bar(enabled: bool = True) -> Iterator[Progress | _Silent]:
    """A progress display with count, rate (items/s), elapsed time and ETA."""
    if not enabled:
        yield _Silent()
        return
    columns = (
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TaskProgressColumn(),
        TextColumn("{task.fields[rate]}"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
    )
    with _RateProgress(*columns) as bar:
        yield bar


class _RateProgress(Progress):
    """Progress that keeps a ``rate`` field (items per second) up to date."""

    def add_task(self, description: str, **kwargs) -> int:
        kwargs.setdefault("rate", "")
        return super().add_task(description, **kwargs)

    def update(self, task_id, **kwargs) -> None:  # type: ignore[override]
        super().update(task_id, **kwargs)
        task = self._tasks[task_id]
        speed = task.speed
        super().update(task_id, rate=f"{speed:.2f}/s" if speed else "")
