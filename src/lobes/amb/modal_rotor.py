"""A flexible rotor given by its modal data: for rotors designed in another FE code.

The data (docs/theory.md §9, README "Modal rotor file"): the rigid-body mass properties, named
stations along the rotor's axis, and per bending mode its natural frequency, modal mass,
damping ratio and the shape at every station; optionally the gyroscopic matrix per unit speed.
The rotor is axisymmetric: each mode is a pair, the same shape in the xz and the yz plane.

Coordinates, as :class:`lobes.amb.flexible.FlexibleRotor`'s: the rigid rotor's
``[x, y, θx, θy]`` about the centre of mass, then each mode's xz copy and yz copy,
mass-normalised (shapes given for a modal mass ``m_k`` are divided by ``√m_k``):

    M = diag(m, m, J, J, 1, …),  K = diag(0, 0, 0, 0, ωk², ωk², …),
    C = diag(0, 0, 0, 0, 2ζk ωk, 2ζk ωk, …),
    x(s) = x + (s − s_c) θy + Σ φk(s) ηk,xz,   y(s) = y − (s − s_c) θx + Σ φk(s) ηk,yz.

Gyroscopics: the matrix ``G`` per unit speed if the data carry it (skew-symmetric, in the
coordinates above, as :func:`lobes.amb.flexible.reduce` builds it). Without it the rigid block
is the rigid rotor's (``Jz``) and the bending modes have none: no forward/backward split of a
bending pair and no spin coupling between tilt and bending. The model is exact only at its
stations: a position that is not one is an error.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lobes.amb.flexible import CUTOFF_FACTOR, FlexibleRotor
from lobes.amb.rotor import Rotor, point_map
from lobes.amb.shaft import MassProperties

__all__ = [
    "STATION_TOLERANCE",
    "ModalRotor",
    "default_band",
    "modal_rotor_data",
    "modal_rotor_from",
]

STATION_TOLERANCE = 1e-9
"""A position [m] is a station when it is within this of the station's position."""


