"""Rigid rotor: point maps ``T(z)``, mass and gyroscopic matrices, rotor→milling frame map.

Rotor frame (docs/theory.md §1): origin at the centre of mass, ``z`` along the spin axis from
bearing A towards the tool. Generalized coordinates ``q = [x, y, θx, θy]`` [m, m, rad, rad].
A point of the axis at ``z`` moves by ``x(z) = x + z θy``, ``y(z) = y − z θx``.

This module is the only place that writes a moment arm: every other module builds
displacements as ``T(z) q`` and generalized forces as ``T(z)ᵀ f`` (virtual work).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ROTOR_TO_MILLING",
    "Rotor",
    "point_map",
    "station_map",
    "to_milling_frame",
]

# x_m = x_r, y_m = −y_r. The rotor spins +Ω about +z_r, which points away from a viewer
# at the spindle looking at the tool tip; the milling frame's φ runs clockwise from +y_m
# for that viewer. One reflection makes the two senses agree (docs/theory.md §1).
ROTOR_TO_MILLING: NDArray[np.float64] = np.array([[1.0, 0.0], [0.0, -1.0]])
ROTOR_TO_MILLING.setflags(write=False)


def to_milling_frame(g: ArrayLike) -> NDArray[np.complex128]:
    """Map a rotor-frame 2×2 FRF (shape (..., 2, 2)) to the milling frame: ``R G Rᵀ``.

    ``R`` is :data:`ROTOR_TO_MILLING`, its own inverse, so the same call maps back.
    """
    # R = diag(1, −1), so (R G Rᵀ)_ij = r_i r_j G_ij: flip the signs of the cross terms
    # instead of two stacked 2×2 products (~10× faster on (n_Ω, n_w, 2, 2) stacks).
    out = np.array(g, dtype=complex)
    out[..., 0, 1] *= -1
    out[..., 1, 0] *= -1
    return out


def point_map(z: float) -> NDArray[np.float64]:
    """Displacement of the axis point at ``z`` [m]: ``u(z) = T(z) q``, shape (2, 4).

    ``T(z) = [[1, 0, 0, z], [0, 1, −z, 0]]`` for ``q = [x, y, θx, θy]``; ``u = [x(z), y(z)]``
    in the rotor frame [m]. Forces ``f`` at ``z`` act as generalized forces ``T(z)ᵀ f``.
    """
    z = float(z)
    return np.array([[1.0, 0.0, 0.0, z], [0.0, 1.0, -z, 0.0]])


def station_map(z_a: float, z_b: float) -> NDArray[np.float64]:
    """Map ``q`` to the displacements ``[xA, xB, yA, yB]`` at stations ``z_a``, ``z_b`` [m].

    Shape (4, 4); raises ``ValueError`` when the stations coincide (the map is singular).
    """
    if not (np.isfinite(z_a) and np.isfinite(z_b)):
        raise ValueError(f"station positions must be finite, got {z_a} and {z_b}")
    if z_a == z_b:
        raise ValueError(f"the two stations are at the same axial position {z_a} m")
    za, zb = float(z_a), float(z_b)
    # the rows of point_map(z_a), point_map(z_b) interleaved, written out (built per
    # closed loop, several times: np.stack of the two maps cost 4× this)
    return np.array(
        [[1.0, 0.0, 0.0, za], [1.0, 0.0, 0.0, zb], [0.0, 1.0, -za, 0.0], [0.0, 1.0, -zb, 0.0]]
    )


def _positive(name: str, value: float) -> None:
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be positive and finite, got {value}")


@dataclass(frozen=True)
class Rotor:
    """Axisymmetric rigid rotor.

    mass : float                 [kg]
    transverse_inertia : float   J = Jx = Jy about the centre of mass [kg m²]
    polar_inertia : float        Jz about the spin axis [kg m²]
    """

    mass: float
    transverse_inertia: float
    polar_inertia: float

    def __post_init__(self) -> None:
        _positive("rotor mass", self.mass)
        _positive("rotor transverse inertia", self.transverse_inertia)
        _positive("rotor polar inertia", self.polar_inertia)

    def mass_matrix(self) -> NDArray[np.float64]:
        """``M = diag(m, m, J, J)`` [kg, kg, kg m², kg m²], shape (4, 4)."""
        m, j = self.mass, self.transverse_inertia
        return np.diag([m, m, j, j])

    def gyroscopic(self, spin: ArrayLike) -> NDArray[np.float64]:
        """Gyroscopic matrix ``G(Ω)`` [N m s/rad], shape ``spin.shape + (4, 4)``.

        spin : rotor speed Ω about +z [rad/s], scalar or array.
        ``G[θx, θy] = +Jz Ω``, ``G[θy, θx] = −Jz Ω``: ``J θ̈x + Jz Ω θ̇y = Mx``,
        ``J θ̈y − Jz Ω θ̇x = My``. Skew-symmetric, so it does no work.
        """
        w = np.asarray(spin, dtype=float)
        g = np.zeros((*w.shape, 4, 4))
        g[..., 2, 3] = self.polar_inertia * w
        g[..., 3, 2] = -self.polar_inertia * w
        return g
