"""An AMB spindle under one controller, seen by the cut as a structure (docs/theory.md §4).

:class:`ControlledSpindle` is speed-dependent (gyroscopics): ``at(Ω)`` gives the
:class:`SpindleAtSpeed` structure, whose FRF, state space and modes are the closed loop's
at that rotor speed. The engine sees only the protocols of :mod:`lobes.structures`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lobes.amb.controllers import Controller
from lobes.amb.spindle import AmbSpindle
from lobes.structures import StateSpace

__all__ = ["ControlledSpindle", "SpindleAtSpeed"]


@dataclass(frozen=True)
class ControlledSpindle:
    """``spindle`` closed by ``controller``; a :class:`~lobes.structures.SpeedDependent`."""

    spindle: AmbSpindle
    controller: Controller

    def at(self, rotor_speed: float) -> SpindleAtSpeed:
        """The closed loop at ``rotor_speed`` [rad/s]."""
        return SpindleAtSpeed(self.spindle, self.controller, float(rotor_speed))

    def frf_over(
        self, omega: NDArray[np.float64], rotor_speeds: ArrayLike
    ) -> NDArray[np.complex128]:
        """Tool FRF, shape (n_speed, n_freq, 2, 2) [m/N]; ``rotor_speeds`` [rad/s]."""
        return self.spindle.tool_frf(self.controller, omega, rotor_speeds)

    def poles_over(self, rotor_speeds: ArrayLike) -> NDArray[np.complex128]:
        """Poles of :meth:`SpindleAtSpeed.state_space` at each rotor speed [rad/s], shape
        (n_speed, n): the closed loop built once, its eigenvalues in one batched call."""
        return self.spindle.poles(self.controller, rotor_speeds)


@dataclass(frozen=True)
class SpindleAtSpeed:
    """The closed loop at one rotor speed [rad/s]; a :class:`~lobes.structures.Structure`."""

    spindle: AmbSpindle
    controller: Controller
    rotor_speed: float

    def frf(self, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
        """Tool FRF, shape (n_freq, 2, 2) [m/N], at ``omega`` [rad/s]."""
        return np.asarray(self.spindle.tool_frf(self.controller, omega, self.rotor_speed)[0])

    def state_space(self) -> StateSpace:
        """Closed loop with the loop delay as a Padé approximant (milling frame)."""
        return self.spindle.state_space(self.controller, self.rotor_speed)

    def natural_freqs(self) -> NDArray[np.float64]:
        """Natural frequencies of the oscillatory closed-loop modes [rad/s]."""
        return self.spindle.natural_frequencies(self.controller, self.rotor_speed)
