"""Console entry of ``lobes``: Ctrl-C while the command line is still importing (numpy,
scipy, typer take about half a second) ends with one line and exit code 130, not a
traceback.

The console script points here (``lobes = "lobes.cli._entry:main"``). Python imports the
parent packages ``lobes`` and ``lobes.cli`` before this module, so they must stay light for
this to cover the whole start-up.
"""

from __future__ import annotations

import sys

__all__ = ["main"]


def main() -> None:
    """Import the typer app and run it; a KeyboardInterrupt is one line and exit 130."""
    try:
        import importlib

        importlib.import_module("lobes.cli.commands").app()
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        raise SystemExit(130) from None
