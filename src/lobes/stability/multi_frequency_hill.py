"""The pieces of the multi-frequency (Hill) matrix ``[A_{p−s} G(ω + s ωT)]`` (Budak &
Altintas 1998; Merdol & Altintas 2004; docs/theory.md §6): the Fourier coefficients ``A_r``
of the directional matrix over a tooth period, and the tool FRF tabulated for the harmonics."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from lobes.cutting import Cutting

__all__ = [
    "FrfTable",
    "directional_harmonics",
]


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
        of a tool that has only one (see
        :func:`~lobes.stability.multi_frequency_scan.multi_frequency_boundary`)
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
