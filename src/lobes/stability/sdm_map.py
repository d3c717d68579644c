"""The discretized one-period map of the milling delay equation (docs/theory.md §6).

Full discretization after Ding et al. (2010): the tooth period's schedule (steps aligned on
tooth entry and exit), the exact step maps of the structure (one augmented ``expm`` per
distinct step length), and the map itself, formed densely for small state spaces or applied
matrix-free (a banded triangular solve per application) with ARPACK finding its leading
multipliers; and the structure-sized characteristic function ``det(μI − Ψ(a(1 − 1/μ)))``
whose roots are the multipliers on the unit circle. :mod:`lobes.stability.sdm` searches the
critical depth on these maps.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg
from numpy.typing import NDArray

from lobes.cutting import Cutting, time_varying_directional_matrix
from lobes.structures import StateSpace

__all__ = [
    "CERT_RADIUS",
    "DENSE_MAX_DIM",
    "FORMED_MIN_BATCH",
    "Period",
    "Schedule",
    "certified_stable",
    "characteristic_function",
    "modal_basis",
    "monodromy_maps",
    "period_maps",
    "radii",
    "radii_dense",
    "radii_formed",
    "step_maps",
    "step_schedule",
]  # internal to lobes.stability

# Maps up to this size (n + 2M unknowns) are formed and solved by dense ``eigvals``, batched
# over depths; larger ones by Arnoldi on the matrix-free step maps. Measured crossover
# (benchmarks/README.md, "SDM: dense or Arnoldi"): see there.
DENSE_MAX_DIM = 64
# Arnoldi: multipliers sought per call, and ARPACK's relative tolerance. ρ only has to
# land on the right side of 1 (the crossing itself is then solved on the characteristic
# function): 1e-7 gives the boundary of 1e-10 to 1e-11 on the 200-speed slotting grid,
# same kinds, in 8–11 % less time (benchmarks/README.md, "Fast SDM").
_ARNOLDI_K = 6
_ARNOLDI_TOL = 1e-7
# Stability certificate (:func:`certified_stable`): it proves ρ < CERT_RADIUS, far enough
# below 1 that no eigenvalue solver (relative error ~1e-7 here) would have reported ρ ≥ 1;
# a modal basis worse conditioned than _CERT_COND is not trusted to that accuracy.
CERT_RADIUS = 1.0 - 1e-3
_CERT_COND = 1e8
# Formed maps + ARPACK (:func:`radii_formed`) for a batch of at least this many depths:
# forming costs a fixed loop over the nodes (≈1 ms for 80 steps) shared by the batch.
FORMED_MIN_BATCH = 4


@dataclass(frozen=True)
class Schedule:
    """One tooth period in cutter angle, independent of the spindle speed.

    The period is a cycle of M transitions node i → node i+1 (node M is node 0 of the next
    period). ``dtheta[i]`` is the transition's angle [rad]; ``cut[i]`` says whether it is a
    cutting step (force interpolated) or free flight (no tooth in cut); ``k_start[i]`` and
    ``k_end[i]`` are ``½·Kt·A`` just after node i and just before node i+1 (one-sided values:
    the directional matrix may jump at a node), shape (M, 2, 2) [N/m² per m of depth].
    ``d_start``, ``d_end`` (same shape, or None without process damping) are the process
    damping's ``(C/(D/2))·Σ_j u_n,j u_n,jᵀ`` over the engaged teeth, likewise one-sided: the
    force is ``−(b/Ω)·d·u̇`` [N·s/m per m of depth, times rad/s].
    """

    dtheta: NDArray[np.float64]
    cut: NDArray[np.bool_]
    k_start: NDArray[np.float64]
    k_end: NDArray[np.float64]
    d_start: NDArray[np.float64] | None = None
    d_end: NDArray[np.float64] | None = None


def _in_cut(phi: NDArray[np.float64], cutting: Cutting) -> NDArray[np.bool_]:
    # Same membership rule as lobes.cutting.time_varying_directional_matrix.
    phi_st, phi_ex = cutting.angles
    wrapped = np.mod(phi, 2 * np.pi)
    return (wrapped >= phi_st) & (wrapped <= phi_ex)


def step_schedule(cutting: Cutting, steps: int) -> Schedule:
    n_teeth = cutting.teeth
    pitch = 2 * np.pi / n_teeth
    phi_st, phi_ex = cutting.angles
    # The summed directional matrix is smooth except where a tooth enters or leaves, i.e. at
    # phi_st and phi_ex modulo the pitch: those are the only breakpoints in a period.
    start = np.mod(phi_st, pitch)
    d = np.mod(phi_ex - phi_st, pitch)
    eps = 1e-12 * pitch
    cuts = [0.0, pitch] if d < eps or d > pitch - eps else [0.0, d, pitch]
    teeth = 2 * np.pi * np.arange(n_teeth) / n_teeth
    segments = []
    for lo, hi in itertools.pairwise(cuts):
        mask = _in_cut(start + 0.5 * (lo + hi) + teeth, cutting)
        segments.append((lo, hi, mask))
    cut_length = sum(hi - lo for lo, hi, mask in segments if mask.any())
    dtheta: list[float] = []
    cut: list[bool] = []
    k_start: list[NDArray[np.float64]] = []
    k_end: list[NDArray[np.float64]] = []
    d_start: list[NDArray[np.float64]] = []
    d_end: list[NDArray[np.float64]] = []
    zero = np.zeros((2, 2))
    damping = 0.0
    if cutting.process_damping > 0.0:
        assert cutting.tool_diameter is not None
        damping = cutting.process_damping / (0.5 * cutting.tool_diameter)
    for lo, hi, mask in segments:
        if not mask.any():
            dtheta.append(hi - lo)
            cut.append(False)
            k_start.append(zero)
            k_end.append(zero)
            d_start.append(zero)
            d_end.append(zero)
            continue
        m = max(1, round(steps * (hi - lo) / cut_length))
        nodes = start + np.linspace(lo, hi, m + 1)
        # Unmasked matrices of the teeth that cut in this segment, at every node.
        phi = nodes[:, None] + teeth[mask]
        a = time_varying_directional_matrix(phi, 0.0, 2 * np.pi, cutting.kr)
        k = 0.5 * cutting.kt * a.sum(axis=1)
        un = np.stack([np.sin(phi), np.cos(phi)], axis=-1)  # (m + 1, teeth, 2)
        d = damping * np.einsum("ntj,ntk->njk", un, un)
        dtheta.extend([(hi - lo) / m] * m)
        cut.extend([True] * m)
        k_start.extend(k[:-1])
        k_end.extend(k[1:])
        d_start.extend(d[:-1])
        d_end.extend(d[1:])
    arrays = (np.asarray(dtheta), np.asarray(cut), np.asarray(k_start), np.asarray(k_end))
    if damping == 0.0:
        return Schedule(*arrays)
    return Schedule(*arrays, np.asarray(d_start), np.asarray(d_end))


@dataclass(frozen=True)
class Period:
    """Per-speed exponentials of one tooth period, reused for every depth.

    phi : (M, n, n)   e^{A h_i}
    g0 : (M, n, 2)    ∫₀^h e^{A(h−s)} (1 − s/h) ds B   weight of the force at the step start
    g1 : (M, n, 2)    ∫₀^h e^{A(h−s)} (s/h) ds B       weight of the force at the step end
    c : (r, n)        the displacement in r = rank(C) coordinates, ``C = U c`` (``U``: 2×r,
                      orthonormal columns): a direction that never moves (a 1-DOF tool) is
                      dropped from the delayed history, which halves the map
    g0k, g1k : (M, n, r)   ``g0 K⁺ U`` and ``g1 K⁻ U``, the delayed terms' weights
    modal : (V, V⁻¹), complex (n, n)   eigenvectors of A (V⁻¹ all nan if V is too badly
                      conditioned to trust), the basis of :func:`certified_stable`
    e0, e1 : (M, n, n) or None   process damping per m of depth, ``g0 E⁺`` and ``g1 E⁻``
                      with ``E = −(d/Ω)·C·A`` the force per state (the velocity ``u̇ = C A x``,
                      the displacement output having ``C B = 0``); None without it
    """

    schedule: Schedule
    c: NDArray[np.float64]
    phi: NDArray[np.float64]
    g0: NDArray[np.float64]
    g1: NDArray[np.float64]
    period: float
    g0k: NDArray[np.float64]
    g1k: NDArray[np.float64]
    modal: tuple[NDArray[np.complex128], NDArray[np.complex128]]
    e0: NDArray[np.float64] | None = None
    e1: NDArray[np.float64] | None = None


def modal_basis(a: NDArray[np.float64]) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """Eigenvectors V of ``a`` and V⁻¹ (all nan if V is too badly conditioned to trust)."""
    _, v = np.linalg.eig(a)
    v = np.asarray(v, dtype=complex)
    if not np.linalg.cond(v) < _CERT_COND:
        return v, np.full(v.shape, np.nan, dtype=complex)
    return v, np.asarray(np.linalg.inv(v), dtype=complex)


def step_exponentials(
    a: NDArray[np.float64], b: NDArray[np.float64], h_all: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Per step of duration ``h_all`` (M,) [s]: ``Φ = e^{Ah}`` (M, n, n) and the weights of
    the force at the step's start and end, ``g0 = ∫₀ʰ e^{A(h−s)}(1 − s/h) ds B`` and
    ``g1 = ∫₀ʰ e^{A(h−s)}(s/h) ds B`` (M, n, 2)."""
    n = a.shape[0]
    # Only a handful of distinct step lengths exist (one per segment): one expm each.
    h_unique, inverse = np.unique(np.round(h_all, 15), return_inverse=True)
    big = np.zeros((h_unique.size, n + 4, n + 4))
    big[:, :n, :n] = a * h_unique[:, None, None]
    big[:, :n, n : n + 2] = b * h_unique[:, None, None]
    big[:, n : n + 2, n + 2 :] = np.eye(2)
    e = scipy.linalg.expm(big)
    phi = e[:, :n, :n]
    gamma0 = e[:, :n, n : n + 2]  # ∫ e^{A(h−s)} ds B
    gamma1 = e[:, :n, n + 2 :]  # ∫ e^{A(h−s)} (s/h) ds B
    return phi[inverse], (gamma0 - gamma1)[inverse], gamma1[inverse]


