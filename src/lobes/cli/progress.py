"""The terminal rendering of :mod:`lobes.progress`: a rich progress bar per stage, with
count, rate and time left, on stderr; nothing on a non-terminal or with ``--quiet``."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator
from typing import Any

from lobes.progress import Progress

__all__ = ["progress_bar"]


def _is_terminal() -> bool:
    return sys.stderr.isatty()


@contextlib.contextmanager
def progress_bar(quiet: bool = False) -> Iterator[Progress | None]:
    """A :class:`~lobes.progress.Progress` that draws on the terminal (None: draw nothing).

    Each new label becomes a line with its own bar; the bars stay when the work is done.
    """
    if quiet or not _is_terminal():
        yield None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        ProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.progress import Progress as RichProgress
    from rich.text import Text

    class RateColumn(ProgressColumn):
        def render(self, task: Any) -> Text:
            speed = task.finished_speed or task.speed
            return Text("" if speed is None else f"{speed:.3g}/s", style="progress.data.speed")

    columns = (
        TextColumn("{task.description}"),
        BarColumn(bar_width=24),
        MofNCompleteColumn(),
        RateColumn(),
        TimeElapsedColumn(),
        TextColumn("left"),
        TimeRemainingColumn(),
    )
    console = Console(file=sys.stderr, force_terminal=True)
    with RichProgress(*columns, console=console) as bar:
        tasks: dict[str, Any] = {}

        def update(done: int, total: int, label: str) -> None:
            if label not in tasks:
                tasks[label] = bar.add_task(label, total=total)
            bar.update(tasks[label], completed=done, total=total)

        yield update
