"""Speed-consistent ZOA boundaries of many candidates in one pass (docs/theory.md §5).

The same solution as :func:`lobes.stability.consistent.speed_consistent_boundary` (Altintas–Budak
roots paired by continuity, every lobe segment interpolated in ``1/b`` at the grid speeds
it spans, nodes interpolated in ``1/b`` against rotor speed), vectorized over candidates:
per node, the (lobe, segment) pairs that can reach the node's grid speeds are the same for
every candidate, so one set of arrays (candidate × pair × branch) serves them all.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from lobes.cutting import Cutting
from lobes.stability.zoa import UNIFORM_SLACK, alpha_g_roots, swapped, uniform_step

__all__ = ["consistent_boundaries", "needed_nodes", "zoa_roots"]

_CANDIDATES_PER_CHUNK = 16
_FIRST_PASS = 5  # the first pass takes the lowest fifth of the segments (by limit)


def zoa_roots(
    frf: NDArray[np.complex128], cutting: Cutting, alpha: NDArray[np.float64] | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Limit ``b`` [m] (nan where not positive) and phase ``ε`` [rad] of both branches,
    shape (n_node, n_w, n_c, 2) (each node frequency first, as :func:`_node_boundary`
    gathers them), of FRF entries (2, 2, n_c, n_node, n_w) [m/N]: ``zoa_lobes`` along
    frequency for every candidate and node, all nodes in one pass. ``alpha``:
    ``cutting.alpha`` [-], if known (the property integrates the directional matrix at
    every call)."""
    al = cutting.alpha if alpha is None else alpha
    big, small = alpha_g_roots(al, frf[0, 0], frf[0, 1], frf[1, 0], frf[1, 1])
    flipped = swapped(big, small)
    # limits and phases of each root apart (real arrays), then paired into branches:
    # the same numbers as pairing the complex roots first, without complex temporaries
    depth = np.empty((big.shape[1], big.shape[2], big.shape[0], 2))
    phase = np.empty_like(depth)
    flip = flipped.transpose(1, 2, 0)
    for root, br, other in ((big, 0, 1), (small, 1, 0)):
        re = root.real
        with np.errstate(divide="ignore", invalid="ignore"):
            b = (2 * np.pi / (cutting.teeth * cutting.kt)) / re
            kappa = -root.imag / re
        valid = np.isfinite(b) & (b > 0)
        b = np.where(valid, b, np.nan).transpose(1, 2, 0)
        eps = (np.pi - 2 * np.arctan(np.where(valid, kappa, 0.0))).transpose(1, 2, 0)
        np.copyto(depth[..., br], b, where=~flip)
        np.copyto(depth[..., other], b, where=flip)
        np.copyto(phase[..., br], eps, where=~flip)
        np.copyto(phase[..., other], eps, where=flip)
    return depth, phase