@dataclass(frozen=True)
class ModalRotor:
    """A free-free flexible rotor from modal data (module doc); a
    :class:`lobes.amb.rotor.RotorModel`.

    properties : MassProperties                   mass [kg], centre of mass along the axis [m],
                                                  transverse inertia about it, polar inertia [kg m²]
    stations : tuple of str (n_st,)               station names
    positions : ndarray, shape (n_st,)            station positions along the axis [m]
    frequency : ndarray, shape (n_b,)             bending natural frequencies ωk [rad/s]
    damping : ndarray, shape (n_b,)               modal damping ratios ζk [-]
    shape : ndarray, shape (n_b, n_st)            mass-normalised shapes φk(s) [kg^-½]
    residual : ndarray of bool, shape (n_b,)      static-flexibility pseudo-modes
    modal_gyroscopic : ndarray | None, (n, n)     G per unit speed [kg m² per coordinate
                                                  pair], skew; None: rigid block only
    band : float                                  highest frequency the data are meant
                                                  for [rad/s]
    """

    properties: MassProperties
    stations: tuple[str, ...]
    positions: NDArray[np.float64]
    frequency: NDArray[np.float64]
    damping: NDArray[np.float64]
    shape: NDArray[np.float64]
    residual: NDArray[np.bool_]
    modal_gyroscopic: NDArray[np.float64] | None
    band: float

    def __post_init__(self) -> None:
        n_b, n_st = self.frequency.size, self.positions.size
        if self.shape.shape != (n_b, n_st) or self.damping.shape != (n_b,):
            raise ValueError(f"modal data of {n_b} modes at {n_st} stations: shapes disagree")
        if len(self.stations) != n_st:
            raise ValueError("one name per station")
        if np.any(~np.isfinite(self.frequency)) or np.any(self.frequency <= 0):
            raise ValueError("bending frequencies must be positive and finite")
        if np.any(~np.isfinite(self.damping)) or np.any((self.damping < 0) | (self.damping >= 1)):
            raise ValueError("modal damping ratios must lie in [0, 1)")
        g = self.modal_gyroscopic
        n = 4 + 2 * n_b
        if g is not None:
            if g.shape != (n, n):
                raise ValueError(f"the gyroscopic matrix must be {n}×{n}, got {g.shape}")
            scale = max(float(np.abs(g).max()), 1e-300)
            if float(np.abs(g + g.T).max()) > 1e-9 * scale:
                raise ValueError("the gyroscopic matrix must be skew-symmetric")
        if not self.band > 0:  # inf: no bending modes to bound it
            raise ValueError(f"the band must be positive [rad/s], got {self.band}")
        Rotor(
            self.properties.mass, self.properties.transverse_inertia, self.properties.polar_inertia
        )

    # ---- the RotorModel protocol

    @property
    def n_modal(self) -> int:
        """4 rigid + 2 per bending mode."""
        return 4 + 2 * int(self.frequency.size)

    @property
    def n_coordinates(self) -> int:
        """:attr:`n_modal`."""
        return self.n_modal

    @property
    def bending(self) -> NDArray[np.bool_]:
        """True for the bending coordinates, shape (n,)."""
        return np.arange(self.n_modal) >= 4

    @property
    def max_frequency(self) -> float:
        """:attr:`band` [rad/s]."""
        return self.band

    @property
    def modal_damping_ratio(self) -> float:
        """The least modal damping ratio of the true bending modes [-] (0 if none)."""
        true = self.damping[~self.residual]
        return float(true.min()) if true.size else 0.0

    def _diagonal(
        self, rigid: Sequence[float], per_mode: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        return np.diag(np.concatenate([rigid, np.repeat(per_mode, 2)]))

    def mass_matrix(self) -> NDArray[np.float64]:
        """``diag(m, m, J, J, 1, …)``, shape (n, n)."""
        p = self.properties
        j = p.transverse_inertia
        return self._diagonal([p.mass, p.mass, j, j], np.ones(self.frequency.size))

    def damping_matrix(self) -> NDArray[np.float64]:
        """``diag(0, 0, 0, 0, 2ζk ωk, …)``, shape (n, n)."""
        return self._diagonal([0.0] * 4, 2.0 * self.damping * self.frequency)

    def stiffness_matrix(self) -> NDArray[np.float64]:
        """``diag(0, 0, 0, 0, ωk², …)``, shape (n, n)."""
        return self._diagonal([0.0] * 4, self.frequency**2)

    def gyroscopic_matrix(self) -> NDArray[np.float64]:
        """``G`` per unit speed, shape (n, n): the data's, or the rigid rotor's block alone."""
        if self.modal_gyroscopic is not None:
            return self.modal_gyroscopic
        g = np.zeros((self.n_modal, self.n_modal))
        g[:4, :4] = self.rigid_rotor().gyroscopic(1.0)
        return g

    def gyroscopic(self, spin: ArrayLike) -> NDArray[np.float64]:
        """``Ω G`` for spin ``Ω`` [rad/s], shape ``spin.shape + (n, n)``."""
        w = np.asarray(spin, dtype=float)
        return w[..., None, None] * self.gyroscopic_matrix()

    def station_index(self, position: float) -> int:
        """The station at ``position`` [m]; ``ValueError`` naming the stations if none."""
        k = int(np.argmin(np.abs(self.positions - float(position))))
        if abs(self.positions[k] - float(position)) > STATION_TOLERANCE:
            known = ", ".join(
                f"{n} {z:g} m" for n, z in zip(self.stations, self.positions, strict=True)
            )
            raise ValueError(
                f"position {float(position):g} m is not a station of the modal data ({known})"
            )
        return k

    def point_map(self, position: float) -> NDArray[np.float64]:
        """``[x(s), y(s)] = P(s) η`` at the station at ``position`` [m], shape (2, n)."""
        k = self.station_index(position)
        out = np.zeros((2, self.n_modal))
        out[:, :4] = point_map(float(self.rotor_frame(position)))
        out[0, 4::2] = self.shape[:, k]
        out[1, 5::2] = self.shape[:, k]
        return out

    def station_map(self, position_a: float, position_b: float) -> NDArray[np.float64]:
        """``[xA, xB, yA, yB]`` at two stations [m], shape (4, n)."""
        pa, pb = self.point_map(position_a), self.point_map(position_b)
        return np.stack([pa[0], pb[0], pa[1], pb[1]])

    def rotor_frame(self, position: ArrayLike) -> NDArray[np.float64]:
        """Axial position [m] → ``z = s − s_c`` [m] of the rigid rotor's frame."""
        return np.asarray(position, dtype=float) - self.properties.centre_of_mass

    def rigid_rotor(self) -> Rotor:
        """The rigid rotor with the same mass properties."""
        p = self.properties
        return Rotor(p.mass, p.transverse_inertia, p.polar_inertia)

    def mass_normalising_scale(self) -> NDArray[np.float64]:
        """``sqrt(diag M)``, shape (n,)."""
        return np.sqrt(np.diag(self.mass_matrix()))

    def angular_momentum(self) -> NDArray[np.complex128]:
        """Hermitian ``A`` (n, n), as :meth:`FlexibleRotor.angular_momentum`. The modes are
        M-orthonormal within each plane and about the centre of mass, so the xz–yz cross
        products pair each coordinate with its own copy only: ``m`` for the translations,
        ``J`` for the tilts, 1 for each bending pair."""
        ang = np.zeros((self.n_modal, self.n_modal), dtype=complex)
        ang[:4, :4] = self.rigid_rotor().angular_momentum()
        for k in range(4, self.n_modal, 2):
            ang[k, k + 1], ang[k + 1, k] = 0.5j, -0.5j
        return ang


def modal_rotor_from(
    rotor: FlexibleRotor,
    stations: Mapping[str, float],
    gyroscopics: bool = True,
) -> ModalRotor:
    """The modal data of an FE rotor's reduction at ``stations`` (name → position along the
    shaft [m]): every modal coordinate it keeps (residual pseudo-modes included), with the
    full gyroscopic matrix unless ``gyroscopics`` is False. Its FRFs and closed-loop roots
    are the FE rotor's at those stations."""
    names = tuple(stations)
    pos = np.array([float(stations[n]) for n in names])
    idx = np.arange(4, rotor.n_modal, 2)
    shape = np.stack([rotor.point_map(s)[0, idx] for s in pos], axis=1)
    return ModalRotor(
        properties=rotor.properties,
        stations=names,
        positions=pos,
        frequency=np.asarray(rotor.frequency[idx], dtype=float),
        damping=np.full(idx.size, rotor.damping_ratio),
        shape=np.asarray(shape, dtype=float),
        residual=np.asarray(rotor.residual[idx], dtype=bool),
        modal_gyroscopic=np.array(rotor.modal_gyroscopic) if gyroscopics else None,
        band=rotor.max_frequency,
    )


def modal_rotor_data(rotor: ModalRotor) -> dict[str, Any]:
    """The plain data of the modal rotor file format (README "Modal rotor file"), in its
    units (Hz, kg, m), floats written to round-trip exactly; shapes mass-normalised."""
    p = rotor.properties
    modes: list[dict[str, Any]] = []
    for k in range(rotor.frequency.size):
        mode: dict[str, Any] = {
            "frequency_hz": float(rotor.frequency[k] / (2 * np.pi)),
            "modal_mass_kg": 1.0,
            "damping_ratio": float(rotor.damping[k]),
        }
        if rotor.residual[k]:
            mode["residual"] = True
        mode["shape"] = {n: float(rotor.shape[k, j]) for j, n in enumerate(rotor.stations)}
        modes.append(mode)
    data: dict[str, Any] = {
        "format": "lobes modal rotor 1",
        "rigid_body": {
            "mass_kg": float(p.mass),
            "centre_of_mass_m": float(p.centre_of_mass),
            "transverse_inertia_kgm2": float(p.transverse_inertia),
            "polar_inertia_kgm2": float(p.polar_inertia),
        },
        "stations": {n: float(z) for n, z in zip(rotor.stations, rotor.positions, strict=True)},
        "max_frequency_hz": float(rotor.band / (2 * np.pi)),
        "modes": modes,
    }
    if rotor.modal_gyroscopic is not None:
        data["gyroscopic"] = [[float(v) for v in row] for row in rotor.modal_gyroscopic]
    return data


def default_band(frequency: NDArray[np.float64], residual: NDArray[np.bool_]) -> float:
    """The band [rad/s] modal data are good for without a stated one: a third of the
    highest true bending frequency (the FE reduction's rule, :data:`CUTOFF_FACTOR`)."""
    true = frequency[~residual]
    return float(true.max() / CUTOFF_FACTOR) if true.size else float("inf")
