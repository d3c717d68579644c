"""The ``lobes`` command line (typer), a thin layer over the library. The console entry
point is :func:`lobes.__main__.main`, which takes over Ctrl-C before this loads."""

from lobes.cli.app import app

__all__ = ["app"]
