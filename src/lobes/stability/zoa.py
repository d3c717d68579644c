"""Zero-order (Altintas–Budak 1995) stability solution on a 2×2 tool-point FRF.

For each chatter frequency ``ωc`` the eigenvalues ``λ`` of ``[α]·G(iωc)`` give
``Λ = −1/λ``, the limiting depth ``b = −(2π/(N·Kt))·Λ_R·(1 + κ²)`` with ``κ = Λ_I/Λ_R``,
and for lobe ``k`` the tooth period ``T = (ε + 2kπ)/ωc`` with ``ε = π − 2·atan(κ)``.
Branches are the two roots of the closed-form quadratic, paired by continuity between
neighbouring frequencies (:func:`zoa_lobes`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from lobes.cutting import Cutting
from lobes.stability.results import Boundary, LobeSet

__all__ = [
    "UNIFORM_SLACK",
    "alpha_g_roots",
    "eig2x2",
    "lobe_boundary",
    "swapped",
    "uniform_step",
    "zoa_lobes",
]

# (lobe, segment) pairs per chunk of the boundary work. Small enough that the dozen
# temporaries of a chunk (8 bytes a pair each) stay in cache: 16 k pairs ran the Qiao
# boundary 2.5× faster than 2 M pairs per chunk, where every temporary was fresh memory.
_CHUNK_POINTS = 16_384

# A grid is "uniform" when no speed is further than this many steps from ``linspace``;
# the pre-filter in ``_scatter_min`` then widens each segment by ``UNIFORM_SLACK`` steps,
# which covers that deviation and the rounding of the index arithmetic many times over.
_UNIFORM_TOL = 1e-6
UNIFORM_SLACK = 1e-3


def eig2x2(m: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Both eigenvalues of 2×2 matrices, shape ``m.shape[:-2] + (2,)``.

    The larger root comes from ``(tr ± √disc)/2`` with the sign that adds magnitudes,
    the smaller from ``det / larger`` (Vieta), so neither root suffers cancellation.
    """
    flat = np.asarray(m, dtype=complex).reshape(-1, 2, 2)
    a, b = flat[:, 0, 0].copy(), flat[:, 0, 1].copy()  # _eig2x2 overwrites these two
    roots = np.stack(_eig2x2(a, b, flat[:, 1, 0], flat[:, 1, 1]), axis=-1)
    return roots.reshape((*np.shape(m)[:-2], 2))


