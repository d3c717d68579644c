"""Zero-order (Altintas–Budak 1995) stability solution on a 2×2 tool-point FRF.

For each chatter frequency ``ωc`` the eigenvalues ``λ`` of ``[α]·G(iωc)`` give
``Λ = −1/λ``, the limiting depth ``b = −(2π/(N·Kt))·Λ_R·(1 + κ²)`` with ``κ = Λ_I/Λ_R``,
and for lobe ``k`` the tooth period ``T = (ε + 2kπ)/ωc`` with ``ε = π − 2·atan(κ)``.
Branches are the two roots of the closed-form quadratic, never sorted or tracked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from lobes.cutting import Cutting

__all__ = ["Boundary", "LobeSet", "eig2x2", "lobe_boundary", "zoa_lobes"]

# Bound each chunk of the (lobe × frequency × branch) work to about this many points.
_CHUNK_POINTS = 2_000_000


def eig2x2(m: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Both eigenvalues of 2×2 matrices, shape ``m.shape[:-2] + (2,)``.

    The larger root comes from ``(tr ± √disc)/2`` with the sign that adds magnitudes,
    the smaller from ``det / larger`` (Vieta), so neither root suffers cancellation.
    """
    a, b, c, d = m[..., 0, 0], m[..., 0, 1], m[..., 1, 0], m[..., 1, 1]
    tr = a + d
    det = a * d - b * c
    # (a − d)² + 4bc equals tr² − 4det but does not cancel when a ≈ d.
    root = np.sqrt((a - d) ** 2 + 4 * b * c)
    sign = np.where((tr.real * root.real + tr.imag * root.imag) >= 0, 1.0, -1.0)
    big = 0.5 * (tr + sign * root)
    with np.errstate(divide="ignore", invalid="ignore"):
        small = np.where(big != 0, det / np.where(big != 0, big, 1), 0)
    return np.stack([big, small], axis=-1)


@dataclass(frozen=True)
class LobeSet:
    """Every lobe and eigenvalue branch of one case, on the chatter-frequency grid.

    chatter_freq  : ndarray, shape (n_freq,)                  [rad/s]
    depth_limit   : ndarray, shape (n_freq, 2)                [m], nan where not positive
    phase         : ndarray, shape (n_freq, 2)                ε [rad]
    eigenvalues   : ndarray, shape (n_freq, 2) complex        λ of [α]G [m/N]
    teeth         : int
    n_lobes       : int                                       lobes k = 0 .. n_lobes − 1
    """

    chatter_freq: NDArray[np.float64]
    depth_limit: NDArray[np.float64]
    phase: NDArray[np.float64]
    eigenvalues: NDArray[np.complex128]
    teeth: int
    n_lobes: int

    def spindle_speed(self, lobes: NDArray[np.int_] | None = None) -> NDArray[np.float64]:
        """Spindle speed of every point, shape (n_lobe, n_freq, 2) [rad/s].

        ``Ω = 2π/(N·T)`` with ``T = (ε + 2kπ)/ωc``.
        """
        k = np.arange(self.n_lobes) if lobes is None else np.asarray(lobes)
        period = (self.phase[None] + 2 * np.pi * k[:, None, None]) / self.chatter_freq[
            None, :, None
        ]
        return 2 * np.pi / (self.teeth * period)


@dataclass(frozen=True)
class Boundary:
    """Stability boundary on a spindle-speed grid: the lowest limit over lobes and branches.

    spindle_speed : ndarray, shape (n_speed,)   [rad/s]
    depth_limit   : ndarray, shape (n_speed,)   [m], inf where no lobe reaches
    chatter_freq  : ndarray, shape (n_speed,)   [rad/s], nan where no lobe reaches
    lobe          : ndarray of int, shape (n_speed,), −1 where no lobe reaches
    """

    spindle_speed: NDArray[np.float64]
    depth_limit: NDArray[np.float64]
    chatter_freq: NDArray[np.float64]
    lobe: NDArray[np.int_]


def zoa_lobes(
    frf: NDArray[np.complex128],
    chatter_freq: NDArray[np.float64],
    cutting: Cutting,
    n_lobes: int,
) -> LobeSet:
    """ZOA limits of one case.

    frf : shape (n_freq, 2, 2) [m/N], the tool FRF in the milling frame at ``chatter_freq``
    chatter_freq : shape (n_freq,) [rad/s], positive and increasing
    """
    lam = eig2x2(cutting.alpha @ frf)
    with np.errstate(divide="ignore", invalid="ignore"):
        big_lambda = -1.0 / lam
        re, im = big_lambda.real, big_lambda.imag
        kappa = im / re
        depth = -(2 * np.pi / (cutting.teeth * cutting.kt)) * re * (1 + kappa**2)
    valid = np.isfinite(depth) & (depth > 0)
    depth = np.where(valid, depth, np.nan)
    phase = np.pi - 2 * np.arctan(np.where(valid, kappa, 0.0))
    return LobeSet(chatter_freq, depth, phase, lam, cutting.teeth, n_lobes)


