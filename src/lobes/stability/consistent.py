"""Speed-consistent boundaries, where the rotor speed equals the spindle speed
(docs/theory.md §5): :func:`refined_boundary` for any fixed-speed solver, and the zero-order
one on it (the multi-frequency one is in :mod:`lobes.stability.multi_frequency`).

The FRF is computed at rotor-speed nodes; at each node the fixed-speed boundary is found on
the grid speeds of the intervals next to it, and between two nodes ``1/b`` is interpolated
linearly in rotor speed. With ``refine`` the nodes are a subset of the given ones: a coarse
start (every ``2^m``-th node), each interval halved again while its two end nodes disagree at
a grid speed inside it (another lobe or kind, or ``1/b`` differing by more than ``refine``), down
to the given spacing. Where the lobes do not swap between nodes, ``1/b`` is smooth in rotor
speed and the coarse nodes already interpolate it closely; the cusps, where the nearest
lobe changes with rotor speed, get the fine nodes.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from lobes.cutting import Cutting
from lobes.stability.results import AbsoluteLimit, Boundary
from lobes.stability.zoa import lobe_boundary, zoa_lobes

__all__ = ["NodeBoundary", "refined_boundary", "speed_consistent_boundary", "speed_consistent_zoa"]

_NODE_BATCH = 8
"""Rotor-speed nodes per batched FRF call (memory: ``_NODE_BATCH × n_freq × 4`` complex)."""

_COARSE_INTERVALS = 8
"""With ``refine``, the coarse start has at least this many intervals."""


@dataclass(frozen=True)
class NodeBoundary:
    """One node's fixed-speed boundary on the grid speeds ``start .. start + n − 1``.

    inv : shape (n,) [1/m], 1/b (0 where no limit); freq : shape (n,) [rad/s];
    label : shape (n,), what distinguishes one limiting branch from another: the ZOA lobe
    number, or the multi-frequency 'hopf' | 'flip'.
    """

    start: int
    inv: NDArray[np.float64]
    freq: NDArray[np.float64]
    label: NDArray[Any]

    @classmethod
    def of(
        cls, span: slice, depth: NDArray[np.float64], freq: NDArray[np.float64], label: NDArray[Any]
    ) -> NodeBoundary:
        """From the limits ``depth`` [m] (inf: none) on ``grid[span]``."""
        with np.errstate(divide="ignore"):
            inv = 1 / depth
        return cls(span.start, inv, freq, label)

    def at(self, idx: NDArray[np.int_]) -> tuple[NDArray[Any], ...]:
        k = idx - self.start
        return self.inv[k], self.freq[k], self.label[k]


NodeSolver = Callable[[NDArray[np.int_], list[slice]], list[NodeBoundary]]
"""``solve(js, spans)``: the fixed-speed boundaries at rotor speeds ``nodes[js]`` on the grid
speeds ``grid[span]`` of each."""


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
    """Zero-order boundary where the structure's rotor speed equals the spindle speed
    (docs/theory.md §5).

    frf_over(Ω) gives the tool FRF, shape (n, n_freq, 2, 2) [m/N], at rotor speeds Ω (n,)
    [rad/s] (called on batches of nodes); nodes : shape (n_node,), increasing rotor speeds
    [rad/s] spanning ``spindle_speed``; refine : None to use every node, else the relative
    difference [-] of ``1/b`` between an interval's end nodes above which it is halved (see
    the module). ``progress(done, total)`` is called after each batch of nodes (``total``
    grows while refinement adds nodes).
    """
    return speed_consistent_zoa(
        frf_over, nodes, chatter_freq, cutting, n_lobes, spindle_speed, progress, refine
    )[0]


def speed_consistent_zoa(
    frf_over: Callable[[NDArray[np.float64]], NDArray[np.complex128]],
    nodes: NDArray[np.float64],
    chatter_freq: NDArray[np.float64],
    cutting: Cutting,
    n_lobes: int,
    spindle_speed: NDArray[np.float64],
    progress: Callable[[int, int], None] | None = None,
    refine: float | None = None,
) -> tuple[Boundary, AbsoluteLimit | None]:
    """:func:`speed_consistent_boundary` (same arguments) and the absolute limit of the
    speed-consistent case: the lowest of the fixed-speed absolute limits
    (:meth:`LobeSet.absolute_limit`) at the rotor-speed nodes solved.

    That minimum is a safe figure: between two nodes the boundary interpolates ``1/b``
    linearly, and each node's limits lie at or above its own absolute limit, so every
    boundary value is at or above the smaller of the two nodes' absolute limits.
    """
    grid = np.asarray(spindle_speed, dtype=float)
    absolute: dict[float, AbsoluteLimit | None] = {}

    def solve(js: NDArray[np.int_], spans: list[slice]) -> list[NodeBoundary]:
        out = []
        for j, span, g in zip(js, spans, frf_over(nodes[js]), strict=True):  # one FRF call
            lobes = zoa_lobes(g, chatter_freq, cutting, n_lobes)
            absolute[float(nodes[j])] = lobes.absolute_limit()
            b = lobe_boundary(lobes, grid[span])
            out.append(NodeBoundary.of(span, b.depth_limit, b.chatter_freq, b.lobe))
        return out

    depth, freq, lobe = refined_boundary(solve, nodes, grid, refine, progress)
    found = {w: a for w, a in absolute.items() if a is not None}
    lowest = None
    if found:
        at = min(found, key=lambda w: found[w].depth)
        lowest = dataclasses.replace(
            found[at], spindle_speeds=np.empty(0), rotor_speed=at, rotor_speeds=len(absolute)
        )
    return Boundary(grid, depth, freq, lobe.astype(int)), lowest


def refined_boundary(
    solve: NodeSolver,
    nodes: NDArray[np.float64],
    grid: NDArray[np.float64],
    refine: float | None,
    progress: Callable[[int, int], None] | None = None,
    batch: int = _NODE_BATCH,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[Any]]:
    """Limit [m] (inf: none), chatter frequency [rad/s] and label per grid speed (n_grid,),
    from the fixed-speed boundaries at rotor-speed ``nodes`` [rad/s] (increasing, spanning
    ``grid``) that ``solve`` gives: every node (``refine`` None) or a refined subset (see
    the module); ``1/b`` linear in rotor speed between nodes, frequency and label from the
    nearer one.
    ``solve`` gets up to ``batch`` nodes at a time; ``progress`` is called after each."""
    if nodes[0] > grid[0] or nodes[-1] < grid[-1] or np.any(np.diff(nodes) <= 0):
        raise ValueError("nodes must increase and span the spindle-speed grid")
    last = nodes.size - 1
    step = 1
    if refine is not None:
        while last // (2 * step) >= _COARSE_INTERVALS:
            step *= 2
    start = sorted({*range(0, last, step), last})
    values: dict[int, NodeBoundary] = {}
    wanted = list(zip(start, [0, *start[:-1]], [*start[1:], last], strict=True))
    while wanted:
        todo = [(j, _span(grid, nodes[a], nodes[b])) for j, a, b in wanted]
        todo = [(j, sp) for j, sp in todo if sp.stop > sp.start]
        for c in range(0, len(todo), batch):
            chunk = todo[c : c + batch]
            js = np.array([j for j, _ in chunk], dtype=int)
            for (j, _), v in zip(chunk, solve(js, [sp for _, sp in chunk]), strict=True):
                values[j] = v
            if progress is not None:
                progress(len(values), len(values) + len(todo) - c - len(chunk))
        wanted = [] if refine is None else _to_halve(grid, nodes, sorted(values), values, refine)
    return _interpolated(grid, nodes, sorted(values), values)


def _span(grid: NDArray[np.float64], lo: float, hi: float) -> slice:
    """Indices of the grid speeds in [lo, hi] [rad/s], as a slice."""
    return slice(int(np.searchsorted(grid, lo, "left")), int(np.searchsorted(grid, hi, "right")))


def _to_halve(
    grid: NDArray[np.float64],
    nodes: NDArray[np.float64],
    done: list[int],
    values: dict[int, NodeBoundary],
    refine: float,
) -> list[tuple[int, int, int]]:
    """Midpoints (j, a, b) of the intervals [a, b] between solved nodes whose ends disagree
    at a grid speed inside them: another label, a limit at one end only, or ``1/b`` apart
    by more than ``refine`` of the larger."""
    out = []
    for a, b in itertools.pairwise(done):
        span = _span(grid, nodes[a], nodes[b])
        if b - a < 2 or span.stop <= span.start:
            continue
        idx = np.arange(span.start, span.stop)
        inv_a, _, label_a = values[a].at(idx)
        inv_b, _, label_b = values[b].at(idx)
        apart = np.abs(inv_a - inv_b) > refine * np.maximum(inv_a, inv_b)
        if np.any((label_a != label_b) | apart):
            out.append(((a + b) // 2, a, b))
    return out


def _interpolated(
    grid: NDArray[np.float64],
    nodes: NDArray[np.float64],
    done: list[int],
    values: dict[int, NodeBoundary],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[Any]]:
    """``1/b`` linear in rotor speed between the solved nodes on each side of every grid
    speed, returned as the limit [m]; chatter frequency and label from the nearer one."""
    at = np.asarray(done)
    slot = np.clip(np.searchsorted(nodes[at], grid, side="right") - 1, 0, at.size - 2)
    label_dtype = values[int(at[0])].label.dtype
    inv = np.zeros((2, grid.size))
    freq = np.zeros((2, grid.size))
    label = np.zeros((2, grid.size), dtype=label_dtype)
    for i in np.unique(slot):
        idx = np.flatnonzero(slot == i)
        for side in (0, 1):
            inv[side, idx], freq[side, idx], label[side, idx] = values[int(at[i + side])].at(idx)
    left, right = nodes[at[slot]], nodes[at[slot + 1]]
    t = (grid - left) / (right - left)
    near = (t > 0.5).astype(int)
    cols = np.arange(grid.size)
    inv_b = (1 - t) * inv[0] + t * inv[1]
    with np.errstate(divide="ignore"):
        depth = np.where(inv_b > 0, 1 / inv_b, np.inf)
    return depth, freq[near, cols], label[near, cols]
