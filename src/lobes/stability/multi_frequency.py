"""Multi-frequency stability solution (Budak & Altintas 1998; Merdol & Altintas 2004) with
its harmonics converged: the boundary at fixed harmonics H
(:func:`~lobes.stability.multi_frequency_scan.multi_frequency_boundary`, docs/theory.md
§6) solved again with H raised where the limit has not converged, the helix's fixed point
in the depth, and the speed-consistent boundary of an AMB spindle. The solution's pieces
(:mod:`lobes.stability.multi_frequency_hill`) and the boundary at fixed H are re-exported
here, the one module to import the method from."""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from lobes.cutting import Cutting
from lobes.stability.multi_frequency_hill import FrfTable, directional_harmonics
from lobes.stability.multi_frequency_scan import multi_frequency_boundary
from lobes.stability.results import Boundary, HarmonicsCheck

__all__ = [
    "HARMONICS_TOLERANCE",
    "FrfTable",
    "HarmonicsCheck",
    "converged_boundary",
    "directional_harmonics",
    "helix_boundary",
    "multi_frequency_boundary",
    "raised_harmonics",
    "speed_consistent_multi_frequency",
]

MAX_HARMONICS = 40
"""The most harmonics H :func:`converged_boundary` raises to: the Hill matrices are
2(2H + 1) square, 162 at 40 (0.4 MB each, eig time ∝ H³)."""

HARMONICS_TOLERANCE = 0.005
"""Relative difference [-] of the depth limit between H and :func:`raised_harmonics` (≈ 1.5 H)
harmonics below which H is taken as converged at a speed (:func:`converged_boundary`)."""

# Convergence check (converged_boundary): evenly spaced check speeds per run of speeds, on
# top of the run's ends, the boundary's minima and both sides of every change of lobe; a
# chatter frequency moving by more than _LOBE_JUMP tooth frequencies between neighbouring
# speeds is a change of lobe.
_EVEN_CHECKS = 4
_LOBE_JUMP = 0.05


# Helix fixed point (helix_boundary): relative change of the depth at which it has converged,
# and the most iterations (the helix moves the limit by a few per cent: 3–5 are used).
_HELIX_RTOL = 1e-6
_HELIX_MAX = 30


def helix_boundary(
    table_for: Callable[[int], FrfTable],
    cutting: Cutting,
    straight: Boundary,
    chatter_range: tuple[float, float],
) -> tuple[Boundary, NDArray[np.bool_]]:
    """The boundary of a helical cutter from the straight one's (``straight``, with its
    ``harmonics`` per speed): the directional harmonics depend on the depth itself
    (:func:`directional_harmonics`), so at each speed the limit is the fixed point
    ``b = b_lim(b)``, iterated from the straight limit. Returns the boundary and where the
    iteration did not converge in ``_HELIX_MAX`` steps (shape (n_speed,))."""
    grid = straight.spindle_speed
    depth = straight.depth_limit.copy()
    freq = straight.chatter_freq.copy()
    assert straight.kind is not None
    assert straight.harmonics is not None
    kind = straight.kind.copy()
    stuck = np.zeros(grid.size, dtype=bool)
    for i in np.flatnonzero(np.isfinite(depth)):
        h = int(straight.harmonics[i])
        b = float(depth[i])
        for _ in range(_HELIX_MAX):
            at = multi_frequency_boundary(
                table_for(h), cutting, grid[i : i + 1], chatter_range, h, depth_at=b
            )
            new = float(at.depth_limit[0])
            done = not np.isfinite(new) or abs(new - b) <= _HELIX_RTOL * b
            b = new
            if done:
                break
        else:
            stuck[i] = True
        assert at.kind is not None
        depth[i], freq[i], kind[i] = b, at.chatter_freq[0], at.kind[0]
    return Boundary(
        grid, depth, freq, straight.lobe, kind=kind, harmonics=straight.harmonics
    ), stuck


