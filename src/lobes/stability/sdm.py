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
maps (up to ``DENSE_MAX_DIM`` unknowns) are formed and solved with dense ``eigvals``,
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
lobe. The map is built in :mod:`lobes.stability.sdm_map`, the search at one speed runs in
:mod:`lobes.stability.sdm_search`; this module holds the settings, the result and the sweep.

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

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lobes._threads import single_blas_thread
from lobes.cutting import Cutting
from lobes.errors import UnstableStructureError
from lobes.stability.sdm_delays import (
    delay_critical_depth,
    delay_maps,
    delay_schedule,
    needs_delays,
    period_angle,
)
from lobes.stability.sdm_map import (
    Schedule,
    monodromy_maps,
    period_maps,
    radii,
    step_schedule,
)
from lobes.stability.sdm_search import bifurcation_kind, search_critical_depth
from lobes.structures import StateSpace
from lobes.units import RPM

__all__ = [
    "MAX_RESOLVED_STEPS",
    "STEPS_PER_CHATTER_PERIOD",
    "Discretization",
    "SdmBoundary",
    "critical_depth",
    "dominant_structure_frequency",
    "fallback_warning",
    "monodromy",
    "resolution_note",
    "sdm_boundary",
    "spectral_radius",
    "steps_needed",
    "unfold_chatter_freq",
    "zoa_estimate",
]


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
    resolve : bool     raise ``steps`` at a speed whose chatter period would span fewer
                       than :data:`STEPS_PER_CHATTER_PERIOD` steps (:func:`sdm_boundary`);
                       False: exactly ``steps`` everywhere (convergence studies)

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
    resolve: bool = True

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
    steps         : ndarray of int, shape (n,)    steps per tooth period used at each speed
                                                  (above ``Discretization.steps`` where the
                                                  resolution rule raised them)
    """

    spindle_speed: NDArray[np.float64]
    depth_limit: NDArray[np.float64]
    kind: NDArray[np.str_]
    chatter_freq: NDArray[np.float64]
    multiplier: NDArray[np.complex128]
    depth_max: float
    extrapolated: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, dtype=bool))
    warnings: tuple[str, ...] = ()
    steps: NDArray[np.int_] = field(default_factory=lambda: np.zeros(0, dtype=int))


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
    if needs_delays(cutting):
        sch = delay_schedule(cutting, method.steps, depth)
        return delay_maps(ss, sch, sch.dtheta / spindle_speed, depth).formed()
    per = period_maps(ss, step_schedule(cutting, method.steps), spindle_speed)
    return np.asarray(monodromy_maps(per, np.array([float(depth)]))[0], dtype=float)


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
    if needs_delays(cutting):
        sch = delay_schedule(cutting, method.steps, depth)
        mu1 = delay_maps(ss, sch, sch.dtheta / spindle_speed, depth).leading(route)
        return abs(mu1), mu1
    per = period_maps(ss, step_schedule(cutting, method.steps), spindle_speed)
    rho, mu = radii(per, np.array([float(depth)]), route)
    return float(rho[0]), complex(mu[0])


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
    near: float | None = None,
) -> SdmBoundary:
    """Stability boundary on a spindle-speed grid.

    ss : the structure (any StateSpace, stable)
    spindle_speed : shape (n,) [rad/s], each > 0
    depth_max : [m] > 0, upper end of the depth search
    rtol : relative tolerance of the critical depth from ``brentq`` (the discretization
           error is set by ``method.steps``, not by this)
    zoa_depth : shape (n,) [m], the ZOA limit at each speed, the search's first guess
                (``method.start == 'zoa'``); computed from ``ss.frf`` when not given
    near : [rad/s], the dominant structural frequency, near which the chatter frequency
           is unfolded for the resolution rule; from ``ss.frf`` when not given

    ``method.steps`` is a floor: at a speed whose limit puts fewer than
    :data:`STEPS_PER_CHATTER_PERIOD` steps in one chatter period (low speeds, where a tooth
    period spans many vibrations), the speed is solved again with enough steps
    (docs/theory.md §6), up to :data:`MAX_RESOLVED_STEPS`; ``warnings`` says where.

    Raises :class:`~lobes.errors.UnstableStructureError` (the CLI names the field
    'structure') if the structure itself is unstable (ρ ≥ 1 at zero
    depth): lobes of an unstable structure mean nothing.
    """
    method = method or Discretization()
    speeds = _checked_speeds(ss, spindle_speed, depth_max, rtol)
    n = speeds.size
    guess = _first_guesses(ss, cutting, speeds, method, zoa_depth)
    # A helix, variable pitch or runout: several delays, maps built per depth (sdm_delays).
    schedules = None if needs_delays(cutting) else _schedules(cutting, method)
    depth = np.full(n, np.inf)
    kind = np.full(n, "", dtype="<U4")
    freq = np.full(n, np.nan)
    mult = np.full(n, complex(np.nan, np.nan))
    lobes = np.zeros(n, dtype=bool)
    for i, omega in enumerate(speeds):
        # Continuation: the neighbouring speed's depth is the closer guess, except where no
        # limit was found there (then the ZOA limit at this speed).
        g = float(depth[i - 1]) if i > 0 and np.isfinite(depth[i - 1]) else float(guess[i])
        a_crit, mu, period, note = _one_speed(
            ss, cutting, schedules, float(omega), float(depth_max), method, rtol, g
        )
        lobes[i] = note == "lobes"
        if np.isfinite(a_crit):
            depth[i] = a_crit
            kind[i] = bifurcation_kind(mu)
            freq[i] = abs(np.angle(mu)) / period
            mult[i] = mu
    if near is None:
        near = dominant_structure_frequency(ss)
    steps = np.full(n, method.steps)
    for _ in range(3 if method.resolve else 0):  # a finer map may chatter on another lobe
        need = steps_needed(cutting, steps, speeds, freq, near)
        redo = np.flatnonzero(np.isfinite(depth) & (need > steps))
        if redo.size == 0:
            break
        for j in redo:
            steps[j] = need[j]
            finer = replace(method, steps=int(need[j]))
            finer_schedules = None if schedules is None else _schedules(cutting, finer)
            a_crit, mu, period, note = _one_speed(
                ss, cutting, finer_schedules, float(speeds[j]), float(depth_max), finer, rtol,
                float(depth[j]),
            )  # fmt: skip
            lobes[j] = note == "lobes"
            depth[j], kind[j], freq[j], mult[j] = np.inf, "", np.nan, complex(np.nan, np.nan)
            if np.isfinite(a_crit):
                depth[j] = a_crit
                kind[j] = bifurcation_kind(mu)
                freq[j] = abs(np.angle(mu)) / period
                mult[j] = mu
    extrapolated = np.isfinite(depth) & ~lobes & method.richardson
    warnings: tuple[str, ...] = ()
    if lobes.any():
        warnings = (fallback_warning(speeds[lobes], method.steps),)
    raised = steps > method.steps
    if raised.any():
        warnings += (resolution_note(speeds[raised], steps[raised], method.steps),)
    return SdmBoundary(
        speeds, depth, kind, freq, mult, float(depth_max), extrapolated, warnings, steps
    )


STEPS_PER_CHATTER_PERIOD = 12
"""Fewest steps of the finer map in one period of the chatter frequency. With Richardson
extrapolation, 12 keeps the 1-DOF slotting benchmark within 0.5% of the converged limit
down to 500 rpm, where 160 steps per tooth period alone (2.9 per chatter period) are 63%
high (docs/theory.md §6)."""

MAX_RESOLVED_STEPS = 4000
"""The most steps per tooth period the resolution rule asks for: below about
``Ω = MAX/(12·N)`` of the chatter frequency, the speed keeps fewer and says so."""


def _one_speed(
    ss: StateSpace,
    cutting: Cutting,
    schedules: tuple[Schedule, Schedule | None, Schedule | None] | None,
    spindle_speed: float,
    depth_max: float,
    method: Discretization,
    rtol: float,
    guess: float,
) -> tuple[float, complex, float, str]:
    """The critical depth at one speed: the straight-tooth map on ``schedules``, or (None)
    the several-delay map of a helix, variable pitch or runout."""
    if schedules is None:
        return delay_critical_depth(ss, cutting, spindle_speed, depth_max, method, rtol, guess)
    return search_critical_depth(ss, schedules, spindle_speed, depth_max, method, rtol, guess)


def _schedules(
    cutting: Cutting, method: Discretization
) -> tuple[Schedule, Schedule | None, Schedule | None]:
    return (
        step_schedule(cutting, method.steps),
        step_schedule(cutting, method.steps // 2) if method.richardson else None,
        step_schedule(cutting, method.island_steps) if method.island_steps else None,
    )


def dominant_structure_frequency(ss: StateSpace) -> float:
    """Frequency [rad/s] of the largest direct compliance ``|Gxx| + |Gyy|`` of ``ss`` on the
    grid of :func:`zoa_estimate` (0.2× the lowest to 2× the highest modal frequency)."""
    lam = np.linalg.eigvals(np.asarray(ss.a, float))
    wd = np.abs(lam[lam.imag > 0]) if np.any(lam.imag > 0) else np.abs(lam)
    w = np.linspace(0.2 * wd.min(), 2.0 * wd.max(), 1500)
    g = ss.frf(w)
    return float(w[int(np.argmax(np.abs(g[:, 0, 0]) + np.abs(g[:, 1, 1])))])


def steps_needed(
    cutting: Cutting,
    steps: NDArray[np.int_],
    spindle_speed: NDArray[np.float64],
    chatter_freq: NDArray[np.float64],
    near: float,
    per_period: int = STEPS_PER_CHATTER_PERIOD,
) -> NDArray[np.int_]:
    """Steps per tooth period that put ``per_period`` steps in one chatter period, shape
    (n,), at least ``steps`` (n,) and at most :data:`MAX_RESOLVED_STEPS`.

    chatter_freq : principal frequencies [rad/s] (nan: no limit), unfolded near ``near``
    [rad/s]; the step is the longest cutting step of ``steps`` per tooth period.
    """
    # The multiplier's phase fixes the frequency modulo the period's passes per revolution.
    passes = round(2 * np.pi / period_angle(cutting))
    wc = np.abs(unfold_chatter_freq(chatter_freq, spindle_speed, passes, near))
    wc = np.where(np.isfinite(wc), np.maximum(wc, np.abs(np.nan_to_num(chatter_freq))), 0.0)
    out = np.asarray(steps, dtype=int).copy()
    # The step of the straight cutter of the same teeth and immersion: the several-delay
    # schedule puts ``steps`` cutting steps in each tooth pass on average too.
    straight = replace(cutting, helix_angle=0.0, pitch_angles=None, runout=None)
    for i in np.flatnonzero(wc > 0):
        sch = step_schedule(straight, int(out[i]))
        h = float(sch.dtheta[sch.cut].max()) / float(spindle_speed[i])  # [s]
        have = 2 * np.pi / (wc[i] * h)
        if have < per_period:
            want = int(np.ceil(out[i] * per_period / have))
            out[i] = min(MAX_RESOLVED_STEPS, want + want % 2)
    return out


def resolution_note(speeds: NDArray[np.float64], used: NDArray[np.int_], steps: int) -> str:
    """The note for speeds [rad/s] solved with more than ``steps`` steps (``used``)."""
    rpm = np.asarray(speeds, dtype=float) / RPM
    capped = used >= MAX_RESOLVED_STEPS
    text = (
        f"sdm: at {rpm.size} speed(s) from {rpm.min():.0f} to {rpm.max():.0f} rpm a chatter "
        f"period spans fewer than {STEPS_PER_CHATTER_PERIOD} of the {steps} steps per tooth "
        f"period, so they were solved with up to {int(used.max())} steps"
    )
    if capped.any():
        text += (
            f"; below {rpm[capped].max():.0f} rpm even {MAX_RESOLVED_STEPS} steps stay under "
            f"{STEPS_PER_CHATTER_PERIOD} per chatter period: those limits are less accurate"
        )
    return text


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
