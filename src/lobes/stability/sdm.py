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
(2 per node)]``: only the tool displacement is delayed, so an AMB loop with 40 states costs
``40 + 2M`` unknowns, not ``40·M``. Expected convergence of the critical depth: second order
in the step (local error O(h³) of the linear force interpolation); ``tests/test_sdm.py``
measures it.

Stability: the spectral radius ``ρ`` of the one-period (monodromy) map is below 1. The
critical depth per speed is bracketed by a geometric scan of depths and refined with
``brentq`` on ``ρ(a) − 1``. A real negative critical multiplier is a flip (period-doubling)
lobe, a complex one a Hopf lobe.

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

import itertools
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from lobes._threads import single_blas_thread
from lobes.cutting import Cutting, time_varying_directional_matrix
from lobes.errors import InputError
from lobes.structures import StateSpace

__all__ = [
    "SdmBoundary",
    "SemiDiscretization",
    "critical_depth",
    "monodromy",
    "sdm_boundary",
    "spectral_radius",
    "unfold_chatter_freq",
]

# A multiplier this close to the negative real axis (relative imaginary part) is a flip.
# LAPACK returns real eigenvalues of a real matrix with an exactly zero imaginary part; the
# tolerance only absorbs a pair that is about to split off the axis.
_FLIP_TOL = 1e-7


