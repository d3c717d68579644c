"""Batch evaluation of candidate controllers: poles, sensitivity, tool FRF and boundary.

On a flexible rotor, or with filters searched, :func:`evaluate` goes through
:mod:`lobes.design.station_kernel` (any rotor model, any filtered law, the two damping
classes); what follows is the kernel of a rigid rotor with a plain PID or modal law.

Every candidate's law ``K_c(s) = Kp + KI/s + Kd s/(1 + s/ωd)`` is stacked over candidates,
and the three questions are answered in batches over candidates × rotor speeds ×
frequencies (docs/theory.md §3–5):

- damping: the roots ``λ`` of the closed loop ``A(Ω) = A0 + Ω A1`` (delay as a Padé
  approximant of ``pade_order``), ``ζ = −Re λ/|λ|`` for every root at every rotor speed;
- the tool-point FRF ``T Z⁻¹ Tᵀ`` and the output sensitivity
  ``S_o = I − H T_s Z⁻¹ T_bᵀ ki K_c`` (exact delay), with
  ``Z = −ω²M + iωΩG − T_bᵀ ks T_b + T_bᵀ ki H K_c T_s``;
- the speed-consistent ZOA boundary (rotor speed = spindle speed) on those FRFs.

The spindle is isotropic (the same loop in the x and y planes), so every one of these
matrices commutes with the quarter turn ``J`` of the x/y pairs and splits on the ``±i``
eigenspaces of ``J``: ``Z₊ = Pᴴ Z P`` is 2×2 (inverted in closed form) and
``Z⁻¹(iω) = P Z₊(ω)⁻¹ Pᴴ + conj(P Z₊(−ω)⁻¹ Pᴴ)``; the closed loop's roots are those of
``Pᴴ A P`` (half the states) and their conjugates. With translation and tilt apart in
``P``, the rotor speed enters ``Z₊`` in one entry, so ``Z₊⁻¹`` is an adjugate over
(candidate, frequency) divided by a determinant linear in ``iωΩ``; the roots come from
one eigenproblem per candidate and block (:mod:`lobes.design.loop_basis`,
:mod:`lobes.design.roots`). :func:`evaluate_serial` is the same evaluation through the
one-at-a-time :class:`~lobes.amb.spindle.AmbSpindle` methods.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from lobes.amb.controllers import ControlLaw, Controller
from lobes.amb.rotor import ROTOR_TO_MILLING, point_map
from lobes.amb.spindle import STABILITY_MARGIN, AmbSpindle
from lobes.cutting import Cutting
from lobes.design.boundary import consistent_boundaries, needed_nodes
from lobes.design.candidates import PARAMETERS, Family, FilterSearch, controller_of
from lobes.design.loop_basis import loop_blocks
from lobes.design.roots import closed_loop_roots
from lobes.errors import InputError, UnstableLoopError
from lobes.stability.consistent import speed_consistent_boundary

__all__ = ["DesignProblem", "Evaluation", "evaluate", "evaluate_serial"]

# Stable candidates per block of the sensitivity batch: its largest arrays are
# (block × n_r × 2 n_w) complex, ~2.5 MB each at 13 rotor speeds and 600 frequencies.
_CANDIDATES_PER_BLOCK = 16
# Feasible candidates per block of the tool FRF and boundary (FRF entries 2 × 2 × block ×
# 12 nodes × 1200 frequencies complex: ~18 MB at 24).
_FEASIBLE_PER_BLOCK = 24


@dataclass(frozen=True)
class DesignProblem:
    """What a candidate is judged on, in SI.

    spindle : AmbSpindle (hardware, tool modes)     cutting : Cutting
    family : 'modal' | 'decentralized'
    chatter_freq : (n_w,) [rad/s], increasing; the grid of the tool FRF
    sensitivity_freq : (n_ws,) [rad/s], increasing; the grid of the sensitivity peaks
    spindle_speed : (n_s,) [rad/s], increasing; the objective's grid
    rotor_speeds : (n_r,) [rad/s], increasing from 0 to the top speed; the constraint
        grid and the nodes of the speed-consistent boundary (they span ``spindle_speed``)
    lobes : int                                     ZOA lobes k = 0 .. lobes − 1
    window : (lo, hi) [rad/s] or None               objective: lowest limit in the window;
                                                    None: over all of ``spindle_speed``
    min_damping_ratio : float [-]                   max_sensitivity : float [-]
    pade_order : int                                Padé order of the loop delay
    min_bending_damping_ratio : float [-]           floor of the bending class (a
                                                    flexible rotor's; docs/theory.md §9)
    filters : FilterSearch | None                   filters searched with the gains
    root_speeds : (n_rr,) [rad/s] or None           rotor speeds of the damping
                                                    constraints; None: ``rotor_speeds``
    """

    spindle: AmbSpindle
    cutting: Cutting
    family: Family
    chatter_freq: NDArray[np.float64]
    sensitivity_freq: NDArray[np.float64]
    spindle_speed: NDArray[np.float64]
    rotor_speeds: NDArray[np.float64]
    lobes: int
    window: tuple[float, float] | None
    min_damping_ratio: float
    max_sensitivity: float
    pade_order: int = 6
    min_bending_damping_ratio: float = 0.0
    filters: FilterSearch | None = None
    root_speeds: NDArray[np.float64] | None = None

    @property
    def damping_speeds(self) -> NDArray[np.float64]:
        """The rotor speeds [rad/s] the damping constraints are checked at."""
        return self.rotor_speeds if self.root_speeds is None else self.root_speeds

    @property
    def general(self) -> bool:
        """Judged by :mod:`lobes.design.station_kernel`: a flexible rotor or filters."""
        return self.spindle.flexible or (self.filters is not None and bool(self.filters.kinds))

    def objective_of(self, depth: NDArray[np.float64]) -> NDArray[np.float64]:
        """Objective [m] of boundaries ``depth`` (..., n_s) [m]: their minimum over the
        spindle speeds of the window (all of them without one)."""
        grid = self.spindle_speed
        use = (
            np.ones(grid.size, dtype=bool)
            if self.window is None
            else (grid >= self.window[0]) & (grid <= self.window[1])
        )
        return np.asarray(np.min(depth[..., use], axis=-1))


@dataclass(frozen=True)
class Evaluation:
    """Figures of ``n_c`` candidates.

    parameters : (n_c, n_p)            the rows evaluated (units of candidates.PARAMETERS)
    min_damping_ratio : (n_c,) [-]     least ζ of any closed-loop root of the main class
                                       (every root on a rigid rotor) at any rotor speed
    sensitivity_peak : (n_c, 4) [-]    peak |S_o[j, j]| per axis [xA, xB, yA, yB] over
                                       rotor speeds and frequencies (inf if unstable)
    max_sensitivity : (n_c,) [-]       the largest of those
    feasible : (n_c,) bool             both constraints met
    boundary : (n_c, n_s) [m]          speed-consistent boundary; nan unless feasible
    objective : (n_c,) [m]             objective of the boundary; nan unless feasible
    min_bending_damping_ratio : (n_c,) [-]  least ζ of the bending class (inf: none)
    """

    parameters: NDArray[np.float64]
    min_damping_ratio: NDArray[np.float64]
    sensitivity_peak: NDArray[np.float64]
    max_sensitivity: NDArray[np.float64]
    feasible: NDArray[np.bool_]
    boundary: NDArray[np.float64]
    objective: NDArray[np.float64]
    min_bending_damping_ratio: NDArray[np.float64]


def _damping(lam: NDArray[np.complex128]) -> NDArray[np.float64]:
    mag = np.abs(lam)
    return np.where(mag > 0, -lam.real / np.where(mag > 0, mag, 1.0), 0.0)


_PQ = np.array([[1, 0], [-1j, 0], [0, 1], [0, -1j]]) / np.sqrt(2)
"""Orthonormal basis of the ``+i`` eigenspace of :data:`_JQ`: translation ``x + iy`` and
tilt ``θx + iθy`` apart, so that the gyroscopic matrix (tilt only) is one entry of it."""


def _law_terms(
    laws: list[ControlLaw], omega: NDArray[np.float64]
) -> tuple[list[NDArray[np.float64]], list[NDArray[np.complex128]]]:
    """Stacked gains ``[Kp, Kd, KI]`` (n_c, 4, 4) each and their frequency factors
    ``[1, s/(1 + s/ωd), 1/s]`` (n_c, n_w) at ``s = iω``: ``K_c = Σ gain · factor``; a
    term zero for every candidate (KI of a modal law) is left out, Kp never. Raises
    ValueError for a law with series dynamics, which this form would drop."""
    if any(lw.series for lw in laws):
        # The kernel's closed forms hold for this law alone; a law with series dynamics
        # (filters, a transfer function) goes through AmbSpindle (evaluate_serial).
        raise ValueError("the design batch kernel takes PID laws without series dynamics")
    s = 1j * omega
    gains = [
        np.stack([lw.proportional for lw in laws]),
        np.stack([lw.derivative for lw in laws]),
        np.stack([lw.integral for lw in laws]),
    ]
    wd = np.array([np.inf if lw.derivative_filter is None else lw.derivative_filter for lw in laws])
    n_c = len(laws)
    factors = [
        np.ones((n_c, omega.size), dtype=complex),
        s / (1 + s / wd[:, None]),
        np.broadcast_to(1 / s, (n_c, omega.size)),
    ]
    keep = [k for k, g in enumerate(gains) if k == 0 or np.any(g)]
    return [gains[k] for k in keep], [factors[k] for k in keep]


@dataclass(frozen=True)
class _ZHalf:
    """``Z₊(ω, Ω) = Z⁰(ω) + s G₊``, ``s = iωΩ``, as the pieces of its inverse:
    ``Z₊⁻¹ = (adj Z⁰ + s adj G₊) / det``, ``det = d0 + s d1 + s² d2``.

    adj0 : (2, 2, n_c, n_w)   adjugate of Z⁰ at the frequencies
    adj_g : (2, 2)            adjugate of G₊ (linear in its entries, as 2×2)
    d0, d1 : (n_c, n_w)       d2 : complex, the determinant of G₊
    Units: those of Z (N/m on translation, N m/rad on tilt) and of G(Ω)/Ω
    (N m s²/rad² on tilt), multiplied as the products say.
    """

    adj0: NDArray[np.complex128]
    adj_g: NDArray[np.complex128]
    d0: NDArray[np.complex128]
    d1: NDArray[np.complex128]
    d2: complex

    def inv_det(self, spin: NDArray[np.complex128]) -> NDArray[np.complex128]:
        """``1/det`` (n_c, n_r, n_w) at ``spin = iωΩ`` (n_r, n_w) [rad²/s²]."""
        det = self.d1[:, None, :] * spin[None]  # in place from here: no fresh temporaries
        det += self.d0[:, None, :]
        if self.d2 != 0:
            det += self.d2 * spin**2
        return np.asarray(np.reciprocal(det, out=det))


def _z_half(
    problem: DesignProblem,
    gains: list[NDArray[np.float64]],
    factors: list[NDArray[np.complex128]],
    omega: NDArray[np.float64],
) -> _ZHalf:
    """``Z₊`` at ``omega`` (n_w,) [rad/s] (:class:`_ZHalf`).

    ``Z⁰ = Pᴴ(−ω²M − ks T_bᵀT_b)P + ki H (Pᴴ T_bᵀ) K_c (T_s P)``, ``G₊ = PᴴG(1)P``. The
    2×2 matrices are held as their four entries, each an array over (candidate,
    frequency): elementwise products run ~10× faster than matmul or einsum on millions of
    2×2 stacks. The rotor speed enters only through ``G₊``, in the tilt entry alone with
    :data:`_PQ`, so nothing here is repeated per rotor speed.
    """
    sp = problem.spindle
    tb, ts = sp.bearings.station_map(), sp.sensor_map()
    ks, ki = sp.bearings.ks, sp.bearings.ki
    ph = _PQ.conj().T
    left, right = ts @ _PQ, ph @ tb.T
    h = sp.loop_filter(omega)
    m_half, k_half = ph @ sp.rigid_rotor.mass_matrix() @ _PQ, ks * ph @ tb.T @ tb @ _PQ  # (2, 2)
    g = ph @ sp.rigid_rotor.gyroscopic(1.0) @ _PQ
    z = np.empty((2, 2, gains[0].shape[0], omega.size), dtype=complex)
    for ia in range(2):
        for ib in range(2):
            loop = sum(
                (ki * _bilinear(right[ia], k, left[:, ib]))[:, None] * f
                for k, f in zip(gains, factors, strict=True)
            )
            z[ia, ib] = h * loop - (omega**2 * m_half[ia, ib] + k_half[ia, ib])
    adj0 = np.array([[z[1, 1], -z[0, 1]], [-z[1, 0], z[0, 0]]])
    adj_g = np.array([[g[1, 1], -g[0, 1]], [-g[1, 0], g[0, 0]]])
    d1 = z[0, 0] * g[1, 1] + g[0, 0] * z[1, 1] - z[0, 1] * g[1, 0] - g[0, 1] * z[1, 0]
    d2 = complex(g[0, 0] * g[1, 1] - g[0, 1] * g[1, 0])
    return _ZHalf(adj0, adj_g, z[0, 0] * z[1, 1] - z[0, 1] * z[1, 0], d1, d2)


def _dot4(rows: NDArray[np.float64], vec: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """``rows @ vec`` for ``rows`` (n_c, 4), term by term in a fixed order: a BLAS product
    rounds a row differently by how many rows the batch has, and a candidate's numbers
    must not depend on its batch (the Dask route splits populations otherwise)."""
    out = rows[:, 0] * vec[0]
    for i in range(1, 4):
        out = out + rows[:, i] * vec[i]
    return np.asarray(out)


def _bilinear(
    u: NDArray[np.complex128], k: NDArray[np.float64], v: NDArray[np.complex128]
) -> NDArray[np.complex128]:
    """``u @ k[c] @ v`` (n_c,) for ``k`` (n_c, 4, 4), as :func:`_dot4`, in a fixed order."""
    out = u[0] * _dot4(k[:, 0], v)
    for i in range(1, 4):
        out = out + u[i] * _dot4(k[:, i], v)
    return np.asarray(out)


def _pair_sum(
    weight: NDArray[np.complex128], arrays: NDArray[np.complex128]
) -> NDArray[np.complex128]:
    """``Σ_ab weight[a, b] arrays[a, b]`` over 2 × 2 in a fixed order, so that every
    candidate's numbers are the same whatever else is in its batch (an einsum or a sum
    over two axes may order the terms by the array's shape)."""
    out = weight[0, 0] * arrays[0, 0]
    for a, b in ((0, 1), (1, 0), (1, 1)):
        out = out + weight[a, b] * arrays[a, b]
    return np.asarray(out)


def _spin(speeds: NDArray[np.float64], omega: NDArray[np.float64]) -> NDArray[np.complex128]:
    """``iωΩ`` (n_r, n_w) [rad²/s²] at rotor speeds (n_r,) and ``omega`` (n_w,) [rad/s]."""
    return np.asarray(1j * speeds[:, None] * omega[None, :])


def _tool_frf(
    problem: DesignProblem, laws: list[ControlLaw], speeds: NDArray[np.float64]
) -> NDArray[np.complex128]:
    """Tool FRF entries (2, 2, n_c, n_r, n_w) [m/N] at rotor ``speeds`` (n_r,) [rad/s]
    (entry first: each one contiguous over frequency), milling frame, tool modes
    included, on the chatter grid: ``T Z⁻¹ Tᵀ = F(ω) + conj(F(−ω))``,
    ``F = (TP) Z₊⁻¹ (TP)ᴴ``, each entry ``F_pq = (C_pq + s E_pq)/det`` with
    ``C = (TP) adj Z⁰ (TP)ᴴ``, ``E = (TP) adj G₊ (TP)ᴴ``.

    The tool point of an isotropic spindle turns with it, ``(TP)_y = i (TP)_x``, so
    ``F_yy = F_xx`` and ``F_xy = −F_yx = −i F_xx``: one entry gives all four.
    """
    sp, w = problem.spindle, problem.chatter_freq
    n_w = w.size
    both = np.concatenate([w, -w])
    zh = _z_half(problem, *_law_terms(laws, both), both)
    spin = _spin(speeds, both)
    inv_det = zh.inv_det(spin)
    tp = ROTOR_TO_MILLING @ point_map(sp.tool_position) @ _PQ  # (2, 2)

    def half(p: int, q: int) -> NDArray[np.complex128]:  # F_pq (n_c, n_r, 2 n_w) at ±ω
        weight = tp[p][:, None] * np.conj(tp[q])[None, :]  # (a, b)
        f = (complex(np.sum(weight * zh.adj_g)) * spin)[None] + _pair_sum(weight, zh.adj0)[
            :, None, :
        ]
        f *= inv_det
        np.conjugate(f[..., n_w:], out=f[..., n_w:])  # conj(F(−ω))
        return np.asarray(f)

    frf = np.empty((2, 2, len(laws), speeds.size, n_w), dtype=complex)
    if np.abs(tp[1] - 1j * tp[0]).max() <= 1e-15 * np.abs(tp).max():
        f = half(0, 0)
        np.add(f[..., :n_w], f[..., n_w:], out=frf[0, 0])
        np.subtract(f[..., :n_w], f[..., n_w:], out=frf[0, 1])
        frf[0, 1] *= -1j
        frf[1, 1] = frf[0, 0]
        np.negative(frf[0, 1], out=frf[1, 0])
    else:
        for p in range(2):
            for q in range(2):
                f = half(p, q)
                np.add(f[..., :n_w], f[..., n_w:], out=frf[p, q])
    if sp.tool_modes is not None:
        tool = sp.tool_modes.frf(w)
        for p in range(2):
            for q in range(2):
                if np.any(tool[:, p, q]):
                    frf[p, q] += tool[:, p, q]
    return frf


def _sensitivity_peaks(
    problem: DesignProblem, laws: list[ControlLaw], parity: bool = False
) -> NDArray[np.float64]:
    """Peak ``|S_o[j, j]|`` (n_c, 4) over rotor speeds and the sensitivity grid; with
    ``parity`` (the loop commutes with the bearing swap A ↔ B, :func:`loop_blocks`), the
    bearings' peaks are equal and computed once.

    ``S_o = I − H T_s Z⁻¹ T_bᵀ ki K_c``, so with ``L = T_s P``, ``R = Pᴴ T_bᵀ``:
    ``S_jj(ω) = 1 − Σ_ab [Z₊⁻¹(ω)_ab Q_abj + conj(Z₊⁻¹(−ω))_ab Q̄_abj]``,
    ``Q_abj = L_ja (R ki H K_c)_bj``, ``Q̄`` the same with ``L``, ``R`` conjugated; with
    ``Z₊⁻¹ = (adj Z⁰ + s adj G₊)/det`` each sum is ``(U + s V)/det``, ``U``, ``V`` over
    (candidate, frequency) only.
    """
    sp, w = problem.spindle, problem.sensitivity_freq
    n_w = w.size
    both = np.concatenate([w, -w])
    gains, factors = _law_terms(laws, both)
    terms = list(zip(gains, factors, strict=True))
    zh = _z_half(problem, gains, factors, both)
    spin = _spin(problem.rotor_speeds, w)  # s(−ω) = −s(ω)
    inv_det = zh.inv_det(np.concatenate([spin, -spin], axis=1))
    det_p, det_m = inv_det[..., :n_w], inv_det[..., n_w:]
    adj_p, adj_m = zh.adj0[..., :n_w], zh.adj0[..., n_w:]
    left, right = sp.sensor_map() @ _PQ, _PQ.conj().T @ sp.bearings.station_map().T
    hk = sp.bearings.ki * sp.loop_filter(w)
    peaks = np.empty((len(laws), 4))
    # S_o commutes with the quarter turn of the channels: S[yA, yA] = S[xA, xA], and B
    channels = 1 if parity else 2
    for j in range(channels):
        # (R ki K_c)_bj over (b, candidate, frequency), and with R conjugated
        rk = [
            np.array(
                [
                    sum(_dot4(k[:, :, j], rb[ib])[:, None] * f[:, :n_w] for k, f in terms)
                    for ib in range(2)
                ]
            )
            for rb in (right, right.conj())
        ]
        q = left[j][:, None, None, None] * (hk * rk[0])[None]  # Q_abj (a, b, c, w)
        q_bar = left[j][:, None, None, None] * np.conj(hk * rk[1])[None]  # conj(Q̄_abj)
        u_p, u_m = _pair_sum(adj_p, q), _pair_sum(adj_m, q_bar)
        v_p, v_m = _pair_sum(zh.adj_g, q), _pair_sum(zh.adj_g, q_bar)
        plus = v_p[:, None] * spin[None]  # (U + sV)/det at ω, then S in place
        plus += u_p[:, None]
        plus *= det_p
        minus = v_m[:, None] * spin[None]  # (U' − sV')/det at −ω
        np.subtract(u_m[:, None], minus, out=minus)
        minus *= det_m
        np.subtract(1, plus, out=plus)
        plus -= np.conjugate(minus, out=minus)
        peaks[:, j] = np.abs(plus).max(axis=(1, 2))
    peaks[:, channels:2] = peaks[:, :1]  # with parity S[xB, xB] = S[xA, xA]
    peaks[:, 2:] = peaks[:, :2]
    return peaks


def _boundaries(problem: DesignProblem, laws: list[ControlLaw]) -> NDArray[np.float64]:
    """Speed-consistent boundary (n_c, n_s) [m] of candidates' ``laws``, from the tool
    FRF at the rotor speeds it needs."""
    speeds = problem.rotor_speeds
    frf = _tool_frf(problem, laws, speeds[needed_nodes(speeds, problem.spindle_speed)])
    return consistent_boundaries(
        frf,
        speeds,
        problem.chatter_freq,
        problem.cutting,
        problem.lobes,
        problem.spindle_speed,
    )


def evaluate(problem: DesignProblem, x: NDArray[np.float64]) -> Evaluation:
    """Evaluate candidate rows ``x`` (n_c, n_p) in one batch (module docstring).

    Candidates whose realization has another state count (a decentralized ``ki`` of
    exactly 0 has no integrator) are batched apart.
    """
    x = np.atleast_2d(np.asarray(x, dtype=float))
    if problem.general:
        return _evaluate_general(problem, x)
    n_c = x.shape[0]
    sp = problem.spindle
    ctrls, ports = [], []
    for row in x:
        try:
            ctrl = controller_of(problem.family, row, sp.rigid_rotor)
        except ValueError as exc:
            raise InputError("design.bounds", str(exc)) from None
        ctrls.append(ctrl)
        ports.append(sp.closed_loop_ports(ctrl, problem.pade_order))
    zeta = np.empty(n_c)
    peaks = np.full((n_c, 4), np.inf)
    depth = np.full((n_c, problem.spindle_speed.size), np.nan)
    n_state = np.array([p[0].shape[0] for p in ports])
    parity = np.zeros(n_c, dtype=bool)
    for n in np.unique(n_state):
        idx = np.flatnonzero(n_state == n)
        a0 = np.stack([ports[i][0] for i in idx])
        a1 = ports[idx[0]][1]  # gyroscopics: the same for every candidate
        for sub, blocks in loop_blocks(sp, a0, a1, problem.pade_order):
            zeta[idx[sub]] = _least_damping(problem, a0[sub], a1, blocks)
            parity[idx[sub]] = len(blocks) == 2
    stable = np.flatnonzero(zeta > STABILITY_MARGIN)
    laws = {int(i): sp.law(ctrls[i]) for i in stable}  # the unstable need none
    for flag in (True, False):
        same = stable[parity[stable] == flag]
        for c0 in range(0, same.size, _CANDIDATES_PER_BLOCK):
            sel = same[c0 : c0 + _CANDIDATES_PER_BLOCK]
            peaks[sel] = _sensitivity_peaks(problem, [laws[i] for i in sel], flag)
    good = stable[
        (zeta[stable] >= problem.min_damping_ratio)
        & (peaks[stable].max(axis=1) <= problem.max_sensitivity)
    ]
    # the feasible of all blocks together: a block of a few costs the per-node overhead
    # of a full one
    for c0 in range(0, good.size, _FEASIBLE_PER_BLOCK):
        sel = good[c0 : c0 + _FEASIBLE_PER_BLOCK]
        depth[sel] = _boundaries(problem, [laws[i] for i in sel])
    return _evaluation(problem, x, zeta, peaks, depth)


def _least_damping(
    problem: DesignProblem,
    a0: NDArray[np.float64],
    a1: NDArray[np.float64],
    blocks: list[NDArray[np.complex128]],
) -> NDArray[np.float64]:
    """Least damping ratio (n_c,) [-] of any root of ``a0[c] + Ω a1`` at any of the
    problem's rotor speeds, from the blocks of the loop's bases ``blocks``."""
    zeta = np.full(a0.shape[0], np.inf)
    for basis in blocks:
        bh = basis.conj().T
        lam = closed_loop_roots(bh @ a0 @ basis, bh @ a1 @ basis, problem.rotor_speeds)
        zeta = np.minimum(zeta, _damping(lam).min(axis=(1, 2)))
    return zeta


def _evaluation(
    problem: DesignProblem,
    x: NDArray[np.float64],
    zeta: NDArray[np.float64],
    peaks: NDArray[np.float64],
    depth: NDArray[np.float64],
    zeta_bending: NDArray[np.float64] | None = None,
) -> Evaluation:
    worst = peaks.max(axis=1)
    feasible = (zeta >= problem.min_damping_ratio) & (worst <= problem.max_sensitivity)
    if zeta_bending is None:
        zeta_bending = np.full(zeta.shape, np.inf)
    else:
        feasible &= zeta_bending >= problem.min_bending_damping_ratio
    objective = np.where(
        feasible, problem.objective_of(np.where(feasible[:, None], depth, 0)), np.nan
    )
    return Evaluation(x, zeta, peaks, worst, feasible, depth, objective, zeta_bending)


def _candidate(problem: DesignProblem, row: NDArray[np.float64]) -> Controller:
    """The controller of a row; a value no controller takes is an InputError naming the
    part of ``design`` it came from."""
    n = len(PARAMETERS[problem.family])
    try:
        controller_of(problem.family, row[:n], problem.spindle.rigid_rotor)
    except ValueError as exc:
        raise InputError("design.bounds", str(exc)) from None
    try:
        return controller_of(problem.family, row, problem.spindle.rigid_rotor, problem.filters)
    except ValueError as exc:
        raise InputError("design.filters", str(exc)) from None


def _evaluate_general(problem: DesignProblem, x: NDArray[np.float64]) -> Evaluation:
    """:func:`evaluate` by :mod:`lobes.design.station_kernel`: any rotor model, filters."""
    from lobes.design import station_kernel as sk

    n_c = x.shape[0]
    sp = problem.spindle
    ctrls = [_candidate(problem, row) for row in x]
    ports = [sp.closed_loop_ports(c, problem.pade_order) for c in ctrls]
    z_main = np.full(n_c, np.inf)
    z_bend = np.full(n_c, np.inf)
    n_state = np.array([p[0].shape[0] for p in ports])
    for n in np.unique(n_state):
        idx = np.flatnonzero(n_state == n)
        a0 = np.stack([ports[i][0] for i in idx])
        cd = sk.class_damping(sp, a0, ports[idx[0]][1], problem.damping_speeds, problem.pade_order)
        z_main[idx], z_bend[idx] = cd.main, cd.bending
    peaks = np.full((n_c, 4), np.inf)
    depth = np.full((n_c, problem.spindle_speed.size), np.nan)
    stable = np.flatnonzero(np.minimum(z_main, z_bend) > STABILITY_MARGIN)
    if stable.size:
        rec = sk.station_receptances(sp, problem.sensitivity_freq, problem.rotor_speeds)
        laws = [sp.law(ctrls[i]) for i in stable]
        peaks[stable] = sk.sensitivity_peaks(sp, laws, rec)
    good = stable[
        (z_main[stable] >= problem.min_damping_ratio)
        & (z_bend[stable] >= problem.min_bending_damping_ratio)
        & (peaks[stable].max(axis=1) <= problem.max_sensitivity)
    ]
    if good.size:
        speeds = problem.rotor_speeds
        nodes = speeds[needed_nodes(speeds, problem.spindle_speed)]
        rec = sk.station_receptances(sp, problem.chatter_freq, nodes)
        every = np.arange(nodes.size)
        for c0 in range(0, good.size, _FEASIBLE_PER_BLOCK):
            sel = good[c0 : c0 + _FEASIBLE_PER_BLOCK]
            frf = sk.tool_frf(sp, [sp.law(ctrls[i]) for i in sel], rec, every)
            depth[sel] = consistent_boundaries(
                frf,
                speeds,
                problem.chatter_freq,
                problem.cutting,
                problem.lobes,
                problem.spindle_speed,
            )
    return _evaluation(problem, x, z_main, peaks, depth, z_bend)


def evaluate_serial(problem: DesignProblem, x: NDArray[np.float64]) -> Evaluation:
    """:func:`evaluate` one candidate at a time through the public AmbSpindle methods
    (``campbell``, ``check_stable``, ``sensitivity_peaks``, ``tool_frf``, exact delay) and
    :func:`~lobes.stability.consistent.speed_consistent_boundary`: the reference route.
    On a flexible rotor or with filters the damping classes come from
    ``closed_loop_modes`` at each rotor speed (:func:`class_damping_serial`)."""
    x = np.atleast_2d(np.asarray(x, dtype=float))
    if problem.general:
        return _evaluate_general_serial(problem, x)
    sp, w, speeds = problem.spindle, problem.chatter_freq, problem.rotor_speeds
    zeta = np.empty(x.shape[0])
    peaks = np.full((x.shape[0], 4), np.inf)
    depth = np.full((x.shape[0], problem.spindle_speed.size), np.nan)
    for i, row in enumerate(x):
        ctrl = controller_of(problem.family, row, sp.rigid_rotor)
        try:
            sp.check_stable(ctrl, speeds, "candidate", problem.pade_order)
        except UnstableLoopError:
            zeta[i] = -1.0  # unstable: below any constraint
            continue
        zeta[i] = float(np.nanmin(sp.campbell(ctrl, speeds, problem.pade_order).damping_ratio))
        peaks[i] = sp.sensitivity_peaks(ctrl, speeds, problem.sensitivity_freq).max(axis=0)
        if zeta[i] < problem.min_damping_ratio or peaks[i].max() > problem.max_sensitivity:
            continue

        def frf_over(s: NDArray[np.float64], ctrl: Controller = ctrl) -> NDArray[np.complex128]:
            return sp.tool_frf(ctrl, w, s)

        depth[i] = speed_consistent_boundary(
            frf_over, speeds, w, problem.cutting, problem.lobes, problem.spindle_speed
        ).depth_limit
    return _evaluation(problem, x, zeta, peaks, depth)


def class_damping_serial(
    spindle: AmbSpindle, ctrl: Controller, speeds: NDArray[np.float64], pade_order: int = 6
) -> tuple[float, float]:
    """Least damping ratio [-] of the main and of the bending class (inf if empty) over
    the oscillatory closed-loop modes at ``speeds`` [rad/s], by
    ``AmbSpindle.closed_loop_modes`` one speed at a time; the other roots are damped at
    ζ ≥ 0.99."""
    main, bend = np.inf, np.inf
    for s in speeds:
        md = spindle.closed_loop_modes(ctrl, float(s), pade_order)
        b = md.bending
        if (~b).any():
            main = min(main, float(md.damping_ratio[~b].min()))
        if b.any():
            bend = min(bend, float(md.damping_ratio[b].min()))
    return main, bend


def _evaluate_general_serial(problem: DesignProblem, x: NDArray[np.float64]) -> Evaluation:
    sp, w, speeds = problem.spindle, problem.chatter_freq, problem.rotor_speeds
    roots_at = problem.damping_speeds
    z_main = np.empty(x.shape[0])
    z_bend = np.empty(x.shape[0])
    peaks = np.full((x.shape[0], 4), np.inf)
    depth = np.full((x.shape[0], problem.spindle_speed.size), np.nan)
    for i, row in enumerate(x):
        ctrl = _candidate(problem, row)
        try:
            sp.check_stable(ctrl, roots_at, "candidate", problem.pade_order)
        except UnstableLoopError:
            z_main[i] = z_bend[i] = -1.0  # unstable: below any constraint
            continue
        z_main[i], z_bend[i] = class_damping_serial(sp, ctrl, roots_at, problem.pade_order)
        peaks[i] = sp.sensitivity_peaks(ctrl, speeds, problem.sensitivity_freq).max(axis=0)
        if (
            z_main[i] < problem.min_damping_ratio
            or z_bend[i] < problem.min_bending_damping_ratio
            or peaks[i].max() > problem.max_sensitivity
        ):
            continue

        def frf_over(s: NDArray[np.float64], ctrl: Controller = ctrl) -> NDArray[np.complex128]:
            return sp.tool_frf(ctrl, w, s)

        depth[i] = speed_consistent_boundary(
            frf_over, speeds, w, problem.cutting, problem.lobes, problem.spindle_speed
        ).depth_limit
    return _evaluation(problem, x, z_main, peaks, depth, z_bend)