def period_maps(
    ss: StateSpace,
    schedule: Schedule,
    spindle_speed: float,
    modal: tuple[NDArray[np.complex128], NDArray[np.complex128]] | None = None,
    exponentials: tuple[NDArray[np.float64], ...] | None = None,
) -> Period:
    """The step exponentials of ``schedule`` at ``spindle_speed`` [rad/s]; ``modal`` is
    ``modal_basis(ss.a)`` when the caller has it already (it depends on the structure only), and
    ``exponentials`` the per-step ``(Φ, g0, g1)`` (shapes (M, n, n), (M, n, 2), (M, n, 2)) when
    the caller has computed them (:func:`step_exponentials` is the default)."""
    a, b = np.asarray(ss.a, float), np.asarray(ss.b, float)
    h_all = schedule.dtheta / spindle_speed
    if exponentials is None:
        phi, g0, g1 = step_exponentials(a, b, h_all)
    else:
        phi, g0, g1 = exponentials
    c_out = np.asarray(ss.c, float)
    u, sv, vt = np.linalg.svd(c_out)
    r = max(1, int(np.sum(sv > 1e-12 * sv[0]))) if sv[0] > 0 else 1
    e0 = e1 = None
    if schedule.d_start is not None and schedule.d_end is not None:
        cb = c_out @ b
        if np.abs(cb).max() > 1e-9 * np.abs(c_out @ a @ b).max():
            raise ValueError("process damping needs a displacement output with C·B = 0")
        ca = c_out @ a
        e0 = -g0 @ (schedule.d_start / spindle_speed) @ ca
        e1 = -g1 @ (schedule.d_end / spindle_speed) @ ca
    return Period(
        schedule,
        sv[:r, None] * vt[:r],
        phi,
        g0,
        g1,
        float(schedule.dtheta.sum() / spindle_speed),
        g0 @ schedule.k_start @ u[:, :r],
        g1 @ schedule.k_end @ u[:, :r],
        modal_basis(a) if modal is None else modal,
        e0,
        e1,
    )


