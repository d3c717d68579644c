"""Tool FRFs measured at several spindle speeds: a speed-dependent measured structure.

Spindle dynamics change with speed (bearing stiffness, gyroscopics), so shops tap-test at
several speeds. :class:`SpeedDependentFRF` satisfies
:class:`~lobes.structures.SpeedDependent`; with the measurement speeds as the
speed-consistent nodes, the boundary of each measurement is found on the grid speeds next
to it and the limit is interpolated linearly in 1/b between measurement speeds, exactly as
for the AMB spindle (docs/theory.md §5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lobes.structures import MeasuredFRF

__all__ = ["SpeedDependentFRF"]


@dataclass(frozen=True)
class SpeedDependentFRF:
    """Measured tool FRFs, one per spindle speed.

    speeds : ndarray, shape (n_meas,), strictly increasing [rad/s]
    measurements : tuple of n_meas MeasuredFRF [m/N]
    """

    speeds: NDArray[np.float64]
    measurements: tuple[MeasuredFRF, ...]

    def __post_init__(self) -> None:
        if len(self.measurements) != self.speeds.size or np.any(np.diff(self.speeds) <= 0):
            raise ValueError("one measurement per speed, speeds strictly increasing")

    @property
    def freq_range(self) -> tuple[float, float]:
        """The frequency range every measurement covers [rad/s]."""
        return (
            max(float(m.freq[0]) for m in self.measurements),
            min(float(m.freq[-1]) for m in self.measurements),
        )

    def at(self, rotor_speed: float) -> MeasuredFRF:
        """The measurement taken at ``rotor_speed`` [rad/s] (one of ``speeds``)."""
        hit = np.flatnonzero(self.speeds == rotor_speed)
        if not hit.size:
            raise ValueError(f"no measurement at {rotor_speed:g} rad/s")
        return self.measurements[int(hit[0])]

    def frf_over(
        self, omega: NDArray[np.float64], rotor_speeds: ArrayLike
    ) -> NDArray[np.complex128]:
        """Measured receptance at measurement speeds, shape (n_speed, n_freq, 2, 2) [m/N]."""
        speeds = np.atleast_1d(np.asarray(rotor_speeds, dtype=float))
        return np.stack([self.at(float(s)).frf(omega) for s in speeds])

    def poles_over(self, rotor_speeds: ArrayLike) -> NDArray[np.complex128]:
        """No state space: shape (n_speed, 0)."""
        return np.empty((np.atleast_1d(np.asarray(rotor_speeds)).size, 0), dtype=complex)