def _node_boundary(
    depth: NDArray[np.float64],
    phase: NDArray[np.float64],
    w: NDArray[np.float64],
    teeth: int,
    n_lobes: int,
    grid: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Fixed-speed boundary (n_c, n_g) [m] on ``grid`` (n_g,) of roots (n_w, n_c, 2).

    In two passes, exactly as in one: a segment's interpolated limit is never below the
    smaller limit at its ends (``1/b`` is interpolated), so once the segments with the
    lowest limits (the lowest fifth, per candidate) give a boundary ``best₁`` on the grid,
    a segment whose ends both lie above ``max best₁`` cannot lower the boundary anywhere;
    the second pass skips those (on the Qiao & Tang (2020) design grids nearly all the rest).
    """
    n_c = depth.shape[1]
    best = np.full((n_c, grid.size), np.inf)
    k_all = np.arange(n_lobes)
    # Lobe k reaches speeds in (ω/(N(k+1)), ω/(N k)): segments [i, i + 1] with
    # ω_{i+1} ≥ N k Ω_min and ω_i ≤ N (k+1) Ω_max (widened by 1e-9, as lobe_boundary).
    lo = np.searchsorted(w[1:], teeth * k_all * grid[0] * (1 - 1e-9), side="left")
    hi = np.searchsorted(w[:-1], teeth * (k_all + 1) * grid[-1] * (1 + 1e-9), side="right")
    size = np.maximum(hi - lo, 0)
    if not size.any():
        return best
    lobe = np.repeat(k_all, size)
    seg = np.arange(size.sum()) + np.repeat(lo - (np.cumsum(size) - size), size)
    with np.errstate(invalid="ignore"):
        low = np.minimum(depth[:-1], depth[1:])  # (n_w − 1, n_c, 2), nan: no segment
    finite = np.isfinite(low)
    by_case = np.where(finite, low, np.inf).transpose(1, 0, 2).reshape(n_c, -1)
    kth = by_case.shape[1] // _FIRST_PASS
    tenth = np.partition(by_case, kth, axis=1)[:, kth]
    first = finite & (low <= tenth[None, :, None])
    _scatter(depth, phase, w, teeth, lobe, seg, grid, first, best)
    # the margin covers the rounding of the interpolation (a few ulp)
    cut = best.max(axis=1) * (1 + 1e-12)
    with np.errstate(invalid="ignore"):
        rest = finite & ~first & (low <= cut[None, :, None])
    _scatter(depth, phase, w, teeth, lobe, seg, grid, rest, best)
    return best


def _scatter(
    depth: NDArray[np.float64],
    phase: NDArray[np.float64],
    w: NDArray[np.float64],
    teeth: int,
    lobe: NDArray[np.int_],
    seg: NDArray[np.int_],
    grid: NDArray[np.float64],
    use: NDArray[np.bool_],
    best: NDArray[np.float64],
) -> None:
    """Lower ``best`` (n_c, n_g) [m], in place, to the limits of the segments ``use``
    (n_w − 1, n_c, 2) of every lobe's pairs (``lobe``, ``seg``: (n_pair,)) at the grid
    speeds they span."""
    n_c = depth.shape[1]
    # flat (pair, candidate, branch) index of the live pairs, and of their first ends in
    # the flat (n_w, n_c, 2) roots
    live = np.flatnonzero(use[seg])
    if not live.size:
        return
    pair = live // (2 * n_c)
    at0 = live + (seg[pair] - pair) * (2 * n_c)
    two_pi_k = 2 * np.pi * lobe[pair]
    ph = phase.ravel()
    s0 = 2 * np.pi * w[seg[pair]] / (teeth * (ph[at0] + two_pi_k))
    s1 = 2 * np.pi * w[seg[pair] + 1] / (teeth * (ph[at0 + 2 * n_c] + two_pi_k))
    hit, first, count = _spanning(grid, s0, s1)
    if not hit.size:
        return
    at0 = at0[hit]
    inv_depth = 1 / depth.ravel()
    inv0, inv1 = inv_depth[at0], inv_depth[at0 + 2 * n_c]
    case = (live[hit] % (2 * n_c)) // 2
    rep = np.repeat(np.arange(hit.size), count)  # ragged → flat: one row per grid speed
    g = first[rep] + (np.arange(rep.size) - np.repeat(np.cumsum(count) - count, count))
    x0, x1 = s0[hit][rep], s1[hit][rep]
    span = x1 - x0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(span != 0, (grid[g] - x0) / span, 0.5)
    a0, a1 = inv0[rep], inv1[rep]
    # one flat index: ufunc.at's fast path
    np.minimum.at(best.ravel(), case[rep] * grid.size + g, 1 / (a0 + t * (a1 - a0)))


def _spanning(
    grid: NDArray[np.float64], s0: NDArray[np.float64], s1: NDArray[np.float64]
) -> tuple[NDArray[np.int_], NDArray[np.int_], NDArray[np.int_]]:
    """The segments from ``s0`` to ``s1`` (flat) [rad/s] that span a speed of ``grid``:
    their indices, the first grid index and the count of grid speeds each spans (the
    ``searchsorted`` left of the low end and right of the high end, exactly)."""
    s_lo, s_hi = np.minimum(s0, s1), np.maximum(s0, s1)
    uniform = uniform_step(grid)
    if uniform is None:
        first = np.searchsorted(grid, s_lo, side="left")
        count = np.searchsorted(grid, s_hi, side="right") - first
        hit = np.flatnonzero(count > 0)
        return hit, first[hit], count[hit]
    # On a uniform grid (within _UNIFORM_TOL of a step, far less than UNIFORM_SLACK), a
    # speed u steps above grid[0] has between ⌊u − slack⌋ + 1 and ⌊u + slack⌋ + 1 grid
    # speeds below it: with both floors clipped to the grid (−1 … n − 1), a segment can
    # only span one if ⌊u_hi + slack⌋ > ⌊u_lo − slack⌋ (~20 % of them here), and one
    # comparison with the grid settles either end.
    g0, inv_step = uniform
    n = grid.size
    top = s_hi - g0
    top *= inv_step
    top += UNIFORM_SLACK
    np.floor(top, out=top)
    np.minimum(top, n - 1, out=top)
    bottom = s_lo - g0
    bottom *= inv_step
    bottom -= UNIFORM_SLACK
    np.floor(bottom, out=bottom)
    np.maximum(bottom, -1, out=bottom)
    cand = np.flatnonzero(top > bottom)
    first = bottom[cand].astype(np.int_) + 1  # in 0 … n − 1
    first += grid[first] < s_lo[cand]
    end = top[cand].astype(np.int_) + 1  # in 1 … n
    end -= grid[end - 1] > s_hi[cand]
    count = end - first
    spans = count > 0
    return cand[spans], first[spans], count[spans]


def _slots(nodes: NDArray[np.float64], grid: NDArray[np.float64]) -> NDArray[np.int_]:
    """The node interval (n_s,) of every grid speed: node j serves the speeds between its
    neighbours."""
    return np.clip(np.searchsorted(nodes, grid, side="right") - 1, 0, nodes.size - 2)


def needed_nodes(nodes: NDArray[np.float64], grid: NDArray[np.float64]) -> NDArray[np.int_]:
    """Indices of the ``nodes`` [rad/s] whose FRF the boundary on ``grid`` [rad/s] uses
    (a node below the lowest grid speed's interval is not)."""
    slot = _slots(nodes, grid)
    j = np.arange(nodes.size)
    return np.flatnonzero(np.isin(j, slot) | np.isin(j - 1, slot))


def consistent_boundaries(
    frf: NDArray[np.complex128],
    nodes: NDArray[np.float64],
    w: NDArray[np.float64],
    cutting: Cutting,
    n_lobes: int,
    grid: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Speed-consistent boundaries (n_c, n_s) [m] on ``grid`` (n_s,) [rad/s] of tool FRF
    entries (2, 2, n_c, n_need, n_w) [m/N] at the :func:`needed_nodes` of the rotor speeds
    ``nodes`` (n_node,) [rad/s], which span the grid; as
    :func:`lobes.stability.consistent.speed_consistent_boundary` per candidate."""
    slot = _slots(nodes, grid)
    need = needed_nodes(nodes, grid)
    if frf.shape[3] != need.size:
        raise ValueError(f"FRFs at {frf.shape[3]} nodes, the grid needs {need.size}")
    n_c = frf.shape[2]
    alpha = cutting.alpha
    inv = np.zeros((2, n_c, grid.size))
    for c0 in range(0, n_c, _CANDIDATES_PER_CHUNK):
        cs = slice(c0, c0 + _CANDIDATES_PER_CHUNK)
        depth, phase = zoa_roots(frf[:, :, cs], cutting, alpha)
        for k, j in enumerate(need):
            use = np.flatnonzero((slot == j) | (slot == j - 1))
            b = _node_boundary(depth[k], phase[k], w, cutting.teeth, n_lobes, grid[use])
            for side, own in ((0, slot[use] == j), (1, slot[use] == j - 1)):
                inv[side][cs, use[own]] = 1 / b[:, own]
    t = (grid - nodes[slot]) / (nodes[slot + 1] - nodes[slot])
    inv_b = (1 - t) * inv[0] + t * inv[1]
    with np.errstate(divide="ignore"):
        return np.where(inv_b > 0, 1 / inv_b, np.inf)
