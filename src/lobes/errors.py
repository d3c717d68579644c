"""Errors: domain errors raised by the core, and the input error the CLI prints.

The core (structures, AMB, stability, simulation) raises domain errors that name physical
things (a controller, a rotor speed, a mode). The friendly layer (config, CLI) maps them to
an :class:`InputError` that names the config field, which the CLI prints as one line with
exit code 2.
"""

from __future__ import annotations

__all__ = ["InputError", "UnstableLoopError", "UnstableStructureError"]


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


class UnstableLoopError(ValueError):
    """The AMB closed loop has a mode with non-positive damping at a rotor speed.

    controller : the controller's name; message : what went wrong, in user units
    """

    def __init__(self, controller: str, message: str) -> None:
        super().__init__(message)
        self.controller = controller

    def __reduce__(self) -> tuple[type[UnstableLoopError], tuple[str, str]]:
        return (UnstableLoopError, (self.controller, str(self)))


class UnstableStructureError(ValueError):
    """The structure is unstable (or marginal) on its own, without any cut."""
