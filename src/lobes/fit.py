"""A pole-residue model fitted to a measured FRF (vector fitting), so SDM and `verify` run on it.

The terms ``G_ij(s)`` of the 2×2 tool FRF are fitted together by vector fitting
(Gustavsen & Semlyen (1999), "Rational approximation of frequency domain responses by vector
fitting", IEEE Trans. Power Delivery 14(3)) as strictly proper sums over common stable poles,

    G_ij(s) ≈ Σ_k r_ij,k / (s − p_k) + conj,

and realised as a real state space (per force direction, one 2-state block per pole
pair). A receptance of real modes is exactly of this form, so a tap test of a modal tool
point is reproduced to its noise floor. The fit is checked where the stability boundary
is decided: near the dominant modes, where Re G is negative.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from lobes._threads import single_blas_thread
from lobes.errors import InputError
from lobes.structures import MeasuredFRF, StateSpace, Structure

__all__ = ["FittedStructure", "FittedTerm", "fit_structure", "vector_fit"]

_INDEX = {"xx": (0, 0), "yy": (1, 1), "xy": (0, 1), "yx": (1, 0)}
_AUTO_MAX = 8  # pole pairs tried per term by modes: auto
_AUTO_SLACK = 1.1  # auto: the fewest pairs within 10% of the best misfit (the noise floor)
_AUTO_FLOOR = 1e-4  # auto: or this close (noise-free data fits to rounding with any surplus)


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
    """Common poles and per-response residues of ``h_t(iω) ≈ Σ r_t/(iω − p) + conj``.

    Vector fitting (Gustavsen & Semlyen (1999)) with one weight function σ shared by all
    responses. omega : shape (n,) [rad/s]; h : shape (n,) or (n_resp, n) complex;
    n_pairs : starting complex pole pairs. Returns the poles, shape (m,), stable, pairs listed
    once with Im p > 0 and real poles with Im p = 0 [rad/s], and the residues, shape (m,) or
    (n_resp, m) [h·rad/s]. Frequency and each response's magnitude are scaled to 1.
    """
    hs = np.atleast_2d(h)
    w0 = float(omega.max())
    f0 = np.abs(hs).max(axis=1)
    f0[f0 == 0] = 1.0
    s: NDArray[np.complex128] = (1j * omega / w0).astype(complex)
    f = hs / f0[:, None]
    n_resp = f.shape[0]
    beta = np.linspace(omega.min() / w0, 1.0, n_pairs)
    poles: NDArray[np.complex128] = (-beta / 100 + 1j * beta).astype(complex)
    for _ in range(iterations):
        phi = _basis(s, poles)
        nb = phi.shape[1]
        # Per response t, [Φ, −f_t Φ] [c_t, c̃] = f_t; a QR of each block leaves the rows in
        # c̃ alone, stacked over responses (fast VF, Deschrijver et al. (2008)).
        lower, rhs = [], []
        for t in range(n_resp):
            blk = np.concatenate([phi, -f[t][:, None] * phi], axis=1)
            a_t = np.concatenate([blk.real, blk.imag])
            q, r = np.linalg.qr(a_t)
            lower.append(r[nb:, nb:])
            rhs.append(q[:, nb:].T @ np.concatenate([f[t].real, f[t].imag]))
        sigma = np.linalg.lstsq(np.concatenate(lower), np.concatenate(rhs), rcond=None)[0]
        a_mat, b = _pole_matrix(poles)
        new = _tidy(np.linalg.eigvals(a_mat - np.outer(b, sigma)).astype(complex))
        converged = new.size == poles.size and np.allclose(new, poles, rtol=1e-10, atol=1e-12)
        poles = new
        if converged:
            break
    phi = _basis(s, poles)
    res = np.array([_residues(_lstsq(phi, f[t]), poles) for t in range(n_resp)])
    res = res * w0 * f0[:, None]
    out = np.asarray(poles * w0, dtype=complex)
    return out, (res[0] if np.ndim(h) == 1 else res)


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
    poles : ndarray, shape (m,) complex [rad/s], shared by all terms; pairs once (Im > 0),
        real poles Im = 0
    residues : ndarray, shape (m,) complex [m/(N s)]
    misfit : rms |G_fit − G| where Re G is below half its minimum, over |min Re G| [-]
    misfit_band : rms |G_fit − G| over rms |G|, the whole measured band [-]
    """

    term: str
    poles: NDArray[np.complex128]
    residues: NDArray[np.complex128]
    misfit: float
    misfit_band: float

    @property
    def zero(self) -> bool:
        """The term is zero (every residue is): a measured zero term, nothing fitted."""
        return not np.any(self.residues)

    def frf(self, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
        """The fitted term at ``omega`` [rad/s], shape (n,) [m/N]."""
        return _evaluate(np.asarray(omega, dtype=float), self.poles, self.residues)


@dataclass(frozen=True)
class FittedStructure:
    """A measured FRF's fitted pole-residue model; answers ``frf`` and ``state_space``.

    terms : the fitted terms (xx, yy, and xy, yx when measured), on common poles
    measured : the FRF it was fitted to, for overlays
    tolerance : the misfit allowed near the dominant modes [-]
    """

    terms: tuple[FittedTerm, ...]
    measured: MeasuredFRF
    tolerance: float

    def frf(self, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
        """Tool FRF at ``omega`` [rad/s], shape (n_freq, 2, 2) [m/N]."""
        omega = np.asarray(omega, dtype=float)
        g = np.zeros((omega.size, 2, 2), dtype=complex)
        for t in self.terms:
            i, j = _INDEX[t.term]
            g[:, i, j] = t.frf(omega)
        return g

    def state_space(self) -> StateSpace:
        """Per force direction j one copy of the pole blocks, driven by input j; output i
        reads it through the residues of term ij (``c (sI − A)⁻¹ b`` = the term)."""
        poles = self.terms[0].poles
        a_p, b_p = _pole_matrix(poles)
        m = a_p.shape[0]
        a = np.zeros((2 * m, 2 * m))
        b = np.zeros((2 * m, 2))
        c = np.zeros((2, 2 * m))
        for j in range(2):
            a[j * m : (j + 1) * m, j * m : (j + 1) * m] = a_p
            b[j * m : (j + 1) * m, j] = b_p
        for t in self.terms:
            i, j = _INDEX[t.term]
            pairs = zip(poles, t.residues, strict=True)
            row = np.concatenate([[r.real] if p.imag == 0 else [r.real, r.imag] for p, r in pairs])
            c[i, j * m : (j + 1) * m] = row
        return StateSpace(a, b, c)

    def natural_freqs(self) -> NDArray[np.float64]:
        """Undamped natural frequencies |p| of the fitted pole pairs [rad/s], shape (n,)."""
        p = self.terms[0].poles
        return np.asarray(np.abs(p[p.imag != 0]), dtype=float)

    def report(self) -> tuple[str, ...]:
        """One line per term: pole pairs and misfits."""
        n = int((self.terms[0].poles.imag != 0).sum())
        return tuple(
            f"structure.fit: {t.term}: the measured term is zero: nothing to fit, its model is zero"
            if t.zero
            else f"structure.fit: {t.term}: {n} mode(s), misfit {100 * t.misfit:.2g}% near the "
            f"dominant modes (tolerance {100 * self.tolerance:g}%), "
            f"{100 * t.misfit_band:.2g}% over the band"
            for t in self.terms
        )


def _dominant(h: NDArray[np.complex128]) -> NDArray[np.bool_]:
    """Where Re G is below half its (negative) minimum: near the dominant modes."""
    low = h.real.min()
    return h.real <= 0.5 * low if low < 0 else np.zeros(h.shape, dtype=bool)


def _fit_terms(
    omega: NDArray[np.float64],
    h: dict[str, NDArray[np.complex128]],
    n_pairs: int,
    regions: dict[str, NDArray[np.bool_]],
    scales: dict[str, float],
) -> tuple[FittedTerm, ...]:
    names = list(h)
    poles, res = vector_fit(omega, np.array([h[t] for t in names]), n_pairs)
    out = []
    for t, r in zip(names, res, strict=True):
        err = _evaluate(omega, poles, r) - h[t]
        band = float(np.sqrt(np.mean(np.abs(err) ** 2) / np.mean(np.abs(h[t]) ** 2)))
        reg = regions[t]
        near = float(np.sqrt(np.mean(np.abs(err[reg]) ** 2))) / scales[t] if reg.any() else 0.0
        out.append(FittedTerm(t, poles, r, near, band))
    return tuple(out)


@single_blas_thread  # many small least-squares problems: threads only add overhead
def fit_structure(
    frf: MeasuredFRF, modes: int | Literal["auto"], tolerance: float, where: str
) -> FittedStructure:
    """Fit every measured term on common poles; refuse (InputError at ``where``) a fit that
    misses the data by more than ``tolerance`` near the dominant modes.

    ``modes: auto`` takes the fewest pole pairs (1 .. 8) whose worst band misfit is within 10%
    of the best (the noise floor) or below 1e-4. Direct terms are judged where their own
    Re G is below half its minimum, relative to that minimum; cross terms where either direct
    term is, relative to the smaller direct minimum.
    """
    w = frf.freq
    present = ["xx", "yy"] + (["xy", "yx"] if np.any(frf.h[:, 0, 1] != 0) else [])
    h = {t: frf.h[:, _INDEX[t][0], _INDEX[t][1]] for t in present}
    zero = [t for t in present if not np.any(h[t])]
    if len(zero) == len(present):
        raise InputError(where, "every measured term is zero: nothing to fit")
    regions = {t: _dominant(h[t]) for t in ("xx", "yy")}
    scales = {t: max(-float(h[t].real.min()), 0.0) or 1.0 for t in ("xx", "yy")}
    for t in ("xy", "yx"):
        regions[t] = regions["xx"] | regions["yy"]
        scales[t] = min(scales["xx"], scales["yy"])
    # A zero term has nothing to fit (its misfit would be 0/0): its model is zero.
    nonzero = {t: v for t, v in h.items() if t not in zero}
    counts = range(1, _AUTO_MAX + 1) if modes == "auto" else [modes]
    fits = [_fit_terms(w, nonzero, n, regions, scales) for n in counts]
    worst = [max(t.misfit_band for t in fit) for fit in fits]
    floor = max(_AUTO_SLACK * min(worst), _AUTO_FLOOR)
    fitted = (
        next(fit for fit, e in zip(fits, worst, strict=True) if e <= floor)
        if len(fits) > 1
        else fits[0]
    )
    poles = fitted[0].poles
    by_name = {ft.term: ft for ft in fitted}
    terms = tuple(
        by_name.get(t) or FittedTerm(t, poles, np.zeros(poles.shape, dtype=complex), 0.0, 0.0)
        for t in present
    )
    for ft in terms:
        if ft.misfit > tolerance:
            raise InputError(
                where,
                f"{ft.term}: the fit misses the measured FRF by {ft.misfit:.1%} (rms near the "
                f"dominant modes, where Re G < 0) > tolerance {tolerance:.0%}; give more "
                "modes, or check the measurement",
            )
    return FittedStructure(terms, frf, tolerance)


def frf_overlay(
    structures: Sequence[tuple[str, Structure]], omega: NDArray[np.float64]
) -> tuple[NDArray[np.complex128], tuple[tuple[str, str], ...]]:
    """FRFs of fixed structures for ``lobes frf``, a fitted model beside what it was fitted to.

    structures : (rotor-speed label, structure) per fixed case
    Returns the FRFs, shape (n_case, n_freq, 2, 2) [m/N], and (name, label) per case:
    ('measured', label) and ('fitted', label) for a fitted model, ('', label) otherwise.
    """
    frfs, labels = [], []
    for label, s in structures:
        if isinstance(s, FittedStructure):
            frfs += [s.measured.frf(omega), s.frf(omega)]
            labels += [("measured", label), ("fitted", label)]
        else:
            frfs.append(s.frf(omega))
            labels.append(("", label))
    return np.stack(frfs), tuple(labels)
