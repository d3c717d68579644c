"""Reference implementations in the style of the public lobe codes, kept as speed baselines.

Neither is used by ``lobes``; ``benchmarks/run.py`` times them against the package and checks
that they agree with it, so a speed ratio always compares equal answers.

- :func:`zoa_per_point`: the zero-order solution the way the public MATLAB and Python
  scripts write it: a loop over chatter frequencies with a 2×2 ``eig`` per point, then a
  loop over lobes that maps each lobe onto the spindle-speed grid.
- :func:`classic_sdm_critical_depth`: a straightforward port of the classic 1-DOF
  semi-discretization code (Insperger & Stépán 2002, 2004; zeroth order): per depth, one
  ``expm`` and one dense ``(m+2)×(m+2)`` product per step to build the monodromy matrix.
"""

from __future__ import annotations

import itertools

import numpy as np
import scipy.linalg
from numpy.typing import NDArray
from scipy.optimize import brentq

from lobes.cutting import Cutting


def zoa_per_point(
    frf: NDArray[np.complex128],
    chatter_freq: NDArray[np.float64],
    cutting: Cutting,
    n_lobes: int,
    spindle_speed: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Boundary depth [m] on ``spindle_speed`` (n_speed,) [rad/s], inf where no lobe.

    frf : (n_freq, 2, 2) [m/N] milling frame; chatter_freq : (n_freq,) [rad/s].
    Same mathematics as :func:`lobes.stability.zoa.zoa_lobes` +
    :func:`lobes.stability.zoa.lobe_boundary`
    (both eigenvalues, branches labelled by continuity, interpolation in ``1/b`` along each
    lobe curve), written point by point.
    """
    n_freq = chatter_freq.size
    alpha = cutting.alpha
    lam = np.empty((n_freq, 2), dtype=complex)
    for i in range(n_freq):  # one 2×2 eigenproblem per chatter frequency
        ev = np.linalg.eigvals(alpha @ frf[i])
        if i > 0:
            same = abs(ev[0] - lam[i - 1, 0]) + abs(ev[1] - lam[i - 1, 1])
            cross = abs(ev[1] - lam[i - 1, 0]) + abs(ev[0] - lam[i - 1, 1])
            if cross < same:
                ev = ev[::-1]
        lam[i] = ev
    big = -1.0 / lam
    kappa = big.imag / big.real
    depth = -(2 * np.pi / (cutting.teeth * cutting.kt)) * big.real * (1 + kappa**2)
    depth[~(depth > 0)] = np.nan
    phase = np.pi - 2 * np.arctan(kappa)

    best = np.full(spindle_speed.size, np.inf)
    for k in range(n_lobes):  # one lobe at a time
        period = (phase + 2 * np.pi * k) / chatter_freq[:, None]
        speed = 2 * np.pi / (cutting.teeth * period)
        for br in range(2):
            s, inv = speed[:, br], 1 / depth[:, br]
            # Cut the curve into runs monotone in speed with no missing point; np.interp on
            # each run interpolates along the curve, as the package does per segment.
            step = np.sign(np.diff(s))
            breaks = np.flatnonzero((step[1:] != step[:-1]) | ~np.isfinite(inv[1:-1]))
            edges = np.concatenate([[0], breaks + 1, [n_freq - 1]])
            for lo, hi in itertools.pairwise(edges):
                run = slice(lo, hi + 1)
                if not (np.isfinite(inv[lo]) and np.isfinite(inv[hi])) or hi == lo:
                    continue
                xs, ys = s[run], inv[run]
                if xs[0] > xs[-1]:
                    xs, ys = xs[::-1], ys[::-1]
                on = (spindle_speed >= xs[0]) & (spindle_speed <= xs[-1])
                if on.any():
                    b = 1 / np.interp(spindle_speed[on], xs, ys)
                    best[on] = np.minimum(best[on], b)
    return best


def _classic_h(cutting: Cutting, tau: float, steps: int, n_int: int = 40) -> NDArray[np.float64]:
    """Step averages of the specific force variation ``h(t)`` [N/m² per m of depth]."""
    phi_st, phi_ex = cutting.angles
    kt, kn = cutting.kt, cutting.kr * cutting.kt
    dt = tau / steps
    h = np.zeros(steps)
    for i in range(steps):
        for j in range(cutting.teeth):
            for sub in range(n_int):
                t = i * dt + sub * dt / n_int
                phi = np.mod(
                    2 * np.pi * t / (cutting.teeth * tau) + j * 2 * np.pi / cutting.teeth, 2 * np.pi
                )
                if phi_st <= phi <= phi_ex:
                    h[i] += (kt * np.cos(phi) + kn * np.sin(phi)) * np.sin(phi) / n_int
    return h


def classic_sdm_radius(
    h: NDArray[np.float64], tau: float, depth: float, wn: float, zeta: float, mass: float
) -> float:
    """Spectral radius of the classic zeroth-order SD monodromy matrix at one depth [m]."""
    m = h.size
    dt = tau / m
    d = np.zeros((m + 2, m + 2))
    d[3:, 2:-1] = np.eye(m - 1)  # shift the delayed positions down by one slot
    d[2, 0] = 1.0
    fi = np.eye(m + 2)
    for i in range(m):
        a = np.array([[0.0, 1.0], [-(wn**2) - depth * h[i] / mass, -2 * zeta * wn]])
        b = np.array([[0.0, 0.0], [depth * h[i] / mass, 0.0]])
        p = scipy.linalg.expm(a * dt)
        r = (p - np.eye(2)) @ np.linalg.inv(a) @ b
        d[:2, :2] = p
        d[:2, m] = 0.5 * r[:, 0]
        d[:2, m + 1] = 0.5 * r[:, 0]
        fi = d @ fi
    return float(np.max(np.abs(np.linalg.eigvals(fi))))


def classic_sdm_critical_depth(
    cutting: Cutting,
    spindle_speed: float,
    wn: float,
    zeta: float,
    stiffness: float,
    steps: int = 40,
    depth_max: float = 10e-3,
    scan: int = 24,
    scan_low: float = 1e-3,
    rtol: float = 1e-4,
) -> float:
    """Critical depth [m] of the 1-DOF (x only) tool at ``spindle_speed`` [rad/s].

    The same depth search as :func:`lobes.stability.sdm.sdm_boundary` (geometric scan, then
    brentq to ``rtol``), so only the construction of the monodromy matrix differs.
    """
    tau = 2 * np.pi / (cutting.teeth * spindle_speed)
    mass = stiffness / wn**2
    h = _classic_h(cutting, tau, steps)

    def excess(a: float) -> float:
        return classic_sdm_radius(h, tau, a, wn, zeta, mass) - 1.0

    depths = depth_max * np.geomspace(scan_low, 1.0, scan)
    prev = depths[0]
    if excess(prev) >= 0:
        return float(prev)
    for a in depths[1:]:
        if excess(a) >= 0:
            return float(brentq(excess, prev, a, rtol=rtol))
        prev = a
    return np.inf