def monodromy_maps(per: Period, depth: NDArray[np.float64]) -> NDArray[np.float64]:
    """One-period maps for every depth, shape (n_depth, n + rM, n + rM).

    Columns (and rows) of the map: x at the period start (n), then the displacement (r
    coordinates, ``per.c``) at nodes 0..M−1 of the previous period. ``x`` carries the state
    at the current node as a linear function of those unknowns; ``w`` carries
    ``u(t) − u(t − T)`` there.
    """
    if per.e0 is not None:
        return _damped_maps(per, depth)
    sch, c = per.schedule, per.c
    r_, n = c.shape
    n_nodes = sch.cut.size
    dim = n + r_ * n_nodes
    nd = depth.size
    aa = depth[:, None, None]
    g0k, g1k = per.g0k, per.g1k  # (M, n, r)
    eye = np.eye(r_)
    # x' = Φx + a G0 K⁺ w + a G1 K⁻ w' with w' = C x' − h': the implicit part has rank r,
    # so w' = S (C r − h') with the r×r S = (I − a C G1 K⁻)⁻¹, for all steps at once.
    s_all = np.linalg.inv(eye - depth[None, :, None, None] * (c @ g1k)[:, None])  # (M, nd, r, r)
    x = np.zeros((nd, n, dim))
    x[:, :, :n] = np.eye(n)
    rows = np.empty((nd, dim, dim))
    y = np.broadcast_to(c @ x[0], (nd, r_, dim))
    w = y.copy()
    w[:, :, n : n + r_] -= eye
    for i in range(n_nodes):
        j = n + r_ * i
        rows[:, j : j + r_] = y
        if sch.cut[i]:
            r = per.phi[i] @ x + g0k[i] @ (aa * w)
            w = c @ r
            if i + 1 < n_nodes:
                w[:, :, j + r_ : j + 2 * r_] -= eye
            else:  # node M is node 0 of the next period: its delayed value is u(0) now
                w[:, :, :n] -= c
            w = s_all[i] @ w
            x = r + (aa * g1k[i]) @ w
            y = c @ x
        else:
            x = per.phi[i] @ x
            y = c @ x
            w = y.copy()
            if i + 1 < n_nodes:
                w[:, :, j + r_ : j + 2 * r_] -= eye
            else:
                w[:, :, :n] -= c
    rows[:, :n] = x
    return rows


