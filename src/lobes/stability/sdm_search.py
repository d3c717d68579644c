"""The critical-depth search of the SDM at one spindle speed (docs/theory.md §6).

On a fixed fine geometric grid of depths (:class:`Search`): a bracket from a guess (the ZOA
limit, the neighbouring speed's depth) or the scan from the bottom, the island check below
the bracket, and the crossing in its cell solved on the n×n characteristic function
(:func:`char_root`); :func:`search_critical_depth` combines the fine and coarse maps by Richardson
extrapolation. The one-period map itself is in :mod:`lobes.stability.sdm_map`, the sweep
over speeds in :mod:`lobes.stability.sdm`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from lobes.stability.sdm_map import (  # the one-period map
    DENSE_MAX_DIM,
    FORMED_MIN_BATCH,
    Period,
    Schedule,
    certified_stable,
    characteristic_function,
    period_maps,
    radii,
    radii_dense,
    radii_formed,
)
from lobes.structures import StateSpace

if TYPE_CHECKING:
    from lobes.stability.sdm import Discretization

__all__ = [
    "Search",
    "bifurcation_kind",
    "char_root",
    "combined_search",
    "search_critical_depth",
]  # internal to lobes.stability

# A multiplier this close to the negative real axis (relative imaginary part) is a flip.
# LAPACK returns real eigenvalues of a real matrix with an exactly zero imaginary part; the
# tolerance only absorbs a pair that is about to split off the axis.
_FLIP_TOL = 1e-7

# Fine depth cells per scan ratio: the searches end in a cell of ratio (1/scan_low)^(1/
# (scan−1)/_SUBDIV) (1.039 for the defaults), refined on the characteristic function.
_SUBDIV = 8
# Dense route: fine-grid neighbours evaluated with each single request (same call).
_SPECULATE = 2
# Newton iterations for a Hopf root of the characteristic function (quadratic: 3–5 used).
_NEWTON_MAX = 12


def bifurcation_kind(mu: complex) -> str:
    return "flip" if mu.real < 0 and abs(mu.imag) <= _FLIP_TOL * abs(mu) else "hopf"


Char = Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.complex128]]


def char_root(
    char: Char,
    lo: float,
    hi: float,
    at_hi: tuple[float, complex],
    at_lo: tuple[float, complex] | None,
    rtol: float,
    depth_secant: bool = False,
) -> tuple[float, complex] | None:
    """Root of the characteristic function ``char(depth, θ)`` (:func:`characteristic_function`
    of a map) in the depth cell [lo, hi] [m] for the critical multiplier found at ``hi``;
    None if it is not found there (the caller falls back).

    ``depth_secant``: for maps rebuilt at every depth (a helix), the Hopf Newton's depth
    derivative comes from the previous iterate (a secant, corrected by the θ derivative)
    after the first step, so that each iteration asks for one new depth, not two; the θ
    derivative stays a difference at the same depth. Same root, to the same 1e-10."""
    rho_hi, mu_hi = at_hi
    if not np.isfinite(rho_hi) or lo <= 0 or at_lo is None:
        return None
    if bifurcation_kind(mu_hi) == "flip":
        pi = np.array([np.pi])

        def f(a: float) -> float:
            return float(char(np.array([a]), pi)[0].real)

        f_lo, f_hi = f(lo), f(hi)
        if not np.isfinite(f_lo * f_hi) or f_lo * f_hi > 0:
            return None
        root = float(brentq(f, lo, hi, xtol=1e-12 * hi, rtol=min(rtol, 1e-10)))
        return root, complex(-1.0, 0.0)
    rho_lo = at_lo[0]
    a = lo + (hi - lo) * (0.0 - np.log(rho_lo)) / (np.log(rho_hi) - np.log(rho_lo))
    th = abs(float(np.angle(mu_hi)))
    th0 = th
    prev: tuple[float, float, complex, complex] | None = None
    for _ in range(2 * _NEWTON_MAX if depth_secant else _NEWTON_MAX):
        da, dt = 1e-7 * a, 1e-7
        if prev is None or a == prev[0]:
            f0, fa, ft = char(np.array([a, a + da, a]), np.array([th, th, th + dt]))
            dfa = fa - f0
            col_a = (dfa.real / da, dfa.imag / da)
        else:
            f0, ft = char(np.array([a, a]), np.array([th, th + dt]))
            a_p, th_p, f_p, dft_p = prev
            dfa = f0 - f_p - 0.5 * (dft_p + (ft - f0) / dt) * (th - th_p)
            col_a = (dfa.real / (a - a_p), dfa.imag / (a - a_p))
        if depth_secant:
            prev = (a, th, complex(f0), complex((ft - f0) / dt))
        jac = np.array([[col_a[0], (ft - f0).real / dt],
                        [col_a[1], (ft - f0).imag / dt]])  # fmt: skip
        try:
            step = np.linalg.solve(jac, -np.array([f0.real, f0.imag]))
        except np.linalg.LinAlgError:
            return None
        a, th = a + float(step[0]), th + float(step[1])
        if not (np.isfinite(a) and np.isfinite(th)) or a <= 0:
            return None
        if abs(step[0]) <= 1e-10 * a and abs(step[1]) <= 1e-10:
            break
    else:
        return None
    # The same multiplier (near its phase at hi), crossing inside the cell.
    if not (lo * (1 - 1e-9) <= a <= hi * (1 + 1e-9)) or abs(th - th0) > 0.2 or th < 0:
        return None
    return a, complex(np.exp(1j * th))


class Search:
    """Critical-depth search on one map, on a fixed fine geometric grid of depths.

    ``fine[k] = depth_max·q^(k − K)``, with the scan grid's ratio an integer power of q
    (``_SUBDIV``), so every scan depth is a fine depth. Any search (from the bottom of the
    scan, from a ZOA or neighbouring-speed guess) ends in the fine cell ``[fine[k],
    fine[k+1]]`` with ρ < 1 ≤ ρ at its ends and runs ``brentq`` there: the root depends on
    the cell only, not on the guess, so serial and parallel sweeps agree bit for bit and a
    guessed start gives the scan's depth. Evaluations are cached by index.
    """

    def __init__(self, per: Period, depth_max: float, method: Discretization, rtol: float) -> None:
        self.per = per
        dim = per.c.shape[1] + per.c.shape[0] * per.schedule.cut.size
        self._grid(depth_max, method, rtol, dim)

    def _grid(self, depth_max: float, method: Discretization, rtol: float, dim: int) -> None:
        self.rtol, self.route = rtol, method.route
        self.sub = _SUBDIV
        size = self.sub * (method.scan - 1) + 1
        self.fine = depth_max * np.geomspace(method.scan_low, 1.0, size)
        self.cache: dict[int, tuple[float, complex]] = {}
        self.dense = method.route == "dense" or (method.route == "auto" and dim <= DENSE_MAX_DIM)
        self.extra: dict[float, tuple[float, complex]] = {}

    def _radii(
        self, depth: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
        """Spectral radius and critical multiplier at each depth [m]."""
        return radii(self.per, depth, self.route)

    def _root(self, lo: float, hi: float, k: int) -> tuple[float, complex] | None:
        """The crossing in [lo, hi] without eigenvalues, or None (then brentq on ρ − 1)."""
        char = functools.partial(characteristic_function, self.per)
        return char_root(char, lo, hi, self.cache[k + 1], self.cache.get(k), self.rtol)

    def rho(self, index: ArrayLike) -> NDArray[np.float64]:
        k = np.atleast_1d(np.asarray(index, dtype=int))
        todo = np.array([i for i in dict.fromkeys(k.tolist()) if i not in self.cache], dtype=int)
        if todo.size == 1 and self.dense:
            # A formed map costs mostly the per-call work: its neighbours come almost free,
            # and the bracket and cell searches ask for them next.
            near = todo[0] + np.arange(-_SPECULATE, _SPECULATE + 1)
            near = near[(near >= 0) & (near < self.fine.size)]
            todo = np.array([i for i in near.tolist() if i not in self.cache], dtype=int)
        if todo.size:
            r, mu = self._radii(self.fine[todo])
            self.cache.update(
                zip(todo.tolist(), zip(r.tolist(), mu.tolist(), strict=True), strict=True)
            )
        return np.array([self.cache[i][0] for i in k.tolist()])

    def _at(self, depth: float) -> tuple[float, complex]:
        if depth not in self.extra:
            r, mu = self._radii(np.array([depth]))
            self.extra[depth] = (float(r[0]), complex(mu[0]))
        return self.extra[depth]

    def index_of(self, depth: float) -> int:
        top = self.fine.size - 1
        k = top + np.log(depth / self.fine[-1]) / np.log(self.fine[1] / self.fine[0])
        return int(np.clip(np.round(k), 0, top))

    def refine(self, k: int) -> tuple[float, complex]:
        """The crossing in the cell ``[fine[k], fine[k+1]]`` (k = −1: ``[0, fine[0]]``).

        First on the n×n characteristic function (:func:`characteristic_function`, no eigenvalue
        solve): a flip root by ``brentq``, a Hopf root by Newton in (depth, θ), from the
        critical multiplier at the top of the cell; accepted only inside the cell and near
        that multiplier. Otherwise ``brentq`` on ρ − 1.
        """
        lo = float(self.fine[k]) if k >= 0 else 0.0
        hi = float(self.fine[k + 1])
        found = self._root(lo, hi, k)
        if found is not None:
            return found

        def excess(a: float) -> float:
            if a == hi:
                return float(self.rho(k + 1)[0]) - 1.0
            if k >= 0 and a == lo:
                return float(self.rho(k)[0]) - 1.0
            return self._at(a)[0] - 1.0

        root = float(brentq(excess, lo, hi, xtol=1e-9 * hi, rtol=self.rtol))
        # The multiplier just beyond the root is the one that has crossed the unit circle.
        probe = min(root * (1 + self.rtol), hi)
        mu = self.cache[k + 1][1] if probe == hi else self._at(probe)[1]
        return root, complex(mu)

    def _narrow(self, lo: int, hi: int) -> int:
        """From ρ(lo) < 1 ≤ ρ(hi) to adjacent indices (secant on log ρ, kept inside)."""
        while hi - lo > 1:
            r_lo, r_hi = np.log(self.rho([lo, hi]))
            t = -r_lo / (r_hi - r_lo) if r_hi > r_lo else 0.5
            k = int(np.clip(round(lo + t * (hi - lo)), lo + 1, hi - 1))
            if self.rho(k)[0] >= 1.0:
                hi = k
            else:
                lo = k
        return lo

    def bracket(self, guess: float, limit: int | None = None) -> int | None:
        """Lower index of a cell with a crossing, searched from ``guess`` [m]; None if none
        within ``limit`` indices of it (or, without a limit, in the whole fine grid above
        ``fine[0]``)."""
        top = self.fine.size - 1
        k0 = self.index_of(guess)
        lo_bound = 0 if limit is None else max(0, k0 - limit)
        hi_bound = top if limit is None else min(top, k0 + limit)
        up = self.rho(k0)[0] < 1.0
        prev, step = k0, 1
        while True:
            k = int(np.clip(prev + (step if up else -step), lo_bound, hi_bound))
            if k == prev:
                return None
            below = self.rho(k)[0] < 1.0
            if below != up:  # the crossing lies between prev and k
                lo, hi = (prev, k) if up else (k, prev)
                return self._narrow(lo, hi)
            r_prev, r_k = np.log(self.rho([prev, k]))
            slope = (r_k - r_prev) / (k - prev)
            jump = -r_k / slope if slope != 0 else np.inf
            if np.isfinite(jump) and (jump > 0) == up:
                step = int(np.clip(np.ceil(abs(jump) * 1.25), 1, 4 * step))
            else:
                step *= 2
            prev = k

    def scan(self, below: int | None = None) -> int | None:
        """The scan grid (every ``sub``-th fine depth) from the bottom, below fine index
        ``below`` if given: the lower index of the cell of the first crossing, −1 if ρ ≥ 1
        already at the lowest scan depth, None if ρ < 1 at every scanned depth."""
        idx = np.arange(0, self.fine.size, self.sub)
        if below is not None:
            idx = idx[idx < below]
        if idx.size == 0:
            return None
        unstable = np.flatnonzero(self.rho(idx) >= 1.0)
        if unstable.size == 0:
            return None
        j = int(unstable[0])
        return -1 if j == 0 else self._narrow(int(idx[j - 1]), int(idx[j]))

    def stable_below(self, below: int) -> bool:
        """Whether ρ < 1 at every scan depth below fine index ``below``, decided without
        touching the cache: a norm bound certifies the lowest depths
        (:func:`certified_stable`), the rest are evaluated in one batch (formed maps with
        ARPACK on the Arnoldi route, equal to its multipliers to ARPACK's tolerance). False means
        "possibly not": the caller then runs :meth:`scan` as before, so a boundary does not
        depend on this shortcut."""
        idx = np.arange(0, self.fine.size, self.sub)
        return self._stable(self.fine[idx[idx < below]])

    def _stable(self, depth: NDArray[np.float64]) -> bool:
        """Whether ρ < 1 at every depth [m] (see :meth:`stable_below`)."""
        depth = depth[~certified_stable(self.per, depth)]
        if depth.size == 0:
            return True
        if self.dense:
            rho = radii_dense(self.per, depth)[0]
        elif depth.size >= FORMED_MIN_BATCH:
            rho = radii_formed(self.per, depth)[0]
        else:
            rho = radii(self.per, depth, self.route)[0]
        return bool(np.all(rho < 1.0))

    def first_crossing(
        self, guess: float | None, islands: bool, check: Search | None = None
    ) -> tuple[float, complex]:
        """Lowest crossing of ρ = 1 (ρ < 1 at 0), or (inf, nan) if ρ < 1 on the scan grid.

        Without ``guess``: the scan grid from the bottom, as before. With a guess [m] (ZOA
        limit, the neighbouring speed's depth): a bracket searched from the guess; then, if
        ``islands``, every scan depth below that bracket is evaluated too, and the lowest
        unstable one wins, so no crossing that the scan finds is skipped.
        """
        if guess is None or not np.isfinite(guess) or guess <= 0:
            k = self.scan()
        else:
            k = self.bracket(guess)
            if k is None:
                k = self.scan()
            elif islands and not (check or self).stable_below(k + 1):
                probe = check or self
                lower = probe.scan(below=k + 1)
                if lower is not None and lower < k:
                    # An island below: on this map, from the check map's cell.
                    k = lower if probe is self else self.bracket(float(self.fine[lower + 1]))
                    if k is None:
                        k = self.scan()
        if k is None:
            return np.inf, complex(np.nan, np.nan)
        return self.refine(k)


def search_critical_depth(
    ss: StateSpace,
    schedules: tuple[Schedule, Schedule | None, Schedule | None],
    spindle_speed: float,
    depth_max: float,
    method: Discretization,
    rtol: float,
    guess: float | None,
) -> tuple[float, complex, float, str]:
    """Critical depth [m] at one speed, its multiplier, the tooth period [s] and a note.

    With Richardson extrapolation the bracket and a first root use the coarse map (half the
    steps, cheap), the fine map is solved in a narrow bracket around it, and the two roots
    are combined as ``a_f + (a_f − a_c)/(r² − 1)`` (second-order error, step ratio ``r``).
    So the first crossing is the coarse map's: a crossing that only the fine map has below
    the bracket (a near-tangency of ρ = 1) would be missed. ``note`` is '' or 'lobes'
    (the two maps found different lobes: no extrapolation, the fine map's depth).
    """
    fine_sch, coarse_sch, island_sch = schedules

    def search(schedule: Schedule) -> Search:
        return Search(period_maps(ss, schedule, spindle_speed), depth_max, method, rtol)

    fine = search(fine_sch)
    check = None if island_sch is None else search(island_sch)
    coarse = None if coarse_sch is None else search(coarse_sch)
    ratio = 0.0 if coarse_sch is None else float(fine_sch.cut.sum() / coarse_sch.cut.sum())
    return combined_search(
        fine, coarse, check, lambda _: ratio, fine.per.period, depth_max, method, guess
    )


def combined_search(
    fine: Search,
    coarse: Search | None,
    check: Search | None,
    ratio: Callable[[float], float],
    period: float,
    depth_max: float,
    method: Discretization,
    guess: float | None,
) -> tuple[float, complex, float, str]:
    """:func:`search_critical_depth` on given searches: ``fine``, ``coarse`` (None: no
    Richardson), the island ``check``; ``ratio(depth)`` is the step ratio fine/coarse of the
    maps at a depth [m], ``period`` the map's period [s]."""
    if coarse is None:
        root, mu = fine.first_crossing(guess, method.islands, check)
        return root, mu, period, ""
    a_c, mu_c = coarse.first_crossing(guess, method.islands, check)
    if not np.isfinite(a_c):
        if fine.rho(fine.fine.size - 1)[0] < 1.0:
            return np.inf, complex(np.nan, np.nan), period, ""
        root, mu = fine.first_crossing(None, method.islands)
        return root, mu, period, "lobes"
    # The two maps differ by O(h²), so the fine root lies close to the coarse one: search
    # within a factor 2 of it (cheaper than a second full scan).
    k = fine.bracket(a_c, limit=int(np.ceil(np.log(2.0) / np.log(fine.fine[1] / fine.fine[0]))))
    if k is None:
        # Resolutions disagree (a lobe crossing or far too few steps): fine map alone.
        root, mu = fine.first_crossing(a_c, method.islands)
        return root, mu, period, "lobes"
    a_f, mu_f = fine.refine(k)
    if bifurcation_kind(mu_f) != bifurcation_kind(mu_c) or abs(mu_f - mu_c) > 0.1:
        # Different branches at the two resolutions (a lobe intersection): no extrapolation.
        return a_f, mu_f, period, "lobes"
    r = ratio(a_f)
    a = a_f + (a_f - a_c) / (r**2 - 1.0)
    return (a if a <= depth_max else np.inf), mu_f, period, ""
