"""Batch evaluation of candidates on any isotropic rotor model and any filtered law: the
flexible rotor's bending coordinates, controller filters, amplifier, sensor and delay
(docs/theory.md §9).

Two facts make a batch over candidates cheap:

- **Roots.** The closed loop ``A(Ω) = A0 + Ω A1`` (delay as a Padé approximant) commutes
  with the quarter turn ``J`` of the x/y pairs, on a flexible rotor too (each bending
  coordinate of the xz plane turns into its yz copy), so its ``+i`` half
  ``Pᴴ A P`` (:func:`lobes.design.loop_basis.loop_blocks`) carries every root once, up to
  conjugation. Its eigenvalues and eigenvectors come from one stacked
  ``numpy.linalg.eig`` over (candidate, rotor speed); the eigenvector ``P w`` gives each
  root's bending share (:func:`lobes.amb.modes.bending_share`) and so its damping class.
- **Frequency responses.** The loop enters the dynamic stiffness only through the four
  bearing axes, ``Z = Z_s + T_bᵀ W T_s``, ``W = ki H K_c``. The structure ``Z_s`` (rotor,
  bearings' negative stiffness) is the same for every candidate; with a fictitious
  collocated spring–damper ``S = k0 + d0 s`` added to it and taken away in the loop
  (:mod:`lobes.amb.station_loop`), its receptances ``R`` between the stations are solved
  once per problem, exactly, at every (rotor speed, frequency). A candidate then costs one
  4×4 solve of ``E = I + W R_sb − S R_bb`` per (rotor speed, frequency):

      T_s Z⁻¹ T_bᵀ = R_sb E⁻¹,   S_o = I − H T_s Z⁻¹ T_bᵀ ki K_c = I − R_sb E⁻¹ W,
      T_t Z⁻¹ T_tᵀ = R_tt − R_tb E⁻¹ (W R_st − S R_bt)

  (Woodbury's identity, exact delay ``e^{−iωτ}`` in ``H``).

:func:`lobes.design.evaluate.evaluate_serial` is the same evaluation through the
one-at-a-time :class:`~lobes.amb.spindle.AmbSpindle` methods.
"""

from __future__ import annotations

import hashlib
import pickle
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from lobes._threads import single_blas_thread
from lobes.amb.controllers import ControlLaw
from lobes.amb.spindle import STABILITY_MARGIN, AmbSpindle
from lobes.design.loop_basis import coordinate_turn, loop_blocks

__all__ = [
    "ClassDamping",
    "StationReceptances",
    "class_damping",
    "sensitivity_curves",
    "sensitivity_peaks",
    "station_receptances",
    "tool_frf",
]

_SOLVES_PER_CHUNK = 4000
"""(rotor speed, frequency) points per chunk of the structure's n×n solves (~60 MB of
complex n×n matrices at n = 44)."""
_CANDIDATES_PER_BLOCK = 12
"""Candidates per block of the stacked eigenproblems (eigenvectors ~1 MB per candidate at
66 states × 13 rotor speeds)."""
_PROBE_BAND = 1e-6
"""Damping ratios [-] this close above the stability margin are decided on eigenvalues
computed without eigenvectors, as without the top-speed probe (:func:`_least_roots`):
LAPACK's eigenvalues with and without eigenvectors agree to round-off."""
_POINTS_PER_BLOCK = 100_000
"""(candidate, rotor speed, frequency) points per block of the 4×4 solves (~26 MB per
4×4 complex array)."""
_CACHE: OrderedDict[str, StationReceptances] = OrderedDict()
_CACHE_SIZE = 4


@dataclass(frozen=True)
class StationReceptances:
    """The stabilized structure's receptances between the stations.

    omega : (n_w,) [rad/s]          speeds : (n_r,) [rad/s]
    r : (n_r, n_w, 10, 6) [m/N]     rows: tool x, y; sensors xA, xB, yA, yB; bearings
                                    xA, xB, yA, yB (displacements, rotor frame); columns:
                                    forces at the tool x, y and the bearings xA, xB, yA, yB
    k0 : float [N/m]                d0 : float [N s/m], the fictitious spring–damper
    """

    omega: NDArray[np.float64]
    speeds: NDArray[np.float64]
    r: NDArray[np.complex128]
    k0: float
    d0: float

    def stabilizer(self) -> NDArray[np.complex128]:
        """``S(iω) = k0 + iω d0`` (n_w,) [N/m]."""
        return np.asarray(self.k0 + 1j * self.omega * self.d0)


