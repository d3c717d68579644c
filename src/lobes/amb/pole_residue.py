"""Numerical kernels of the AMB closed loop: first-order low passes, the Padé realization
of the loop delay, and the pole–residue form of a state space's FRF (docs/theory.md §4).

Without a delay the closed loop is a finite state space, so one eigen-decomposition per
rotor speed gives ``G(iω) = Σ_k R_k/(iω − λ_k)``: a sum over poles instead of a 4×4 solve
per frequency.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "companion_realization",
    "low_pass",
    "pade_channels",
    "pade_coefficients",
    "pole_residue",
    "sum_of_poles",
]  # internal to lobes.amb

POLE_BLOCK = 32768
"""Frequencies × states per block of the pole–residue sum: ``1/(iω − λ)`` is at most
``POLE_BLOCK`` complex numbers (512 kB), cache-sized."""


def low_pass(omega: NDArray[np.float64], corner: float | None) -> NDArray[np.complex128]:
    if corner is None:
        return np.ones(omega.shape, dtype=complex)
    return np.asarray(corner / (1j * omega + corner), dtype=np.complex128)


def pade_coefficients(order: int) -> tuple[list[float], list[float]]:
    """Numerator and denominator of the Padé approximant of ``e^{−s}`` (delay 1 s), highest
    power first, normalized to a monic denominator: the coefficients of ``control.pade(1,
    order)``, by the same recurrence (Golub & van Loan, Alg. 11.3.1), without importing
    python-control (seconds: it imports matplotlib)."""
    num = [0.0] * (order + 1)
    den = [0.0] * (order + 1)
    num[-1] = den[-1] = 1.0
    cn = cd = 1.0
    for k in range(1, order + 1):
        cn *= -1.0 * (order - k + 1) / (2 * order - k + 1) / k
        cd *= 1.0 * (order - k + 1) / (2 * order - k + 1) / k
        num[order - k] = cn
        den[order - k] = cd
    lead = den[0]
    return [x / lead for x in num], [x / lead for x in den]


def companion_realization(
    num: list[float], den: list[float]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(A, B, C, D)`` of the proper SISO ``num/den`` (highest power first, equal degrees)
    in controller-companion form: the matrices of ``scipy.signal.tf2ss`` (tested to be
    identical), without importing ``scipy.signal`` (about a second of start-up)."""
    n_arr, d_arr = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    n = d_arr.size - 1
    if n_arr.size != d_arr.size or n < 1:
        raise ValueError("num and den must have the same degree, at least 1")
    d = n_arr[0] / d_arr[0]
    a = np.zeros((n, n))
    a[0, :] = -d_arr[1:] / d_arr[0]
    a[1:, :-1] = np.eye(n - 1)
    b = np.zeros((n, 1))
    b[0, 0] = 1.0
    c = ((n_arr[1:] - d * d_arr[1:]) / d_arr[0]).reshape(1, n)
    return a, b, c, np.array([[d]])


@functools.lru_cache(maxsize=32)
def _pade_realization(
    delay: float, order: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """SISO ``(A, B, C, D)`` of the Padé approximant of ``e^{−sτ}`` (:func:`pade_coefficients`,
    in the companion form ``control.tf2ss`` gives without slycot).

    Realized for ``τ = 1`` and balanced, then time-scaled (``A/τ``, ``B/τ``): the companion
    form at ``τ = 50 µs`` has entries up to 1e31 and breaks linear solves.
    """
    if order < 1:
        raise ValueError(f"Padé order must be at least 1, got {order}")
    from scipy.linalg import matrix_balance  # scipy.linalg costs ~0.2 s of start-up

    a, b, c, d = companion_realization(*pade_coefficients(order))
    _, (scale, _) = matrix_balance(a, permute=False, separate=True)
    a = a * scale[None, :] / scale[:, None]
    b = b / scale[:, None]
    c = c * scale[None, :]
    out = (a / delay, b / delay, c, d)
    for m in out:
        m.setflags(write=False)  # cached: shared by every caller
    return out


@functools.lru_cache(maxsize=32)
def pade_channels(
    delay: float, order: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """:func:`_pade_realization` of four channels at once (``I₄ ⊗ A`` …, the states axis by
    axis), cached with it: the Kronecker products were ~60 % of building a closed loop."""
    eye = np.eye(4)
    out = tuple(np.asarray(np.kron(eye, m), dtype=float) for m in _pade_realization(delay, order))
    for m in out:
        m.setflags(write=False)  # cached: shared by every caller
    return out[0], out[1], out[2], out[3]


# Above this eigenvector condition number the pole–residue sum loses more than ~1e-8 of
# relative accuracy to cancellation, and the tool FRF is taken by the 4×4 solves instead.
_MAX_EIGVEC_COND = 1e8


def pole_residue(
    a: NDArray[np.float64], b: NDArray[np.float64], c: NDArray[np.float64]
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]] | None:
    """Poles ``λ`` (n,) [rad/s] and residues ``R`` (n, p, m) of ``C (sI − A)⁻¹ B``.

    ``A = V Λ V⁻¹`` gives ``C (sI − A)⁻¹ B = Σ_k R_k / (s − λ_k)`` with
    ``R_k = (C V)[:, k] (V⁻¹ B)[k, :]``: one eigen-decomposition per rotor speed replaces
    a 4×4 solve per frequency. ``None`` when ``V`` is too ill-conditioned to trust.
    """
    lam, vec = np.linalg.eig(a)
    if np.linalg.cond(vec) > _MAX_EIGVEC_COND:
        return None
    left = c @ vec  # (p, n)
    right = np.linalg.solve(vec, b)  # (n, m)
    return lam, np.einsum("pk,km->kpm", left, right)


def sum_of_poles(
    lam: NDArray[np.complex128], res: NDArray[np.complex128], omega: NDArray[np.float64]
) -> NDArray[np.complex128]:
    """``Σ_k R_k / (iω − λ_k)``, shape (n_w, p, m); lam (n,), res (n, p, m), omega (n_w,).

    One (rows × n) @ (n × p·m) product per block of ``POLE_BLOCK / n`` frequencies.
    """
    flat = res.reshape(lam.size, -1)
    out = np.empty((omega.size, flat.shape[1]), dtype=complex)
    rows_per = max(1, POLE_BLOCK // max(lam.size, 1))
    for start in range(0, omega.size, rows_per):
        rows = slice(start, start + rows_per)
        inv = np.subtract.outer(1j * omega[rows], lam)
        np.reciprocal(inv, out=inv)
        # Cache-sized blocks, 8× faster than one product over all frequencies or einsum
        # (measured); rows × n × p·m stays below OpenBLAS's threshold for threading a
        # zgemm (65536 · 4), so no BLAS threads are woken on a busy machine.
        out[rows] = inv @ flat
    return out.reshape(omega.size, *res.shape[1:])
