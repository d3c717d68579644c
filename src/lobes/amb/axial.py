"""Axial (thrust) magnetic bearing: the fifth degree of freedom ``z`` of the rotor.

Li & Zeng (2023) §2.2: the axial motion couples to the radial ones only weakly and is controlled on
its own, ``m z̈ = ksz z + kiz iz`` (Li & Zeng (2023) Eq. (7), fifth row; its Table 1 prints the
displacement stiffness with a negative sign, the magnitude is what the physics needs: a
differential thrust bearing pulls the rotor towards the nearer pole, docs/theory.md §2). The
rotor's ``z`` is its axial displacement from the centre of the thrust bearing [m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lobes.amb.bearings import Electromagnet, LinearizedForce

__all__ = ["AxialBearing", "AxialPD"]


def _positive(name: str, value: float) -> None:
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be positive and finite, got {value}")


@dataclass(frozen=True)
class AxialBearing(LinearizedForce):
    """Differential thrust bearing, linearized at the bias point: ``f = ksz z + kiz iz``.

    displacement_stiffness : float  ksz > 0, magnitude of the negative stiffness [N/m]
    current_stiffness : float       kiz > 0 [N/A]
    magnet : Electromagnet | None   physical model (pole half-angle 0 for a thrust disc),
                                    for the nonlinear force
    """

    displacement_stiffness: float
    current_stiffness: float
    magnet: Electromagnet | None = None

    def __post_init__(self) -> None:
        _positive("axial displacement stiffness ksz (a magnitude)", self.displacement_stiffness)
        _positive("axial current stiffness kiz", self.current_stiffness)

    @classmethod
    def from_physical(
        cls, air_gap: float, bias_current: float, turns: float, pole_area: float
    ) -> AxialBearing:
        """Thrust bearing from its magnet design: air gap [m], bias current [A], turns [-],
        pole area [m²]; the poles face the disc squarely (half-angle 0)."""
        magnet = Electromagnet(air_gap, bias_current, turns, pole_area, 0.0)
        return cls(magnet.displacement_stiffness, magnet.current_stiffness, magnet)

    def linear_force(self, displacement: ArrayLike, current: ArrayLike) -> NDArray[np.float64]:
        """``f = ksz z + kiz iz`` [N]; displacement [m], current [A], broadcast."""
        z = np.asarray(displacement, dtype=float)
        i = np.asarray(current, dtype=float)
        return self.displacement_stiffness * z + self.current_stiffness * i

    def force(self, displacement: ArrayLike, current: ArrayLike) -> NDArray[np.float64]:
        """Axial force [N], nonlinear when the magnet design is known (else linear)."""
        if self.magnet is None:
            return self.linear_force(displacement, current)
        return self.magnet.force(displacement, current)


@dataclass(frozen=True)
class AxialPD:
    """Axial PD for the controllers that only define a radial law: ``iz = −(kp z + kd ż)``.

    kp : float   [A/m]      kd : float   [A s/m]
    """

    kp: float
    kd: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.kp) and np.isfinite(self.kd) and self.kd >= 0):
            raise ValueError(f"axial PD gains must be finite, kd ≥ 0; got {self.kp}, {self.kd}")

    @classmethod
    def from_target(
        cls, mass: float, bearing: AxialBearing, frequency: float, damping_ratio: float
    ) -> AxialPD:
        """Gains that put the axial mode at ``frequency`` [rad/s], ``damping_ratio`` [-]:
        ``m z̈ + kiz kd ż + (kiz kp − ksz) z = 0`` matched to ``z̈ + 2ζω ż + ω² z = 0``;
        mass [kg]."""
        _positive("axial target frequency", frequency)
        if not (math.isfinite(damping_ratio) and damping_ratio >= 0):
            raise ValueError(f"axial damping ratio must be non-negative, got {damping_ratio}")
        kp = (mass * frequency**2 + bearing.ks) / bearing.ki
        kd = 2.0 * damping_ratio * frequency * mass / bearing.ki
        return cls(kp, kd)
