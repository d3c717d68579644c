"""The ``lobes`` command line (typer), a thin layer over the library."""

from lobes.cli.app import app

__all__ = ["app"]
