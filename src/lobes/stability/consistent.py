"""Speed-consistent zero-order boundary: the rotor speed equals the spindle speed
(docs/theory.md §5).

The FRF is computed at rotor-speed nodes; at each node the fixed-speed boundary is found on
the grid speeds of the intervals next to it, and between two nodes ``1/b`` is interpolated
linearly in rotor speed. With ``refine`` the nodes are a subset of the given ones: a coarse
start (every ``2^m``-th node), each interval halved again while its two end nodes disagree at
a grid speed inside it (another lobe, or ``1/b`` differing by more than ``refine``), down
to the given spacing. Where the lobes do not swap between nodes, ``1/b`` is smooth in rotor
speed and the coarse nodes already interpolate it closely; the cusps, where the nearest
lobe changes with rotor speed, get the fine nodes.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from lobes.cutting import Cutting
from lobes.stability.results import Boundary
from lobes.stability.zoa import lobe_boundary, zoa_lobes

__all__ = ["speed_consistent_boundary"]

_NODE_BATCH = 8
"""Rotor-speed nodes per batched FRF call (memory: ``_NODE_BATCH × n_freq × 4`` complex)."""

_COARSE_INTERVALS = 8
"""With ``refine``, the coarse start has at least this many intervals."""


@dataclass(frozen=True)
class _NodeValues:
    """One node's fixed-speed boundary on the grid speeds ``start .. start + n − 1``."""

    start: int
    inv: NDArray[np.float64]  # 1/b [1/m], 0 where no lobe reaches
    freq: NDArray[np.float64]  # [rad/s]
    lobe: NDArray[np.int_]

    def at(self, idx: NDArray[np.int_]) -> tuple[NDArray[np.float64], ...]:
        k = idx - self.start
        return self.inv[k], self.freq[k], self.lobe[k].astype(float)


def speed_consistent_boundary(
    frf_over: Callable[[NDArray[np.float64]], NDArray[np.complex128]],
    nodes: NDArray[np.float64],
    chatter_freq: NDArray[np.float64],
    cutting: Cutting,
    n_lobes: int,
    spindle_speed: NDArray[np.float64],
    progress: Callable[[int, int], None] | None = None,
    refine: float | None = None,
) -> Boundary:
    """Boundary where the structure's rotor speed equals the spindle speed (docs/theory.md §5).

    frf_over(Ω) gives the tool FRF, shape (n, n_freq, 2, 2) [m/N], at rotor speeds Ω (n,)
    [rad/s] (called on batches of nodes); nodes : shape (n_node,), increasing rotor speeds
    [rad/s] spanning ``spindle_speed``; refine : None to use every node, else the relative
    difference [-] of ``1/b`` between an interval's end nodes above which it is halved (see
    the module). ``progress(done, total)`` is called after each batch of nodes (``total``
    grows while refinement adds nodes).
    """
    grid = np.asarray(spindle_speed, dtype=float)
    nodes = np.asarray(nodes, dtype=float)
    if nodes[0] > grid[0] or nodes[-1] < grid[-1] or np.any(np.diff(nodes) <= 0):
        raise ValueError("nodes must increase and span the spindle-speed grid")
    last = nodes.size - 1
    step = 1
    if refine is not None:
        while last // (2 * step) >= _COARSE_INTERVALS:
            step *= 2
    start = sorted({*range(0, last, step), last})
    values: dict[int, _NodeValues] = {}
    wanted = list(zip(start, [0, *start[:-1]], [*start[1:], last], strict=True))

    def solve(batch: list[tuple[int, int, int]]) -> None:
        """Each node j of ``batch`` with its boundary on the grid speeds in [node a, node b]."""
        todo = [(j, _span(grid, nodes[a], nodes[b])) for j, a, b in batch]
        todo = [(j, s) for j, s in todo if s.stop > s.start]
        for c in range(0, len(todo), _NODE_BATCH):
            chunk = todo[c : c + _NODE_BATCH]
            frfs = frf_over(nodes[[j for j, _ in chunk]])
            for (j, span), g in zip(chunk, frfs, strict=True):
                b = lobe_boundary(zoa_lobes(g, chatter_freq, cutting, n_lobes), grid[span])
                with np.errstate(divide="ignore"):
                    inv = 1 / b.depth_limit
                values[j] = _NodeValues(span.start, inv, b.chatter_freq, b.lobe)
            if progress is not None:
                progress(len(values), len(values) + len(todo) - c - len(chunk))

    while wanted:
        solve(wanted)
        wanted = [] if refine is None else _to_halve(grid, nodes, sorted(values), values, refine)
    return _interpolated(grid, nodes, sorted(values), values)


def _span(grid: NDArray[np.float64], lo: float, hi: float) -> slice:
    """Indices of the grid speeds in [lo, hi] [rad/s], as a slice."""
    return slice(int(np.searchsorted(grid, lo, "left")), int(np.searchsorted(grid, hi, "right")))


def _to_halve(
    grid: NDArray[np.float64],
    nodes: NDArray[np.float64],
    done: list[int],
    values: dict[int, _NodeValues],
    refine: float,
) -> list[tuple[int, int, int]]:
    """Midpoints (j, a, b) of the intervals [a, b] between solved nodes whose ends disagree
    at a grid speed inside them: another lobe, a limit at one end only, or ``1/b`` apart
    by more than ``refine`` of the larger."""
    out = []
    for a, b in itertools.pairwise(done):
        span = _span(grid, nodes[a], nodes[b])
        if b - a < 2 or span.stop <= span.start:
            continue
        idx = np.arange(span.start, span.stop)
        inv_a, _, lobe_a = values[a].at(idx)
        inv_b, _, lobe_b = values[b].at(idx)
        apart = np.abs(inv_a - inv_b) > refine * np.maximum(inv_a, inv_b)
        if np.any((lobe_a != lobe_b) | apart):
            out.append(((a + b) // 2, a, b))
    return out


def _interpolated(
    grid: NDArray[np.float64],
    nodes: NDArray[np.float64],
    done: list[int],
    values: dict[int, _NodeValues],
) -> Boundary:
    """``1/b`` linear in rotor speed between the solved nodes on each side of every grid
    speed; chatter frequency and lobe from the nearer one."""
    at = np.asarray(done)
    slot = np.clip(np.searchsorted(nodes[at], grid, side="right") - 1, 0, at.size - 2)
    inv = np.zeros((2, grid.size))
    other = np.zeros((2, 2, grid.size))  # (side, freq | lobe, grid)
    for i in np.unique(slot):
        idx = np.flatnonzero(slot == i)
        for side in (0, 1):
            v, f, k = values[int(at[i + side])].at(idx)
            inv[side, idx], other[side, 0, idx], other[side, 1, idx] = v, f, k
    left, right = nodes[at[slot]], nodes[at[slot + 1]]
    t = (grid - left) / (right - left)
    inv_b = (1 - t) * inv[0] + t * inv[1]
    with np.errstate(divide="ignore"):
        depth = np.where(inv_b > 0, 1 / inv_b, np.inf)
    near = (t > 0.5).astype(int)
    cols = np.arange(grid.size)
    return Boundary(grid, depth, other[near, 0, cols], other[near, 1, cols].astype(int))
