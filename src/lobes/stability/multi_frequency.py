"""Multi-frequency stability solution (Budak & Altintas 1998; Merdol & Altintas 2004).

The delay equation of docs/theory.md §6, ``f(t) = ½·a·Kt·A(t)·(u(t) − u(t − T))`` with the
tool FRF ``u = G f``, is solved with a Floquet ansatz ``u(t) = Σ_s U_s e^{i(ω + s ωT) t}``
(``ωT = 2π/T`` the tooth frequency). Since ``e^{−i s ωT T} = 1`` every harmonic sees the same
delay factor ``z = 1 − e^{−iωT}``, and with ``A(t) = Σ_r A_r e^{i r ωT t}``

    F_p = ½·a·Kt·z·Σ_s A_{p−s} U_s,    U_s = G(ω + s ωT) F_s

so ``1/(½ a Kt z)`` is an eigenvalue ``μ`` of the block matrix ``M = [A_{p−s} G(ω + s ωT)]``
(``p, s = −H .. H``, size ``2(2H+1)``). The depth ``a = 2/(Kt z μ)`` is real and positive
where ``z μ`` is: with ``θ = ωT`` that is the phase condition ``θ ≡ π + 2 arg μ (mod 2π)``,
``Re μ > 0``, and then ``a = 1/(Kt Re μ)`` (``|z| = 2 cos arg μ``). With ``H = 0``,
``M = (N/2π)[α]G`` and this is the zero-order solution of docs/theory.md §5 exactly.

Per spindle speed the chatter frequency is scanned over the chatter grid's range, on a grid
of ``band_points`` points per tooth-frequency band; the sign changes of the phase residual
along each eigenvalue branch are refined by regula falsi. Flip (period-doubling) limits,
``ω = ωT/2`` and ``z = 2``, are found separately with the harmonics ``(m + ½)ωT`` taken
symmetrically about zero, so that the matrix is similar to its complex conjugate and a flip
multiplier is exactly real: ``a = 1/(Kt μ)`` for each real ``μ > 0``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from lobes.cutting import Cutting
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

# Matrices per batched eig call: keeps the (n, m, m) complex temporaries near 10 MB.
_CHUNK_BYTES = 32_000_000
# A flip multiplier is taken as real when |Im μ| ≤ this × |μ| (the symmetric window makes
# it exactly real; this only absorbs rounding in eig).
_REAL_TOL = 1e-7
# A Hopf root within this many tooth frequencies of (k + ½)ωT whose depth the flip limit
# matches to _SAME_FLIP is that flip limit (see multi_frequency_boundary).
_HALF_TOL = 1e-3
_SAME_FLIP = 0.02
# Crossings refined (_hopf): those whose bracket ends reach this fraction of the best
# centred root's Re μ at their speed (measured: a root's Re μ is at most 1.25× its larger
# end's on the 1-DOF benchmark at a_e/D = 0.05 and on the Qiao & Tang spindle).
_PRUNE = 0.5
# Inverse iteration (_eigenvector): the shift's relative offset from the eigenvalue.
_SHIFT = 1e-10
# Regula-falsi (Illinois) steps refining each phase root in the chatter frequency.
_REFINE_STEPS = 6
# Convergence check (converged_boundary): evenly spaced check speeds per run of speeds, on
# top of the run's ends, the boundary's minima and both sides of every change of lobe; a
# chatter frequency moving by more than _LOBE_JUMP tooth frequencies between neighbouring
# speeds is a change of lobe.
_EVEN_CHECKS = 4
_LOBE_JUMP = 0.05


def directional_harmonics(
    cutting: Cutting, harmonics: int, depth: float = 0.0
) -> NDArray[np.complex128]:
    """Fourier coefficients ``A_r`` of the summed directional matrix over a tooth period,
    ``r = −harmonics .. harmonics`` (index ``r + harmonics``), shape (2H+1, 2, 2) [-].

    ``A(t) = Σ_r A_r e^{i r ωT t}``. With ``φ = Ωt`` and every tooth sweeping one pitch per
    tooth period, ``A_r = (N/2π) ∫_{φst}^{φex} a(φ) e^{−i r N φ} dφ`` in closed form
    (``a(φ)`` the per-tooth matrix of docs/theory.md §5); ``A_0 = (N/2π)[α]``. With a helix
    and the axial depth ``depth`` [m], the depth average of the matrix lagged by
    ``ψ(z) = 2z·tan β/D``: ``A_r·(1/b)∫₀ᵇ e^{−i r N ψ(z)} dz = A_r·(1 − e^{−i r N ψ_b})/(i r N
    ψ_b)``, ``ψ_b = 2b·tan β/D`` (docs/theory.md §6).
    """
    n = cutting.teeth
    p0, p1 = cutting.angles
    kr = cutting.kr
    r = np.arange(-harmonics, harmonics + 1)

    def integral(q: NDArray[np.float64]) -> NDArray[np.complex128]:
        """``∫_{φst}^{φex} e^{i q φ} dφ`` for integer ``q``."""
        with np.errstate(divide="ignore", invalid="ignore"):
            val = (np.exp(1j * q * p1) - np.exp(1j * q * p0)) / (1j * q)
        return np.where(q == 0, p1 - p0, val)

    q = -(r * n).astype(float)
    i0 = integral(q)
    ip, im = integral(q + 2), integral(q - 2)
    ic = 0.5 * (ip + im)  # ∫ cos2φ e^{iqφ}
    is_ = (ip - im) / 2j  # ∫ sin2φ e^{iqφ}
    a = np.empty((r.size, 2, 2), dtype=complex)
    a[:, 0, 0] = -(is_ + kr * (i0 - ic))
    a[:, 0, 1] = -((i0 + ic) + kr * is_)
    a[:, 1, 0] = (i0 - ic) - kr * is_
    a[:, 1, 1] = is_ - kr * (i0 + ic)
    if cutting.helix_angle > 0.0 and depth > 0.0:
        assert cutting.tool_diameter is not None
        psi = 2.0 * depth * np.tan(cutting.helix_angle) / cutting.tool_diameter
        x = r * n * psi
        with np.errstate(divide="ignore", invalid="ignore"):
            lag = np.where(r == 0, 1.0, -np.expm1(-1j * x) / (1j * x))
        a = a * lag[:, None, None]
    return np.asarray(a * (n / (2 * np.pi)), dtype=complex)


@dataclass(frozen=True)
class FrfTable:
    """A tool FRF tabulated at non-negative frequencies, interpolated linearly in real and
    imaginary parts; ``G(−ω) = conj G(ω)``, zero above the table.

    freq : ndarray, shape (n,), increasing, from 0 or above [rad/s]
    h : ndarray, shape (n, d, d) complex [m/N]; d = 2, or 1 for the one flexible direction
        of a tool that has only one (see :func:`multi_frequency_boundary`)
    """

    freq: NDArray[np.float64]
    h: NDArray[np.complex128]

    @classmethod
    def of(
        cls,
        frf: Callable[[NDArray[np.float64]], NDArray[np.complex128]],
        chatter_freq: NDArray[np.float64],
        top: float,
        extra_points: int = 8192,
    ) -> FrfTable:
        """Tabulate ``frf`` on ``chatter_freq`` [rad/s] plus ``extra_points`` evenly from 0 to
        ``top`` [rad/s] (the harmonics reach beyond the chatter grid)."""
        w = np.union1d(chatter_freq, np.linspace(0.0, top, extra_points))
        return cls(w, frf(w))

    def __call__(self, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
        """FRF at ``omega`` [rad/s] of any sign and shape, shape ``omega.shape + (d, d)``."""
        w = np.abs(omega).ravel()
        d = self.h.shape[1]
        g = np.empty((w.size, d, d), dtype=complex)
        for i in range(d):
            for j in range(d):
                col = self.h[:, i, j]
                g[:, i, j] = np.interp(w, self.freq, col.real, 0.0, 0.0) + 1j * np.interp(
                    w, self.freq, col.imag, 0.0, 0.0
                )
        g = np.where((np.ravel(omega) < 0)[:, None, None], g.conj(), g)
        return g.reshape((*np.shape(omega), d, d))


def _block_eigs(
    a_hat: NDArray[np.complex128],
    g: NDArray[np.complex128],
) -> NDArray[np.complex128]:
    """Eigenvalues of ``[A_{p−s} G_s]`` for each of n samples, shape (n, 2m).

    a_hat : shape (m, m, d, d), ``A_{p−s}`` at [p, s]; g : shape (n, m, d, d), ``G_s``.
    """
    n, m, d = g.shape[0], g.shape[1], g.shape[2]
    out = np.empty((n, d * m), dtype=complex)
    per = max(1, _CHUNK_BYTES // (16 * d * d * m * m))
    for c in range(0, n, per):
        blk = np.einsum("psik,nskj->npisj", a_hat, g[c : c + per], optimize=True)
        out[c : c + per] = np.linalg.eigvals(blk.reshape(-1, d * m, d * m))
    return out


def _centred(
    a_hat: NDArray[np.complex128], g: NDArray[np.complex128], mu: NDArray[np.complex128]
) -> NDArray[np.bool_]:
    """Per root (n,): True where the displacement of the eigenvector of ``mu`` is largest in
    the window's centre harmonic ``s = 0``. A root whose vibration sits in another harmonic
    ``s`` is the same chatter seen from a window off its centre, truncated unevenly; the scan
    also holds it at ``ω + s ωT``, centred, so only centred roots are kept."""
    n, m, d = g.shape[0], g.shape[1], g.shape[2]
    blk = np.einsum("psik,nskj->npisj", a_hat, g, optimize=True).reshape(n, d * m, d * m)
    force = _eigenvector(blk, mu).reshape(n, m, d)
    disp = np.einsum("nsij,nsj->nsi", g, force)
    size = np.linalg.norm(disp, axis=2)
    return np.asarray(np.argmax(size, axis=1) == m // 2)


def _eigenvector(blk: NDArray[np.complex128], mu: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """The eigenvector of each matrix (n, k, k) for its eigenvalue ``mu`` (n,), by two steps
    of inverse iteration shifted a hair off ``mu`` (a solve is ~10× cheaper than ``eig``
    with vectors, which took a fifth of a multi-frequency sweep on an AMB spindle); the
    full ``eig`` where a shifted matrix is singular all the same."""
    k = blk.shape[-1]
    shifted = blk - (mu * (1 + _SHIFT))[:, None, None] * np.eye(k)
    start = np.random.default_rng(k).standard_normal(k) + 0j
    try:
        v = np.linalg.solve(shifted, np.broadcast_to(start, (blk.shape[0], k))[..., None])
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        v = np.linalg.solve(shifted, v)[..., 0]
    except np.linalg.LinAlgError:
        val, vec = np.linalg.eig(blk)
        pick = np.argmin(np.abs(val - mu[:, None]), axis=1)
        return np.asarray(vec[np.arange(blk.shape[0]), :, pick])
    return np.asarray(v / np.linalg.norm(v, axis=1, keepdims=True))


def _toeplitz(a_r: NDArray[np.complex128], m: int) -> NDArray[np.complex128]:
    """``A_{p−s}`` for ``p, s = 0 .. m−1``, shape (m, m, d, d), from ``a_r`` of
    ``r = −(m−1) .. m−1`` (index ``r + m − 1``)."""
    p = np.arange(m)
    return np.asarray(a_r[p[:, None] - p[None, :] + m - 1], dtype=complex)


def _residual(theta: NDArray[np.float64], mu: NDArray[np.complex128]) -> NDArray[np.float64]:
    """Phase residual ``θ − π − 2 arg μ`` wrapped to (−π, π] [rad]."""
    return np.asarray(np.angle(-np.exp(1j * theta[..., None]) * np.conj(mu) ** 2), dtype=float)


def _scan_points(
    table: FrfTable,
    wt: NDArray[np.float64],
    w_lo: float,
    w_hi: float,
    band_points: int,
) -> tuple[NDArray[np.float64], NDArray[np.int_]]:
    """Chatter-frequency samples [rad/s] and their speed index, flat and sorted by (speed,
    frequency): ``band_points`` per tooth-frequency band ``wt`` [rad/s] (the delay phase
    turns by 2π per band) merged with a speed-independent set spaced evenly in the FRF's
    relative variation, so a resonance, where ``arg μ`` turns fast, is sampled as finely
    as a band."""
    inside = (table.freq >= w_lo) & (table.freq <= w_hi)
    f, h = table.freq[inside], table.h[inside]
    size = np.abs(h).sum(axis=(1, 2))
    step = np.abs(np.diff(h, axis=0)).sum(axis=(1, 2)) / np.maximum(
        0.5 * (size[1:] + size[:-1]), 1e-300
    )
    var = np.concatenate(([0.0], np.cumsum(step)))
    n_var = int(np.ceil(var[-1] / (2 * np.pi / band_points)))
    fixed = np.interp(np.linspace(0, var[-1], max(n_var, 2)), var, f)
    count = np.ceil((w_hi - w_lo) / (wt / band_points)).astype(int) + 1
    owner = np.repeat(np.arange(wt.size), count)
    start = np.repeat(np.cumsum(count) - count, count)
    frac = (np.arange(owner.size) - start) / np.repeat(count - 1, count)
    w = np.concatenate([w_lo + frac * (w_hi - w_lo), np.tile(fixed, wt.size)])
    owner = np.concatenate([owner, np.repeat(np.arange(wt.size), fixed.size)])
    order = np.lexsort((w, owner))
    return w[order], owner[order]


def _hopf(
    table: FrfTable,
    a_r: NDArray[np.complex128],
    harmonics: int,
    cutting: Cutting,
    speeds: NDArray[np.float64],
    w_lo: float,
    w_hi: float,
    band_points: int,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lowest phase-condition depth [m] and its chatter frequency [rad/s] per speed,
    shape (n_speed,) each (inf / nan where none)."""
    h = harmonics
    a_hat = _toeplitz(a_r, 2 * h + 1)
    s = np.arange(-h, h + 1)
    wt = cutting.teeth * speeds
    w, owner = _scan_points(table, wt, w_lo, w_hi, band_points)
    wt_o = wt[owner]

    def eigs(freq: NDArray[np.float64], tooth: NDArray[np.float64]) -> NDArray[np.complex128]:
        g = table(freq[:, None] + s[None, :] * tooth[:, None])
        return _block_eigs(a_hat, g)

    mu = eigs(w, wt_o)
    found = _crossings(w, owner, wt_o, mu)
    depth = np.full(speeds.size, np.inf)
    freq = np.full(speeds.size, np.nan)
    if found is None:
        return depth, freq
    k, bracket = found
    tooth, at_speed = wt_o[k], owner[k]
    # Refine the likeliest roots first: Re μ at the bracket's ends estimates 1/depth (the
    # root's Re μ measured at most 1.25× the larger end's). A crossing whose ends both lie
    # below half the best refined root's Re μ at its speed cannot set the limit there; the
    # others are refined, most promising first, until none is left.
    est = np.maximum(bracket[4].real, bracket[5].real)
    best = np.zeros(speeds.size)  # the highest Re μ of a centred root so far, per speed
    top = np.zeros(speeds.size)
    np.maximum.at(top, at_speed, est)
    todo = est >= _PRUNE * top[at_speed]
    done = np.zeros(k.size, dtype=bool)
    parts = []
    while todo.any():
        sel = np.flatnonzero(todo)
        x, mu_at = _refine(eigs, tooth[sel], *(b[sel] for b in bracket))
        g = table(x[:, None] + s[None, :] * tooth[sel][:, None])
        ok = (mu_at.real > 0) & _centred(a_hat, g, mu_at)
        a = np.where(ok, 1 / (cutting.kt * np.where(ok, mu_at.real, 1.0)), np.inf)
        parts.append((at_speed[sel], a, x))
        np.maximum.at(best, at_speed[sel], np.where(ok, mu_at.real, 0.0))
        done[sel] = True
        todo = ~done & (est >= _PRUNE * best[at_speed])
    owner_c, a_all, x_all = (np.concatenate(c) for c in zip(*parts, strict=True))
    _lowest_per_speed(owner_c, a_all, x_all, depth, freq)
    return depth, freq


