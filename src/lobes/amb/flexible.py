"""Flexible rotor in modal coordinates: the rigid rotor's four motions plus bending modes.

The free-free FE model of :mod:`lobes.amb.shaft` is reduced on the basis ``Φ = [Φr, Φb]``
(docs/theory.md §9):

- ``Φr`` (4 columns): the rigid motions ``q = [x, y, θx, θy]`` of :class:`lobes.amb.rotor.Rotor`
  about the centre of mass. These coordinates *are* the rigid rotor's: their block of the
  reduced mass matrix is ``diag(m, m, J, J)`` and of the gyroscopic matrix ``Rotor.gyroscopic``.
  A point at shaft position ``s`` is at ``z = s − s_c`` in the rigid rotor's frame
  (:meth:`FlexibleRotor.rotor_frame`).
- ``Φb``: the free-free bending modes at rest, one per plane for each frequency (xz plane
  first, then its copy in the yz plane), mass-normalised and M-orthogonal to ``Φr``.
- residual pairs (optional, ``load_positions``): the static deflection of the modes left out
  under a unit force at each load point (bearings, tool), orthonormalised like modes, so the
  truncation keeps the exact static flexibility between load points and stations.

Reduced equation, ``η`` the modal coordinates (rigid first):

    M η̈ + (C + Ω G) η̇ + K η = Φᵀ f,      u(s) = [x(s), y(s)] = P(s) η

with ``M = diag(m, m, J, J, 1, …)``, ``K = diag(0, 0, 0, 0, ωk², …)``, ``C = diag(0, 0, 0, 0,
2ζωk, …)`` (bending modes get the modal damping ratio ζ; the rigid modes none: the bearings
suspend them) and ``G = Φᵀ G_FE Φ``, full: spin couples the planes, splits each bending pair
into forward and backward whirl, and couples the rigid tilt to the bending modes.

Cut-off rule (:func:`reduce`): keep every bending mode up to
``max(3 × the highest frequency any analysis uses, 2π·30 kHz)``. Modes above it add at most
their static flexibility inside the band; :func:`modal_convergence` measures what doubling
the modes kept changes in the station receptances.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lobes.amb.rotor import Rotor
from lobes.amb.shaft import MassProperties, ShaftModel

__all__ = [
    "CUTOFF_FACTOR",
    "CUTOFF_FLOOR",
    "BendingModes",
    "FlexibleRotor",
    "modal_convergence",
    "reduce",
]

CUTOFF_FACTOR = 3.0
"""Bending modes are kept up to this multiple of the highest analysis frequency [-]."""

CUTOFF_FLOOR = 2 * np.pi * 30e3
"""…and at least up to this frequency [rad/s] (30 kHz: with the residual pairs, doubling
the modes then changes the bundled rotor's station receptances by < 1e-4 up to 5 kHz at
15000 rpm; at 20 kHz by 2e-3, the gyroscopic coupling to the modes left out)."""


@dataclass(frozen=True)
class BendingModes:
    """Free-free bending modes at rest, one per frequency (each is a pair: xz and yz plane).

    frequency : ndarray, shape (n_b,)              natural frequency [rad/s], ascending
    positions : ndarray, shape (n_pos,)            stations along the shaft [m]
    shape : ndarray, shape (n_b, n_pos)            x(s) of the xz-plane mode [-], scaled so
                                                   that its largest |x| along the shaft is 1
    """

    frequency: NDArray[np.float64]
    positions: NDArray[np.float64]
    shape: NDArray[np.float64]


@dataclass(frozen=True)
class FlexibleRotor:
    """A free-free flexible rotor reduced to modal coordinates (module doc).

    shaft : ShaftModel                               the FE model it reduces
    modes : ndarray, shape (4 n_node, n)             basis Φ: nodal DOFs per modal coordinate
    modal_mass : ndarray, shape (n, n)               M = diag(m, m, J, J, 1, …) [kg, kg m², 1]
    modal_stiffness : ndarray, shape (n, n)          K = diag(0, 0, 0, 0, ωk², …)
    modal_damping : ndarray, shape (n, n)            C = diag(0, 0, 0, 0, 2ζωk, …)
    modal_gyroscopic : ndarray, shape (n, n)         G for Ω = 1 rad/s, skew-symmetric
    frequency : ndarray, shape (n,)                  0 (rigid), ωk (bending) [rad/s]
    residual : ndarray of bool, shape (n,)           the residual pseudo-modes (static
                                                     flexibility of the modes left out)
    damping_ratio : float                            ζ of every bending mode [-]
    cutoff : float                                   highest bending frequency allowed [rad/s]
    load_positions : tuple of float                  shaft positions of the residual loads [m]

    Units of ``η``: m and rad for the rigid coordinates, m·kg^½ for the bending ones.
    """

    shaft: ShaftModel
    modes: NDArray[np.float64]
    modal_mass: NDArray[np.float64]
    modal_stiffness: NDArray[np.float64]
    modal_damping: NDArray[np.float64]
    modal_gyroscopic: NDArray[np.float64]
    frequency: NDArray[np.float64]
    residual: NDArray[np.bool_]
    damping_ratio: float
    cutoff: float
    load_positions: tuple[float, ...] = ()

    @property
    def n_modal(self) -> int:
        """Number of modal coordinates: 4 rigid + 2 per bending frequency."""
        return int(self.frequency.size)

    @property
    def n_coordinates(self) -> int:
        """:attr:`n_modal` (the :class:`lobes.amb.rotor.RotorModel` protocol)."""
        return self.n_modal

    @property
    def max_frequency(self) -> float:
        """The band the reduction is built for [rad/s]: ``cutoff / CUTOFF_FACTOR``."""
        return self.cutoff / CUTOFF_FACTOR

    @property
    def modal_damping_ratio(self) -> float:
        """:attr:`damping_ratio` of every bending mode [-]."""
        return self.damping_ratio

    @property
    def properties(self) -> MassProperties:
        """Mass, centre of mass, transverse and polar inertia."""
        return self.shaft.properties

    @property
    def bending(self) -> NDArray[np.bool_]:
        """True for the bending coordinates (residual pseudo-modes included), shape (n,)."""
        return np.arange(self.n_modal) >= 4

    def mass_normalising_scale(self) -> NDArray[np.float64]:
        """``sqrt(diag M)``, shape (n,): ``scale · η`` are mass-normalised coordinates
        (``[√m, √m, √J, √J, 1, …]``)."""
        return np.sqrt(np.diag(self.modal_mass))

    def rigid_rotor(self) -> Rotor:
        """The rigid rotor with the same mass properties (centre-of-mass frame)."""
        p = self.properties
        return Rotor(p.mass, p.transverse_inertia, p.polar_inertia)

    def rotor_frame(self, position: ArrayLike) -> NDArray[np.float64]:
        """Shaft position ``s`` [m] → ``z = s − s_c`` [m] of the rigid rotor's frame."""
        return np.asarray(position, dtype=float) - self.properties.centre_of_mass

    def mass_matrix(self) -> NDArray[np.float64]:
        """``M`` [kg, kg m², 1], shape (n, n)."""
        return self.modal_mass

    def damping_matrix(self) -> NDArray[np.float64]:
        """``C`` [N s/m per coordinate], shape (n, n)."""
        return self.modal_damping

    def stiffness_matrix(self) -> NDArray[np.float64]:
        """``K`` [N/m per coordinate], shape (n, n)."""
        return self.modal_stiffness

    def angular_momentum(self) -> NDArray[np.complex128]:
        """Hermitian ``A`` (n, n): ``Re(ηᴴ A η)`` is the orbital angular momentum about +z
        of the whole rotor's motion ``Re(η e^{iωt})`` per unit ω [kg m²]: with each plane's
        beam DOFs ``w_x = (x, θy)``, ``w_y = (y, −θx)`` along the shaft and the plane mass
        matrix ``Mp``, ``Im(w_xᵀ Mp w̄_y)``. On the rigid coordinates it is the rigid
        rotor's :meth:`lobes.amb.rotor.Rotor.angular_momentum`."""
        mp, _, dof_x = _plane(self.shaft)
        n = self.shaft.nodes.size
        dof_y = (4 * np.arange(n)[:, None] + np.array([1, 2])[None, :]).ravel()
        sign = np.tile([1.0, -1.0], n)[:, None]
        wx, wy = self.modes[dof_x], sign * self.modes[dof_y]
        cross = wx.T @ mp @ wy
        return np.asarray(0.5j * (cross - cross.T))

    def gyroscopic(self, spin: ArrayLike) -> NDArray[np.float64]:
        """``Ω G`` for spin ``Ω`` [rad/s] about +z, shape ``spin.shape + (n, n)``."""
        w = np.asarray(spin, dtype=float)
        return w[..., None, None] * self.modal_gyroscopic

    def point_map(self, position: float) -> NDArray[np.float64]:
        """``u(s) = [x(s), y(s)] = P(s) η`` [m] at shaft position ``s`` [m], shape (2, n);
        forces ``f`` at ``s`` act as modal forces ``P(s)ᵀ f``. Its rigid block is
        :func:`lobes.amb.rotor.point_map` at ``s − s_c``."""
        return self.shaft.displacement_map(position) @ self.modes

    def station_map(self, position_a: float, position_b: float) -> NDArray[np.float64]:
        """``[xA, xB, yA, yB]`` at two shaft positions [m], shape (4, n) (the row order of
        :func:`lobes.amb.rotor.station_map`)."""
        pa, pb = self.point_map(position_a), self.point_map(position_b)
        return np.stack([pa[0], pb[0], pa[1], pb[1]])

    def dynamic_stiffness(self, omega: ArrayLike, spin: float = 0.0) -> NDArray[np.complex128]:
        """``−ω² M + iω (C + Ω G) + K`` for ``omega`` (n_w,) [rad/s], shape (n_w, n, n)."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))[:, None, None]
        c = self.modal_damping + float(spin) * self.modal_gyroscopic
        return -(w**2) * self.modal_mass + 1j * w * c + self.modal_stiffness

    def receptance(
        self,
        omega: ArrayLike,
        out_positions: Sequence[float],
        in_positions: Sequence[float] | None = None,
        spin: float = 0.0,
    ) -> NDArray[np.complex128]:
        """Free-free receptance [m/N] from forces at ``in_positions`` (default: the outputs)
        to displacements at ``out_positions`` [m], shape (n_w, 2 n_out, 2 n_in), rows
        ``[x(s1), y(s1), x(s2), …]``. ``omega`` [rad/s] must not contain 0."""
        p_out = np.vstack([self.point_map(s) for s in out_positions])
        ins = out_positions if in_positions is None else in_positions
        p_in = np.vstack([self.point_map(s) for s in ins])
        z = self.dynamic_stiffness(omega, spin)
        rhs = np.broadcast_to(p_in.T.astype(complex), (z.shape[0], *p_in.T.shape))
        return np.asarray(p_out @ np.linalg.solve(z, rhs))

    def eigenvalues(self, spin: float = 0.0) -> NDArray[np.complex128]:
        """Roots of the free-free reduced model at spin ``Ω`` [rad/s], shape (2n,), sorted
        by imaginary part (the eight rigid-body roots are 0)."""
        n = self.n_modal
        m_inv = np.diag(1.0 / np.diag(self.modal_mass))
        a = np.zeros((2 * n, 2 * n))
        a[:n, n:] = np.eye(n)
        a[n:, :n] = -m_inv @ self.modal_stiffness
        a[n:, n:] = -m_inv @ (self.modal_damping + float(spin) * self.modal_gyroscopic)
        lam = np.linalg.eigvals(a)
        return np.asarray(lam[np.argsort(lam.imag, kind="stable")])

    def bending_modes(self, positions: Sequence[float]) -> BendingModes:
        """The free-free bending modes at rest with their xz-plane shapes at ``positions``
        (shaft positions [m]), each scaled so that its largest |x| at the nodes is 1 and
        the largest is positive."""
        idx = np.flatnonzero(self.bending & ~self.residual)[::2]  # xz-plane copy of each pair
        along = self.modes[0::4, idx]  # x at every node, (n_node, n_b)
        k = np.argmax(np.abs(along), axis=0)
        peak = along[k, np.arange(idx.size)]
        at = (
            np.vstack([self.point_map(s)[0, idx] for s in positions]).T
            if len(positions)
            else (np.zeros((idx.size, 0)))
        )
        return BendingModes(
            self.frequency[idx].copy(),
            np.asarray(positions, dtype=float),
            at / peak[:, None],
        )


def _plane(shaft: ShaftModel) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """The xz plane's mass and stiffness over (x, θy) of every node, and their DOF indices
    (the yz plane has the same matrices over (y, −θx): M and K do not couple the planes)."""
    n = shaft.nodes.size
    dof = (4 * np.arange(n)[:, None] + np.array([0, 3])[None, :]).ravel()
    return shaft.mass[np.ix_(dof, dof)], shaft.stiffness[np.ix_(dof, dof)], dof


def reduce(
    shaft: ShaftModel,
    max_frequency: float = 0.0,
    damping_ratio: float = 0.005,
    load_positions: Sequence[float] = (),
    floor: float = CUTOFF_FLOOR,
    n_bending: int | None = None,
) -> FlexibleRotor:
    """Reduce ``shaft`` to its rigid motions and free-free bending modes (module doc).

    max_frequency : the highest frequency any analysis uses [rad/s]; bending modes are
        kept up to ``cutoff = max(CUTOFF_FACTOR × max_frequency, floor)`` [rad/s].
    damping_ratio : modal damping ratio ζ of each bending mode [-], in [0, 1).
    load_positions : shaft positions [m] where forces enter (bearings, tool). For each,
        one residual pair is added per plane: the static deflection of the modes left out
        under a unit force there (modal truncation augmentation, Dickens, Nakagawa &
        Wittbrodt (1997)), so the reduced model keeps the exact static flexibility between
        those points and any other; without it the truncated modes' flexibility is lost.
    n_bending : keep exactly this many bending frequencies (pairs) instead, if the mesh
        has them (for :func:`modal_convergence`).
    """
    import scipy.linalg as sl

    if not (np.isfinite(damping_ratio) and 0 <= damping_ratio < 1):
        raise ValueError(f"modal damping ratio must lie in [0, 1), got {damping_ratio}")
    if not (np.isfinite(max_frequency) and max_frequency >= 0):
        raise ValueError(f"max frequency must be non-negative [rad/s], got {max_frequency}")
    cutoff = max(CUTOFF_FACTOR * float(max_frequency), float(floor))
    mp, kp, dof = _plane(shaft)
    rigid = shaft.rigid_modes()
    rp = rigid[np.ix_(dof, np.array([0, 3]))]  # x-plane rigid motions: translation x, tilt θy
    lam, vec = sl.eigh(kp, mp)
    # The two lowest are the plane's rigid motions (a free-free shaft has no others).
    lam, vec = lam[2:], vec[:, 2:]
    # M-orthogonal to the exact rigid motions (eigh gives it to round-off of the zero pair)
    vec = vec - rp @ np.linalg.solve(rp.T @ mp @ rp, rp.T @ mp @ vec)
    vec = vec / np.sqrt(np.einsum("ik,ij,jk->k", vec, mp, vec))
    omega = np.sqrt(np.maximum(lam, 0.0))
    if n_bending is None:
        keep = int(np.searchsorted(omega, cutoff, side="right"))
    else:
        keep = min(int(n_bending), omega.size)
    kept, w_kept = vec[:, :keep], omega[:keep]
    res, w_res = _residual_modes(shaft, mp, kp, vec[:, keep:], lam[keep:], load_positions)
    plane = np.hstack([kept, res])
    omega = np.concatenate([w_kept, w_res])

    n_node = shaft.nodes.size
    nb = omega.size
    phi = np.zeros((4 * n_node, 4 + 2 * nb))
    phi[:, :4] = rigid
    xz = phi[:, 4::2]
    yz = phi[:, 5::2]
    xz[0::4] = plane[0::2]  # x = w
    xz[3::4] = plane[1::2]  # θy = ψ
    yz[1::4] = plane[0::2]  # y = w
    yz[2::4] = -plane[1::2]  # θx = −ψ
    freq = np.concatenate([np.zeros(4), np.repeat(omega, 2)])
    residual = np.concatenate([np.zeros(4 + 2 * keep, bool), np.ones(2 * w_res.size, bool)])
    p = shaft.properties
    mass = np.diag(
        np.concatenate(
            [[p.mass, p.mass, p.transverse_inertia, p.transverse_inertia], np.ones(2 * nb)]
        )
    )
    stiff = np.diag(freq**2)
    damp = np.diag(np.where(freq > 0, 2 * damping_ratio * freq, 0.0))
    gyro = phi.T @ shaft.gyroscopic @ phi
    gyro = 0.5 * (gyro - gyro.T)
    for a in (phi, mass, stiff, damp, gyro, freq, residual):
        a.setflags(write=False)
    return FlexibleRotor(
        shaft,
        phi,
        mass,
        stiff,
        damp,
        gyro,
        freq,
        residual,
        float(damping_ratio),
        cutoff,
        tuple(float(s) for s in load_positions),
    )


def _residual_modes(
    shaft: ShaftModel,
    mp: NDArray[np.float64],
    kp: NDArray[np.float64],
    left_out: NDArray[np.float64],
    lam: NDArray[np.float64],
    positions: Sequence[float],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """xz-plane residual vectors of unit forces at ``positions`` [m], orthonormalised
    within their span (mass-normalised pseudo-modes, shape (n_plane, n_pos)), and their
    frequencies [rad/s]: ``ψ_j = Σ_left_out φk φk(s_j)/ωk²``, exact for the FE model."""
    if not len(positions) or not lam.size:
        return np.zeros((mp.shape[0], 0)), np.zeros(0)
    rows = np.vstack([shaft.displacement_map(s)[0] for s in positions])  # (n_pos, 4 n_node)
    _, _, dof = _plane(shaft)
    load = rows[:, dof].T  # (n_plane, n_pos)
    psi = left_out @ ((left_out.T @ load) / lam[:, None])
    # independent directions only (two loads at one node give one vector)
    u, sv, _ = np.linalg.svd(psi * (1.0 / np.linalg.norm(psi, axis=0)), full_matrices=False)
    basis = u[:, sv > 1e-8 * sv[0]]
    import scipy.linalg as sl

    lam_r, vec_r = sl.eigh(basis.T @ kp @ basis, basis.T @ mp @ basis)
    return basis @ vec_r, np.sqrt(np.maximum(lam_r, 0.0))


def modal_convergence(
    rotor: FlexibleRotor, omega: ArrayLike, positions: Sequence[float], spin: float = 0.0
) -> float:
    """Largest relative change of the station receptance when the bending modes kept are
    doubled: ``max_ω ‖H_2n(ω) − H_n(ω)‖ / ‖H_2n(ω)‖`` (Frobenius norm of the
    (2 n_pos × 2 n_pos) matrix at ``positions`` [m]) over ``omega`` [rad/s, no 0] at spin
    ``Ω`` [rad/s]. ``inf`` if the mesh has too few modes to double them."""
    n = int(np.count_nonzero(rotor.bending & ~rotor.residual)) // 2
    total = rotor.shaft.nodes.size * 2 - 2
    if 2 * n > total or n == 0:
        return float("inf")
    finer = reduce(
        rotor.shaft,
        damping_ratio=rotor.damping_ratio,
        load_positions=rotor.load_positions,
        n_bending=2 * n,
    )
    h = rotor.receptance(omega, positions, spin=spin)
    h2 = finer.receptance(omega, positions, spin=spin)
    num = np.linalg.norm(h2 - h, axis=(1, 2))
    den = np.linalg.norm(h2, axis=(1, 2))
    return float(np.max(num / den))