def _fingerprint(
    spindle: AmbSpindle, omega: NDArray[np.float64], speeds: NDArray[np.float64]
) -> str:
    return hashlib.sha256(
        pickle.dumps((spindle, omega.tobytes(), speeds.tobytes()), protocol=4)
    ).hexdigest()


def station_receptances(
    spindle: AmbSpindle, omega: NDArray[np.float64], speeds: NDArray[np.float64]
) -> StationReceptances:
    """:class:`StationReceptances` of ``spindle`` at ``omega`` (n_w,) and rotor ``speeds``
    (n_r,) [rad/s], by one n×n solve per point; kept for the next call with the same
    spindle and grids (a worker process evaluates many populations of one problem)."""
    key = _fingerprint(spindle, omega, speeds)
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key]
    out = _receptances(spindle, omega, speeds)
    _CACHE[key] = out
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return out


@single_blas_thread
def _receptances(
    spindle: AmbSpindle, omega: NDArray[np.float64], speeds: NDArray[np.float64]
) -> StationReceptances:
    """The solves of :func:`station_receptances`, on the ``+i`` half of the quarter turn:
    ``L Z⁻¹ R = (LP) Z₊(ω)⁻¹ (PᴴR) + conj((LP) Z₊(−ω)⁻¹ (PᴴR))`` with ``Z₊ = Pᴴ Z P``, two
    (n/2)×(n/2) solves instead of one n×n (``Z`` real in s and isotropic)."""
    rotor = spindle.rotor
    ks = spindle.bearings.ks
    tt = rotor.point_map(spindle.tool_position)
    ts, tb = spindle.sensor_map(), spindle.bearing_map()
    # twice the negative stiffness (a net +ks) and the rigid rotor's critical damping there
    k0 = 2.0 * ks
    d0 = float(np.sqrt(2.0 * ks * spindle.rigid_rotor.mass))
    val, vec = np.linalg.eigh(1j * coordinate_turn(spindle))
    p = vec[:, val < 0]  # J v = i v  ⇔  (iJ) v = −v
    ph = p.conj().T
    btb = tb.T @ tb
    m = ph @ rotor.mass_matrix() @ p
    c = ph @ (rotor.damping_matrix() + d0 * btb) @ p
    k = ph @ (rotor.stiffness_matrix() + (k0 - ks) * btb) @ p
    g = ph @ rotor.gyroscopic(1.0) @ p
    left = np.vstack([tt, ts, tb]) @ p  # (10, m)
    right = ph @ np.vstack([tt, tb]).T  # (m, 6)
    n_w = omega.size
    both = np.concatenate([omega, -omega])
    z0 = -(both**2)[:, None, None] * m + 1j * both[:, None, None] * c + k
    f = np.empty((speeds.size, both.size, 10, 6), dtype=complex)
    step = max(1, _SOLVES_PER_CHUNK // max(speeds.size, 1))
    for w0 in range(0, both.size, step):
        ws = slice(w0, w0 + step)
        z = z0[None, ws] + (1j * speeds[:, None] * both[None, ws])[..., None, None] * g
        x = np.linalg.solve(z, np.broadcast_to(right, (*z.shape[:2], *right.shape)))
        f[:, ws] = left @ x
    r = f[:, :n_w] + np.conj(f[:, n_w:])
    return StationReceptances(omega, speeds, r, k0, d0)


def _loop_gain(
    spindle: AmbSpindle, laws: list[ControlLaw], omega: NDArray[np.float64]
) -> NDArray[np.complex128]:
    """``W = ki H K_c`` (n_c, n_w, 4, 4) [N/m] at ``omega`` [rad/s]."""
    h = spindle.bearings.ki * spindle.loop_filter(omega)[:, None, None]
    return np.stack([h * lw.transfer(omega) for lw in laws])


def _closure(
    rec: StationReceptances, w_loop: NDArray[np.complex128], speed_index: NDArray[np.int_]
) -> NDArray[np.complex128]:
    """``E = I + W R_sb − S R_bb`` (n_c, n_r, n_w, 4, 4) at the receptances' speeds
    ``speed_index``."""
    r = rec.r[speed_index]
    e = w_loop[:, None] @ r[None, :, :, 2:6, 2:6]
    e -= (rec.stabilizer()[None, None, :, None, None]) * r[None, :, :, 6:10, 2:6]
    e += np.eye(4)
    return np.asarray(e)


def _per_block(rec: StationReceptances, speeds: int) -> int:
    """Candidates per block of the 4×4 solves: at most :data:`_POINTS_PER_BLOCK`
    (candidate, speed, frequency) points."""
    return max(1, _POINTS_PER_BLOCK // max(speeds * rec.omega.size, 1))


@single_blas_thread
def sensitivity_curves(
    spindle: AmbSpindle, laws: list[ControlLaw], rec: StationReceptances
) -> NDArray[np.float64]:
    """Peak over the receptances' rotor speeds of ``|S_o[j, j](iω)|`` (n_c, n_w, 4) per
    sensed axis [xA, xB, yA, yB]: ``S_o = I − R_sb E⁻¹ W`` (module docstring)."""
    out = np.empty((len(laws), rec.omega.size, 4))
    every = np.arange(rec.speeds.size)
    block = _per_block(rec, every.size)
    for c0 in range(0, len(laws), block):
        part = laws[c0 : c0 + block]
        w_loop = _loop_gain(spindle, part, rec.omega)
        x = np.linalg.solve(_closure(rec, w_loop, every), w_loop[:, None])
        s = np.eye(4) - rec.r[None, :, :, 2:6, 2:6] @ x
        out[c0 : c0 + len(part)] = np.abs(np.diagonal(s, axis1=-2, axis2=-1)).max(axis=1)
    return out


def sensitivity_peaks(
    spindle: AmbSpindle, laws: list[ControlLaw], rec: StationReceptances
) -> NDArray[np.float64]:
    """Peak ``|S_o[j, j]|`` (n_c, 4) over the receptances' rotor speeds and frequencies."""
    return np.asarray(sensitivity_curves(spindle, laws, rec).max(axis=1))


@single_blas_thread
def tool_frf(
    spindle: AmbSpindle,
    laws: list[ControlLaw],
    rec: StationReceptances,
    speed_index: NDArray[np.int_],
) -> NDArray[np.complex128]:
    """Tool FRF entries (2, 2, n_c, n_r, n_w) [m/N] at the receptances' rotor speeds
    ``speed_index`` (n_r,), milling frame, tool modes included:
    ``R_tt − R_tb E⁻¹ (W R_st − S R_bt)``."""
    w = rec.omega
    r = rec.r[speed_index]
    out = np.empty((2, 2, len(laws), speed_index.size, w.size), dtype=complex)
    flip = np.array([1.0, -1.0])  # rotor → milling frame: y_m = −y_r
    sign = flip[:, None] * flip[None, :]
    tool = spindle.tool_modes.frf(w) if spindle.tool_modes is not None else None
    block = _per_block(rec, speed_index.size)
    for c0 in range(0, len(laws), block):
        part = laws[c0 : c0 + block]
        w_loop = _loop_gain(spindle, part, w)
        e = _closure(rec, w_loop, speed_index)
        rhs = w_loop[:, None] @ r[None, :, :, 2:6, 0:2]
        rhs -= rec.stabilizer()[None, None, :, None, None] * r[None, :, :, 6:10, 0:2]
        g = r[None, :, :, 0:2, 0:2] - r[None, :, :, 0:2, 2:6] @ np.linalg.solve(e, rhs)
        g = g * sign
        if tool is not None:
            g = g + tool[None, None]
        out[:, :, c0 : c0 + len(part)] = np.moveaxis(g, (-2, -1), (0, 1))
    return out


@dataclass(frozen=True)
class ClassDamping:
    """Least damping ratios per candidate (n_c,) [-] over the rotor speeds: ``main`` and
    ``bending`` class (inf where the class is empty), ``least`` of any root."""

    main: NDArray[np.float64]
    bending: NDArray[np.float64]

    @property
    def least(self) -> NDArray[np.float64]:
        return np.asarray(np.minimum(self.main, self.bending))

    @property
    def stable(self) -> NDArray[np.bool_]:
        return np.asarray(self.least > STABILITY_MARGIN)


def _damping(lam: NDArray[np.complex128]) -> NDArray[np.float64]:
    mag = np.abs(lam)
    return np.where(mag > 0, -lam.real / np.where(mag > 0, mag, 1.0), 0.0)


def _least_roots(
    h: NDArray[np.complex128],
) -> tuple[NDArray[np.float64], NDArray[np.complex128], NDArray[np.complex128]]:
    """Least damping ratio (n_c,) [-] of any eigenvalue of ``h`` (n_c, n_r, m, m), the
    same figure as the eigenvalues of every matrix give; and, of the candidates where it
    is above :data:`STABILITY_MARGIN`, in order, the eigenvalues (k, n_r, m) and
    eigenvectors (k, n_r, m, m) of their matrices.

    The eigenvalues at the last speed (the top one, where a flexible rotor's loop is least
    damped) come first: a candidate unstable there gets those of the other speeds; one
    stable there gets the eigenvectors at every speed, whose eigenvalues give its least
    damping. Where that lies within :data:`_PROBE_BAND` of the margin the eigenvalues
    alone decide, as with and without eigenvectors LAPACK's eigenvalues may differ in
    round-off."""
    least = _damping(np.asarray(np.linalg.eigvals(h[:, -1]), dtype=complex)).min(axis=1)
    late = least <= STABILITY_MARGIN
    if late.any() and h.shape[1] > 1:
        rest = np.asarray(np.linalg.eigvals(h[late, :-1]), dtype=complex)
        least[late] = np.minimum(least[late], _damping(rest).min(axis=(1, 2)))
    early = np.flatnonzero(~late)
    if not early.size:
        empty = np.empty((0, *h.shape[1:]), dtype=complex)
        return least, empty[..., 0], empty
    lam, vec = np.linalg.eig(h[early])
    least[early] = _damping(lam).min(axis=(1, 2))
    near = early[least[early] <= STABILITY_MARGIN + _PROBE_BAND]
    if near.size:
        every = np.asarray(np.linalg.eigvals(h[near]), dtype=complex)
        least[near] = _damping(every).min(axis=(1, 2))
    keep = least[early] > STABILITY_MARGIN
    return least, lam[keep], vec[keep]


@single_blas_thread
def class_damping(
    spindle: AmbSpindle,
    a0: NDArray[np.float64],
    a1: NDArray[np.float64],
    speeds: NDArray[np.float64],
    pade_order: int,
) -> ClassDamping:
    """Least damping ratio of each class (module docstring) of the roots of
    ``a0[c] + Ω a1`` (a0 (n_c, n, n), a1 (n, n), states of
    :meth:`AmbSpindle.closed_loop_ports`) at rotor ``speeds`` (n_r,) [rad/s].

    An unstable candidate gets the least damping ratio of any of its roots in both
    classes: it meets no constraint whatever the class, and the search ranks it by how far
    it is from stable. The eigenvalues at the top speed come first, for every candidate
    (:func:`_least_roots`); the eigenvectors, which cost ~1.8× the eigenvalues, only for
    the candidates stable there."""
    rotor = spindle.rotor
    n_q = rotor.n_coordinates
    bend = rotor.bending
    scale = rotor.mass_normalising_scale()
    main = np.full(a0.shape[0], np.inf)
    bending = np.full(a0.shape[0], np.inf)
    for sub, bases in loop_blocks(spindle, a0, a1, pade_order):
        for basis in bases:
            bh = basis.conj().T
            h1 = bh @ a1 @ basis
            q_rows = scale[:, None] * basis[:n_q]
            for c0 in range(0, sub.size, _CANDIDATES_PER_BLOCK):
                idx = sub[c0 : c0 + _CANDIDATES_PER_BLOCK]
                h = bh @ a0[idx] @ basis
                h = h[:, None] + speeds[None, :, None, None] * h1
                least, lam, vec = _least_roots(h)
                bad = least <= STABILITY_MARGIN
                main[idx[bad]] = np.minimum(main[idx[bad]], least[bad])
                bending[idx[bad]] = np.minimum(bending[idx[bad]], least[bad])
                if bad.all():
                    continue
                idx = idx[~bad]  # the candidates of lam and vec
                zeta = _damping(lam)
                if bend.any():
                    u = np.abs(q_rows @ vec) ** 2  # (c, r, n_q, m)
                    total = u.sum(axis=-2)
                    share = u[..., bend, :].sum(axis=-2) / np.where(total > 0, total, 1.0)
                    is_bending = share > 0.5
                else:
                    is_bending = np.zeros(zeta.shape, dtype=bool)
                main[idx] = np.minimum(
                    main[idx], np.where(is_bending, np.inf, zeta).min(axis=(1, 2))
                )
                bending[idx] = np.minimum(
                    bending[idx], np.where(is_bending, zeta, np.inf).min(axis=(1, 2))
                )
    return ClassDamping(main, bending)
