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
from lobes.stability.zoa import _eig2x2

__all__ = ["consistent_boundaries", "zoa_roots"]


def zoa_roots(
    frf: NDArray[np.complex128], cutting: Cutting
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Limit ``b`` [m] (nan where not positive) and phase ``ε`` [rad] of both branches,
    shape (..., n_w, 2), of FRFs (..., n_w, 2, 2) [m/N]: ``zoa_lobes`` along the last
    frequency axis of every leading index."""
    al = cutting.alpha
    g00, g01, g10, g11 = frf[..., 0, 0], frf[..., 0, 1], frf[..., 1, 0], frf[..., 1, 1]
    big, small = _eig2x2(
        al[0, 0] * g00 + al[0, 1] * g10,
        al[0, 0] * g01 + al[0, 1] * g11,
        al[1, 0] * g00 + al[1, 1] * g10,
        al[1, 0] * g01 + al[1, 1] * g11,
    )
    flipped = np.zeros(big.shape, dtype=bool)
    if big.shape[-1] > 1:
        same = np.abs(big[..., 1:] - big[..., :-1]) + np.abs(small[..., 1:] - small[..., :-1])
        cross = np.abs(big[..., 1:] - small[..., :-1]) + np.abs(small[..., 1:] - big[..., :-1])
        flipped[..., 1:] = np.cumsum(cross < same, axis=-1) % 2 == 1
    lam = np.stack([np.where(flipped, small, big), np.where(flipped, big, small)], axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = -lam.imag / lam.real
        depth = (2 * np.pi / (cutting.teeth * cutting.kt)) / lam.real
    valid = np.isfinite(depth) & (depth > 0)
    return np.where(valid, depth, np.nan), np.pi - 2 * np.arctan(np.where(valid, kappa, 0.0))


def _node_boundary(
    depth: NDArray[np.float64],
    phase: NDArray[np.float64],
    w: NDArray[np.float64],
    teeth: int,
    n_lobes: int,
    grid: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Fixed-speed boundary (n_c, n_g) [m] on ``grid`` (n_g,) of roots (n_c, n_w, 2)."""
    n_c = depth.shape[0]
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
    two_pi_k = (2 * np.pi * lobe)[None, :, None]
    w0, w1 = w[seg][None, :, None], w[seg + 1][None, :, None]
    s0 = 2 * np.pi * w0 / (teeth * (phase[:, seg] + two_pi_k))  # (n_c, n_pair, 2)
    s1 = 2 * np.pi * w1 / (teeth * (phase[:, seg + 1] + two_pi_k))
    inv0, inv1 = 1 / depth[:, seg], 1 / depth[:, seg + 1]
    first = np.searchsorted(grid, np.minimum(s0, s1), side="left")
    count = np.searchsorted(grid, np.maximum(s0, s1), side="right") - first
    count = np.where(np.isnan(inv0 + inv1), 0, count).ravel()
    hit = np.flatnonzero(count > 0)
    if hit.size == 0:
        return best
    rep = np.repeat(hit, count[hit])
    g = first.ravel()[rep] + (
        np.arange(rep.size) - np.repeat(np.cumsum(count[hit]) - count[hit], count[hit])
    )
    x0, x1 = s0.ravel()[rep], s1.ravel()[rep]
    span = x1 - x0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(span != 0, (grid[g] - x0) / span, 0.5)
    a0, a1 = inv0.ravel()[rep], inv1.ravel()[rep]
    value = 1 / (a0 + t * (a1 - a0))
    case = rep // (seg.size * 2)
    np.minimum.at(best, (case, g), value)
    return best


def consistent_boundaries(
    frf: NDArray[np.complex128],
    nodes: NDArray[np.float64],
    w: NDArray[np.float64],
    cutting: Cutting,
    n_lobes: int,
    grid: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Speed-consistent boundaries (n_c, n_s) [m] on ``grid`` (n_s,) [rad/s] of tool FRFs
    (n_c, n_node, n_w, 2, 2) [m/N] at rotor speeds ``nodes`` (n_node,) [rad/s], which span
    the grid; as :func:`lobes.stability.consistent.speed_consistent_boundary` per candidate."""
    slot = np.clip(np.searchsorted(nodes, grid, side="right") - 1, 0, nodes.size - 2)
    n_c = frf.shape[0]
    inv = np.zeros((2, n_c, grid.size))
    for j in range(nodes.size):
        use = np.flatnonzero((slot == j) | (slot == j - 1))
        if not use.size:
            continue
        depth, phase = zoa_roots(frf[:, j], cutting)
        b = _node_boundary(depth, phase, w, cutting.teeth, n_lobes, grid[use])
        for side, own in ((0, slot[use] == j), (1, slot[use] == j - 1)):
            inv[side][:, use[own]] = 1 / b[:, own]
    t = (grid - nodes[slot]) / (nodes[slot + 1] - nodes[slot])
    inv_b = (1 - t) * inv[0] + t * inv[1]
    with np.errstate(divide="ignore"):
        return np.where(inv_b > 0, 1 / inv_b, np.inf)
