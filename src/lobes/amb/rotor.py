"""Rigid rotor: point maps ``T(z)``, mass and gyroscopic matrices, rotor→milling frame map.

Rotor frame (docs/theory.md §1): origin at the centre of mass, ``z`` along the spin axis from
bearing A towards the tool. Generalized coordinates ``q = [x, y, θx, θy]`` [m, m, rad, rad].
A point of the axis at ``z`` moves by ``x(z) = x + z θy``, ``y(z) = y − z θx``.

This module is the only place that writes a moment arm: every other module builds
displacements as ``T(z) q`` and generalized forces as ``T(z)ᵀ f`` (virtual work).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ROTOR_TO_MILLING",
    "Rotor",
    "RotorModel",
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


class RotorModel(Protocol):
    """What the AMB loop needs of a rotor (:class:`Rotor`, or a flexible one,
    :class:`lobes.amb.flexible.FlexibleRotor`): ``n`` structural coordinates ``η`` with

        M η̈ + (C + Ω G) η̇ + K η = Σ P(s_k)ᵀ f_k,      u(s) = [x(s), y(s)] = P(s) η

    and the rigid rotor with its mass properties, on which controllers are designed.
    Positions ``s`` [m] are the rotor's own axial coordinate: from the centre of mass for a
    rigid rotor, along the shaft for a flexible one (:meth:`rotor_frame` maps them to the
    rigid rotor's frame).
    """

    @property
    def n_coordinates(self) -> int:
        """Number of structural coordinates ``n`` (4 for the rigid rotor)."""
        ...

    @property
    def bending(self) -> NDArray[np.bool_]:
        """True for the bending coordinates, shape (n,); the first four are rigid."""
        ...

    @property
    def max_frequency(self) -> float:
        """Highest frequency [rad/s] the model is meant for (``inf`` for a rigid rotor)."""
        ...

    @property
    def modal_damping_ratio(self) -> float:
        """Structural damping ratio of the bending modes [-] (0 for a rigid rotor)."""
        ...

    def mass_matrix(self) -> NDArray[np.float64]:
        """``M``, shape (n, n)."""
        ...

    def damping_matrix(self) -> NDArray[np.float64]:
        """``C`` (structural damping), shape (n, n)."""
        ...

    def stiffness_matrix(self) -> NDArray[np.float64]:
        """``K`` (elastic stiffness), shape (n, n)."""
        ...

    def gyroscopic(self, spin: ArrayLike) -> NDArray[np.float64]:
        """``Ω G`` for spin ``Ω`` [rad/s], shape ``spin.shape + (n, n)``."""
        ...

    def point_map(self, position: float) -> NDArray[np.float64]:
        """``P(s)`` at position ``s`` [m], shape (2, n)."""
        ...

    def station_map(self, position_a: float, position_b: float) -> NDArray[np.float64]:
        """``[xA, xB, yA, yB]`` at two positions [m], shape (4, n)."""
        ...

    def rotor_frame(self, position: ArrayLike) -> NDArray[np.float64]:
        """Position [m] → axial position from the centre of mass [m]."""
        ...

    def rigid_rotor(self) -> Rotor:
        """The rigid rotor of the same mass properties."""
        ...

    def mass_normalising_scale(self) -> NDArray[np.float64]:
        """``sqrt(diag M)``, shape (n,): ``scale · η`` are mass-normalised coordinates."""
        ...

    def angular_momentum(self) -> NDArray[np.complex128]:
        """Hermitian ``A`` (n, n): ``Re(ηᴴ A η)`` is the orbital angular momentum about +z
        of the motion ``Re(η e^{iωt})`` per unit ω [kg m²] (:func:`lobes.amb.modes.whirl_sense`)."""
        ...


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

    # ---- the RotorModel protocol: four coordinates q, no elastic stiffness or damping

    @property
    def n_coordinates(self) -> int:
        """4: ``q = [x, y, θx, θy]``."""
        return 4

    @property
    def bending(self) -> NDArray[np.bool_]:
        """No bending coordinates, shape (4,)."""
        return np.zeros(4, dtype=bool)

    @property
    def max_frequency(self) -> float:
        """``inf``: a rigid body has no modes of its own to resolve."""
        return float("inf")

    @property
    def modal_damping_ratio(self) -> float:
        """0: no bending modes."""
        return 0.0

    def damping_matrix(self) -> NDArray[np.float64]:
        """Zero (4, 4): the bearings alone damp a rigid rotor."""
        return np.zeros((4, 4))

    def stiffness_matrix(self) -> NDArray[np.float64]:
        """Zero (4, 4): the bearings alone suspend a rigid rotor."""
        return np.zeros((4, 4))

    def point_map(self, position: float) -> NDArray[np.float64]:
        """:func:`point_map` at ``position`` [m] from the centre of mass, shape (2, 4)."""
        return point_map(position)

    def station_map(self, position_a: float, position_b: float) -> NDArray[np.float64]:
        """:func:`station_map` of two positions [m] from the centre of mass, shape (4, 4)."""
        return station_map(position_a, position_b)

    def rotor_frame(self, position: ArrayLike) -> NDArray[np.float64]:
        """The identity: positions are already from the centre of mass [m]."""
        return np.asarray(position, dtype=float)

    def rigid_rotor(self) -> Rotor:
        """This rotor."""
        return self

    def mass_normalising_scale(self) -> NDArray[np.float64]:
        """``[√m, √m, √J, √J]``."""
        return np.sqrt(np.diag(self.mass_matrix()))

    def angular_momentum(self) -> NDArray[np.complex128]:
        """``A`` (4, 4): ``Re(qᴴ A q) = m Im(x ȳ) + J Im(θx θ̄y)`` (the tilt vector turns as
        the orbit ``(z θy, −z θx)`` of any axis point does)."""
        m, j = self.mass, self.transverse_inertia
        ang = np.zeros((4, 4), dtype=complex)
        ang[0, 1], ang[1, 0] = 0.5j * m, -0.5j * m
        ang[2, 3], ang[3, 2] = 0.5j * j, -0.5j * j
        return ang
