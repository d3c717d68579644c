"""Console entry of ``lobes``: Ctrl-C while the command line is still importing (numpy,
scipy, typer take about half a second) ends with one line and exit code 130, not a
traceback.

The console script points here (``lobes = "_lobes_entry:main"``). It lives outside the
``lobes`` package because Python imports a package before any of its modules, and
``import lobes`` loads the numerical core: only a module outside it can catch a Ctrl-C
during that import.
"""

import sys

__all__ = ["main"]


def main() -> None:
    """Import the typer app and run it; a KeyboardInterrupt is one line and exit 130."""
    try:
        from lobes.cli.commands import app

        app()
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        raise SystemExit(130) from None
