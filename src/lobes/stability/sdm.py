"""Discretized one-period map of the milling delay equation: the accuracy reference.

The structure ``ẋ = A x + B f``, ``u = C x`` (any size: a modal model or an AMB closed loop)
cutting with depth ``a`` obeys the periodic delay equation (docs/theory.md §6)

    ẋ = A x + B f(t),   f(t) = a·K(t)·(u(t) − u(t − T)),   K(t) = ½·Kt·A(t),

with ``T = 2π/(N Ω)`` the tooth period and ``A(t)`` the cutter's time-varying directional
matrix. The scheme is a **full discretization** in the sense of Ding et al. (2010): the
constant part ``A`` is integrated exactly (``scipy.linalg.expm``) and the whole periodic term,
the cutting force ``f``, is interpolated linearly between the nodes of each step (its
one-sided values at both ends of the step). Two choices differ from the paper and are why
the scheme stays second order and fast:

- Step boundaries sit on tooth entry and exit, so ``K(t)`` is smooth inside every step and
  the jumps do not cap the order. ``steps`` counts the steps across the part of the tooth
  period in which some tooth cuts; the free flight (no tooth in cut, low immersion) is one
  exact step ``expm(A τ)``: it needs no nodes because no delayed term acts there.
- The depth enters only through ``a·K``, so ``expm`` is evaluated once per spindle speed
  (``Φ = e^{Ah}`` and the two force-ramp integrals, from one augmented exponential); the
  map for a given depth is then a product of small matrices, built for many depths at once.
  The force at the end of a step depends on the state there (the scheme is implicit); the
  coupling has rank 2, so it is solved with 2×2 systems, never with n×n ones.

The discrete state is ``[x at the period start (n), u at every node of the previous period
(r = rank C per node)]``: only the tool displacement is delayed, so an AMB loop with 8
states costs ``8 + 2M`` unknowns, not ``8·M``, and a tool flexible in one direction
``2 + M``. Expected convergence of the critical depth: second order in the step (local
error O(h³) of the linear force interpolation); ``tests/test_sdm.py`` measures it.

Stability: the spectral radius ``ρ`` of the one-period (monodromy) map is below 1. Small
maps (up to ``_DENSE_MAX_DIM`` unknowns) are formed and solved with dense ``eigvals``,
batched over depths; larger ones are never formed: the period is a product of sparse step
maps applied as a ``LinearOperator`` (one sparse triangular solve), and ARPACK's Arnoldi
iteration finds the few largest multipliers (benchmarks/README.md gives the measured
crossover). The critical depth per speed is searched on a fixed geometric grid of depth
cells, starting from the ZOA limit at the first speed and from the neighbouring speed's
depth after it; every scan depth below the bracket is checked too (an unstable island below
the start), so the depth found is never above the first unstable scan depth: the guarantee
of the plain scan from the bottom, which misses an island narrower than one scan ratio. The
crossing in its cell is then solved on the n×n characteristic function
``det(μI − Ψ(a(1 − 1/μ)))`` (for an eigenvector the history is the present divided by μ):
``brentq`` at μ = −1 for a flip, Newton in (depth, arg μ) for a Hopf crossing, with
``brentq`` on ρ − 1 as the fallback.
A real negative critical multiplier is a flip (period-doubling) lobe, a complex one a Hopf
lobe.

Chatter frequency: the multiplier ``μ = e^{iωc T}`` fixes ``ωc`` only modulo the tooth-passing
frequency ``ωT = 2π/T`` and in sign (``μ`` and ``μ̄`` are both multipliers), so the reported
``chatter_freq`` is the principal (aliased) value ``|arg μ|/T`` in ``[0, ωT/2]``: ``ωT/2`` for a
flip. The physical frequency is one of ``±ωc + k·ωT``; :func:`unfold_chatter_freq` picks the
member nearest a given frequency (e.g. the dominant structural mode).

References: T. Insperger, G. Stépán, Updated semi-discretization method for periodic
delay-differential equations with discrete delay, IJNME 61 (2004) 117–141; Y. Ding, L. Zhu,
X. Zhang, H. Ding, A full-discretization method for prediction of milling stability, IJMTM 50
(2010) 502–509.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from lobes._threads import single_blas_thread
from lobes.cutting import Cutting
from lobes.errors import UnstableStructureError
from lobes.stability.sdm_map import (  # the one-period map
    _DENSE_MAX_DIM,
    _FORMED_MIN_BATCH,
    _certified_stable,
    _characteristic,
    _monodromy,
    _Period,
    _period,
    _radii,
    _radii_dense,
    _radii_formed,
    _Schedule,
    _schedule,
)
from lobes.structures import StateSpace
from lobes.units import RPM

__all__ = [
    "Discretization",
    "SdmBoundary",
    "critical_depth",
    "fallback_warning",
    "monodromy",
    "sdm_boundary",
    "spectral_radius",
    "unfold_chatter_freq",
    "zoa_estimate",
]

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


@dataclass(frozen=True)
class Discretization:
    """Discretized one-period map (full discretization, see the module docstring).

    steps : int        steps across the cutting part of each tooth period (≥ 2)
    richardson : bool  critical depths from the maps with ``steps`` and ``steps // 2``,
                       Richardson-extrapolated (error O(h⁴) instead of O(h²) for about
                       1.3× the cost); multipliers and ``spectral_radius`` use ``steps``
    scan : int         depths scanned, geometrically from ``depth_max·scan_low`` to
                       ``depth_max``, to bracket the first crossing of ``ρ = 1`` (≥ 2)
    scan_low : float   lowest scanned depth as a fraction of ``depth_max``, in (0, 1)
    start : str        'zoa': the bracket starts at the ZOA limit of the speed (the first
                       speed) or at the neighbouring speed's depth; 'scan': the scan from
                       the bottom at every speed (the search before the guessed start)
    islands : bool     with a guessed start, also evaluate every scan depth below the
                       bracket, so that the guess never skips a crossing that the scan
                       finds (an unstable island below the guess)
    island_steps : int steps of the map on which the island check runs; 0: the map that
                       brackets (with Richardson the ``steps // 2`` one, as the scan did)
    route : str        'auto' | 'dense' | 'arnoldi': how multipliers are found (dense
                       ``eigvals`` of the formed map, or Arnoldi on the step maps)

    A crossing pair closer together than one scan ratio ``(1/scan_low)^(1/(scan−1))``
    (a narrow unstable island in depth) can be missed; raise ``scan`` to resolve it.
    """

    steps: int = 40
    richardson: bool = True
    scan: int = 24
    scan_low: float = 1e-3
    start: str = "zoa"
    islands: bool = True
    island_steps: int = 0
    route: str = "auto"

    def __post_init__(self) -> None:
        if int(self.steps) != self.steps or self.steps < 2:
            raise ValueError(f"steps must be an integer ≥ 2, got {self.steps}")
        if self.richardson and self.steps < 4:
            raise ValueError(f"Richardson extrapolation needs steps ≥ 4, got {self.steps}")
        if int(self.scan) != self.scan or self.scan < 2:
            raise ValueError(f"scan must be an integer ≥ 2, got {self.scan}")
        if not 0.0 < self.scan_low < 1.0:
            raise ValueError(f"scan_low must lie in (0, 1), got {self.scan_low}")
        if int(self.island_steps) != self.island_steps or not (
            self.island_steps == 0 or self.island_steps >= 2
        ):
            raise ValueError(f"island_steps must be 0 or an integer ≥ 2, got {self.island_steps}")
        if self.start not in ("zoa", "scan"):
            raise ValueError(f"start must be zoa or scan, got {self.start!r}")
        if self.route not in ("auto", "dense", "arnoldi"):
            raise ValueError(f"route must be auto, dense or arnoldi, got {self.route!r}")


@dataclass(frozen=True)
class SdmBoundary:
    """Stability boundary from the discretized one-period map.

    spindle_speed : ndarray, shape (n,)           [rad/s]
    depth_limit   : ndarray, shape (n,)           [m], inf where stable up to depth_max
    kind          : ndarray of str, shape (n,)    'hopf' | 'flip' | '' (no limit found)
    chatter_freq  : ndarray, shape (n,)           [rad/s], principal |arg μ|/T in
                                                  [0, ωT/2]; nan where no limit
    multiplier    : ndarray complex, shape (n,)   critical multiplier μ at the limit
                                                  (|μ| ≈ 1); nan where no limit
    depth_max     : float                         [m], the searched range
    extrapolated  : ndarray of bool, shape (n,)   Richardson applied at that speed (False
                                                  where it is off, no limit was found, or
                                                  the two step counts found different lobes)
    warnings      : tuple of str                  speeds whose depth may miss the accuracy
                                                  that ``steps`` promises, named in rpm
    """

    spindle_speed: NDArray[np.float64]
    depth_limit: NDArray[np.float64]
    kind: NDArray[np.str_]
    chatter_freq: NDArray[np.float64]
    multiplier: NDArray[np.complex128]
    depth_max: float
    extrapolated: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, dtype=bool))
    warnings: tuple[str, ...] = ()


def _check(spindle_speed: float, depth: float) -> None:
    if not np.isfinite(spindle_speed) or spindle_speed <= 0:
        raise ValueError(f"spindle_speed must be positive [rad/s], got {spindle_speed}")
    if not np.isfinite(depth) or depth < 0:
        raise ValueError(f"depth must be ≥ 0 [m], got {depth}")


def monodromy(
    ss: StateSpace,
    cutting: Cutting,
    spindle_speed: float,
    depth: float,
    method: Discretization | None = None,
) -> NDArray[np.float64]:
    """One-period map at ``spindle_speed`` [rad/s] and ``depth`` [m], shape (n+rM, n+rM).

    ``M`` is the number of nodes in a tooth period (``method.steps``, plus one per
    free-flight segment), ``r`` the rank of ``C`` (1 for a tool flexible in one direction).
    """
    method = method or Discretization()
    _check(spindle_speed, depth)
    per = _period(ss, _schedule(cutting, method.steps), spindle_speed)
    return np.asarray(_monodromy(per, np.array([float(depth)]))[0], dtype=float)


@single_blas_thread
def spectral_radius(
    ss: StateSpace,
    cutting: Cutting,
    spindle_speed: float,
    depth: float,
    method: Discretization | None = None,
    route: str = "auto",
) -> tuple[float, complex]:
    """Spectral radius ``ρ`` [-] of the one-period map and its critical multiplier ``μ``.

    spindle_speed [rad/s] > 0, depth [m] ≥ 0. Stable iff ``ρ < 1``. At zero depth
    ``ρ = exp(σ_max T)`` with ``σ_max`` the largest real part of the eigenvalues of ``A``.
    route : 'auto' | 'dense' | 'arnoldi' (see the module docstring).
    """
    method = method or Discretization()
    _check(spindle_speed, depth)
    if route not in ("auto", "dense", "arnoldi"):
        raise ValueError(f"route must be auto, dense or arnoldi, got {route!r}")
    per = _period(ss, _schedule(cutting, method.steps), spindle_speed)
    rho, mu = _radii(per, np.array([float(depth)]), route)
    return float(rho[0]), complex(mu[0])


def _kind(mu: complex) -> str:
    return "flip" if mu.real < 0 and abs(mu.imag) <= _FLIP_TOL * abs(mu) else "hopf"


def _char_root(
    per: _Period,
    lo: float,
    hi: float,
    at_hi: tuple[float, complex],
    at_lo: tuple[float, complex] | None,
    rtol: float,
) -> tuple[float, complex] | None:
    """Root of the characteristic function in the depth cell [lo, hi] [m] for the critical
    multiplier found at ``hi``; None if it is not found there (the caller falls back)."""
    rho_hi, mu_hi = at_hi
    if not np.isfinite(rho_hi) or lo <= 0 or at_lo is None:
        return None
    if _kind(mu_hi) == "flip":
        pi = np.array([np.pi])

        def f(a: float) -> float:
            return float(_characteristic(per, np.array([a]), pi)[0].real)

        f_lo, f_hi = f(lo), f(hi)
        if not np.isfinite(f_lo * f_hi) or f_lo * f_hi > 0:
            return None
        root = float(brentq(f, lo, hi, xtol=1e-12 * hi, rtol=min(rtol, 1e-10)))
        return root, complex(-1.0, 0.0)
    rho_lo = at_lo[0]
    a = lo + (hi - lo) * (0.0 - np.log(rho_lo)) / (np.log(rho_hi) - np.log(rho_lo))
    th = abs(float(np.angle(mu_hi)))
    th0 = th
    for _ in range(_NEWTON_MAX):
        da, dt = 1e-7 * a, 1e-7
        f0, fa, ft = _characteristic(per, np.array([a, a + da, a]), np.array([th, th, th + dt]))
        jac = np.array([[(fa - f0).real / da, (ft - f0).real / dt],
                        [(fa - f0).imag / da, (ft - f0).imag / dt]])  # fmt: skip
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


class _Search:
    """Critical-depth search on one map, on a fixed fine geometric grid of depths.

    ``fine[k] = depth_max·q^(k − K)``, with the scan grid's ratio an integer power of q
    (``_SUBDIV``), so every scan depth is a fine depth. Any search (from the bottom of the
    scan, from a ZOA or neighbouring-speed guess) ends in the fine cell ``[fine[k],
    fine[k+1]]`` with ρ < 1 ≤ ρ at its ends and runs ``brentq`` there: the root depends on
    the cell only, not on the guess, so serial and parallel sweeps agree bit for bit and a
    guessed start gives the scan's depth. Evaluations are cached by index.
    """

    def __init__(self, per: _Period, depth_max: float, method: Discretization, rtol: float) -> None:
        self.per, self.rtol, self.route = per, rtol, method.route
        self.sub = _SUBDIV
        size = self.sub * (method.scan - 1) + 1
        self.fine = depth_max * np.geomspace(method.scan_low, 1.0, size)
        self.cache: dict[int, tuple[float, complex]] = {}
        dim = per.c.shape[1] + per.c.shape[0] * per.schedule.cut.size
        self.dense = method.route == "dense" or (method.route == "auto" and dim <= _DENSE_MAX_DIM)
        self.extra: dict[float, tuple[float, complex]] = {}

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
            r, mu = _radii(self.per, self.fine[todo], self.route)
            self.cache.update(
                zip(todo.tolist(), zip(r.tolist(), mu.tolist(), strict=True), strict=True)
            )
        return np.array([self.cache[i][0] for i in k.tolist()])

    def _at(self, depth: float) -> tuple[float, complex]:
        if depth not in self.extra:
            r, mu = _radii(self.per, np.array([depth]), self.route)
            self.extra[depth] = (float(r[0]), complex(mu[0]))
        return self.extra[depth]

    def index_of(self, depth: float) -> int:
        top = self.fine.size - 1
        k = top + np.log(depth / self.fine[-1]) / np.log(self.fine[1] / self.fine[0])
        return int(np.clip(np.round(k), 0, top))

    def refine(self, k: int) -> tuple[float, complex]:
        """The crossing in the cell ``[fine[k], fine[k+1]]`` (k = −1: ``[0, fine[0]]``).

        First on the n×n characteristic function (:func:`_characteristic`, no eigenvalue
        solve): a flip root by ``brentq``, a Hopf root by Newton in (depth, θ), from the
        critical multiplier at the top of the cell; accepted only inside the cell and near
        that multiplier. Otherwise ``brentq`` on ρ − 1.
        """
        lo = float(self.fine[k]) if k >= 0 else 0.0
        hi = float(self.fine[k + 1])
        found = _char_root(self.per, lo, hi, self.cache[k + 1], self.cache.get(k), self.rtol)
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
        (:func:`_certified_stable`), the rest are evaluated in one batch (formed maps with
        ARPACK on the Arnoldi route, equal to its multipliers to ARPACK's tolerance). False means
        "possibly not": the caller then runs :meth:`scan` as before, so a boundary does not
        depend on this shortcut."""
        idx = np.arange(0, self.fine.size, self.sub)
        depth = self.fine[idx[idx < below]]
        depth = depth[~_certified_stable(self.per, depth)]
        if depth.size == 0:
            return True
        if self.dense:
            rho = _radii_dense(self.per, depth)[0]
        elif depth.size >= _FORMED_MIN_BATCH:
            rho = _radii_formed(self.per, depth)[0]
        else:
            rho = _radii(self.per, depth, self.route)[0]
        return bool(np.all(rho < 1.0))

    def first_crossing(
        self, guess: float | None, islands: bool, check: _Search | None = None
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


def _critical(
    ss: StateSpace,
    schedules: tuple[_Schedule, _Schedule | None, _Schedule | None],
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
    fine = _Search(_period(ss, fine_sch, spindle_speed), depth_max, method, rtol)
    period = fine.per.period
    if coarse_sch is None:
        check = (
            None
            if island_sch is None
            else _Search(_period(ss, island_sch, spindle_speed), depth_max, method, rtol)
        )
        root, mu = fine.first_crossing(guess, method.islands, check)
        return root, mu, period, ""
    coarse = _Search(_period(ss, coarse_sch, spindle_speed), depth_max, method, rtol)
    check = (
        None
        if island_sch is None
        else _Search(_period(ss, island_sch, spindle_speed), depth_max, method, rtol)
    )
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
    if _kind(mu_f) != _kind(mu_c) or abs(mu_f - mu_c) > 0.1:
        # Different branches at the two resolutions (a lobe intersection): no extrapolation.
        return a_f, mu_f, period, "lobes"
    r = fine_sch.cut.sum() / coarse_sch.cut.sum()
    a = a_f + (a_f - a_c) / (r**2 - 1.0)
    return (a if a <= depth_max else np.inf), mu_f, period, ""


def critical_depth(
    ss: StateSpace,
    cutting: Cutting,
    spindle_speed: float,
    depth_max: float,
    method: Discretization | None = None,
    rtol: float = 1e-4,
) -> tuple[float, complex]:
    """Lowest depth [m] in (0, depth_max] with ρ = 1 at one speed [rad/s], and its μ.

    Returns ``(inf, nan)`` when the cut is stable up to ``depth_max``; ``rtol`` is the
    relative tolerance of the root in depth.
    """
    b = sdm_boundary(ss, cutting, np.array([spindle_speed]), depth_max, method, rtol)
    return float(b.depth_limit[0]), complex(b.multiplier[0])


def zoa_estimate(
    ss: StateSpace, cutting: Cutting, spindle_speed: NDArray[np.float64]
) -> NDArray[np.float64]:
    """ZOA limit [m] of the state space at each spindle speed [rad/s] (inf: no lobe there).

    The bracket's starting point only: its chatter grid spans the structure's modes (1,500
    points from 0.2× the lowest to 2× the highest modal frequency), coarse for a boundary
    but within a few per cent of it, far closer than the SDM search needs.
    """
    from lobes.stability.zoa import lobe_boundary, zoa_lobes

    lam = np.linalg.eigvals(np.asarray(ss.a, float))
    wd = np.abs(lam.imag[lam.imag > 0])
    wn = np.abs(lam[lam.imag > 0]) if wd.size else np.abs(lam)
    w = np.linspace(0.2 * wn.min(), 2.0 * wn.max(), 1500)
    lobes = int(np.ceil(w[-1] / (cutting.teeth * spindle_speed.min()))) + 2
    return lobe_boundary(zoa_lobes(ss.frf(w), w, cutting, lobes), spindle_speed).depth_limit


def _checked_speeds(
    ss: StateSpace, spindle_speed: ArrayLike, depth_max: float, rtol: float
) -> NDArray[np.float64]:
    """The speeds [rad/s] as a 1-D array, after checking the arguments of
    :func:`sdm_boundary` (``ValueError``) and the structure's stability
    (``UnstableStructureError``)."""
    speeds = np.atleast_1d(np.asarray(spindle_speed, dtype=float))
    if speeds.ndim != 1 or speeds.size == 0:
        raise ValueError("spindle_speed must be a non-empty 1-D array [rad/s]")
    if not np.all(np.isfinite(speeds)) or np.any(speeds <= 0):
        raise ValueError("spindle_speed must be positive [rad/s]")
    if not np.isfinite(depth_max) or depth_max <= 0:
        raise ValueError(f"depth_max must be positive [m], got {depth_max}")
    if not 0 < rtol < 0.1:
        raise ValueError(f"rtol must lie in (0, 0.1), got {rtol}")
    eig_a = np.linalg.eigvals(np.asarray(ss.a, float))
    if eig_a.size and eig_a.real.max() >= 0:
        raise UnstableStructureError(
            f"unstable or marginal: an eigenvalue of A has real part {eig_a.real.max():.3g} 1/s"
        )
    return speeds


def _first_guesses(
    ss: StateSpace,
    cutting: Cutting,
    speeds: NDArray[np.float64],
    method: Discretization,
    zoa_depth: ArrayLike | None,
) -> NDArray[np.float64]:
    """The search's first guess [m] per speed, shape (n,): the ZOA limit (given, or from
    ``ss.frf``) with ``method.start == 'zoa'``, else nan (scan from the bottom)."""
    n = speeds.size
    if method.start != "zoa":
        return np.full(n, np.nan)
    if zoa_depth is None:
        return zoa_estimate(ss, cutting, speeds)
    return np.broadcast_to(np.asarray(zoa_depth, dtype=float), (n,))


@single_blas_thread
def sdm_boundary(
    ss: StateSpace,
    cutting: Cutting,
    spindle_speed: ArrayLike,
    depth_max: float,
    method: Discretization | None = None,
    rtol: float = 1e-4,
    zoa_depth: ArrayLike | None = None,
) -> SdmBoundary:
    """Stability boundary on a spindle-speed grid.

    ss : the structure (any StateSpace, stable)
    spindle_speed : shape (n,) [rad/s], each > 0
    depth_max : [m] > 0, upper end of the depth search
    rtol : relative tolerance of the critical depth from ``brentq`` (the discretization
           error is set by ``method.steps``, not by this)
    zoa_depth : shape (n,) [m], the ZOA limit at each speed, the search's first guess
                (``method.start == 'zoa'``); computed from ``ss.frf`` when not given

    Raises :class:`~lobes.errors.UnstableStructureError` (the CLI names the field
    'structure') if the structure itself is unstable (ρ ≥ 1 at zero
    depth): lobes of an unstable structure mean nothing.
    """
    method = method or Discretization()
    speeds = _checked_speeds(ss, spindle_speed, depth_max, rtol)
    n = speeds.size
    guess = _first_guesses(ss, cutting, speeds, method, zoa_depth)
    schedules = (
        _schedule(cutting, method.steps),
        _schedule(cutting, method.steps // 2) if method.richardson else None,
        _schedule(cutting, method.island_steps) if method.island_steps else None,
    )
    depth = np.full(n, np.inf)
    kind = np.full(n, "", dtype="<U4")
    freq = np.full(n, np.nan)
    mult = np.full(n, complex(np.nan, np.nan))
    lobes = np.zeros(n, dtype=bool)
    for i, omega in enumerate(speeds):
        # Continuation: the neighbouring speed's depth is the closer guess, except where no
        # limit was found there (then the ZOA limit at this speed).
        g = float(depth[i - 1]) if i > 0 and np.isfinite(depth[i - 1]) else float(guess[i])
        a_crit, mu, period, note = _critical(
            ss, schedules, float(omega), float(depth_max), method, rtol, g
        )
        lobes[i] = note == "lobes"
        if np.isfinite(a_crit):
            depth[i] = a_crit
            kind[i] = _kind(mu)
            freq[i] = abs(np.angle(mu)) / period
            mult[i] = mu
    extrapolated = np.isfinite(depth) & ~lobes & method.richardson
    warnings: tuple[str, ...] = ()
    if lobes.any():
        warnings = (fallback_warning(speeds[lobes], method.steps),)
    return SdmBoundary(speeds, depth, kind, freq, mult, float(depth_max), extrapolated, warnings)


def fallback_warning(speeds: NDArray[np.float64], steps: int, most: int = 8) -> str:
    """The warning for spindle speeds [rad/s] where Richardson extrapolation fell back.

    For a sweep that splits one boundary into several ``sdm_boundary`` calls: collect
    ``np.isfinite(b.depth_limit) & ~b.extrapolated`` over the calls, then one message.
    """
    rpm = np.asarray(speeds, dtype=float) / RPM
    names = ", ".join(f"{x:.0f}" for x in rpm[:most])
    more = f" and {rpm.size - most} more" if rpm.size > most else ""
    return (
        f"sdm: Richardson extrapolation not applied at {rpm.size} speed(s) ({names}{more} rpm): "
        f"the {steps}- and {steps // 2}-step maps reach different lobes there (a lobe "
        f"crossing), so the depth is the {steps}-step value, second-order accurate only; "
        "raise sweep.sdm_steps to check it"
    )


def unfold_chatter_freq(
    principal: ArrayLike, spindle_speed: ArrayLike, teeth: int, near: float
) -> NDArray[np.float64]:
    """Member of ``{±ωc + k·ωT}`` nearest ``near`` [rad/s], ωT = N·Ω the tooth frequency.

    principal : [rad/s], the aliased chatter frequency in [0, ωT/2]
    spindle_speed : [rad/s], broadcast against ``principal``
    near : [rad/s], e.g. the natural frequency of the dominant structural mode
    """
    w = np.asarray(principal, dtype=float)
    wt = teeth * np.asarray(spindle_speed, dtype=float)
    candidates = []
    for sign in (1.0, -1.0):
        k = np.round((near - sign * w) / wt)
        candidates.append(sign * w + k * wt)
    c0, c1 = candidates
    return np.asarray(np.where(np.abs(c0 - near) <= np.abs(c1 - near), c0, c1), dtype=float)