def _crossings(
    w: NDArray[np.float64],
    owner: NDArray[np.int_],
    wt_o: NDArray[np.float64],
    mu: NDArray[np.complex128],
) -> tuple[NDArray[np.int_], tuple[NDArray[Any], ...]] | None:
    """Sign changes of the phase residual between neighbouring scan points of one speed,
    each eigenvalue paired with the nearest one at the next point: the scan index of each
    and its bracket (lo, hi, residuals, eigenvalues at both ends); None if there are none."""
    res = _residual(2 * np.pi * w / wt_o, mu)
    same = owner[1:] == owner[:-1]
    j = np.flatnonzero(same)
    dist = np.abs(mu[j][:, :, None] - mu[j + 1][:, None, :])
    nxt = np.argmin(dist, axis=2)
    r0 = res[j]
    r1 = np.take_along_axis(res[j + 1], nxt, axis=1)
    m1 = np.take_along_axis(mu[j + 1], nxt, axis=1)
    scale = np.max(np.abs(mu), axis=1)
    relevant = (mu[j].real > 0) & (np.abs(mu[j]) > 1e-6 * scale[j][:, None])
    cross = relevant & (r0 * r1 <= 0) & (np.abs(r0 - r1) < np.pi / 2)
    ci, cb = np.nonzero(cross)
    if ci.size == 0:
        return None
    k = j[ci]
    return k, (w[k], w[k + 1], r0[ci, cb], r1[ci, cb], mu[j][ci, cb], m1[ci, cb])


