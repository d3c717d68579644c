"""Closed-loop roots of many candidates at many rotor speeds, from one eigenproblem each.

The gyroscopic term of the loop ``A(Ω) = A0 + Ω A1`` acts on the tilt velocities only, so
in the complex (x + iy) half of an isotropic loop it is of rank one, ``A1 = u vᴴ``. With
``A0 = V diag(λ) V⁻¹`` (once per candidate), the roots at a rotor speed Ω are the zeros of
the secular function ``f(s) = 1 − Ω Σ_i r_i/(s − λ_i)``, ``r_i = (vᴴV)_i (V⁻¹u)_i``
(``det(sI − A0 − Ω u vᴴ) = det(sI − A0) f(s)``). They are found by Aberth–Ehrlich
iterations on every candidate at once, continued from one rotor speed to the next: a
few elementwise passes over (candidate × root × root) arrays instead of one dense
eigenproblem per (candidate, rotor speed), which cost ~30 % of the batch before.

Roots with ``|Ω_max r_i|`` below 1e-13 ``|λ_i|`` do not move (the translation modes of a
spindle with symmetric bearings): they are kept as ``λ_i``. Where the iteration does not
converge, or the roots do not sum to the trace of ``A(Ω)``, that (candidate, speed) falls
back to ``numpy.linalg.eigvals``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["closed_loop_roots"]

_MAX_ITERATIONS = 40
_STEP_TOL = 1e-8
"""A root is converged once its Aberth correction is below this fraction of it: the
iteration converges quadratically near a simple root, so after that correction the root
is good to ~1e-16 (on 256 candidates × 13 speeds of the Qiao design problem the least
damping ratio agrees with dense eigvals of the same blocks to 5e-12 at 1e-6 or 1e-10)."""
_FIXED = 1e-13
_TRACE_TOL = 1e-10


def closed_loop_roots(
    a0: NDArray[np.complex128], a1: NDArray[np.complex128], speeds: NDArray[np.float64]
) -> NDArray[np.complex128]:
    """Eigenvalues (n_c, n_r, n) [rad/s] of ``a0[c] + speeds[r] a1``; ``a0`` (n_c, n, n),
    ``a1`` (n, n) [SI], ``speeds`` (n_r,) [rad/s], increasing. In no particular order."""
    _, sv, vh = np.linalg.svd(a1)
    top = np.abs(speeds).max()
    # a block the rotor speed does not reach (shifts below the rounding of a0's entries)
    if top * sv[0] <= 1e-13 * max(np.abs(a0).max(), 1.0):
        return np.repeat(np.linalg.eigvals(a0)[:, None, :], speeds.size, axis=1)
    if sv[1] > 1e-12 * sv[0]:  # not of rank one: one eigenproblem per speed
        return np.asarray(np.linalg.eigvals(a0[:, None] + speeds[:, None, None] * a1))
    v = vh[0].conj()
    u = a1 @ v  # a1 = u vᴴ, as vᴴv = 1
    lam, vec = np.linalg.eig(a0)
    r = (v.conj() @ vec) * np.linalg.solve(vec, np.broadcast_to(u, lam.shape)[..., None])[..., 0]
    moving = np.abs(top * r) > _FIXED * np.abs(lam)
    out = np.empty((lam.shape[0], speeds.size, lam.shape[1]), dtype=complex)
    count = moving.sum(axis=1)
    for m in np.unique(count):
        idx = np.flatnonzero(count == m)
        order = np.argsort(~moving[idx], axis=1, kind="stable")  # moving roots first
        lam_s = np.take_along_axis(lam[idx], order, 1)
        out[idx] = lam_s[:, None, :]
        if m:
            out[idx, :, :m] = _continued(
                lam_s[:, :m], np.take_along_axis(r[idx], order, 1)[:, :m], speeds
            )
    _check(out, a0, a1, speeds)
    return out


def _continued(
    lam: NDArray[np.complex128], r: NDArray[np.complex128], speeds: NDArray[np.float64]
) -> NDArray[np.complex128]:
    """Zeros (n_c, n_r, m) of the secular functions of poles ``lam`` and residues ``r``
    (n_c, m) at every speed; nan where one did not converge. Each speed's iteration
    starts from the roots extrapolated along the speeds so far, from ``(0, λ)`` with
    slope ``r`` (the first-order shift): two iterations instead of four from the last
    roots alone."""
    out = np.empty((lam.shape[0], speeds.size, lam.shape[1]), dtype=complex)
    c_prev, z_prev, slope = 0.0, lam, r  # the last known roots and their rate [rad/s per rad/s]
    for j, c in enumerate(speeds):
        if c == 0:
            out[:, j] = lam
            c_prev, z_prev, slope = 0.0, lam, r
            continue
        z, done = _aberth(lam, r, float(c), z_prev + (c - c_prev) * slope)
        out[:, j] = np.where(done, z, np.nan)
        # a root that did not converge restarts from the first order in Ω
        slope = np.where(done, (z - z_prev) / (c - c_prev), r)
        z_prev = np.where(done, z, lam + c * r)
        c_prev = float(c)
    return out


def _aberth(
    lam: NDArray[np.complex128], r: NDArray[np.complex128], c: float, z: NDArray[np.complex128]
) -> tuple[NDArray[np.complex128], NDArray[np.bool_]]:
    """Aberth–Ehrlich iterations on ``p(s) = Π(s − λ_i) f(s)`` from guesses ``z`` (n_c, m):
    ``z_k −= 1/(p'/p(z_k) − Σ_{j≠k} 1/(z_k − z_j))``, with
    ``p'/p = Σ_i 1/(s − λ_i) + c Σ_i r_i/(s − λ_i)² / f(s)``. Returns roots and converged.

    Only the candidates with a root still unconverged iterate; the sums over poles are
    stacked matrix–vector products (~4× faster than a product and a sum on these small
    stacks)."""
    z = z.copy()
    done = np.zeros(z.shape, dtype=bool)
    act = np.arange(z.shape[0])
    diag = np.arange(z.shape[1])
    ones = np.ones((z.shape[1], 1))
    for _ in range(_MAX_ITERATIONS):
        za, ra, dn = z[act], r[act][:, :, None], done[act]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            d = np.reciprocal(za[:, :, None] - lam[act][:, None, :])
            f = 1 - c * (d @ ra)[..., 0]
            log_der = (d @ ones)[..., 0] + c * ((d * d) @ ra)[..., 0] / f
            dz = za[:, :, None] - za[:, None, :]
            dz[:, diag, diag] = np.inf  # no self-repulsion: 1/∞ = 0
            step = 1 / (log_der - (np.reciprocal(dz, out=dz) @ ones)[..., 0])
        # a non-finite step is no step: on a root hit exactly (f = 0) it is converged, on a
        # pole it stays unconverged and falls back to eigvals
        ok = np.isfinite(step)
        za = np.where(dn | ~ok, za, za - step)
        dn |= np.where(ok, np.abs(step) <= _STEP_TOL * np.abs(za), f == 0)
        z[act], done[act] = za, dn
        act = act[~dn.all(axis=1)]
        if not act.size:
            break
    return z, done


def _check(
    out: NDArray[np.complex128],
    a0: NDArray[np.complex128],
    a1: NDArray[np.complex128],
    speeds: NDArray[np.float64],
) -> None:
    """Replace, in place, the roots of every (candidate, speed) that did not converge or
    do not sum to ``tr A(Ω)`` (a root found twice, one missed) by ``eigvals``."""
    trace = np.trace(a0, axis1=1, axis2=2)[:, None] + speeds[None, :] * np.trace(a1)
    with np.errstate(invalid="ignore"):
        err = np.abs(out.sum(axis=-1) - trace)
        bad = ~(err <= _TRACE_TOL * np.abs(out).sum(axis=-1))
    c_bad, r_bad = np.nonzero(bad)
    if c_bad.size:
        out[c_bad, r_bad] = np.linalg.eigvals(a0[c_bad] + speeds[r_bad, None, None] * a1)
