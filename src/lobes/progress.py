"""The progress protocol: how long computations report how far they are.

A computation that takes a progress callable calls ``progress(done, total, label)``: of the
stage named ``label``, ``done`` of ``total`` units (cases, node batches, tasks, steps) are
complete. Within a stage ``done`` never decreases and ends at ``total``; a new label starts
a new stage. The library only calls it; drawing it (a terminal bar) is the CLI's business.
"""

from __future__ import annotations

from typing import Protocol

__all__ = ["Progress", "report"]


class Progress(Protocol):
    """``progress(done, total, label)``: ``done`` of ``total`` units of stage ``label``."""

    def __call__(self, done: int, total: int, label: str) -> None: ...


def report(progress: Progress | None, done: int, total: int, label: str) -> None:
    """Call ``progress`` if there is one."""
    if progress is not None:
        progress(done, total, label)