@dataclass(frozen=True)
class SemiDiscretization:
    """Discretized one-period map (full discretization, see the module docstring).

    steps : int        steps across the cutting part of each tooth period (≥ 2)
    richardson : bool  critical depths from the maps with ``steps`` and ``steps // 2``,
                       Richardson-extrapolated (error O(h⁴) instead of O(h²) for about
                       1.3× the cost); multipliers and ``spectral_radius`` use ``steps``
    scan : int         depths scanned, geometrically from ``depth_max·scan_low`` to
                       ``depth_max``, to bracket the first crossing of ``ρ = 1`` (≥ 2)
    scan_low : float   lowest scanned depth as a fraction of ``depth_max``, in (0, 1)

    A crossing pair closer together than one scan ratio ``(1/scan_low)^(1/(scan−1))``
    (a narrow unstable island in depth) can be missed; raise ``scan`` to resolve it.
    """

    steps: int = 40
    richardson: bool = True
    scan: int = 24
    scan_low: float = 1e-3

    def __post_init__(self) -> None:
        if int(self.steps) != self.steps or self.steps < 2:
            raise ValueError(f"steps must be an integer ≥ 2, got {self.steps}")
        if self.richardson and self.steps < 4:
            raise ValueError(f"Richardson extrapolation needs steps ≥ 4, got {self.steps}")
        if int(self.scan) != self.scan or self.scan < 2:
            raise ValueError(f"scan must be an integer ≥ 2, got {self.scan}")
        if not 0.0 < self.scan_low < 1.0:
            raise ValueError(f"scan_low must lie in (0, 1), got {self.scan_low}")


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
    """

    spindle_speed: NDArray[np.float64]
    depth_limit: NDArray[np.float64]
    kind: NDArray[np.str_]
    chatter_freq: NDArray[np.float64]
    multiplier: NDArray[np.complex128]
    depth_max: float


@dataclass(frozen=True)
class _Schedule:
    """One tooth period in cutter angle, independent of the spindle speed.

    The period is a cycle of M transitions node i → node i+1 (node M is node 0 of the next
    period). ``dtheta[i]`` is the transition's angle [rad]; ``cut[i]`` says whether it is a
    cutting step (force interpolated) or free flight (no tooth in cut); ``k_start[i]`` and
    ``k_end[i]`` are ``½·Kt·A`` just after node i and just before node i+1 (one-sided values:
    the directional matrix may jump at a node), shape (M, 2, 2) [N/m² per m of depth].
    """

    dtheta: NDArray[np.float64]
    cut: NDArray[np.bool_]
    k_start: NDArray[np.float64]
    k_end: NDArray[np.float64]


def _in_cut(phi: NDArray[np.float64], cutting: Cutting) -> NDArray[np.bool_]:
    # Same membership rule as lobes.cutting.time_varying_directional_matrix.
    phi_st, phi_ex = cutting.angles
    wrapped = np.mod(phi, 2 * np.pi)
    return (wrapped >= phi_st) & (wrapped <= phi_ex)


def _schedule(cutting: Cutting, steps: int) -> _Schedule:
    n_teeth = cutting.teeth
    pitch = 2 * np.pi / n_teeth
    phi_st, phi_ex = cutting.angles
    # The summed directional matrix is smooth except where a tooth enters or leaves, i.e. at
    # phi_st and phi_ex modulo the pitch: those are the only breakpoints in a period.
    start = np.mod(phi_st, pitch)
    d = np.mod(phi_ex - phi_st, pitch)
    eps = 1e-12 * pitch
    cuts = [0.0, pitch] if d < eps or d > pitch - eps else [0.0, d, pitch]
    teeth = 2 * np.pi * np.arange(n_teeth) / n_teeth
    segments = []
    for lo, hi in itertools.pairwise(cuts):
        mask = _in_cut(start + 0.5 * (lo + hi) + teeth, cutting)
        segments.append((lo, hi, mask))
    cut_length = sum(hi - lo for lo, hi, mask in segments if mask.any())
    dtheta: list[float] = []
    cut: list[bool] = []
    k_start: list[NDArray[np.float64]] = []
    k_end: list[NDArray[np.float64]] = []
    zero = np.zeros((2, 2))
    for lo, hi, mask in segments:
        if not mask.any():
            dtheta.append(hi - lo)
            cut.append(False)
            k_start.append(zero)
            k_end.append(zero)
            continue
        m = max(1, round(steps * (hi - lo) / cut_length))
        nodes = start + np.linspace(lo, hi, m + 1)
        # Unmasked matrices of the teeth that cut in this segment, at every node.
        phi = nodes[:, None] + teeth[mask]
        a = time_varying_directional_matrix(phi, 0.0, 2 * np.pi, cutting.kr)
        k = 0.5 * cutting.kt * a.sum(axis=1)
        dtheta.extend([(hi - lo) / m] * m)
        cut.extend([True] * m)
        k_start.extend(k[:-1])
        k_end.extend(k[1:])
    return _Schedule(np.asarray(dtheta), np.asarray(cut), np.asarray(k_start), np.asarray(k_end))


@dataclass(frozen=True)
class _Period:
    """Per-speed exponentials of one tooth period, reused for every depth.

    phi : (M, n, n)   e^{A h_i}
    g0 : (M, n, 2)    ∫₀^h e^{A(h−s)} (1 − s/h) ds B   weight of the force at the step start
    g1 : (M, n, 2)    ∫₀^h e^{A(h−s)} (s/h) ds B       weight of the force at the step end
    """

    schedule: _Schedule
    c: NDArray[np.float64]
    phi: NDArray[np.float64]
    g0: NDArray[np.float64]
    g1: NDArray[np.float64]
    period: float


def _period(ss: StateSpace, schedule: _Schedule, spindle_speed: float) -> _Period:
    a, b = np.asarray(ss.a, float), np.asarray(ss.b, float)
    n = a.shape[0]
    h_all = schedule.dtheta / spindle_speed
    # Only a handful of distinct step lengths exist (one per segment): one expm each.
    h_unique, inverse = np.unique(np.round(h_all, 15), return_inverse=True)
    big = np.zeros((h_unique.size, n + 4, n + 4))
    big[:, :n, :n] = a * h_unique[:, None, None]
    big[:, :n, n : n + 2] = b * h_unique[:, None, None]
    big[:, n : n + 2, n + 2 :] = np.eye(2)
    e = scipy.linalg.expm(big)
    phi = e[:, :n, :n]
    gamma0 = e[:, :n, n : n + 2]  # ∫ e^{A(h−s)} ds B
    gamma1 = e[:, :n, n + 2 :]  # ∫ e^{A(h−s)} (s/h) ds B
    return _Period(
        schedule,
        np.asarray(ss.c, float),
        phi[inverse],
        (gamma0 - gamma1)[inverse],
        gamma1[inverse],
        float(schedule.dtheta.sum() / spindle_speed),
    )


def _monodromy(per: _Period, depth: NDArray[np.float64]) -> NDArray[np.float64]:
    """One-period maps for every depth, shape (n_depth, n + 2M, n + 2M).

    Columns (and rows) of the map: x at the period start (n), then u at nodes 0..M−1 of the
    previous period (2 each). ``x`` carries the state at the current node as a linear
    function of those unknowns; ``w`` carries ``u(t) − u(t − T)`` there.
    """
    sch, c = per.schedule, per.c
    n = c.shape[1]
    n_nodes = sch.cut.size
    dim = n + 2 * n_nodes
    nd = depth.size
    aa = depth[:, None, None]
    g0k = per.g0 @ sch.k_start  # (M, n, 2)
    g1k = per.g1 @ sch.k_end  # (M, n, 2)
    # x' = Φx + a G0 K⁺ w + a G1 K⁻ w' with w' = C x' − h': the implicit part has rank 2,
    # so w' = S (C r − h') with the 2×2 S = (I − a C G1 K⁻)⁻¹, in closed form for all steps.
    m = np.eye(2) - depth[None, :, None, None] * (c @ g1k)[:, None]  # (M, nd, 2, 2)
    det = m[..., 0, 0] * m[..., 1, 1] - m[..., 0, 1] * m[..., 1, 0]
    s_all = np.empty_like(m)
    s_all[..., 0, 0] = m[..., 1, 1]
    s_all[..., 1, 1] = m[..., 0, 0]
    s_all[..., 0, 1] = -m[..., 0, 1]
    s_all[..., 1, 0] = -m[..., 1, 0]
    s_all /= det[..., None, None]
    x = np.zeros((nd, n, dim))
    x[:, :, :n] = np.eye(n)
    rows = np.empty((nd, dim, dim))
    y = np.broadcast_to(c @ x[0], (nd, 2, dim))
    w = y.copy()
    w[:, :, n : n + 2] -= np.eye(2)
    for i in range(n_nodes):
        rows[:, n + 2 * i : n + 2 * i + 2] = y
        if sch.cut[i]:
            r = per.phi[i] @ x + g0k[i] @ (aa * w)
            w = c @ r
            if i + 1 < n_nodes:
                w[:, :, n + 2 * i + 2 : n + 2 * i + 4] -= np.eye(2)
            else:  # node M is node 0 of the next period: its delayed value is u(0) now
                w[:, :, :n] -= c
            w = s_all[i] @ w
            x = r + (aa * g1k[i]) @ w
            y = c @ x
        else:
            x = per.phi[i] @ x
            y = c @ x
            w = y.copy()
            if i + 1 < n_nodes:
                w[:, :, n + 2 * i + 2 : n + 2 * i + 4] -= np.eye(2)
            else:
                w[:, :, :n] -= c
    rows[:, :n] = x
    return rows


def _check(spindle_speed: float, depth: float) -> None:
    if not np.isfinite(spindle_speed) or spindle_speed <= 0:
        raise ValueError(f"spindle_speed must be positive [rad/s], got {spindle_speed}")
    if not np.isfinite(depth) or depth < 0:
        raise ValueError(f"depth must be ≥ 0 [m], got {depth}")


def _radii(
    per: _Period, depth: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    mu = np.linalg.eigvals(_monodromy(per, depth))
    j = np.argmax(np.abs(mu), axis=-1)
    crit = np.take_along_axis(mu, j[:, None], axis=-1)[:, 0].astype(complex)
    return np.abs(crit).astype(float), crit


def monodromy(
    ss: StateSpace,
    cutting: Cutting,
    spindle_speed: float,
    depth: float,
    method: SemiDiscretization | None = None,
) -> NDArray[np.float64]:
    """One-period map at ``spindle_speed`` [rad/s] and ``depth`` [m], shape (n+2M, n+2M).

    ``M`` is the number of nodes in a tooth period (``method.steps``, plus one per
    free-flight segment).
    """
    method = method or SemiDiscretization()
    _check(spindle_speed, depth)
    per = _period(ss, _schedule(cutting, method.steps), spindle_speed)
    return np.asarray(_monodromy(per, np.array([float(depth)]))[0], dtype=float)


@single_blas_thread
def spectral_radius(
    ss: StateSpace,
    cutting: Cutting,
    spindle_speed: float,
    depth: float,
    method: SemiDiscretization | None = None,
) -> tuple[float, complex]:
    """Spectral radius ``ρ`` [-] of the one-period map and its critical multiplier ``μ``.

    spindle_speed [rad/s] > 0, depth [m] ≥ 0. Stable iff ``ρ < 1``. At zero depth
    ``ρ = exp(σ_max T)`` with ``σ_max`` the largest real part of the eigenvalues of ``A``.
    """
    method = method or SemiDiscretization()
    _check(spindle_speed, depth)
    per = _period(ss, _schedule(cutting, method.steps), spindle_speed)
    rho, mu = _radii(per, np.array([float(depth)]))
    return float(rho[0]), complex(mu[0])


def _kind(mu: complex) -> str:
    return "flip" if mu.real < 0 and abs(mu.imag) <= _FLIP_TOL * abs(mu) else "hopf"


def _first_crossing(per: _Period, scan: NDArray[np.float64], rtol: float) -> tuple[float, complex]:
    """First crossing of ρ = 1 bracketed by the ascending depths ``scan`` [m] (ρ < 1 at 0).

    Returns (depth [m], μ), or (inf, nan) if ρ < 1 at every scanned depth.
    """
    rho, _ = _radii(per, scan)
    above = np.flatnonzero(rho >= 1.0)
    if above.size == 0:
        return np.inf, complex(np.nan, np.nan)
    j = int(above[0])
    lo = float(scan[j - 1]) if j > 0 else 0.0
    hi = float(scan[j])

    def excess(a: float) -> float:
        return float(_radii(per, np.array([a]))[0][0]) - 1.0

    root = float(brentq(excess, lo, hi, xtol=1e-9 * hi, rtol=rtol))
    # The multiplier just beyond the root is the one that has crossed the unit circle.
    _, mu = _radii(per, np.array([min(root * (1 + rtol), hi)]))
    return root, complex(mu[0])


def _critical(
    ss: StateSpace,
    schedules: tuple[_Schedule, _Schedule | None],
    spindle_speed: float,
    depth_max: float,
    method: SemiDiscretization,
    rtol: float,
) -> tuple[float, complex, float]:
    """Critical depth [m] at one speed, its multiplier and the tooth period [s].

    With Richardson extrapolation the scan and a first root use the coarse map (half the
    steps, cheap), the fine map is solved in a narrow bracket around it, and the two roots
    are combined as ``a_f + (a_f − a_c)/(r² − 1)`` (second-order error, step ratio ``r``).
    So the first crossing is the coarse map's: a crossing that only the fine map has below
    the bracket (a near-tangency of ρ = 1) would be missed.
    """
    fine_sch, coarse_sch = schedules
    fine = _period(ss, fine_sch, spindle_speed)
    scan = depth_max * np.geomspace(method.scan_low, 1.0, method.scan)
    if coarse_sch is None:
        root, mu = _first_crossing(fine, scan, rtol)
        return root, mu, fine.period
    coarse = _period(ss, coarse_sch, spindle_speed)
    a_c, mu_c = _first_crossing(coarse, scan, rtol)
    if not np.isfinite(a_c):
        if _radii(fine, np.array([depth_max]))[0][0] < 1.0:
            return np.inf, complex(np.nan, np.nan), fine.period
        root, mu = _first_crossing(fine, scan, rtol)
        return root, mu, fine.period
    # The two maps differ by O(h²), so the fine root lies close to the coarse one: widen a
    # bracket around it until it holds (cheaper than a second full scan).
    for widen in (1.05, 1.3, 2.0):
        lo, hi = a_c / widen, min(a_c * widen, depth_max)
        rho_lo, rho_hi = _radii(fine, np.array([lo, hi]))[0]
        if rho_lo < 1.0 <= rho_hi:
            break
    else:
        # Resolutions disagree (a lobe crossing or far too few steps): fine map alone.
        root, mu = _first_crossing(fine, scan, rtol)
        return root, mu, fine.period
    a_f, mu_f = _first_crossing(fine, np.array([lo, hi]), rtol)
    if _kind(mu_f) != _kind(mu_c) or abs(mu_f - mu_c) > 0.1:
        # Different branches at the two resolutions (a lobe intersection): no extrapolation.
        return a_f, mu_f, fine.period
    r = fine_sch.cut.sum() / coarse_sch.cut.sum()
    a = a_f + (a_f - a_c) / (r**2 - 1.0)
    return (a if a <= depth_max else np.inf), mu_f, fine.period


def critical_depth(
    ss: StateSpace,
    cutting: Cutting,
    spindle_speed: float,
    depth_max: float,
    method: SemiDiscretization | None = None,
    rtol: float = 1e-4,
) -> tuple[float, complex]:
    """Lowest depth [m] in (0, depth_max] with ρ = 1 at one speed [rad/s], and its μ.

    Returns ``(inf, nan)`` when the cut is stable up to ``depth_max``; ``rtol`` is the
    relative tolerance of the root in depth.
    """
    b = sdm_boundary(ss, cutting, np.array([spindle_speed]), depth_max, method, rtol)
    return float(b.depth_limit[0]), complex(b.multiplier[0])


@single_blas_thread
def sdm_boundary(
    ss: StateSpace,
    cutting: Cutting,
    spindle_speed: ArrayLike,
    depth_max: float,
    method: SemiDiscretization | None = None,
    rtol: float = 1e-4,
) -> SdmBoundary:
    """Stability boundary on a spindle-speed grid.

    ss : the structure (any StateSpace, stable)
    spindle_speed : shape (n,) [rad/s], each > 0
    depth_max : [m] > 0, upper end of the depth search
    rtol : relative tolerance of the critical depth from ``brentq`` (the discretization
           error is set by ``method.steps``, not by this)

    Raises ``InputError`` ('structure') if the structure itself is unstable (ρ ≥ 1 at zero
    depth): lobes of an unstable structure mean nothing.
    """
    method = method or SemiDiscretization()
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
        raise InputError(
            "structure",
            f"unstable or marginal: an eigenvalue of A has real part {eig_a.real.max():.3g} 1/s",
        )
    schedules = (
        _schedule(cutting, method.steps),
        _schedule(cutting, method.steps // 2) if method.richardson else None,
    )
    n = speeds.size
    depth = np.full(n, np.inf)
    kind = np.full(n, "", dtype="<U4")
    freq = np.full(n, np.nan)
    mult = np.full(n, complex(np.nan, np.nan))
    for i, omega in enumerate(speeds):
        a_crit, mu, period = _critical(ss, schedules, float(omega), float(depth_max), method, rtol)
        if np.isfinite(a_crit):
            depth[i] = a_crit
            kind[i] = _kind(mu)
            freq[i] = abs(np.angle(mu)) / period
            mult[i] = mu
    return SdmBoundary(speeds, depth, kind, freq, mult, float(depth_max))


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