def _segment_pairs(lobes: LobeSet) -> NDArray[np.int_]:
    """Branch at point i + 1 that continues each branch at point i, shape (n_freq − 1, 2).

    A local nearest match of the two roots between neighbours: it joins the same eigenvalue
    across a change of root labels without tracking branches over the whole grid.
    """
    lam = lobes.eigenvalues
    same = np.abs(lam[1:] - lam[:-1]).sum(axis=1)
    cross = np.abs(lam[1:] - lam[:-1, ::-1]).sum(axis=1)
    swap = cross < same
    nxt = np.tile(np.arange(2), (lam.shape[0] - 1, 1))
    nxt[swap] = [1, 0]
    return nxt


def lobe_boundary(lobes: LobeSet, spindle_speed: NDArray[np.float64]) -> Boundary:
    """Minimum over lobes and branches on ``spindle_speed`` [rad/s], shape (n_speed,).

    Each lobe curve is a polyline through consecutive chatter frequencies; the boundary
    interpolates along every segment that spans a grid speed (linearly in speed for the
    segment parameter, then in 1/depth), so it does not depend on how the frequency points
    fall onto the speed grid.
    """
    grid = np.asarray(spindle_speed, dtype=float)
    if np.any(np.diff(grid) <= 0):
        raise ValueError("spindle_speed must be strictly increasing")
    n_speed, n_freq = grid.size, lobes.chatter_freq.size
    best = np.full(n_speed, np.inf)
    best_freq = np.full(n_speed, np.nan)
    best_lobe = np.full(n_speed, -1, dtype=int)
    if n_freq < 2:
        return Boundary(grid, best, best_freq, best_lobe)

    nxt = _segment_pairs(lobes)
    rows = np.arange(n_freq - 1)[:, None]
    b0 = lobes.depth_limit[:-1]
    b1 = lobes.depth_limit[1:][rows, nxt]
    w0 = np.broadcast_to(lobes.chatter_freq[:-1, None], b0.shape)
    w1 = np.broadcast_to(lobes.chatter_freq[1:, None], b0.shape)
    ok = np.isfinite(b0) & np.isfinite(b1)

    per_lobe = 2 * (n_freq - 1)
    chunk = max(1, _CHUNK_POINTS // per_lobe)
    for start in range(0, lobes.n_lobes, chunk):
        k = np.arange(start, min(start + chunk, lobes.n_lobes))
        speeds = lobes.spindle_speed(k)  # (n_k, n_freq, 2)
        s0 = speeds[:, :-1]
        s1 = speeds[:, 1:][:, rows, nxt]
        _scatter_min(grid, s0, s1, b0, b1, w0, w1, ok, k, best, best_freq, best_lobe)
    return Boundary(grid, best, best_freq, best_lobe)


def _scatter_min(
    grid: NDArray[np.float64],
    s0: NDArray[np.float64],
    s1: NDArray[np.float64],
    b0: NDArray[np.float64],
    b1: NDArray[np.float64],
    w0: NDArray[np.float64],
    w1: NDArray[np.float64],
    ok: NDArray[np.bool_],
    k: NDArray[np.int_],
    best: NDArray[np.float64],
    best_freq: NDArray[np.float64],
    best_lobe: NDArray[np.int_],
) -> None:
    """Interpolate every segment at the grid speeds it spans; keep the running minimum."""
    shape = s0.shape
    mask = np.broadcast_to(ok, shape)
    lo_speed = np.minimum(s0, s1)[mask]
    hi_speed = np.maximum(s0, s1)[mask]
    first = np.searchsorted(grid, lo_speed, side="left")
    stop = np.searchsorted(grid, hi_speed, side="right")
    count = stop - first
    has = count > 0
    if not np.any(has):
        return
    seg = np.flatnonzero(has)
    count = count[has]
    # Expand each segment into the grid indices it spans (ragged → flat).
    seg_of = np.repeat(seg, count)
    offset = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    idx = first[seg_of] + offset

    def take(a: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.broadcast_to(a, shape)[mask][seg_of]

    x0, x1 = take(s0), take(s1)
    span = x1 - x0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(span != 0, (grid[idx] - x0) / span, 0.5)
    # 1/b = (N·Kt/2π)·Re λ is smooth where b itself runs off to infinity near a resonance,
    # so interpolate the reciprocal: 10× smaller error on the steep side of a lobe.
    inv0, inv1 = 1 / take(b0), 1 / take(b1)
    depth = 1 / (inv0 + t * (inv1 - inv0))
    freq = take(w0) + t * (take(w1) - take(w0))
    lobe = np.broadcast_to(k[:, None, None], shape)[mask][seg_of]

    # Per grid index, the smallest depth: sort by (index, depth), keep the first of each.
    order = np.lexsort((depth, idx))
    idx, depth, freq, lobe = idx[order], depth[order], freq[order], lobe[order]
    head = np.ones(idx.size, dtype=bool)
    head[1:] = idx[1:] != idx[:-1]
    idx, depth, freq, lobe = idx[head], depth[head], freq[head], lobe[head]
    better = depth < best[idx]
    idx = idx[better]
    best[idx] = depth[better]
    best_freq[idx] = freq[better]
    best_lobe[idx] = lobe[better]