def _refine(
    eigs: Any,
    tooth: NDArray[np.float64],
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
    rl: NDArray[np.float64],
    rh: NDArray[np.float64],
    ml: NDArray[np.complex128],
    mh: NDArray[np.complex128],
) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """The root of the phase residual inside each bracket, by regula falsi (Illinois), the
    eigenvalue followed by continuity: the chatter frequency [rad/s] and its eigenvalue."""
    mu_at = ml
    x = lo
    for _ in range(_REFINE_STEPS):
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(rh != rl, rl / (rl - rh), 0.5)
        t = np.clip(t, 0.0, 1.0)
        x = lo + t * (hi - lo)
        guess = ml + t * (mh - ml)
        cand = eigs(x, tooth)
        pick = np.argmin(np.abs(cand - guess[:, None]), axis=1)
        mu_at = cand[np.arange(cand.shape[0]), pick]
        rx = _residual(2 * np.pi * x / tooth, mu_at[:, None])[:, 0]
        left = rx * rl > 0  # the root lies in [x, hi]
        # Illinois: halve the stale end's residual so the bracket shrinks from both sides.
        rh = np.where(left, rh * 0.5, rx)
        rl = np.where(left, rx, rl * 0.5)
        hi = np.where(left, hi, x)
        lo = np.where(left, x, lo)
        mh = np.where(left, mh, mu_at)
        ml = np.where(left, mu_at, ml)
    return x, mu_at


