"""The ``lobes`` command line (typer), a thin layer over the library.

``app`` is imported on first use: ``import lobes`` (which imports this package) must not
import typer.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from lobes.cli.commands import app

__all__ = ["app"]


def __getattr__(name: str) -> Any:
    if name == "app":
        from lobes.cli.commands import app

        return app
    raise AttributeError(f"module 'lobes.cli' has no attribute {name!r}")
