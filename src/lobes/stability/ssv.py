"""Stability under spindle speed variation: the discretized map over one modulation period
with a time-varying delay (docs/theory.md §10).

With ``Ω(t) = Ω0 (1 + a·w(t))`` the delay ``τ(t)``, the time since the previous tooth passed
the same angle, solves ``∫_{t−τ}^{t} Ω ds = 2π/N``: it varies with time, and the delay
equation ``ẋ = A x + B f``, ``f = b·K(φ(t))·(u(t) − u(t − τ(t)))`` is periodic in the
modulation period ``Tm`` (made commensurate with the tooth period,
:func:`lobes.spindle_speed.speed_profile`), not in the tooth period. In the cutter angle
``φ`` the delay is constant: the nodes of the full discretization (Ding et al. 2010, as in
:mod:`lobes.stability.sdm_map`) are laid out in angle, the same tooth-period schedule
repeated k times over ``Tm``, so the delayed displacement at node i is exactly the one at
node i − M (M nodes per tooth period). Only the steps' durations ``h_i = t(θ_{i+1}) −
t(θ_i)`` vary, and with them every step's exponentials (:func:`exponentials`: closed forms
in the eigenbasis of A, the augmented ``expm`` per step where that basis is ill-conditioned).

The discrete state is ``z = [x at the period start (n), u at the M nodes of the last tooth
pass (r each)]``, the same size as at constant speed, however many tooth passes ``Tm``
holds. Each tooth pass is a map of that size (:func:`pass_maps`, built for all k passes at
once); the modulation-period map, their product, is never formed: a ``LinearOperator``
applies the k maps in turn, and ARPACK's Arnoldi iteration finds the leading multipliers
(the sparse block lower-triangular solve over the period's k·M node states, tried first,
took 4× longer, benchmarks/README.md). The critical depth per speed is bracketed from a
guess (the constant-speed limit) by geometric steps and solved by ``brentq`` on ``log ρ``,
Richardson-extrapolated from ``steps`` and ``steps // 2`` as at constant speed.

A speed variation only exists relative to a constant-speed reference, so the sweep computes
both boundaries (:class:`lobes.stability.methods.SemiDiscretization`).

References: T. Insperger, G. Stépán, Stability analysis of turning with periodic spindle
speed modulation via semi-discretization, J. Vib. Control 10 (2004) 1835–1855; S. Sastry,
S. G. Kapoor, R. E. DeVor, Floquet theory based approach for stability analysis of the
variable speed face-milling process, J. Manuf. Sci. Eng. 124 (2002) 10–17.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse
import scipy.sparse.linalg
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from lobes._discretize import hold_integrals
from lobes._threads import single_blas_thread
from lobes.cutting import Cutting, SpeedVariation
from lobes.spindle_speed import SpeedProfile, speed_profile
from lobes.stability.sdm_map import Period, Schedule, period_maps, step_maps, step_schedule
from lobes.stability.sdm_search import bifurcation_kind
from lobes.structures import StateSpace

__all__ = [
    "SsvBoundary",
    "SsvJob",
    "SsvMap",
    "exponentials",
    "pass_maps",
    "run_ssv_jobs",
    "ssv_boundary",
    "ssv_map",
    "ssv_radius",
]

# ARPACK: multipliers sought and relative tolerance (as for the constant-speed map).
_ARNOLDI_K = 6
_ARNOLDI_TOL = 1e-7
# Below this size the map is formed from the operator (one block solve) and solved densely.
_DENSE_MAX_DIM = 64
# Bracketing: geometric step in depth, and how many steps before giving up.
_BRACKET_RATIO = 1.25
_BRACKET_MAX = 60


@dataclass(frozen=True)
class SsvMap:
    """The exponentials of one modulation period at one mean speed, reused for every depth.

    period : Period      k·M steps (``period.schedule`` is the tooth-period schedule
                         repeated k times, its ``dtheta`` Ω0·h_i so that ``period.period``
                         is Tm [s])
    nodes : int          M, nodes per tooth period (the delay in nodes)
    profile : SpeedProfile
    """

    period: Period
    nodes: int
    profile: SpeedProfile


def _cut_span(cutting: Cutting) -> float:
    if not cutting.straight:
        raise ValueError(
            "spindle speed variation is modelled for straight teeth at uniform pitch without "
            "runout: their single delay is what varies in time"
        )
    return 2 * np.pi / cutting.teeth


def ssv_map(
    ss: StateSpace,
    cutting: Cutting,
    variation: SpeedVariation,
    mean_speed: float,
    steps: int,
) -> SsvMap:
    """The map's exponentials at mean speed Ω0 = ``mean_speed`` [rad/s] with ``steps`` steps
    across the cutting part of each tooth period."""
    profile = speed_profile(variation, mean_speed, _cut_span(cutting))
    one = step_schedule(cutting, steps)
    k, m = profile.periods, one.cut.size
    theta = np.concatenate([[0.0], np.cumsum(np.tile(one.dtheta, k))])
    theta *= profile.modulation_angle / theta[-1]  # the last node is exactly k·span
    t = profile.time(theta)
    t[0], t[-1] = 0.0, profile.modulation_period
    h = np.diff(t)
    omega = profile.speed(t)
    # The process damping goes as 1/V: its per-speed factor is Ω0/Ω at each node.
    d_start = d_end = None
    if one.d_start is not None and one.d_end is not None:
        d_start = np.tile(one.d_start, (k, 1, 1)) * (mean_speed / omega[:-1])[:, None, None]
        d_end = np.tile(one.d_end, (k, 1, 1)) * (mean_speed / omega[1:])[:, None, None]
    sched = Schedule(
        h * mean_speed,
        np.tile(one.cut, k),
        np.tile(one.k_start, (k, 1, 1)),
        np.tile(one.k_end, (k, 1, 1)),
        d_start,
        d_end,
    )
    return SsvMap(_period(ss, sched, mean_speed, h), m, profile)


def _phi_functions(x: NDArray[np.complex128]) -> tuple[NDArray[np.complex128], ...]:
    """``φ1(x) = (eˣ − 1)/x`` and ``φ2(x) = (eˣ − 1 − x)/x²``, by their series where the
    closed forms cancel (|x| < 0.5: 14 terms, below round-off)."""
    small = np.abs(x) < 0.5
    xs = np.where(small, x, 0.0)
    xl = np.where(small, 1.0, x)
    term1, term2 = np.ones_like(x), np.full_like(x, 0.5)
    s1, s2 = term1.copy(), term2.copy()
    for j in range(1, 15):
        term1 = term1 * xs / (j + 1)
        term2 = term2 * xs / (j + 2)
        s1, s2 = s1 + term1, s2 + term2
    em1 = np.expm1(xl)
    return np.where(small, s1, em1 / xl), np.where(small, s2, (em1 - xl) / xl**2)


def exponentials(
    a: NDArray[np.float64], b: NDArray[np.float64], h: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``e^{A h}``, ``∫₀^h e^{A(h−s)}(1 − s/h) ds B`` and ``∫₀^h e^{A(h−s)}(s/h) ds B`` for
    every step length h [s], shapes (k, n, n), (k, n, 2), (k, n, 2).

    Thousands of distinct steps (one per node of a modulation period): in the eigenbasis
    of A, ``e^{λh}``, ``h φ1(λh)`` and ``h φ2(λh)`` give all three in closed form, ~100×
    faster than one ``expm`` per step. Where the eigenvectors are too badly conditioned to
    trust (a nearly defective A), the augmented ``expm`` per step instead.
    """
    lam, v = np.linalg.eig(a)
    if not np.linalg.cond(v) < 1e8:
        phi, gamma0, gamma1 = hold_integrals(a, b, h, first_order=True)
        return phi, gamma0 - gamma1, gamma1
    v = v.astype(complex)
    v_inv = np.linalg.inv(v)
    vb = v_inv @ b
    x = np.asarray(lam[None, :] * h[:, None], dtype=complex)
    f1, f2 = _phi_functions(x)
    e = np.exp(x)
    phi = np.einsum("ij,kj,jl->kil", v, e, v_inv).real
    gamma0 = np.einsum("ij,kj,jl->kil", v, h[:, None] * f1, vb).real
    gamma1 = np.einsum("ij,kj,jl->kil", v, h[:, None] * f2, vb).real
    return phi, gamma0 - gamma1, gamma1