def _eig2x2(
    a: NDArray[np.complex128],
    b: NDArray[np.complex128],
    c: NDArray[np.complex128],
    d: NDArray[np.complex128],
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """:func:`eig2x2` of ``[[a, b], [c, d]]`` given elementwise: (larger, smaller) root,
    each of shape ``a.shape``. Overwrites ``a`` and ``b`` (pass fresh arrays): fewer
    temporaries, the same operations as the textbook form."""
    tr = a + d
    det = a * d
    det -= b * c
    # (a − d)² + 4bc equals tr² − 4det but does not cancel when a ≈ d.
    root = np.subtract(a, d, out=a)
    root *= root
    b *= c
    b *= 4
    root += b
    np.sqrt(root, out=root)
    # the sign that adds magnitudes: root ← −root where Re(tr r̄) < 0
    np.negative(root, out=root, where=(tr.real * root.real + tr.imag * root.imag) < 0)
    big = np.add(tr, root, out=tr)
    big *= 0.5
    small = np.zeros_like(det)
    np.divide(det, big, out=small, where=big != 0)
    return big, small


def alpha_g_roots(
    al: NDArray[np.float64],
    g00: NDArray[np.complex128],
    g01: NDArray[np.complex128],
    g10: NDArray[np.complex128],
    g11: NDArray[np.complex128],
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """(larger, smaller) eigenvalue of ``[α]·G`` from G's entries, any common shape.

    ``[α]·G`` written out per entry: a stacked 2×2 matmul costs ~10× more than these eight
    elementwise products."""
    return _eig2x2(
        al[0, 0] * g00 + al[0, 1] * g10,
        al[0, 0] * g01 + al[0, 1] * g11,
        al[1, 0] * g00 + al[1, 1] * g10,
        al[1, 0] * g01 + al[1, 1] * g11,
    )


def _power_of_two_near(frf: NDArray[np.complex128]) -> float:
    """2**k with 2**k times the largest real or imaginary part of ``frf`` in [0.5, 1); 1
    for an empty, zero or non-finite FRF."""
    if frf.size == 0:
        return 1.0
    peak = max(float(np.abs(frf.real).max()), float(np.abs(frf.imag).max()))
    if not (np.isfinite(peak) and peak > 0):
        return 1.0
    return float(np.ldexp(1.0, -int(np.frexp(peak)[1])))


def swapped(big: NDArray[np.complex128], small: NDArray[np.complex128]) -> NDArray[np.bool_]:
    """Where the two roots trade places along the last axis (frequency): each step keeps
    the pairing with the smaller jump, and the parity of the swaps so far says whether
    ``big`` belongs to the second branch there. Shape ``big.shape``."""
    flipped = np.zeros(big.shape, dtype=bool)
    if big.shape[-1] > 1:
        same = np.abs(big[..., 1:] - big[..., :-1])
        same += np.abs(small[..., 1:] - small[..., :-1])
        cross = np.abs(big[..., 1:] - small[..., :-1])
        cross += np.abs(small[..., 1:] - big[..., :-1])
        np.logical_xor.accumulate(cross < same, axis=-1, out=flipped[..., 1:])
    return flipped


def zoa_lobes(
    frf: NDArray[np.complex128],
    chatter_freq: NDArray[np.float64],
    cutting: Cutting,
    n_lobes: int,
) -> LobeSet:
    """ZOA limits of one case.

    The two roots are labelled by continuity between neighbouring frequencies (each step
    keeps the pairing with the smaller jump), so a branch is one smooth curve even where the
    closed form's larger and smaller roots trade places; nothing is sorted.

    Parameters
    ----------
    frf : ndarray, shape (n_freq, 2, 2) complex
        The tool FRF in the milling frame at ``chatter_freq`` [m/N].
    chatter_freq : ndarray, shape (n_freq,)
        Chatter frequencies [rad/s], positive and increasing.
    cutting : Cutting
    n_lobes : int
        Lobe numbers ``k = 0 … n_lobes − 1``.

    Returns
    -------
    LobeSet
        Depth [m] and phase per chatter frequency and branch; the speed of each lobe
        follows from the phase (:func:`lobe_boundary` maps them onto a speed grid).

    Examples
    --------
    >>> import numpy as np, lobes
    >>> from lobes.units import HZ, MM, RPM
    >>> tool = lobes.ModalStructure(modes_x=(lobes.Mode(922 * HZ, 0.011, 1.34e6),))
    >>> w = np.linspace(600, 1600, 4000) * HZ
    >>> lobes_ = zoa_lobes(tool.frf(w), w, lobes.Cutting(2, 6e8, 1 / 3, 1.0, "down"), 10)
    >>> b = lobe_boundary(lobes_, np.linspace(5000, 25000, 200) * RPM)
    >>> print(f"{b.depth_limit.min() / MM:.4f} mm")
    0.2981 mm
    """
    # [α]·G is scaled by a power of two that brings max |G| near 1, and its roots back: the
    # squares and products of the quadratic then stay in float range for any G, and every
    # operation is exact under the scaling, so the roots are the same bits as unscaled.
    scale = _power_of_two_near(frf)
    big, small = alpha_g_roots(
        cutting.alpha * scale, frf[:, 0, 0], frf[:, 0, 1], frf[:, 1, 0], frf[:, 1, 1]
    )
    if scale != 1.0:
        big /= scale
        small /= scale
    # Pair the roots by continuity on the two (n_freq,) root arrays before stacking them:
    # contiguous arrays are cheaper to work on than strided (n_freq, 2) views.
    flipped = swapped(big, small)
    lam = np.stack([np.where(flipped, small, big), np.where(flipped, big, small)], axis=-1)
    # With Λ = −1/λ: κ = Λ_I/Λ_R = −Im λ/Re λ and −Λ_R(1 + κ²) = |Λ|²/(−Λ_R) = 1/Re λ,
    # so b_lim = 2π/(N·Kt·Re λ) exactly, without forming Λ.
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = -lam.imag / lam.real
        depth = (2 * np.pi / (cutting.teeth * cutting.kt)) / lam.real
    valid = np.isfinite(depth) & (depth > 0)
    depth = np.where(valid, depth, np.nan)
    phase = np.pi - 2 * np.arctan(np.where(valid, kappa, 0.0))
    return LobeSet(chatter_freq, depth, phase, lam, cutting.teeth, n_lobes)


def lobe_boundary(lobes: LobeSet, spindle_speed: NDArray[np.float64]) -> Boundary:
    """Minimum over lobes and branches on ``spindle_speed`` [rad/s], shape (n_speed,).

    Each lobe curve is a polyline through consecutive chatter frequencies; the boundary
    interpolates along every segment that spans a grid speed (linearly in speed for the
    segment parameter, then in 1/depth), so it does not depend on how the frequency points
    fall onto the speed grid.

    Parameters
    ----------
    lobes : LobeSet
        From :func:`zoa_lobes`.
    spindle_speed : ndarray, shape (n_speed,)
        Spindle speeds [rad/s], strictly increasing.

    Returns
    -------
    Boundary
        ``depth_limit`` [m], with the chatter frequency and lobe that set it, per speed;
        an example is at :func:`zoa_lobes`.
    """
    grid = np.asarray(spindle_speed, dtype=float)
    if np.any(np.diff(grid) <= 0):
        raise ValueError("spindle_speed must be strictly increasing")
    best = np.full(grid.size, np.inf)
    best_freq = np.full(grid.size, np.nan)
    best_lobe = np.full(grid.size, -1, dtype=int)
    if lobes.chatter_freq.size < 2 or grid.size == 0:
        return Boundary(grid, best, best_freq, best_lobe)
    seg = _segments(lobes)
    uniform = uniform_step(grid)
    n = lobes.teeth
    lo, size = _lobe_runs(seg, n, lobes.n_lobes, grid)
    used = np.flatnonzero(size > 0)
    # The pairs of all lobes laid end to end, cut into chunks of _CHUNK_POINTS (a chunk may
    # end inside a lobe's run). Pairs keep their order, so ties between equal depths go
    # the same way whatever the chunk size.
    run_end = np.cumsum(size[used])
    run_start = run_end - size[used]
    for c0 in range(0, int(run_end[-1]) if used.size else 0, _CHUNK_POINTS):
        c1 = c0 + _CHUNK_POINTS  # this chunk: pairs [c0, c1) of the whole sequence
        j = slice(np.searchsorted(run_end, c0, side="right"), np.searchsorted(run_start, c1))
        first = np.maximum(run_start[j], c0)
        count = np.minimum(run_end[j], c1) - first
        ks = used[j]
        _scatter_min(
            grid,
            uniform,
            seg,
            ks,
            lo[ks] + first - run_start[j],
            count,
            n,
            best,
            best_freq,
            best_lobe,
        )
    return Boundary(grid, best, best_freq, best_lobe)


def _segments(lobes: LobeSet) -> _Segments:
    """The segment slots of the lobe curves, in the order of their frequencies.

    Segment slot q = 2i + br joins points i and i + 1 of branch br: with the (n_freq, 2)
    arrays flattened, its ends are entries q and q + 2, so every array is a view. Slots
    without a limit at both ends stay in (1/b is nan there) and are dropped in
    _scatter_min once a slot spans a grid speed: cheaper than compressing all slots.
    """
    w_slot = np.repeat(lobes.chatter_freq, 2)
    ph_flat, inv_flat = lobes.phase.ravel(), 1 / lobes.depth_limit.ravel()
    return _Segments(
        w_slot[:-2], w_slot[2:], ph_flat[:-2], ph_flat[2:], inv_flat[:-2], inv_flat[2:]
    )


def _lobe_runs(
    seg: _Segments, teeth: int, n_lobes: int, grid: NDArray[np.float64]
) -> tuple[NDArray[np.int_], NDArray[np.int_]]:
    """``(lo, size)``, shape (n_lobes,) each: lobe k can reach the speed ``grid`` only
    along the segments ``[lo[k], lo[k] + size[k])``.

    Lobe k maps a frequency ω to a speed in (ω/(N(k+1)), ω/(N k)) since 0 < ε < 2π, so
    only the segments with N·k·Ω_min ≤ ω1 and ω0 ≤ N(k+1)·Ω_max can reach the grid. The
    segments are ordered by frequency: that is one contiguous run per lobe. (Widened by
    1e-9 so that rounding never drops a segment ending on a grid speed.)
    """
    k_all = np.arange(n_lobes)
    lo = np.searchsorted(seg.w1, teeth * k_all * grid[0] * (1 - 1e-9), side="left")
    hi = np.searchsorted(seg.w0, teeth * (k_all + 1) * grid[-1] * (1 + 1e-9), side="right")
    return lo, np.maximum(hi - lo, 0)


def uniform_step(grid: NDArray[np.float64]) -> tuple[float, float] | None:
    """``(grid[0], 1/step)`` [rad/s, s/rad] when ``grid`` (increasing, shape (n,)) is
    uniform to within ``_UNIFORM_TOL`` of a step, as ``np.linspace`` builds it; else None."""
    if grid.size < 2:
        return None
    step = (grid[-1] - grid[0]) / (grid.size - 1)
    dev = np.max(np.abs(grid - (grid[0] + step * np.arange(grid.size))))
    return (float(grid[0]), float(1 / step)) if dev <= _UNIFORM_TOL * step else None


def _ragged(starts: NDArray[np.int_], counts: NDArray[np.int_]) -> tuple[NDArray[np.int_], ...]:
    """Flatten the runs ``starts[j] + [0, counts[j])``: (owner j, value) per element."""
    owner = np.repeat(np.arange(counts.size), counts)
    offset = np.arange(owner.size) - np.repeat(np.cumsum(counts) - counts, counts)
    return owner, starts[owner] + offset


@dataclass(frozen=True)
class _Segments:
    """Lobe-independent ends of every segment slot, shape (n_seg,) each; ``inv*`` [1/m]
    is nan where a slot's end has no limit."""

    w0: NDArray[np.float64]
    w1: NDArray[np.float64]
    ph0: NDArray[np.float64]
    ph1: NDArray[np.float64]
    inv0: NDArray[np.float64]
    inv1: NDArray[np.float64]


def _pair_speeds(
    seg: _Segments,
    k: NDArray[np.int_],
    first_seg: NDArray[np.int_],
    n_seg: NDArray[np.int_],
    teeth: int,
) -> tuple[NDArray[np.int_], NDArray[np.int_], NDArray[np.float64], NDArray[np.float64]]:
    """Flat (lobe, segment) pairs, shape (n_pair,): the runs of segments laid end to end.
    Returns the segment slot of each pair, the runs' ends, and the spindle speeds [rad/s]
    of both ends of each pair on its lobe."""
    run_end = np.cumsum(n_seg)
    ss = np.arange(run_end[-1]) + np.repeat(first_seg - (run_end - n_seg), n_seg)
    two_pi_k = np.repeat(2 * np.pi * k, n_seg)
    s0 = 2 * np.pi * seg.w0[ss] / (teeth * (seg.ph0[ss] + two_pi_k))
    s1 = 2 * np.pi * seg.w1[ss] / (teeth * (seg.ph1[ss] + two_pi_k))
    return ss, run_end, s0, s1


def _spanning(
    grid: NDArray[np.float64],
    uniform: tuple[float, float] | None,
    seg: _Segments,
    ss: NDArray[np.int_],
    s_lo: NDArray[np.float64],
    s_hi: NDArray[np.float64],
) -> tuple[NDArray[np.int_], NDArray[np.int_], NDArray[np.int_]]:
    """The pairs that span at least one grid speed, with the first grid index and the
    count of grid speeds each spans."""
    if uniform is None:
        cand = np.arange(ss.size)
    else:
        # Only ~5 % of the pairs span a grid speed. On a uniform grid, a segment can only
        # span one if its (widened) ends in grid-step units fall on different integers; that
        # test is a few cheap ufuncs, and the exact binary search below, ~20× dearer per
        # pair, runs on those candidates only, so the result is the same as without it.
        g0, inv_step = uniform
        top = (s_hi - g0) * inv_step
        top += UNIFORM_SLACK
        bottom = (s_lo - g0) * inv_step
        bottom -= UNIFORM_SLACK
        cand = np.flatnonzero(np.floor(top, out=top) > np.floor(bottom, out=bottom))
    # Slots without a limit at an end (1/b nan there, never −inf) are no segments.
    sc = ss[cand]
    cand = cand[~np.isnan(seg.inv0[sc] + seg.inv1[sc])]
    first = np.searchsorted(grid, s_lo[cand], side="left")
    count = np.searchsorted(grid, s_hi[cand], side="right") - first
    spans = count > 0
    return cand[spans], first[spans], count[spans]


def _scatter_min(
    grid: NDArray[np.float64],
    uniform: tuple[float, float] | None,
    seg: _Segments,
    k: NDArray[np.int_],
    first_seg: NDArray[np.int_],
    n_seg: NDArray[np.int_],
    teeth: int,
    best: NDArray[np.float64],
    best_freq: NDArray[np.float64],
    best_lobe: NDArray[np.int_],
) -> None:
    """Interpolate segments ``first_seg[j] + [0, n_seg[j])`` (``n_seg[j] > 0``) of lobes
    ``k[j]`` (all (n_k,)) at the grid speeds they span; keep the running minimum in
    ``best``, ``best_freq``, ``best_lobe`` (updated in place). ``uniform`` is
    :func:`uniform_step` of ``grid``."""
    ss, run_end, s0, s1 = _pair_speeds(seg, k, first_seg, n_seg, teeth)
    hit, first, count = _spanning(grid, uniform, seg, ss, np.minimum(s0, s1), np.maximum(s0, s1))
    if hit.size == 0:
        return
    # Expand each segment into the grid indices it spans (ragged → flat).
    rep, idx = _ragged(first, count)
    pair = hit[rep]
    kk = np.searchsorted(run_end, pair, side="right")  # owner run of each pair
    ss = ss[pair]
    x0, x1 = s0[pair], s1[pair]
    span = x1 - x0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(span != 0, (grid[idx] - x0) / span, 0.5)
    # 1/b = (N·Kt/2π)·Re λ is smooth where b itself runs off to infinity near a resonance,
    # so interpolate the reciprocal: far smaller error on the steep side of a lobe.
    inv = seg.inv0[ss] + t * (seg.inv1[ss] - seg.inv0[ss])
    depth = 1 / inv
    freq = seg.w0[ss] + t * (seg.w1[ss] - seg.w0[ss])
    lobe = k[kk]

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
