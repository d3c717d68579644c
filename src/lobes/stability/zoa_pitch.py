"""Zero-order stability of a variable-pitch cutter (Altintas, Engin & Budak 1999).

Tooth ``j`` regenerates against the surface tooth ``j+1`` left ``τ_j = pitch_j/Ω`` earlier.
Every tooth sweeps the same immersion arc, so each one's directional matrix averages to
``[α]/(2π)`` over a revolution, and the zero-order characteristic equation is (docs/theory.md
§5, "Variable pitch")

    det[I − (b·Kt/(4π))·S(ω, Ω)·[α]·G(iω)] = 0,   S = Σ_j (1 − e^{−iω τ_j}),

which for equal pitches is the uniform cutter's ``N(1 − e^{−iωT})``. With ``λ(ω)`` an
eigenvalue of ``[α]·G(iω)`` it reads ``b = 4π/(Kt·S·λ)``, and a real depth needs
``Im(S·λ) = 0``. The phase of ``S`` is not a single ``ωT``, so the lobes are not explicit in
the speed; at each spindle speed of the grid the roots in ω of ``Im(S(ω, Ω)·λ(ω))`` are found
on the chatter-frequency grid (sign changes, refined by linear interpolation between the two
grid points), ``b = 4π/(Kt·Re(S·λ))`` there, and the boundary is the least positive ``b``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from lobes.cutting import Cutting
from lobes.stability.results import Boundary
from lobes.stability.zoa import alpha_g_roots, swapped

__all__ = ["pitch_boundary", "pitch_sum"]

# Spindle speeds per batch: the (speeds, frequencies) arrays stay near 10⁶ entries.
_BATCH_ENTRIES = 1_000_000


def pitch_sum(
    chatter_freq: NDArray[np.float64],
    spindle_speed: NDArray[np.float64],
    pitches: NDArray[np.float64],
) -> NDArray[np.complex128]:
    """``S = Σ_j (1 − e^{−iω·pitch_j/Ω})``, shape (n_speed, n_freq).

    chatter_freq (n_freq,) [rad/s], spindle_speed (n_speed,) [rad/s], pitches (N,) [rad].
    """
    tau = pitches[None, :] / spindle_speed[:, None]  # (n_speed, N) [s]
    phase = chatter_freq[None, :, None] * tau[:, None, :]
    return np.asarray(np.sum(1.0 - np.exp(-1j * phase), axis=-1), dtype=complex)


def pitch_boundary(
    frf: NDArray[np.complex128],
    chatter_freq: NDArray[np.float64],
    cutting: Cutting,
    spindle_speed: NDArray[np.float64],
    progress: Callable[[int, int], None] | None = None,
) -> Boundary:
    """Zero-order boundary of a variable-pitch cutter on ``spindle_speed`` [rad/s], (n_speed,).

    frf : (n_freq, 2, 2) the structure's FRF in the milling frame [m/N]
    chatter_freq : (n_freq,) [rad/s], positive and increasing
    Depth [m] is inf where no root lies in the chatter-frequency range; ``lobe`` is −1 (the
    lobes have no number: no single delay).
    """
    big, small = alpha_g_roots(
        cutting.alpha, frf[:, 0, 0], frf[:, 0, 1], frf[:, 1, 0], frf[:, 1, 1]
    )
    flipped = swapped(big, small)
    lam = np.stack([np.where(flipped, small, big), np.where(flipped, big, small)])  # (2, F)
    n = spindle_speed.size
    depth = np.full(n, np.inf)
    chatter = np.full(n, np.nan)
    per = max(1, _BATCH_ENTRIES // max(1, chatter_freq.size * cutting.teeth))
    for start in range(0, n, per):
        sl = slice(start, min(n, start + per))
        s = pitch_sum(chatter_freq, spindle_speed[sl], cutting.pitches)  # (B, F)
        f = s[:, None, :] * lam[None]  # (B, 2, F)
        im, re = f.imag, f.real
        cross = (np.sign(im[..., :-1]) * np.sign(im[..., 1:]) <= 0) & (im[..., :-1] != im[..., 1:])
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(cross, im[..., :-1] / (im[..., :-1] - im[..., 1:]), np.nan)
            re_at = re[..., :-1] + t * (re[..., 1:] - re[..., :-1])
            b = np.where(cross & (re_at > 0), 4 * np.pi / (cutting.kt * re_at), np.inf)
        b = np.where(np.isfinite(b), b, np.inf).reshape(b.shape[0], -1)  # (B, 2(F−1))
        k = np.argmin(b, axis=1)
        best = b[np.arange(b.shape[0]), k]
        w0 = chatter_freq[:-1][k % (chatter_freq.size - 1)]
        w1 = chatter_freq[1:][k % (chatter_freq.size - 1)]
        tk = t.reshape(t.shape[0], -1)[np.arange(b.shape[0]), k]
        depth[sl] = best
        chatter[sl] = np.where(np.isfinite(best), w0 + tk * (w1 - w0), np.nan)
        if progress is not None:
            progress(min(n, start + per), n)
    return Boundary(spindle_speed, depth, chatter, np.full(n, -1, dtype=int))