def _period(ss: StateSpace, sched: Schedule, mean_speed: float, h: NDArray[np.float64]) -> Period:
    """The :class:`Period` of ``sched`` (steps of durations ``h`` [s]): that of
    :func:`~lobes.stability.sdm_map.period_maps` on these steps' exponentials, its period the
    steps' total (the process damping scales with the mean speed, as there)."""
    a, b = np.asarray(ss.a, float), np.asarray(ss.b, float)
    empty = np.zeros((0, 0), dtype=complex)
    per = period_maps(
        ss, sched, mean_speed, modal=(empty, empty), exponentials=exponentials(a, b, h)
    )
    return replace(per, period=float(h.sum()))


def pass_maps(mp: SsvMap, depth: float) -> NDArray[np.float64]:
    """The map of each tooth pass of the modulation period at ``depth`` [m], shape
    (k, n + rM, n + rM): ``z_p = [x at the pass start; v_0 … v_{M−1}]`` (v: the displacement
    at the nodes of the previous pass, r coordinates each) to ``z_{p+1}``.

    Inside a pass, step j is ``x_{j+1} = T_j x_j + F0_j v_j + F1_j v_{j+1}``
    (:func:`~lobes.stability.sdm_map.step_maps`; ``v_M = c x_0``, node M of the previous
    pass being node 0 of this one): the node states are built as linear functions of
    ``z_p``, one step at a time for all k passes at once.
    """
    per, m = mp.period, mp.nodes
    c = per.c
    r, n = c.shape
    k = per.schedule.cut.size // m
    t_all, w_all = step_maps(per, np.array([depth]))
    t = t_all[0].reshape(k, m, n, n)
    w = w_all[0].reshape(k, m, n, 2 * r)
    dim = n + r * m
    x = np.zeros((k, n, dim))
    x[:, :, :n] = np.eye(n)
    out = np.empty((k, dim, dim))
    for j in range(m):
        out[:, n + r * j : n + r * (j + 1)] = c @ x
        nxt = t[:, j] @ x
        nxt[:, :, n + r * j : n + r * (j + 1)] += w[:, j, :, :r]
        if j + 1 < m:
            nxt[:, :, n + r * (j + 1) : n + r * (j + 2)] += w[:, j, :, r:]
        else:  # v_M = c x_0
            nxt[:, :, :n] += w[:, j, :, r:] @ c
        x = nxt
    out[:, :n] = x
    return out