def _step_maps(
    per: Period, depth: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Each step as ``x_{i+1} = T_i x_i + F_i [v_i; v_{i+1}]`` (v the delayed displacement),
    for every depth: T (n_depth, M, n, n), F (n_depth, M, n, 2r). The process damping
    (``per.e0``, ``per.e1``), not delayed, joins the state terms."""
    c = per.c
    n = c.shape[1]
    a = np.asarray(depth, dtype=float)[:, None, None, None]
    implicit = a * (per.g1k @ c)[None]
    explicit = a * (per.g0k @ c)[None]
    if per.e0 is not None and per.e1 is not None:
        implicit = implicit + a * per.e1[None]
        explicit = explicit + a * per.e0[None]
    d_inv = np.linalg.inv(np.eye(n) - implicit)
    t = d_inv @ (per.phi[None] + explicit)
    weights = -a * np.concatenate([d_inv @ per.g0k[None], d_inv @ per.g1k[None]], axis=-1)
    return t, weights


def step_maps(
    per: Period, depth: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Each step of ``per`` as ``x_{i+1} = T_i x_i + F_i [v_i; v_{i+1}]`` for every depth
    [m] (v the delayed displacement at the step's two nodes): T (n_depth, M, n, n),
    F (n_depth, M, n, 2r); the spindle-speed-variation map builds on them."""
    return _step_maps(per, depth)


def _damped_maps(per: Period, depth: NDArray[np.float64]) -> NDArray[np.float64]:
    """:func:`monodromy_maps` from the step maps of :func:`_step_maps`, the same unknowns:
    x at the period start, then the displacement at nodes 0..M−1 of the previous period."""
    c = per.c
    r, n = c.shape
    m = per.schedule.cut.size
    dim = n + r * m
    t, weights = _step_maps(per, depth)
    nd = depth.size
    x = np.zeros((nd, n, dim))
    x[:, :, :n] = np.eye(n)
    rows = np.empty((nd, dim, dim))
    rows[:, n : n + r] = c @ x[0]
    select = np.zeros((m + 1, 2 * r, dim))
    for i in range(m):
        select[i, :r, n + r * i : n + r * (i + 1)] = np.eye(r)
        if i + 1 < m:
            select[i, r:, n + r * (i + 1) : n + r * (i + 2)] = np.eye(r)
        else:  # node M is node 0 of the next period: its delayed value is u(0) now
            select[i, r:, :n] = c
    for i in range(m):
        x = t[:, i] @ x + weights[:, i] @ select[i]
        if i + 1 < m:
            rows[:, n + r * (i + 1) : n + r * (i + 2)] = c @ x
    rows[:, :n] = x
    return rows


def radii_dense(
    per: Period, depth: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    mu = np.linalg.eigvals(monodromy_maps(per, depth))
    j = np.argmax(np.abs(mu), axis=-1)
    crit = np.take_along_axis(mu, j[:, None], axis=-1)[:, 0].astype(complex)
    return np.abs(crit).astype(float), crit


def certified_stable(per: Period, depth: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Where a cheap norm bound proves ρ < ``CERT_RADIUS`` at each depth [m] (no solve).

    A multiplier μ ≠ 0 of the map is an eigenvalue of the n×n period map Ψ(α), α = a(1 −
    1/μ) (:func:`characteristic_function`), so ``|μ| ≤ ‖Ψ(α)‖`` in any induced norm. For |μ| ≥ R,
    ``|α| ≤ s = a(1 + 1/R)``, and each step ``T_i(α) = (I − α Q_i)⁻¹(Φ_i + α P_i)``
    (``P_i = G0 K⁺ C``, ``Q_i = G1 K⁻ C``) has ``‖T_i‖ ≤ (‖Φ_i‖ + s‖P_i‖)/(1 − s‖Q_i‖)``
    (Neumann series, valid while ``s‖Q_i‖ < 1``). If the product of those bounds is below
    R, no multiplier has |μ| ≥ R. The norm is the 2-norm in the eigenbasis V of A, where
    ``‖Φ_i‖ = e^{σ h_i}`` exactly (σ the largest real part): any invertible V gives a valid
    bound, a good one a useful one. It ignores the phase of the cutting terms, so it only
    certifies depths far below the lobes (measured on the 1-DOF benchmark: up to 1–10 %
    of the critical depth, benchmarks/README.md, "Fast SDM").
    """
    v, v_inv = per.modal
    if not np.isfinite(v_inv).all() or per.e0 is not None:
        # The bound does not carry the process damping's depth-proportional state term.
        return np.zeros(depth.shape, dtype=bool)

    def norms(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(np.linalg.norm(v_inv @ x @ v, ord=2, axis=(-2, -1)), dtype=float)

    phi, p, q = norms(per.phi), norms(per.g0k @ per.c), norms(per.g1k @ per.c)
    s = np.asarray(depth, dtype=float)[:, None] * (1.0 + 1.0 / CERT_RADIUS)
    den = 1.0 - s * q
    with np.errstate(divide="ignore", invalid="ignore"):
        log_b = np.where(den > 0, np.log(phi + s * p) - np.log(np.where(den > 0, den, 1.0)), np.inf)
    return np.asarray(log_b.sum(axis=1) < np.log(CERT_RADIUS), dtype=bool)


def radii_formed(
    per: Period, depth: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """As :func:`radii` with the Arnoldi route, for a batch of depths [m]: the maps formed
    in one batched :func:`monodromy_maps` and ARPACK run on each dense matrix (a dense matvec
    instead of a sparse solve: ≈2× faster per depth for batches, benchmarks/README.md).
    Same start vector and tolerance as :func:`_leading_arnoldi`; the multipliers agree with
    it to that tolerance, not bit for bit."""
    mats = monodromy_maps(per, depth)
    dim = mats.shape[1]
    k = min(_ARNOLDI_K, dim - 2)
    v0 = np.random.default_rng(dim).standard_normal(dim)
    out = np.empty(depth.size, dtype=complex)
    for i, mat in enumerate(mats):
        try:
            mu = scipy.sparse.linalg.eigs(
                mat, k=k, which="LM", tol=_ARNOLDI_TOL, v0=v0, return_eigenvectors=False
            )
        except scipy.sparse.linalg.ArpackNoConvergence:
            mu = np.linalg.eigvals(mat)
        out[i] = mu[np.argmax(np.abs(mu))]
    return np.abs(out), out


def _ordered(
    rows: NDArray[np.int_], cols: NDArray[np.int_], shape: tuple[int, int]
) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int_]]:
    """CSC indices, pointers and the permutation from entry order to CSC order."""
    tag = np.arange(1, rows.size + 1, dtype=float)
    mat = scipy.sparse.coo_matrix((tag, (rows, cols)), shape=shape).tocsc()
    return mat.indices, mat.indptr, mat.data.astype(int) - 1


@functools.lru_cache(maxsize=32)
def _pattern(n: int, m: int) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int_]]:
    """Sparsity of ``L = I − subdiag(T_1 … T_{M−1})`` (n×n blocks; entry order: the
    diagonal, then the T_i blocks), depth-free: each depth only fills ``data``."""
    ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    blk = np.arange(1, m)[:, None, None]
    rows = np.concatenate([np.arange(n * m), (blk * n + ii).ravel()])
    cols = np.concatenate([np.arange(n * m), ((blk - 1) * n + jj).ravel()])
    return _ordered(rows, cols, (n * m, n * m))


def _operator(per: Period, depth: float) -> scipy.sparse.linalg.LinearOperator:
    """The one-period map at ``depth`` [m] as a product of sparse step maps, never formed.

    Same scheme as :func:`monodromy_maps`, with ``z = [x_0; v_0 … v_{M−1}]`` (v: the delayed
    displacement at each node, r coordinates; v_M = C x_0). Each step solved for x_{i+1}
    (the n×n ``D_i = I − a G1 K⁻ C``) is ``x_{i+1} − T_i x_i = F0_i v_i + F1_i v_{i+1}``: the
    node states of a period solve one block lower-bidiagonal sparse system (SuperLU in
    natural order: L is already triangular with a unit diagonal, the factorization is a
    copy), and the map is ``z ↦ [x_M; C x_0; C x_1 … C x_{M−1}]``.
    """
    sch, c = per.schedule, per.c
    r, n = c.shape
    m = sch.cut.size
    t_all, w_all = _step_maps(per, np.array([depth]))
    t, weights = t_all[0], w_all[0]  # (M, n, n), (M, n, 2r)
    indices, indptr, perm = _pattern(n, m)
    data = np.concatenate([np.ones(n * m), -t[1:].ravel()])[perm]
    lower = scipy.sparse.csc_matrix((data, indices, indptr), shape=(n * m, n * m))
    lu = scipy.sparse.linalg.splu(lower, permc_spec="NATURAL", diag_pivot_thresh=0.0)
    t0, dim = t[0], n + r * m

    def apply(z: NDArray[np.float64]) -> NDArray[np.float64]:
        z = np.ravel(z)
        x0 = z[:n]
        u0 = c @ x0
        vv = np.empty((m, 2 * r))
        vv[:, :r] = z[n:].reshape(m, r)
        vv[:-1, r:] = vv[1:, :r]
        vv[-1, r:] = u0  # node M is node 0 of the next period: its delayed value is u(0)
        f = np.matmul(weights, vv[:, :, None])[:, :, 0]
        f[0] += t0 @ x0
        xs = lu.solve(f.ravel()).reshape(m, n)
        out = np.empty(dim)
        out[:n] = xs[-1]
        out[n : n + r] = u0
        out[n + r :] = (xs[:-1] @ c.T).ravel()
        return out

    return scipy.sparse.linalg.LinearOperator((dim, dim), matvec=apply, dtype=float)


def _leading_arnoldi(per: Period, depth: float) -> complex:
    """Largest-modulus multiplier at ``depth`` [m] by implicitly restarted Arnoldi (ARPACK).

    The start vector is fixed (seeded), so a speed gives the same multiplier whatever else
    the process computed before: serial and parallel sweeps agree bit for bit.
    """
    op = _operator(per, depth)
    dim = op.shape[0]
    # A few multipliers, not one: a conjugate pair and a real multiplier of nearly the same
    # modulus (a Hopf and a flip lobe crossing) must both be resolved to rank them.
    k = min(_ARNOLDI_K, dim - 2)
    v0 = np.random.default_rng(dim).standard_normal(dim)
    try:
        mu = scipy.sparse.linalg.eigs(
            op, k=k, which="LM", tol=_ARNOLDI_TOL, v0=v0, return_eigenvectors=False
        )
    except scipy.sparse.linalg.ArpackNoConvergence:
        return complex(radii_dense(per, np.array([depth]))[1][0])
    return complex(mu[np.argmax(np.abs(mu))])


def radii(
    per: Period, depth: NDArray[np.float64], route: str = "auto"
) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """Spectral radius and critical multiplier of the one-period map at each depth [m].

    route : 'dense' (the formed map, batched over depths; faster for small maps),
            'arnoldi' (matrix-free), or 'auto' (by the map's size, ``DENSE_MAX_DIM``)
    """
    dim = per.c.shape[1] + per.c.shape[0] * per.schedule.cut.size
    if route == "dense" or (route == "auto" and dim <= DENSE_MAX_DIM):
        return radii_dense(per, depth)
    mu = np.array([_leading_arnoldi(per, float(a)) for a in depth], dtype=complex)
    return np.abs(mu), mu


def characteristic_function(
    per: Period, depth: NDArray[np.float64], theta: NDArray[np.float64]
) -> NDArray[np.complex128]:
    """``det(μI − Ψ(a(1 − 1/μ)))`` with ``μ = e^{iθ}``, for each (depth [m], θ [rad]) pair.

    A Floquet multiplier μ ≠ 0 of the one-period map has an eigenvector whose history is
    the current period's displacement divided by μ; substituting ``v_i = u_i/μ`` in the
    step maps leaves an n×n period map ``Ψ(α)`` (the steps with ``a`` replaced by
    ``α = a(1 − 1/μ)``), and μ is a multiplier iff ``det(μI − Ψ) = 0``. So a crossing of
    the unit circle is a root of this n×n determinant: no (n + 2M)-sized eigenproblem.
    """
    c = per.c
    n = c.shape[1]
    mu = np.exp(1j * theta)
    alpha = (depth * (1 - 1 / mu))[:, None, None, None]  # (P, 1, 1, 1)
    g0kc = (per.g0k @ c)[None]  # (1, M, n, n)
    g1kc = (per.g1k @ c)[None]
    implicit, explicit = alpha * g1kc, per.phi[None] + alpha * g0kc
    if per.e0 is not None and per.e1 is not None:
        # The process damping acts on the current state, not on u(t) − u(t − T): depth a.
        a = depth[:, None, None, None]
        implicit = implicit + a * per.e1[None]
        explicit = explicit + a * per.e0[None]
    t = np.linalg.solve(np.eye(n) - implicit, explicit)  # (P, M, n, n)
    # Ψ = T_{M−1} ⋯ T_0 by pairwise products (later @ earlier), log₂M batched matmuls.
    while t.shape[1] > 1:
        odd = t[:, -1:] if t.shape[1] % 2 else None
        t = t[:, 1 : 2 * (t.shape[1] // 2) : 2] @ t[:, 0 : 2 * (t.shape[1] // 2) : 2]
        if odd is not None:
            t = np.concatenate([t, odd], axis=1)
    return np.asarray(np.linalg.det(mu[:, None, None] * np.eye(n) - t[:, 0]), dtype=complex)