def _lowest_per_speed(
    owner_c: NDArray[np.int_],
    a: NDArray[np.float64],
    x: NDArray[np.float64],
    depth: NDArray[np.float64],
    freq: NDArray[np.float64],
) -> None:
    """Per speed, the lowest depth ``a`` [m] of its roots and their chatter frequency ``x``
    [rad/s], into ``depth`` and ``freq`` (updated in place)."""
    order = np.lexsort((a, owner_c))
    owner_c, a, x = owner_c[order], a[order], x[order]
    head = np.ones(owner_c.size, dtype=bool)
    head[1:] = owner_c[1:] != owner_c[:-1]
    depth[owner_c[head]] = a[head]
    freq[owner_c[head]] = np.where(np.isfinite(a[head]), x[head], np.nan)


def _flip(
    table: FrfTable,
    cutting: Cutting,
    speeds: NDArray[np.float64],
    w_lo: float,
    w_hi: float,
    harmonics: int,
    keep: NDArray[np.int_],
    depth_at: float = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lowest flip depth [m] and its chatter frequency (the half-integer harmonic of the
    largest |G| on the chatter grid's range) [rad/s] per speed, shape (n_speed,) each.

    The harmonics ``±(m + ½)ωT`` cover ``[w_lo − HωT, w_hi + HωT]`` (and everything below
    when that reaches zero), symmetric about zero, so the spectrum is closed under complex
    conjugation and a period-doubling multiplier is exactly real.
    """
    n = cutting.teeth
    depth = np.full(speeds.size, np.inf)
    freq = np.full(speeds.size, np.nan)
    wt = n * speeds
    top = np.floor((w_hi + harmonics * wt) / wt - 0.5).astype(int)  # largest m
    bottom = np.maximum(np.ceil((w_lo - harmonics * wt) / wt - 0.5), 0).astype(int)
    # Group speeds by their window (m = bottom .. top) so each group is one batched eig.
    keys = np.stack([bottom, top], axis=1)
    uniq, inverse = np.unique(keys, axis=0, return_inverse=True)
    for g, (b, t) in enumerate(uniq):
        if t < b:
            continue
        idx = np.flatnonzero(inverse.ravel() == g)
        half = np.arange(b, t + 1) + 0.5
        orders = np.concatenate([-half[::-1], half])  # harmonic numbers (m + ½), symmetric
        rr = orders[:, None] - orders[None, :]  # integer differences p − s
        r_max = int(np.max(np.abs(rr)))
        a_r = _kept(directional_harmonics(cutting, r_max, depth_at), keep)
        a_hat = a_r[np.rint(rr).astype(int) + r_max]
        gs = table(orders[None, :] * wt[idx][:, None])
        mu = _block_eigs(a_hat, gs)
        real = (np.abs(mu.imag) <= _REAL_TOL * np.abs(mu)) & (mu.real > 0)
        best = np.max(np.where(real, mu.real, 0.0), axis=1)
        found = best > 0
        depth[idx[found]] = 1 / (cutting.kt * best[found])
        # Report the half-integer harmonic nearest the chatter range's largest response.
        mag = np.abs(np.diagonal(gs, axis1=-2, axis2=-1)).sum(axis=-1)
        pick = orders[np.argmax(np.where(orders[None, :] > 0, mag, -1.0), axis=1)]
        freq[idx[found]] = (pick * wt[idx])[found]
    return depth, freq


def _flexible(table: FrfTable) -> NDArray[np.int_]:
    """The directions (0 = x, 1 = y) in which the tool moves: both, unless the FRF's row
    and column of one are zero at every frequency."""
    moving = [i for i in range(2) if np.any(table.h[:, i, :]) or np.any(table.h[:, :, i])]
    return np.array(moving or [0, 1])


def _kept(a: NDArray[np.complex128], keep: NDArray[np.int_]) -> NDArray[np.complex128]:
    """The rows and columns ``keep`` of the trailing 2×2 of ``a``."""
    return np.asarray(a[..., keep, :][..., keep], dtype=complex)


def multi_frequency_boundary(
    table: FrfTable,
    cutting: Cutting,
    spindle_speed: NDArray[np.float64],
    chatter_range: tuple[float, float],
    harmonics: int,
    band_points: int = 24,
    progress: Callable[[int, int], None] | None = None,
    depth_at: float = 0.0,
) -> Boundary:
    """Multi-frequency boundary on ``spindle_speed`` [rad/s], shape (n_speed,).

    table : the tool FRF (milling frame); chatter_range : ``(w_lo, w_hi)`` [rad/s], the range
    scanned for the chatter frequency; harmonics : H, the harmonics ``−H .. H`` of ``A(t)``
    kept (0 gives the zero-order solution, with no flip limits); band_points : samples of the
    chatter frequency per tooth-frequency band before refinement; ``progress(done, total)``
    is called after each chunk of speeds; ``depth_at`` [m]: the axial depth that sets a
    helix's directional harmonics (:func:`directional_harmonics`; no effect without a helix).
    Returns a Boundary with ``kind`` 'hopf' | 'flip' | '' and ``lobe`` −1.
    """
    grid = np.asarray(spindle_speed, dtype=float)
    w_lo, w_hi = chatter_range
    # A tool flexible in one direction only: G = g e eᵀ, and the nonzero eigenvalues of
    # [A_{p−s} G_s] are those of [eᵀA_{p−s}e g_s], half the size (an eight of the eig).
    keep = _flexible(table)
    table = FrfTable(table.freq, _kept(table.h, keep))
    a_r = _kept(directional_harmonics(cutting, 2 * harmonics, depth_at), keep)
    depth = np.full(grid.size, np.inf)
    freq = np.full(grid.size, np.nan)
    # Speeds per chunk: the scan's pairing array holds (2m)² complex per sample.
    m2 = (2 * (2 * harmonics + 1)) ** 2
    per_speed = band_points * (w_hi - w_lo) / (cutting.teeth * max(grid.min(), 1e-9)) + 400
    step = max(1, int(_CHUNK_BYTES * 4 // (16 * m2 * per_speed)))
    for c in range(0, grid.size, step):
        part = slice(c, c + step)
        depth[part], freq[part] = _hopf(
            table, a_r, harmonics, cutting, grid[part], w_lo, w_hi, band_points
        )
        if progress is not None:
            progress(min(c + step, grid.size), grid.size)
    kind = np.where(np.isfinite(depth), "hopf", "").astype("<U4")
    if harmonics > 0:
        d_flip, f_flip = _flip(table, cutting, grid, w_lo, w_hi, harmonics, keep, depth_at)
        # A Hopf root at a half-integer harmonic is the flip seen through the window centred
        # on it, which is not symmetric: it lands a hair off (k + ½)ωT (2e-6 ωT at H = 10 on
        # the 1-DOF benchmark at a_e/D = 0.05) with a slightly different depth (0.1%). The
        # symmetric window is the exact form of that limit, so it is taken there.
        frac = np.mod(freq / (cutting.teeth * grid), 1.0)
        at_half = np.abs(frac - 0.5) < _HALF_TOL
        same = at_half & (d_flip <= depth * (1 + _SAME_FLIP))
        flip = (d_flip < depth) | same
        depth = np.where(flip, d_flip, depth)
        freq = np.where(flip, f_flip, freq)
        kind[flip] = "flip"
    lobe = np.full(grid.size, -1, dtype=int)
    return Boundary(grid, depth, freq, lobe, kind=kind)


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