def _operator(mp: SsvMap, depth: float) -> scipy.sparse.linalg.LinearOperator:
    """The modulation-period map at ``depth`` [m] as a LinearOperator: the product of the k
    tooth-pass maps (:func:`pass_maps`) applied to a vector, never formed (forming it would
    cost k dense products of its own size)."""
    maps = pass_maps(mp, depth)
    dim = maps.shape[1]

    def apply(zz: NDArray[np.float64]) -> NDArray[np.float64]:
        z = np.asarray(zz, dtype=float)
        for ps in maps:
            z = ps @ z
        return z

    return scipy.sparse.linalg.LinearOperator((dim, dim), matvec=apply, matmat=apply, dtype=float)


def _leading(mp: SsvMap, depth: float) -> complex:
    """Largest-modulus multiplier of the modulation-period map at ``depth`` [m]."""
    op = _operator(mp, depth)
    dim = op.shape[0]
    if dim <= _DENSE_MAX_DIM:
        mu = np.linalg.eigvals(op.matmat(np.eye(dim)))
    else:
        k = min(_ARNOLDI_K, dim - 2)
        v0 = np.random.default_rng(dim).standard_normal(dim)
        try:
            mu = scipy.sparse.linalg.eigs(
                op, k=k, which="LM", tol=_ARNOLDI_TOL, v0=v0, return_eigenvectors=False
            )
        except scipy.sparse.linalg.ArpackNoConvergence:
            mu = np.linalg.eigvals(op.matmat(np.eye(dim)))
    return complex(mu[np.argmax(np.abs(mu))])


