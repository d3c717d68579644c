"""The ``lobes`` command line (typer), a thin layer over the library.

``app`` is imported on first use, so that the console entry (:mod:`lobes.cli._entry`)
catches a Ctrl-C during start-up.
"""

from __future__ import annotations

TYPE_CHECKING = False  # no typing import at start-up (see lobes/__init__.py)
if TYPE_CHECKING:
    from typing import Any

    from lobes.cli.commands import app

__all__ = ["app"]


def __getattr__(name: str) -> Any:
    if name == "app":
        from lobes.cli.commands import app

        return app
    raise AttributeError(f"module 'lobes.cli' has no attribute {name!r}")
