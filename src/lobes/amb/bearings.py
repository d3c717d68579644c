"""Radial active magnetic bearings: differential-drive electromagnets, linearized and exact.

Per bearing axis (Li & Zeng (2023) Eqs. (1)–(4), docs/theory.md §2): two opposed magnets with bias
current ``i0`` and control current ``±i``, air gap ``g0 ∓ u``. The net force along ``+u``

    f(u, i) = k [ (i0 + i)² / (g0 − u)² − (i0 − i)² / (g0 + u)² ],   k = μ0 N² A cos α / 4

linearizes at ``u = i = 0`` to ``f = ks u + ki i`` with ``ks = 4 k i0²/g0³ > 0`` (the magnet
pulls the rotor further off centre: negative stiffness) and ``ki = 4 k i0/g0²``. Li & Zeng (2023)
writes the current with the opposite sign; the sign of ``ki`` is a convention, ours makes a
positive current push towards ``+u``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lobes.amb.rotor import station_map

__all__ = ["MU0", "Bearings", "Electromagnet"]

MU0 = 4e-7 * math.pi
"""Vacuum permeability μ0 [H/m] (the SI-2019 value differs by 1e-10 relative)."""


def _positive(name: str, value: float) -> None:
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be positive and finite, got {value}")


class LinearizedForce:
    """``f = ks·u + ki·i`` at the bias point: the short names ``ks`` [N/m] and ``ki`` [N/A]
    of a bearing's ``displacement_stiffness`` and ``current_stiffness``."""

    displacement_stiffness: float
    current_stiffness: float

    @property
    def ks(self) -> float:
        """Displacement stiffness magnitude [N/m]."""
        return self.displacement_stiffness

    @property
    def ki(self) -> float:
        """Current stiffness [N/A]."""
        return self.current_stiffness


@dataclass(frozen=True)
class Electromagnet:
    """One bearing axis: a differential pair of electromagnets.

    air_gap : float            nominal air gap g0 [m]
    bias_current : float       bias current i0 [A]
    turns : float              coil turns per magnet N [-]
    pole_area : float          pole face area A [m²]
    pole_half_angle : float    half angle α between the two poles of a magnet [rad]
                               (π/8 for the usual 8-pole radial bearing)
    """

    air_gap: float
    bias_current: float
    turns: float
    pole_area: float
    pole_half_angle: float = math.pi / 8

    def __post_init__(self) -> None:
        _positive("air gap", self.air_gap)
        _positive("bias current", self.bias_current)
        _positive("coil turns", self.turns)
        _positive("pole area", self.pole_area)
        if not (0.0 <= self.pole_half_angle < math.pi / 2):
            raise ValueError(
                f"pole half-angle must lie in [0, π/2) rad, got {self.pole_half_angle}"
            )

    @property
    def force_constant(self) -> float:
        """``k = μ0 N² A cos α / 4`` [N m²/A²]."""
        return MU0 * self.turns**2 * self.pole_area * math.cos(self.pole_half_angle) / 4.0

    @property
    def displacement_stiffness(self) -> float:
        """``ks = 4 k i0² / g0³`` [N/m], the magnitude of the negative stiffness."""
        return 4.0 * self.force_constant * self.bias_current**2 / self.air_gap**3

    @property
    def current_stiffness(self) -> float:
        """``ki = 4 k i0 / g0²`` [N/A]."""
        return 4.0 * self.force_constant * self.bias_current / self.air_gap**2

    def force(self, displacement: ArrayLike, current: ArrayLike) -> NDArray[np.float64]:
        """Nonlinear net force along ``+u`` [N], broadcast over the inputs.

        displacement : rotor displacement u from the centre towards one magnet [m], |u| < g0
        current : control current i [A]; each coil carries ``i0 ± i``. Coil currents cannot
                  reverse in a real amplifier; here ``(i0 ± i)²`` is used as written, so
                  clip ``|i| ≤ i0`` upstream if the amplifier saturates.
        """
        u = np.asarray(displacement, dtype=float)
        i = np.asarray(current, dtype=float)
        if np.any(np.abs(u) >= self.air_gap):
            raise ValueError("rotor displacement reaches the air gap: the rotor touches down")
        g0, i0 = self.air_gap, self.bias_current
        return self.force_constant * ((i0 + i) ** 2 / (g0 - u) ** 2 - (i0 - i) ** 2 / (g0 + u) ** 2)


@dataclass(frozen=True)
class Bearings(LinearizedForce):
    """Two equal radial bearings A and B, linearized at the bias point.

    a_position : float               axial position of bearing A from the centre of mass [m]
    b_position : float               axial position of bearing B [m] (+ towards the tool)
    displacement_stiffness : float   ks > 0, magnitude of the negative stiffness [N/m]
    current_stiffness : float        ki > 0 [N/A]
    magnet : Electromagnet | None    physical model behind ks, ki, for the nonlinear force
    """

    a_position: float
    b_position: float
    displacement_stiffness: float
    current_stiffness: float
    magnet: Electromagnet | None = None

    def __post_init__(self) -> None:
        if not (np.isfinite(self.a_position) and np.isfinite(self.b_position)):
            raise ValueError("bearing positions must be finite")
        if self.a_position == self.b_position:
            raise ValueError(f"bearings A and B are at the same axial position {self.a_position} m")
        _positive("bearing displacement stiffness ks (a magnitude)", self.displacement_stiffness)
        _positive("bearing current stiffness ki", self.current_stiffness)

    @classmethod
    def from_physical(
        cls,
        a_position: float,
        b_position: float,
        air_gap: float,
        bias_current: float,
        turns: float,
        pole_area: float,
        pole_half_angle: float = math.pi / 8,
    ) -> Bearings:
        """Bearings from the magnet design (Li & Zeng (2023) Eqs. (1)–(4)); units as in
        :class:`Electromagnet` and the positions in [m]."""
        magnet = Electromagnet(air_gap, bias_current, turns, pole_area, pole_half_angle)
        return cls(
            a_position,
            b_position,
            magnet.displacement_stiffness,
            magnet.current_stiffness,
            magnet,
        )

    def station_map(self) -> NDArray[np.float64]:
        """``T_b``: ``q`` → bearing displacements ``[xA, xB, yA, yB]`` [m], shape (4, 4)."""
        return station_map(self.a_position, self.b_position)

    def linear_force(self, displacement: ArrayLike, current: ArrayLike) -> NDArray[np.float64]:
        """``f = ks u + ki i`` [N] per bearing axis, broadcast; u [m], i [A]."""
        u = np.asarray(displacement, dtype=float)
        i = np.asarray(current, dtype=float)
        return self.displacement_stiffness * u + self.current_stiffness * i

    def force(self, displacement: ArrayLike, current: ArrayLike) -> NDArray[np.float64]:
        """Force per bearing axis [N], nonlinear when the magnet design is known.

        displacement : bearing displacements u [m] (any shape, e.g. (..., 4) in the order
                       ``[xA, xB, yA, yB]``); current : control currents i [A], same shape.
        Without an :class:`Electromagnet` this is :meth:`linear_force`.
        """
        if self.magnet is None:
            return self.linear_force(displacement, current)
        return self.magnet.force(displacement, current)