@single_blas_thread
def ssv_radius(
    ss: StateSpace,
    cutting: Cutting,
    variation: SpeedVariation,
    mean_speed: float,
    depth: float,
    steps: int = 40,
) -> tuple[float, complex]:
    """Spectral radius [-] of the modulation-period map at mean speed ``mean_speed``
    [rad/s] and ``depth`` [m], and its critical multiplier; stable iff below 1."""
    mu = _leading(ssv_map(ss, cutting, variation, mean_speed, steps), float(depth))
    return abs(mu), mu


@dataclass(frozen=True)
class SsvBoundary:
    """Stability boundary under spindle speed variation, on a mean-speed grid.

    spindle_speed : ndarray, shape (n,)          Ω0 [rad/s]
    depth_limit   : ndarray, shape (n,)          [m], inf where stable up to depth_max
    kind          : ndarray of str, shape (n,)   'hopf' | 'flip' of the multiplier over Tm
                                                 ('' where no limit)
    multiplier    : ndarray complex, shape (n,)  critical multiplier μ over Tm (|μ| ≈ 1)
    modulation_freq : ndarray, shape (n,)        ωm = 2π/Tm actually used [rad/s]
    depth_max     : float                        [m]
    notes         : tuple of str                 the frequency ratio's rounding, once
    """

    spindle_speed: NDArray[np.float64]
    depth_limit: NDArray[np.float64]
    kind: NDArray[np.str_]
    multiplier: NDArray[np.complex128]
    modulation_freq: NDArray[np.float64]
    depth_max: float
    notes: tuple[str, ...] = ()


def _critical(
    mp: SsvMap, depth_max: float, guess: float, rtol: float, ratio: float = _BRACKET_RATIO
) -> tuple[float, complex]:
    """Crossing of ρ = 1 in (0, depth_max] [m] next to ``guess``: geometric steps from it
    (first of ``ratio``, then as far as the secant on log ρ against log depth says, with
    a margin) until log ρ changes sign, then ``brentq`` on log ρ in that cell."""
    cache: dict[float, complex] = {}

    def mu_at(a: float) -> complex:
        if a not in cache:
            cache[a] = _leading(mp, a)
        return cache[a]

    def excess(a: float) -> float:
        # log ρ, not ρ − 1: over a modulation period ρ spans decades across a small change
        # of depth, and its log is nearly straight there, so brentq's secant steps land.
        return float(np.log(max(abs(mu_at(a)), 1e-300)))

    lo_limit = depth_max * 1e-4
    start = guess if np.isfinite(guess) and guess > 0 else 0.1 * depth_max
    a = float(np.clip(start, lo_limit, depth_max))
    up = excess(a) < 0
    step = np.log(ratio)
    for _ in range(_BRACKET_MAX):
        b = min(a * np.exp(step), depth_max) if up else max(a * np.exp(-step), lo_limit)
        if b == a:
            if up:
                return np.inf, complex(np.nan, np.nan)
            return a, mu_at(a)  # unstable at the lowest depth searched
        if (excess(b) < 0) != up:
            lo, hi = (a, b) if up else (b, a)
            root = float(brentq(excess, lo, hi, xtol=1e-12 * hi, rtol=rtol))
            return root, mu_at(min(root * (1 + rtol), hi))
        la, lb = np.log(abs(mu_at(a))), np.log(abs(mu_at(b)))
        slope = (lb - la) / (np.log(b) - np.log(a))
        jump = -lb / slope if slope != 0 else np.inf
        if np.isfinite(jump) and (jump > 0) == up:
            step = float(np.clip(1.3 * abs(jump), np.log(1.02), np.log(4.0)))
        else:
            step = min(2 * step, np.log(4.0))
        a = b
    return (np.inf, complex(np.nan, np.nan)) if up else (a, mu_at(a))


