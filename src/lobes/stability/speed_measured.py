"""Tool FRFs measured at several spindle speeds, and their speed-consistent ZOA boundary.

Spindle dynamics change with speed (bearing stiffness, gyroscopics), so shops tap-test at
several speeds. At each spindle speed the dynamics measured at that speed are used: the
boundary of each measurement is found on the grid speeds next to it, and between two
measurement speeds the limit is interpolated linearly in 1/b, exactly as the AMB spindle's
speed-consistent boundary interpolates between rotor-speed nodes (docs/theory.md §5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from lobes.cutting import Cutting
from lobes.stability.results import CaseResult
from lobes.stability.zoa import lobe_boundary, speed_consistent_boundary, zoa_lobes
from lobes.structures import MeasuredFRF

__all__ = ["SpeedDependentFRF"]

_RPM = 2 * np.pi / 60  # rad/s per rpm


@dataclass(frozen=True)
class SpeedDependentFRF:
    """Measured tool FRFs, one per spindle speed.

    speeds : ndarray, shape (n_meas,), strictly increasing [rad/s]
    measurements : tuple of n_meas MeasuredFRF [m/N]
    """

    speeds: NDArray[np.float64]
    measurements: tuple[MeasuredFRF, ...]

    @property
    def freq_range(self) -> tuple[float, float]:
        """The frequency range every measurement covers [rad/s]."""
        return (
            max(float(m.freq[0]) for m in self.measurements),
            min(float(m.freq[-1]) for m in self.measurements),
        )

    def frf(self, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
        """Tool FRF of each measurement at ``omega`` [rad/s], shape (n_meas, n_freq, 2, 2)."""
        return np.concatenate([m.frf(omega) for m in self.measurements])

    def zoa_cases(
        self,
        chatter_freq: NDArray[np.float64],
        cutting: Cutting,
        n_lobes: int,
        spindle_speed: NDArray[np.float64],
    ) -> list[CaseResult]:
        """One case per measurement (labelled by its speed in rpm), then the speed-consistent
        case (labelled 'spindle'); ``spindle_speed`` must lie within the measured speeds."""
        cases = []
        for speed, m in zip(self.speeds, self.measurements, strict=True):
            lobes = zoa_lobes(m.frf(chatter_freq)[0], chatter_freq, cutting, n_lobes)
            boundary = lobe_boundary(lobes, spindle_speed)
            cases.append(CaseResult("", float(speed), f"{speed / _RPM:g}", boundary, lobes))
        index = {float(s): i for i, s in enumerate(self.speeds)}

        def frf_at(speed: float) -> NDArray[np.complex128]:
            return self.measurements[index[speed]].frf(chatter_freq)[0]

        consistent = speed_consistent_boundary(
            frf_at, self.speeds, chatter_freq, cutting, n_lobes, spindle_speed
        )
        cases.append(CaseResult("", None, "spindle", consistent))
        return cases
