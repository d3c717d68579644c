"""The console entry point ``lobes`` (and ``python -m lobes``).

It imports nothing heavy before it takes over Ctrl-C: ``import lobes`` is lazy, so an
interrupt at any moment, even while numpy loads, ends with one line and exit code 130,
never a traceback.
"""

from __future__ import annotations

import sys

__all__ = ["INTERRUPTED", "main"]

INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for Ctrl-C


def main() -> None:
    """Run the ``lobes`` command line."""
    try:
        from lobes.cli.app import app

        app()
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        sys.exit(INTERRUPTED)


if __name__ == "__main__":
    main()
