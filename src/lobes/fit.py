"""A pole-residue model fitted to a measured FRF (vector fitting), so SDM and `verify` run on it.

Each term ``G_ij(s)`` of the 2×2 tool FRF is fitted on its own by vector fitting
(Gustavsen & Semlyen (1999), "Rational approximation of frequency domain responses by vector
fitting", IEEE Trans. Power Delivery 14(3)) as a strictly proper sum of stable poles,

    G_ij(s) ≈ Σ_k r_k / (s − p_k) + conj,

and realised as a real state space (one 2-state block per complex pole pair). A receptance
of real modes is exactly of this form, so a tap test of a modal tool point is reproduced to
its noise floor. The fit is checked where the stability boundary is decided: near the
dominant modes, where Re G is negative.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from lobes.errors import InputError
from lobes.structures import MeasuredFRF, StateSpace

__all__ = ["FittedStructure", "FittedTerm", "fit_structure", "fit_term", "vector_fit"]

_INDEX = {"xx": (0, 0), "yy": (1, 1), "xy": (0, 1), "yx": (1, 0)}
_AUTO_MAX = 8  # pole pairs tried per term by modes: auto
_AUTO_SLACK = 1.1  # auto: the fewest pairs within 10% of the best misfit (the noise floor)


def _basis(s: NDArray[np.complex128], poles: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Real-coefficient partial fractions: 1/(s−a) for real a; for a pair a, ā the two
    functions 1/(s−a) + 1/(s−ā) and i/(s−a) − i/(s−ā). Shape (n_s, n_basis)."""
    cols = []
    for a in poles:
        if a.imag == 0:
            cols.append(1 / (s - a.real))
        else:
            p, q = 1 / (s - a), 1 / (s - np.conj(a))
            cols += [p + q, 1j * (p - q)]
    return np.stack(cols, axis=1)


