"""Which tooth cuts which surface, and the directional matrix integrated over the axial depth.

Three cut features change the time-varying directional matrix of the straight, uniform cutter
(docs/theory.md §6, "Helix, variable pitch and runout"):

- **Variable pitch**: tooth ``j`` sits ``Σ_{m<j} pitch_m`` ahead of tooth 0 and cuts the
  surface tooth ``j+1`` left ``pitch_j/Ω`` earlier.
- **Runout**: tooth ``j``'s edge radius is ``R + r_j``. Against the surface left by tooth ``k``
  (the angle from ``j`` to ``k`` being ``Δθ_jk``, ``2π`` for ``k = j``) the static chip at angle
  ``φ`` is ``h_jk(φ) = (N f_z Δθ_jk/2π) sin φ + r_j − r_k``. The surface present is the deepest
  of the earlier passes, so tooth ``j`` cuts the surface of ``argmin_k h_jk(φ)``, and is out of
  the cut where that minimum is ≤ 0.
- **Helix**: the edge at height ``z`` lags the bottom edge by ``ψ = 2 z tan β / D``; the force
  of a tooth is the straight-tooth force integrated over ``z ∈ [0, b]``, which, for ``A(φ)`` a
  trigonometric polynomial, has a closed form in the antiderivative of ``A``.

The functions here are geometry only (angles in rad, SI), shared by every method that resolves
the time-varying force.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lobes.cutting import Cutting, time_varying_directional_matrix

__all__ = [
    "Engagement",
    "directional_antiderivative",
    "engagement",
    "tooth_matrices",
    "tooth_offsets",
]


@dataclass(frozen=True)
class Engagement:
    """Where each tooth cuts, and whose surface, over the immersion arc.

    tooth : (P,) int      the cutting tooth j of each piece
    surface : (P,) int    the tooth k whose surface it cuts there
    lo, hi : (P,) float   the piece's angle range [rad], inside ``[φst, φex]``
    lag : (P,) float      the angle Δθ_jk [rad] from j to k in the direction of rotation
                          (the regenerative delay in cutter angle; 2π for k = j)
    """

    tooth: NDArray[np.int_]
    surface: NDArray[np.int_]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    lag: NDArray[np.float64]

    def cut_fraction(self, teeth: int) -> NDArray[np.float64]:
        """Fraction [-] of the immersion arc over which each tooth cuts, shape (teeth,)."""
        arc = np.zeros(teeth)
        np.add.at(arc, self.tooth, self.hi - self.lo)
        width = float(np.max(self.hi) - np.min(self.lo)) if self.lo.size else 1.0
        return arc / width if width > 0 else arc


def tooth_offsets(cutting: Cutting) -> NDArray[np.float64]:
    """Angle [rad] of each tooth ahead of tooth 0, shape (teeth,): ``Σ_{m<j} pitch_m``."""
    p = cutting.pitches
    return np.concatenate([[0.0], np.cumsum(p[:-1])])


def _lags(cutting: Cutting) -> NDArray[np.float64]:
    """``Δθ_jk`` [rad], shape (teeth, teeth): the angle from tooth j forward to tooth k."""
    n = cutting.teeth
    off = tooth_offsets(cutting)
    lag = np.mod(off[None, :] - off[:, None], 2 * np.pi)
    lag[np.arange(n), np.arange(n)] = 2 * np.pi
    return lag


@functools.lru_cache(maxsize=64)
def engagement(cutting: Cutting) -> Engagement:
    """The pieces of the immersion arc over which each tooth cuts, and whose surface.

    Without runout every tooth cuts the whole arc against the surface of the tooth ahead of
    it. With runout the arc is split where the deepest earlier pass changes or the chip
    ``min_k h_jk`` changes sign (roots of lines in ``sin φ``), exactly.
    """
    n = cutting.teeth
    phi_st, phi_ex = cutting.angles
    lag = _lags(cutting)
    nxt = (np.arange(n) + 1) % n
    runout = np.zeros(n) if cutting.runout is None else np.asarray(cutting.runout, float)
    if not np.any(runout != 0.0):
        return Engagement(
            np.arange(n), nxt, np.full(n, phi_st), np.full(n, phi_ex), lag[np.arange(n), nxt]
        )
    assert cutting.feed_per_tooth is not None
    slope = n * cutting.feed_per_tooth * lag / (2 * np.pi)  # (j, k): h_jk = slope·sin φ + c
    offset = runout[:, None] - runout[None, :]
    teeth, surfaces, los, his, lags = [], [], [], [], []
    for j in range(n):
        a, c = slope[j], offset[j]
        s_roots = [-c / a]
        for k in range(n):
            for m in range(k + 1, n):
                if a[k] != a[m]:
                    s_roots.append(np.array([(c[m] - c[k]) / (a[k] - a[m])]))
        s = np.concatenate([np.ravel(x) for x in s_roots])
        s = s[(s > 0.0) & (s < 1.0)]
        cuts = np.concatenate([[phi_st, phi_ex], np.arcsin(s), np.pi - np.arcsin(s)])
        cuts = np.unique(cuts[(cuts >= phi_st) & (cuts <= phi_ex)])
        pieces: list[tuple[float, float, int]] = []
        for lo, hi in itertools.pairwise(cuts):
            if hi - lo <= 1e-12:
                continue
            h = a * np.sin(0.5 * (lo + hi)) + c
            k = int(np.argmin(h))
            if h[k] <= 0.0:
                continue
            if pieces and pieces[-1][2] == k and pieces[-1][1] == lo:
                pieces[-1] = (pieces[-1][0], float(hi), k)
            else:
                pieces.append((float(lo), float(hi), k))
        for lo, hi, k in pieces:
            teeth.append(j)
            surfaces.append(k)
            los.append(lo)
            his.append(hi)
            lags.append(lag[j, k])
    return Engagement(
        np.asarray(teeth, dtype=int),
        np.asarray(surfaces, dtype=int),
        np.asarray(los, dtype=float),
        np.asarray(his, dtype=float),
        np.asarray(lags, dtype=float),
    )


def directional_antiderivative(phi: ArrayLike, kr: float) -> NDArray[np.float64]:
    """``∫ A(φ) dφ`` of the straight-tooth directional matrix, shape ``phi.shape + (2, 2)``.

    The bracket of :func:`lobes.cutting.average_directional_matrix`, vectorized: its
    difference over ``[φ1, φ2]`` is ``∫_{φ1}^{φ2} A dφ``.
    """
    p = np.asarray(phi, dtype=float)
    c, s = np.cos(2 * p), np.sin(2 * p)
    out = np.empty((*p.shape, 2, 2))
    out[..., 0, 0] = c - 2 * kr * p + kr * s
    out[..., 0, 1] = -s - 2 * p + kr * c
    out[..., 1, 0] = -s + 2 * p + kr * c
    out[..., 1, 1] = -c - 2 * kr * p - kr * s
    return 0.5 * out


def tooth_matrices(
    phi: ArrayLike,
    lo: ArrayLike,
    hi: ArrayLike,
    kr: float,
    lag_span: float,
    straight_inside: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Directional matrix of engagement pieces [lo, hi] [rad] for bottom-edge angles ``phi``
    [rad], averaged over the depth, shape ``broadcast(phi, lo, hi).shape + (2, 2)``.

    ``lag_span`` = ``ψ_b = 2 b tan β / D`` [rad], the top edge's lag: the result is
    ``(1/ψ_b) ∫_{φ−ψ_b}^{φ} A(θ)·[θ ∈ piece (mod 2π)] dθ``, which is the average over
    ``z ∈ [0, b]`` of the straight-tooth matrices ``A(φ − ψ(z))`` (ψ linear in z). With
    ``lag_span`` 0 it is ``A(φ)`` where ``φ`` (mod 2π) is inside the piece; on the piece's
    ends, ``straight_inside`` (if given, broadcast likewise) decides instead, so that a
    step's one-sided value is the inside one.
    """
    p, lo_, hi_ = np.broadcast_arrays(
        np.asarray(phi, dtype=float), np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    )
    if lag_span == 0.0:
        a = time_varying_directional_matrix(p, 0.0, 2 * np.pi, kr)
        if straight_inside is None:
            w = np.mod(p, 2 * np.pi)
            inside = (w >= lo_) & (w <= hi_)
        else:
            inside = np.broadcast_to(np.asarray(straight_inside, dtype=bool), p.shape)
        return np.asarray(a * inside[..., None, None], dtype=float)
    top = np.mod(p, 2 * np.pi)
    bottom = top - lag_span
    out = np.zeros((*p.shape, 2, 2))
    # The window [φ − ψ_b, φ] against every copy [lo + 2πm, hi + 2πm] it can meet.
    for m in range(-int(np.ceil(lag_span / (2 * np.pi))) - 1, 1):
        a = np.maximum(bottom, lo_ + 2 * np.pi * m)
        b = np.maximum(a, np.minimum(top, hi_ + 2 * np.pi * m))
        met = b > a
        if met.any():
            out[met] += directional_antiderivative(b[met], kr) - directional_antiderivative(
                a[met], kr
            )
    return out / lag_span
