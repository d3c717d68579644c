"""Zero-order stability with process damping: a depth-dependent FRF, solved per speed.

The tooth-period mean of the process-damping force is a viscous damping ``C_p(b, Ω)``
(:func:`lobes.cutting.process_damping_matrix`) that adds to the structure's, so the FRF the
zero-order solution sees is ``G_pd(iω) = (G⁻¹ + iω·C_p)⁻¹ = (I + iω·G·C_p)⁻¹·G`` (the second
form needs no inverse of G: a structure with one rigid direction is fine). The limit then
depends on itself: at each spindle speed the depth ``b*`` solves ``b* = b_lim(b*)``, with
``b_lim(b)`` the zero-order limit at that speed on ``G_pd`` (docs/theory.md §5).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.optimize
from numpy.typing import NDArray

from lobes.cutting import Cutting, process_damping_matrix
from lobes.stability.results import ABOVE_DEPTH_MAX, Boundary
from lobes.stability.zoa import lobe_boundary, zoa_lobes

__all__ = ["damped_frf", "process_damped_boundary"]

# Upward scan for the first depth where b_lim(b) < b: each step multiplies b by this.
# b_lim grows with b (more damping, higher limit), so the first sign change brackets the
# smallest fixed point; 1.1 keeps a tangency (two roots within a step) unlikely.
_SCAN_FACTOR = 1.1
_XTOL = 1e-13  # [m], absolute tolerance of the bracketed root (1e-10 mm)
_RTOL = 1e-12


def damped_frf(
    frf: NDArray[np.complex128],
    chatter_freq: NDArray[np.float64],
    cutting: Cutting,
    depth: float,
    spindle_speed: float,
) -> NDArray[np.complex128]:
    """``(I + iω·G·C_p)⁻¹·G`` at each chatter frequency, shape (n_freq, 2, 2) [m/N].

    frf : (n_freq, 2, 2) the structure's FRF G in the milling frame [m/N]
    chatter_freq : (n_freq,) [rad/s]; depth [m]; spindle_speed [rad/s]
    """
    cp = process_damping_matrix(cutting, depth, spindle_speed)
    if not cp.any():
        return frf
    # (I + iω G C_p)⁻¹ by its adjugate, elementwise: a batched solve of the 2×2 systems
    # took 5× the rest of an evaluation (zoa_lobes and lobe_boundary) on 20,000 frequencies.
    jw = 1j * chatter_freq
    g00, g01, g10, g11 = frf[:, 0, 0], frf[:, 0, 1], frf[:, 1, 0], frf[:, 1, 1]
    a = 1.0 + jw * (g00 * cp[0, 0] + g01 * cp[1, 0])
    b = jw * (g00 * cp[0, 1] + g01 * cp[1, 1])
    c = jw * (g10 * cp[0, 0] + g11 * cp[1, 0])
    d = 1.0 + jw * (g10 * cp[0, 1] + g11 * cp[1, 1])
    det = a * d - b * c
    out = np.empty(frf.shape, dtype=complex)
    out[:, 0, 0] = (d * g00 - b * g10) / det
    out[:, 0, 1] = (d * g01 - b * g11) / det
    out[:, 1, 0] = (a * g10 - c * g00) / det
    out[:, 1, 1] = (a * g11 - c * g01) / det
    return out


def process_damped_boundary(
    frf: NDArray[np.complex128],
    chatter_freq: NDArray[np.float64],
    cutting: Cutting,
    n_lobes: int,
    spindle_speed: NDArray[np.float64],
    depth_max: float,
    progress: Callable[[int, int], None] | None = None,
) -> Boundary:
    """Zero-order boundary with process damping on ``spindle_speed`` [rad/s], (n_speed,).

    At each speed the limit ``b*`` is the smallest root of ``b_lim(b) − b`` (``b_lim``: the
    zero-order limit at that speed on :func:`damped_frf`): from ``b_lim(0)`` (no process
    damping) the depth is scanned upward by ``_SCAN_FACTOR`` to the first ``b_lim(b) < b``,
    then the bracket is closed by Brent's method. Depth [m] is inf where no lobe reaches
    (``kind`` '') or where the cut is still stable at ``depth_max`` [m] (``kind``
    ``ABOVE_DEPTH_MAX``; the limit may lie above it, or no depth chatters at that speed).

    frf : (n_freq, 2, 2) the structure's FRF in the milling frame [m/N]
    chatter_freq : (n_freq,) [rad/s], positive and increasing
    progress : optional ``progress(done, total)``, called after each speed
    """
    n = spindle_speed.size
    depth = np.full(n, np.inf)
    chatter = np.full(n, np.nan)
    lobe = np.full(n, -1, dtype=int)
    kind = np.full(n, "", dtype=f"<U{len(ABOVE_DEPTH_MAX)}")
    for i, speed in enumerate(spindle_speed):
        if progress is not None and i:
            progress(i, n)
        grid = np.array([float(speed)])

        def solve(b: float, grid: NDArray[np.float64] = grid) -> Boundary:
            g = damped_frf(frf, chatter_freq, cutting, b, float(grid[0]))
            return lobe_boundary(zoa_lobes(g, chatter_freq, cutting, n_lobes), grid)

        def gap(b: float) -> float:
            return float(solve(b).depth_limit[0]) - b

        lo = float(solve(0.0).depth_limit[0])
        if not np.isfinite(lo):
            continue
        if lo > depth_max:
            kind[i] = ABOVE_DEPTH_MAX
            continue
        hi = lo
        g_hi = gap(hi)
        while g_hi > 0.0 and hi <= depth_max:
            lo, hi = hi, hi * _SCAN_FACTOR
            g_hi = gap(hi)
        if g_hi > 0.0:
            kind[i] = ABOVE_DEPTH_MAX
            continue
        root = hi if g_hi == 0.0 else scipy.optimize.brentq(gap, lo, hi, xtol=_XTOL, rtol=_RTOL)
        at = solve(float(root))
        depth[i] = float(root)
        chatter[i] = at.chatter_freq[0]
        lobe[i] = at.lobe[0]
    if progress is not None:
        progress(n, n)
    return Boundary(spindle_speed, depth, chatter, lobe, kind=kind, depth_max=depth_max)