def raised_harmonics(harmonics: int, cap: int = MAX_HARMONICS) -> int:
    """The harmonics H is checked against: ``ceil(1.5 H)``, at most ``cap``."""
    return min(int(np.ceil(1.5 * harmonics)), cap)


def _relative_difference(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``|a/b − 1|`` per speed; 0 where neither has a limit, inf where only one has."""
    both = np.isfinite(a) & np.isfinite(b)
    out = np.where(np.isfinite(a) == np.isfinite(b), 0.0, np.inf)
    out[both] = np.abs(a[both] / b[both] - 1)
    return out


def _lobes(b: Boundary, teeth: int) -> NDArray[np.int_]:
    """A lobe number per speed of ``b`` (n_speed,): runs of speeds without a change of kind,
    of having a limit, or a jump of the chatter frequency."""
    depth, freq, speed = b.depth_limit, b.chatter_freq, b.spindle_speed
    kind = b.kind if b.kind is not None else np.full(depth.size, "")
    limit = np.isfinite(depth)
    with np.errstate(invalid="ignore"):
        jump = np.abs(np.diff(freq)) > _LOBE_JUMP * teeth * speed[1:]
    change = (kind[1:] != kind[:-1]) | (limit[1:] != limit[:-1]) | jump
    return np.concatenate(([0], np.cumsum(change)))


def _check_speeds(b: Boundary, lobe: NDArray[np.int_]) -> NDArray[np.int_]:
    """Grid indices at which the harmonics of boundary ``b`` are checked: both ends, about
    :data:`_EVEN_CHECKS` evenly spaced, the figures the summary reads (the lowest limit and
    the best pocket), and per lobe (``lobe``, from :func:`_lobes`) the speed of its highest
    ``ωc/Ω``. The harmonics must reach the mirror ``−ωc``, ``H ≳ 2ωc/ωT`` (docs/theory.md
    §6), so that is where a lobe's limit is furthest off: on the 1-DOF benchmark at
    a_e/D = 0.05, its low-speed end next to the cusp."""
    depth, n = b.depth_limit, b.depth_limit.size
    limit = np.isfinite(depth)
    keep = np.zeros(n, dtype=bool)
    keep[np.unique(np.linspace(0, n - 1, _EVEN_CHECKS + 2).round().astype(int))] = True
    if limit.any():
        keep[np.argmin(np.where(limit, depth, np.inf))] = True
    pocket = b.pocket()
    if pocket is not None:
        keep[pocket] = True
    ratio = np.where(limit, b.chatter_freq / b.spindle_speed, -np.inf)
    order = np.lexsort((-ratio, lobe))  # by lobe, then ωc/Ω falling: the first of each lobe
    first = order[np.concatenate(([True], lobe[order][1:] != lobe[order][:-1]))]
    keep[first[limit[first]]] = True
    return np.flatnonzero(keep)


def _failing_part(
    members: NDArray[np.int_],
    depth: NDArray[np.float64],
    ratio: NDArray[np.float64],
    picks: NDArray[np.int_],
    bad: NDArray[np.bool_],
    allowed: float,
    at_next: Callable[[NDArray[np.int_]], Boundary],
    checked: NDArray[np.bool_],
    found: dict[int, tuple[float, float, str]],
) -> NDArray[np.int_]:
    """The speeds of one lobe (``members``, grid indices) whose harmonics must be raised,
    given the checks ``picks`` (``bad``: failed) in it. Along a lobe the harmonics' reach
    ``2ωc/ωT`` falls with ``ωc/Ω`` (``ratio``, per grid speed), and with it the error: the
    speeds of higher ratio than the last failed check fail too, and the first that passes is
    found by bisection in that order (``at_next`` solves speeds with the raised harmonics;
    each probe is marked in ``checked``, a failed one's limit, frequency and kind go in
    ``found``). A lobe without a limit at H is raised whole."""
    if not np.isfinite(depth[members]).all():
        return members
    order = members[np.argsort(-ratio[members], kind="stable")]
    pos = np.empty(depth.size, dtype=int)
    pos[order] = np.arange(order.size)
    inside = np.isin(picks, members)
    lo = int(pos[picks[inside & bad]].max())  # fails
    above = pos[picks[inside & ~bad]]
    hi = int(min(above[above > lo], default=order.size))  # passes (or past the end)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        i = order[mid : mid + 1]
        probe = at_next(i)
        assert probe.kind is not None
        checked[i] = True
        if _relative_difference(depth[i], probe.depth_limit)[0] > allowed:
            found[int(i[0])] = (
                float(probe.depth_limit[0]), float(probe.chatter_freq[0]), str(probe.kind[0])
            )  # fmt: skip
            lo = mid
        else:
            hi = mid
    return order[:hi]


def converged_boundary(
    table_for: Callable[[int], FrfTable],
    cutting: Cutting,
    spindle_speed: NDArray[np.float64],
    chatter_range: tuple[float, float],
    harmonics: int,
    tolerance: float | None = HARMONICS_TOLERANCE,
    cap: int = MAX_HARMONICS,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[Boundary, HarmonicsCheck]:
    """:func:`multi_frequency_boundary` with the harmonics raised where they have not
    converged. ``harmonics`` H at every speed first; then at the check speeds
    (:func:`_check_speeds`) H against H' = :func:`raised_harmonics` (≈ 1.5 H). Where the
    depth limits differ by more than ``tolerance`` [-], the speeds of that check's lobe
    (:func:`_lobes`) that fail too (:func:`_failing_part`) are solved again with H', and the
    failed checks are repeated with H' against its own 1.5×, until every check passes or H'
    is ``cap``. The error of H is about the
    difference over 1 − ρ, ρ the ratio of successive errors (0.04–0.3 measured on the 1-DOF
    benchmark at a_e/D = 0.05, so up to 1.3× the difference).
    ``table_for(H)`` gives the FRF table for H harmonics (its reach grows with H);
    ``progress(done, total)`` follows the first pass; ``tolerance`` None keeps H everywhere.
    Returns the boundary (each speed's limit with the H used there, ``harmonics``) and the
    check's record."""
    grid = np.asarray(spindle_speed, dtype=float)
    b = multi_frequency_boundary(
        table_for(harmonics), cutting, grid, chatter_range, harmonics, progress=progress
    )
    depth, freq = b.depth_limit.copy(), b.chatter_freq.copy()
    assert b.kind is not None
    kind = b.kind.copy()
    used = np.full(grid.size, harmonics, dtype=int)
    checked = np.zeros(grid.size, dtype=bool)
    unconverged = np.zeros(grid.size, dtype=bool)
    worst = 0.0
    todo = np.ones(grid.size, dtype=bool)  # speeds whose harmonics are still unconfirmed
    if tolerance is None:
        picks, allowed = np.empty(0, dtype=int), np.inf
    else:
        picks, allowed = _check_speeds(b, _lobes(b, cutting.teeth)), tolerance
    h = harmonics
    while picks.size and h < cap:
        h_next = raised_harmonics(h, cap)
        table = table_for(h_next)

        def at_next(idx: NDArray[np.int_], table: FrfTable = table, h: int = h_next) -> Boundary:
            return multi_frequency_boundary(table, cutting, grid[idx], chatter_range, h)

        lobe = _lobes(Boundary(grid, depth, freq, b.lobe, kind=kind), cutting.teeth)
        more = at_next(picks)
        assert more.kind is not None
        diff = _relative_difference(depth[picks], more.depth_limit)
        checked[picks] = True
        bad = diff > allowed
        # The raised limits found so far, put in place at the end of this pass.
        found: dict[int, tuple[float, float, str]] = {
            int(i): (float(more.depth_limit[j]), float(more.chatter_freq[j]), str(more.kind[j]))
            for j, i in enumerate(picks)
            if bad[j]
        }
        region = np.zeros(grid.size, dtype=bool)
        for one in np.unique(lobe[picks[bad]]):
            members = np.flatnonzero((lobe == one) & todo)
            region[_failing_part(members, depth, freq / grid, picks, bad, allowed, at_next,
                                 checked, found)] = True  # fmt: skip
        for i, (d, f, k) in found.items():
            if region[i]:
                depth[i], freq[i], kind[i] = d, f, k
        rest = region & ~np.isin(np.arange(grid.size), list(found))
        if rest.any():
            redo = at_next(np.flatnonzero(rest))
            assert redo.kind is not None
            depth[rest], freq[rest], kind[rest] = redo.depth_limit, redo.chatter_freq, redo.kind
        used[region] = h_next
        fail = picks[bad]
        if h_next == cap and bad.any():
            unconverged = region
            worst = float(np.max(diff[bad]))
        todo, picks, h = region, fail, h_next
    result = Boundary(grid, depth, freq, b.lobe, kind=kind, harmonics=used)
    return result, HarmonicsCheck(harmonics, tolerance, cap, checked, unconverged, worst)


def _first(
    table_at: Callable[[NDArray[np.float64], int], list[FrfTable]],
    node: NDArray[np.float64],
    harmonics: int,
) -> FrfTable:
    """The FRF table at the one rotor speed ``node`` (1,) [rad/s] for ``harmonics``."""
    return table_at(node, harmonics)[0]


def speed_consistent_multi_frequency(
    table_at: Callable[[NDArray[np.float64], int], list[FrfTable]],
    nodes: NDArray[np.float64],
    cutting: Cutting,
    spindle_speed: NDArray[np.float64],
    chatter_range: tuple[float, float],
    harmonics: int,
    progress: Callable[[int, int], None] | None = None,
    refine: float | None = None,
    tolerance: float | None = HARMONICS_TOLERANCE,
    cap: int = MAX_HARMONICS,
) -> tuple[Boundary, HarmonicsCheck]:
    """Boundary where the rotor speed equals the spindle speed, as the zero-order
    :func:`lobes.stability.consistent.speed_consistent_boundary` does it: at rotor-speed
    nodes (shape (n_node,), increasing, spanning ``spindle_speed`` [rad/s]; every one, or
    with ``refine`` [-] a subset refined where the ends of an interval disagree) the
    fixed-speed boundary (:func:`converged_boundary`, from ``harmonics``) on the grid speeds
    next to it, ``1/b`` interpolated linearly in rotor speed between nodes; chatter
    frequency and kind from the nearer node, the harmonics the most any node used there.
    ``table_at(Ω, H)`` gives the FRF tables at rotor speeds ``Ω`` (n,) [rad/s] for H
    harmonics."""
    from lobes.stability.consistent import NodeBoundary, refined_boundary

    grid = np.asarray(spindle_speed, dtype=float)
    used = np.zeros(grid.size, dtype=int)
    checked = np.zeros(grid.size, dtype=bool)
    unconverged = np.zeros(grid.size, dtype=bool)
    worst = [0.0]

    def solve(js: NDArray[np.int_], spans: list[slice]) -> list[NodeBoundary]:
        out = []
        for j, span in zip(js, spans, strict=True):
            b, check = converged_boundary(
                functools.partial(_first, table_at, nodes[j : j + 1]),
                cutting, grid[span], chatter_range, harmonics, tolerance, cap,
            )  # fmt: skip
            assert b.kind is not None
            assert b.harmonics is not None
            used[span] = np.maximum(used[span], b.harmonics)
            checked[span] |= check.checked
            unconverged[span] |= check.unconverged
            worst[0] = max(worst[0], check.worst)
            out.append(NodeBoundary.of(span, b.depth_limit, b.chatter_freq, b.kind))
        return out

    # One node at a time: each costs seconds, and the progress bar should say so.
    depth, freq, kind = refined_boundary(solve, nodes, grid, refine, progress, batch=1)
    kind = np.where(np.isfinite(depth), kind, "")
    lobe = np.full(grid.size, -1, dtype=int)
    boundary = Boundary(grid, depth, freq, lobe, kind=kind.astype("<U4"), harmonics=used)
    return boundary, HarmonicsCheck(harmonics, tolerance, cap, checked, unconverged, worst[0])