def ssv_boundary(
    ss: StateSpace,
    cutting: Cutting,
    variation: SpeedVariation,
    spindle_speed: ArrayLike,
    depth_max: float,
    steps: int = 40,
    guess: ArrayLike | None = None,
    rtol: float = 1e-4,
    richardson: bool = True,
) -> SsvBoundary:
    """Critical depth under speed variation at each mean speed Ω0 [rad/s].

    steps : steps across the cutting part of each tooth period (≥ 2; ≥ 4 with Richardson)
    richardson : the depths from the maps with ``steps`` and ``steps // 2``, extrapolated
            as ``a_f + (a_f − a_c)/(r² − 1)`` (the map converges at second order in the
            step, as at constant speed; measured in tests/test_ssv.py); where the two maps
            find different kinds of crossing, the ``steps`` depth alone
    guess : shape (n,) [m], where the bracket starts (e.g. the constant-speed limit) at the
            first speed and wherever the neighbouring speed has no limit (a non-finite
            guess: 0.1·depth_max); elsewhere it starts from the neighbouring speed's depth
    The search finds the crossing next to the guess: a narrower unstable island below it
    is not sought.
    """
    speeds = np.atleast_1d(np.asarray(spindle_speed, dtype=float))
    if speeds.ndim != 1 or speeds.size == 0 or not np.all(np.isfinite(speeds) & (speeds > 0)):
        raise ValueError("spindle_speed must be a non-empty 1-D array of positive speeds [rad/s]")
    if not (np.isfinite(depth_max) and depth_max > 0):
        raise ValueError(f"depth_max must be positive [m], got {depth_max}")
    if int(steps) != steps or steps < (4 if richardson else 2):
        raise ValueError(f"steps must be an integer ≥ {4 if richardson else 2}, got {steps}")
    g = (
        np.full(speeds.size, np.nan)
        if guess is None
        else np.broadcast_to(np.asarray(guess, dtype=float), speeds.shape)
    )
    n = speeds.size
    depth = np.full(n, np.inf)
    kind = np.full(n, "", dtype="<U4")
    mult = np.full(n, complex(np.nan, np.nan))
    wm = np.empty(n)
    notes: list[str] = []
    for i, omega in enumerate(speeds):
        # Continuation: the neighbouring speed's depth is the closer guess (the varied
        # boundary is smoother than the constant-speed one), else the given guess.
        start = float(depth[i - 1]) if i > 0 and np.isfinite(depth[i - 1]) else float(g[i])
        mp = ssv_map(ss, cutting, variation, float(omega), int(steps))
        wm[i] = 2 * np.pi / mp.profile.modulation_period
        if (text := mp.profile.note()) and not notes:
            notes.append(text)
        if richardson:
            coarse = ssv_map(ss, cutting, variation, float(omega), int(steps) // 2)
            a_c, mu_c = _critical(coarse, float(depth_max), start, rtol)
            # The two maps differ by O(h²): the fine crossing lies close to the coarse one.
            near = a_c if np.isfinite(a_c) else start
            a_f, mu = _critical(mp, float(depth_max), near, rtol, ratio=1.03)
            a = a_f
            if (
                np.isfinite(a_c)
                and np.isfinite(a_f)
                and (bifurcation_kind(mu) == bifurcation_kind(mu_c))
            ):
                r = mp.period.schedule.cut.sum() / coarse.period.schedule.cut.sum()
                a = a_f + (a_f - a_c) / (r**2 - 1.0)
                a = a if a <= depth_max else np.inf
        else:
            a, mu = _critical(mp, float(depth_max), start, rtol)
        if np.isfinite(a):
            depth[i], kind[i], mult[i] = a, bifurcation_kind(mu), mu
    return SsvBoundary(speeds, depth, kind, mult, wm, float(depth_max), tuple(notes))


@dataclass(frozen=True)
class SsvJob:
    """One structure's speeds for :func:`run_ssv_jobs`.

    ss : the structure; speeds : (n,) mean speeds Ω0 [rad/s]; guess : (n,) [m]
    """

    ss: StateSpace
    speeds: NDArray[np.float64]
    guess: NDArray[np.float64]


# Below this many speeds in all, the workers' start (fresh interpreters importing scipy)
# costs more than the pool saves; each speed takes tenths of a second.
_PARALLEL_MIN_SPEEDS = 12
_CHUNKS_PER_CORE = 3


@single_blas_thread
def _job(
    ss: StateSpace, cutting: Cutting, variation: SpeedVariation, speeds: NDArray[np.float64],
    depth_max: float, steps: int, guess: NDArray[np.float64],
) -> SsvBoundary:  # fmt: skip
    return ssv_boundary(ss, cutting, variation, speeds, depth_max, steps, guess)


def run_ssv_jobs(
    jobs: list[SsvJob],
    cutting: Cutting,
    variation: SpeedVariation,
    depth_max: float,
    steps: int,
    progress: Callable[[int, int], None] | None = None,
) -> list[SsvBoundary]:
    """:func:`ssv_boundary` of every job, split in contiguous chunks over a process pool
    when there is enough work; ``progress(done, total)`` per chunk."""
    from lobes._threads import end_process_pool, process_pool, usable_cores

    workers = usable_cores()
    n_speeds = sum(j.speeds.size for j in jobs)
    parallel = workers > 1 and n_speeds >= _PARALLEL_MIN_SPEEDS
    chunks: list[tuple[int, NDArray[np.int_]]] = []
    for i, j in enumerate(jobs):
        n_parts = min(j.speeds.size, _CHUNKS_PER_CORE * workers) if parallel else 1
        chunks += [(i, idx) for idx in np.array_split(np.arange(j.speeds.size), n_parts)]
    args = [
        (jobs[i].ss, cutting, variation, jobs[i].speeds[idx], depth_max, steps, jobs[i].guess[idx])
        for i, idx in chunks
    ]
    done: list[SsvBoundary | None] = [None] * len(args)
    if not parallel:
        for k, a in enumerate(args):
            done[k] = _job(*a)
            if progress is not None:
                progress(k + 1, len(args))
    else:
        from joblib.externals.loky import as_completed

        pool = process_pool(workers)
        try:
            futures = {pool.submit(_job, *a): k for k, a in enumerate(args)}
            for count, f in enumerate(as_completed(futures), 1):
                done[futures[f]] = f.result()
                if progress is not None:
                    progress(count, len(args))
        except BaseException:
            end_process_pool()
            raise
    out: list[SsvBoundary] = []
    for i, j in enumerate(jobs):
        parts = [b for (own, _), b in zip(chunks, done, strict=True) if own == i and b is not None]
        out.append(
            SsvBoundary(
                j.speeds,
                np.concatenate([b.depth_limit for b in parts]),
                np.concatenate([b.kind for b in parts]),
                np.concatenate([b.multiplier for b in parts]),
                np.concatenate([b.modulation_freq for b in parts]),
                float(depth_max),
                next((b.notes for b in parts if b.notes), ()),
            )
        )
    return out