def _pole_matrix(poles: NDArray[np.complex128]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Real realisation (A, b) with ``c (sI − A)⁻¹ b`` = the basis of :func:`_basis`."""
    n = sum(1 if a.imag == 0 else 2 for a in poles)
    a_mat = np.zeros((n, n))
    b = np.zeros(n)
    i = 0
    for a in poles:
        if a.imag == 0:
            a_mat[i, i], b[i] = a.real, 1.0
            i += 1
        else:
            a_mat[i : i + 2, i : i + 2] = [[a.real, a.imag], [-a.imag, a.real]]
            b[i] = 2.0
            i += 2
    return a_mat, b


def _tidy(eig: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Stable poles, each pair once (Im > 0), real ones with Im = 0 exactly."""
    eig = -np.abs(eig.real) + 1j * eig.imag  # flip unstable poles (Gustavsen & Semlyen)
    scale = np.abs(eig).max()
    real = eig[np.abs(eig.imag) <= 1e-10 * scale].real
    pairs = eig[eig.imag > 1e-10 * scale]
    return np.concatenate([real.astype(complex), np.sort_complex(pairs)])


def _lstsq(m: NDArray[np.complex128], f: NDArray[np.complex128]) -> NDArray[np.float64]:
    """Real least squares of ``m x = f`` over real and imaginary parts, columns scaled."""
    a = np.concatenate([m.real, m.imag])
    norm = np.linalg.norm(a, axis=0)
    norm[norm == 0] = 1.0
    x = np.linalg.lstsq(a / norm, np.concatenate([f.real, f.imag]), rcond=None)[0]
    return np.asarray(x / norm, dtype=float)


def _residues(c: NDArray[np.float64], poles: NDArray[np.complex128]) -> NDArray[np.complex128]:
    out, i = [], 0
    for a in poles:
        if a.imag == 0:
            out.append(complex(c[i]))
            i += 1
        else:
            out.append(complex(c[i], c[i + 1]))
            i += 2
    return np.array(out, dtype=complex)


def vector_fit(
    omega: NDArray[np.float64], h: NDArray[np.complex128], n_pairs: int, iterations: int = 30
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """Poles and residues of ``h(iω) ≈ Σ r/(iω − p) + conj`` (Gustavsen & Semlyen (1999)).

    omega : shape (n,) [rad/s]; h : shape (n,) complex; n_pairs : starting complex pole pairs.
    Returns poles, shape (m,), stable, pairs listed once with Im p > 0 and real poles with
    Im p = 0 [rad/s], and their residues, shape (m,) [h·rad/s]. Frequency and magnitude are
    scaled to 1 for conditioning.
    """
    w0 = float(omega.max())
    f0 = float(np.abs(h).max())
    s: NDArray[np.complex128] = (1j * omega / w0).astype(complex)
    f = h / f0
    beta = np.linspace(omega.min() / w0, 1.0, n_pairs)
    poles: NDArray[np.complex128] = (-beta / 100 + 1j * beta).astype(complex)
    for _ in range(iterations):
        phi = _basis(s, poles)
        x = _lstsq(np.concatenate([phi, -f[:, None] * phi], axis=1), f)
        sigma = x[phi.shape[1] :]
        a_mat, b = _pole_matrix(poles)
        new = _tidy(np.linalg.eigvals(a_mat - np.outer(b, sigma)).astype(complex))
        converged = new.size == poles.size and np.allclose(new, poles, rtol=1e-10, atol=1e-12)
        poles = new
        if converged:
            break
    c = _lstsq(_basis(s, poles), f)
    return np.asarray(poles * w0, dtype=complex), _residues(c, poles) * w0 * f0


def _evaluate(
    omega: NDArray[np.float64], poles: NDArray[np.complex128], residues: NDArray[np.complex128]
) -> NDArray[np.complex128]:
    s = 1j * omega[:, None]
    g = residues / (s - poles)
    pair = poles.imag != 0
    g = g + np.where(pair, np.conj(residues) / (s - np.conj(poles)), 0)
    return np.asarray(g.sum(axis=1), dtype=complex)


@dataclass(frozen=True)
class FittedTerm:
    """One fitted term of the tool FRF.

    term : 'xx', 'yy', 'xy' or 'yx'
    poles : ndarray, shape (m,) complex [rad/s]; pairs once (Im > 0), real poles Im = 0
    residues : ndarray, shape (m,) complex [m/(N s)]
    misfit : rms |G_fit − G| where Re G is below half its minimum, over |min Re G| [-]
    misfit_band : rms |G_fit − G| over rms |G|, the whole measured band [-]
    """

    term: str
    poles: NDArray[np.complex128]
    residues: NDArray[np.complex128]
    misfit: float
    misfit_band: float

    def frf(self, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
        """The fitted term at ``omega`` [rad/s], shape (n,) [m/N]."""
        return _evaluate(np.asarray(omega, dtype=float), self.poles, self.residues)


@dataclass(frozen=True)
class FittedStructure:
    """A measured FRF's fitted pole-residue model; answers ``frf`` and ``state_space``.

    terms : the fitted terms (xx, yy, and xy, yx when measured)
    measured : the FRF it was fitted to, for overlays
    tolerance : the misfit allowed near the dominant modes [-]
    """

    terms: tuple[FittedTerm, ...]
    measured: MeasuredFRF
    tolerance: float

    def frf(self, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
        """Tool FRF at ``omega`` [rad/s], shape (1, n_freq, 2, 2) [m/N]."""
        omega = np.asarray(omega, dtype=float)
        g = np.zeros((1, omega.size, 2, 2), dtype=complex)
        for t in self.terms:
            i, j = _INDEX[t.term]
            g[0, :, i, j] = t.frf(omega)
        return g

    def state_space(self) -> StateSpace:
        """One real block per pole (pair) and term: input j of term ij drives its block,
        output i reads it (``c (sI − A)⁻¹ b`` = the term)."""
        blocks = []
        for t in self.terms:
            i, j = _INDEX[t.term]
            a_mat, b = _pole_matrix(t.poles)
            pairs = zip(t.poles, t.residues, strict=True)
            c = np.concatenate([[r.real] if p.imag == 0 else [r.real, r.imag] for p, r in pairs])
            blocks.append((a_mat, b, c, i, j))
        n = sum(blk[0].shape[0] for blk in blocks)
        a = np.zeros((n, n))
        bb = np.zeros((n, 2))
        cc = np.zeros((2, n))
        k = 0
        for a_mat, b, c, i, j in blocks:
            m = a_mat.shape[0]
            a[k : k + m, k : k + m] = a_mat
            bb[k : k + m, j] = b
            cc[i, k : k + m] = c
            k += m
        return StateSpace(a, bb, cc)

    def natural_freqs(self) -> NDArray[np.float64]:
        """Undamped natural frequencies |p| of the fitted pole pairs [rad/s], shape (n,)."""
        return np.concatenate([np.abs(t.poles[t.poles.imag != 0]) for t in self.terms])

    def report(self) -> tuple[str, ...]:
        """One line per term: pole pairs and misfits."""
        return tuple(
            f"structure.fit: {t.term}: {int((t.poles.imag != 0).sum())} mode(s), misfit "
            f"{t.misfit:.2%} near the dominant modes (tolerance {self.tolerance:.0%}), "
            f"{t.misfit_band:.2%} over the band"
            for t in self.terms
        )


def _dominant(h: NDArray[np.complex128]) -> NDArray[np.bool_]:
    """Where Re G is below half its (negative) minimum: near the dominant modes."""
    low = h.real.min()
    return h.real <= 0.5 * low if low < 0 else np.zeros(h.shape, dtype=bool)


def fit_term(
    omega: NDArray[np.float64],
    h: NDArray[np.complex128],
    modes: int | Literal["auto"],
    term: str,
    region: NDArray[np.bool_],
    scale: float,
) -> FittedTerm:
    """Fit one term; ``region`` and ``scale`` [m/N] define the misfit near the dominant modes."""
    counts = range(1, _AUTO_MAX + 1) if modes == "auto" else [modes]
    fits = []
    for n in counts:
        poles, res = vector_fit(omega, h, n)
        err = _evaluate(omega, poles, res) - h
        band = float(np.sqrt(np.mean(np.abs(err) ** 2) / np.mean(np.abs(h) ** 2)))
        near = float(np.sqrt(np.mean(np.abs(err[region]) ** 2))) / scale if region.any() else 0.0
        fits.append(FittedTerm(term, poles, res, near, band))
    best = min(f.misfit_band for f in fits)
    return next(f for f in fits if f.misfit_band <= _AUTO_SLACK * best)


def fit_structure(
    frf: MeasuredFRF, modes: int | Literal["auto"], tolerance: float, where: str
) -> FittedStructure:
    """Fit every measured term; refuse (InputError at ``where``) a fit that misses the data
    by more than ``tolerance`` near the dominant modes.

    Direct terms are judged where their own Re G is below half its minimum, relative to that
    minimum; cross terms where either direct term is, relative to the smaller direct minimum.
    """
    w = frf.freq
    present = ["xx", "yy"] + (["xy", "yx"] if np.any(frf.h[:, 0, 1]) else [])
    direct = {t: frf.h[:, _INDEX[t][0], _INDEX[t][1]] for t in ("xx", "yy")}
    regions = {t: _dominant(g) for t, g in direct.items()}
    scales = {t: max(-float(g.real.min()), 0.0) for t, g in direct.items()}
    cross_region = regions["xx"] | regions["yy"]
    cross_scale = min((v for v in scales.values() if v > 0), default=0.0)
    terms = []
    for t in present:
        i, j = _INDEX[t]
        region = regions.get(t, cross_region)
        scale = scales.get(t, cross_scale)
        fitted = fit_term(w, frf.h[:, i, j], modes, t, region, scale or 1.0)
        if fitted.misfit > tolerance:
            raise InputError(
                where,
                f"{t}: the fit misses the measured FRF by {fitted.misfit:.1%} (rms near the "
                f"dominant modes, where Re G < 0) > tolerance {tolerance:.0%}; give more "
                "modes, or check the measurement",
            )
        terms.append(fitted)
    return FittedStructure(tuple(terms), frf, tolerance)
