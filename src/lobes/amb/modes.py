"""Closed-loop modes of an AMB spindle and their grading: whirl data and ISO 14839-3 zones."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from lobes.amb.rotor import RotorModel

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "ISO_14839_LIMITS",
    "OSCILLATORY",
    "Campbell",
    "ClosedLoopModes",
    "bending_share",
    "iso_zone",
    "oscillatory_modes",
    "whirl_sense",
]

# A root counts as a mode when its damping ratio is below 0.99 (Im λ > 0.141 |λ|): the
# amplifier and sensor poles, which gyroscopic coupling turns slightly complex
# (ζ ≈ 0.99999 at a few Hz of damped frequency), are not whirl modes.
OSCILLATORY = float(np.sqrt(1.0 - 0.99**2))

ISO_14839_LIMITS = (3.0, 4.0, 5.0)
"""Peak output sensitivity bounds of zones A/B, B/C, C/D (ISO 14839-3; 9.5, 12, 14 dB)."""


@dataclass(frozen=True)
class ClosedLoopModes:
    """Closed-loop modes (roots with Im λ > 0, ζ < 0.99) at one rotor speed, sorted by
    natural frequency.

    rotor_speed : float                 [rad/s]
    eigenvalue : ndarray (n_mode,)      complex roots with Im λ > 0 [rad/s]
    natural_frequency : ndarray         |λ| [rad/s]
    damped_frequency : ndarray          Im λ [rad/s] (the whirl frequency)
    damping_ratio : ndarray             −Re λ/|λ| [-]
    whirl : tuple of str                'forward' | 'backward' per mode
    whirl_sense : ndarray               orbit angular momentum of the mode, normalized to
                                        [−1, 1], positive with the spin (sign of Ω; +z at 0)
    shape : ndarray (n_mode, n)         rotor part ``q`` of each eigenvector (the rigid
                                        rotor's ``[x, y, θx, θy]``, then a flexible rotor's
                                        bending coordinates), unit 2-norm; the motion is
                                        ``Re(shape e^{λt})``
    rotor_participation : ndarray       share [0, 1] of each mode in the rotor states
                                        (q, q̇): the sum of its participation factors
                                        ``|w_i v_i|`` over them (left and right
                                        eigenvectors, so independent of the states' units);
                                        near 0 for a mode of the controller, filters or
                                        delay approximation rather than of the rotor
    bending_share : ndarray             share [0, 1] of the squared norm of each mode's
                                        mass-normalised displacements in the bending
                                        coordinates (:func:`bending_share`); 0 on a rigid rotor
    """

    rotor_speed: float
    eigenvalue: NDArray[np.complex128]
    natural_frequency: NDArray[np.float64]
    damped_frequency: NDArray[np.float64]
    damping_ratio: NDArray[np.float64]
    whirl: tuple[str, ...]
    whirl_sense: NDArray[np.float64]
    shape: NDArray[np.complex128]
    rotor_participation: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    bending_share: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))

    @property
    def structural(self) -> NDArray[np.bool_]:
        """Modes mainly of the rotor: rotor participation at least one half."""
        return np.asarray(self.rotor_participation >= 0.5)

    @property
    def bending(self) -> NDArray[np.bool_]:
        """Modes of the bending class: bending share above one half."""
        return np.asarray(self.bending_share > 0.5)


@dataclass(frozen=True)
class Campbell:
    """Closed-loop whirl modes against rotor speed; NaN / '' pad speeds with fewer modes.

    rotor_speed : ndarray (n_speed,)             [rad/s]
    frequency : ndarray (n_speed, n_mode)        damped (whirl) frequency Im λ [rad/s]
    natural_frequency : ndarray (n_speed, n_mode) |λ| [rad/s]
    damping_ratio : ndarray (n_speed, n_mode)    [-]
    whirl : ndarray of str (n_speed, n_mode)     'forward' | 'backward' | ''
    teeth : int or None                          the cutter's teeth N, for the figure's
                                                 tooth-passing line N × rotor speed (None:
                                                 no cutter known, no line)
    bending : ndarray of bool (n_speed, n_mode)  the mode is of the bending class (a
                                                 flexible rotor's; False on a rigid one)
    max_frequency : float                        modes above this natural frequency [rad/s]
                                                 are left out: the band a flexible rotor's
                                                 model is built for (inf: none left out)
    Modes are sorted by natural frequency at each speed, not tracked across speeds.
    """

    rotor_speed: NDArray[np.float64]
    frequency: NDArray[np.float64]
    natural_frequency: NDArray[np.float64]
    damping_ratio: NDArray[np.float64]
    whirl: NDArray[np.str_]
    teeth: int | None = None
    bending: NDArray[np.bool_] | None = None
    max_frequency: float = float("inf")

    def plot(self, name: str = "", *, axes: Any = None) -> Figure:
        """:func:`lobes.plot.campbell_figure` of this diagram alone, its column headed
        ``name`` (``axes``: its two Axes)."""
        from lobes.plot import campbell_figure

        return campbell_figure([(name, self)], axes=axes)


def iso_zone(peak: float, limits: tuple[float, float, float] = ISO_14839_LIMITS) -> str:
    """ISO 14839-3 zone of a peak sensitivity ``|S|max`` [-]: 'A' < 3 ≤ 'B' < 4 ≤ 'C' < 5 ≤ 'D'."""
    if not np.isfinite(peak) or peak < 0:
        raise ValueError(f"sensitivity peak must be a non-negative number, got {peak}")
    for zone, bound in zip("ABC", limits, strict=True):
        if peak < bound:
            return zone
    return "D"


def whirl_sense(
    rotor: RotorModel, lam: NDArray[np.complex128], vec: NDArray[np.complex128], speed: float
) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """Whirl sense of each root at one speed, in [−1, 1], positive with the spin, and
    the rotor part ``q`` (n_q, n) of the eigenvectors, circularized for repeated roots.

    The sense is the orbital angular momentum of the eigenvector's rotor part,
    ``L = Re(qᴴ A q)`` (:meth:`lobes.amb.rotor.RotorModel.angular_momentum`; rigid:
    ``m Im(vx v̄y) + J Im(vθx v̄θy)``), over its kinetic weight ``½ qᴴ M q``:
    ``x = Re(v e^{iωt})`` gives ``x ẏ − y ẋ`` averaging to ``ω Im(vx v̄y)``, positive for a
    turn from +x_r to +y_r, which is the sense of a positive spin about +z_r; the tilt
    vector ``(θx, θy)`` turns as the orbit ``(z θy, −z θx)`` of any axis point does. On a
    flexible rotor the sum runs over the whole shaft's mass, so a bending mode's sense is
    that of the orbits where it moves. Multiplied by the spin sign (+ at Ω = 0). Repeated
    roots (isotropic translation under modal decoupling, any pair at Ω = 0) have no
    preferred basis: their eigenspace is rotated to the extreme-sense (circular) whirls,
    one forward and one backward.
    """
    ang = rotor.angular_momentum()
    kin = 0.5 * rotor.mass_matrix()
    q = vec[: rotor.n_coordinates].copy()
    num = np.einsum("in,ij,jn->n", q.conj(), ang, q).real
    den = np.einsum("in,ij,jn->n", q.conj(), kin, q).real
    sense = np.divide(num, den, out=np.zeros_like(num), where=den > 0)
    done = np.zeros(lam.size, dtype=bool)
    for k in range(lam.size):
        if done[k]:
            continue
        group = np.flatnonzero(np.abs(lam - lam[k]) <= 1e-6 * np.abs(lam[k]))
        done[group] = True
        if group.size < 2:
            continue
        qg = q[:, group]
        wg = qg.conj().T @ kin @ qg
        if np.linalg.cond(wg) > 1e8:
            continue
        from scipy.linalg import eigh  # only for repeated roots: keep start-up light

        sense[group], rot = eigh(qg.conj().T @ ang @ qg, wg)
        q[:, group] = qg @ rot
    return sense * (-1.0 if speed < 0 else 1.0), q


def bending_share(rotor: RotorModel, vec: NDArray[np.complex128]) -> NDArray[np.float64]:
    """Share [0, 1] of each eigenvector's (columns of ``vec``, rotor displacements first)
    squared norm of mass-normalised displacements ``sqrt(diag M)·q`` (both planes) held in
    the rotor's bending coordinates, shape (n_vec,): above ½ the root is of the bending
    class, else of the main class (the rigid-body suspension modes and the controller,
    filter, amplifier and delay states; docs/theory.md §9). 0 on a rigid rotor."""
    bend = rotor.bending
    if not bend.any():
        return np.zeros(vec.shape[1])
    u = np.abs(rotor.mass_normalising_scale()[:, None] * vec[: rotor.n_coordinates]) ** 2
    total = u.sum(axis=0)
    return np.asarray(u[bend].sum(axis=0) / np.where(total > 0, total, 1.0))


def oscillatory_modes(
    rotor: RotorModel, lam: NDArray[np.complex128], vec: NDArray[np.complex128], speed: float
) -> ClosedLoopModes:
    """The oscillatory roots (ζ < 0.99) of ``lam`` with eigenvectors ``vec`` (rotor states
    first) at rotor speed ``speed`` [rad/s], by natural frequency, with their whirl."""
    participation = _rotor_participation(vec, 2 * rotor.n_coordinates)
    keep = lam.imag > OSCILLATORY * np.abs(lam)
    lam, vec, participation = lam[keep], vec[:, keep], participation[keep]
    order = np.argsort(np.abs(lam), kind="stable")
    lam, vec, participation = lam[order], vec[:, order], participation[order]
    sense, q = whirl_sense(rotor, lam, vec, speed)
    return ClosedLoopModes(
        rotor_speed=speed,
        eigenvalue=lam,
        natural_frequency=np.abs(lam),
        damped_frequency=lam.imag,
        damping_ratio=-lam.real / np.abs(lam),
        whirl=tuple("forward" if s >= 0 else "backward" for s in sense),
        whirl_sense=sense,
        shape=(q / np.linalg.norm(q, axis=0)).T,
        rotor_participation=participation,
        bending_share=bending_share(rotor, vec),
    )


def _rotor_participation(vec: NDArray[np.complex128], n_rotor: int) -> NDArray[np.float64]:
    """Per eigenvector (column of ``vec``, a full set), its share in the rotor states, the
    first ``n_rotor`` (q and q̇ lead every closed-loop state vector)."""
    try:
        left = np.linalg.inv(vec)
    except np.linalg.LinAlgError:  # defective: the pseudo-inverse still ranks the states
        left = np.linalg.pinv(vec)
    p = np.abs(left.T * vec)  # p[i, k] = |w_k,i v_i,k|
    total = p.sum(axis=0)
    return np.asarray(p[:n_rotor].sum(axis=0) / np.where(total > 0, total, 1.0))
