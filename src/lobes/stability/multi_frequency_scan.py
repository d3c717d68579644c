"""Multi-frequency stability boundary at fixed harmonics (Budak & Altintas 1998; Merdol &
Altintas 2004).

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

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from lobes.cutting import Cutting
from lobes.stability.multi_frequency_hill import FrfTable, directional_harmonics
from lobes.stability.results import Boundary

__all__ = [
    "multi_frequency_boundary",
]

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
