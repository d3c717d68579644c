"""Errors that the CLI turns into one line and exit code 2."""

from __future__ import annotations

__all__ = ["InputError"]


class InputError(Exception):
    """Bad input: a config field, a data file, or an AMB loop that cannot be used.

    ``where`` names the config field (``cutting.radial_immersion``) or the file and line
    (``tap.csv:12``); ``what`` says what is wrong with it.
    """

    def __init__(self, where: str, what: str) -> None:
        super().__init__(f"{where}: {what}")
        self.where = where
        self.what = what

    def __reduce__(self) -> tuple[type[InputError], tuple[str, str]]:
        # Rebuild from both parts when it crosses a process boundary (parallel SDM).
        return (InputError, (self.where, self.what))
