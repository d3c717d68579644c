"""The SDM with several delays: helix, variable pitch and runout (docs/theory.md §6).

The straight, uniform cutter has one delay, the tooth period, and one period map
(:mod:`lobes.stability.sdm_map`). The cut features give each tooth ``j`` its own surface
``k`` and delay ``Δθ_jk/Ω`` (:mod:`lobes.engagement`), so the force is

    f(t) = b · Σ_ℓ K_ℓ(t) (u(t) − u(t − τ_ℓ)),

a sum over the delayed terms ``ℓ`` (the distinct lags ``Δθ_jk``), each ``K_ℓ`` the teeth's
matrices that regenerate at that lag, averaged over the depth with a helix. The period is the
cut's own (:func:`period_angle`): the tooth period for a uniform cutter without runout (a
helix alone), half a revolution for pitches alternating on 4 teeth, else one revolution.

The building blocks, reusable for any per-step schedule of directional matrices and delays
(e.g. a varying spindle speed: the lags are fixed in cutter angle, only the steps'
durations change):

- :class:`DelaySchedule` (:func:`delay_schedule`): one period in cutter angle, or several
  (``period=``): the steps (aligned on every tooth's entry and exit, and with a helix where
  the top edge enters or leaves), the lags, and per step the one-sided matrices ``K_ℓ`` of
  each lag at both ends.
- :func:`delay_assembly`: for given step durations (any, not only ``dθ/Ω``), the step
  exponentials (the exact ``e^{A h}`` and the force-ramp integrals of the full
  discretization of Ding et al. 2010) and the one-period map as a sparse block
  lower-triangular system in the node states, affine in the depth (:class:`DelayAssembly`):
  a delayed sample ``u(t_p − τ_ℓ)`` that falls between two nodes is interpolated linearly
  between them, as in the semi-discretization of Insperger & Stépán (2004) for a delay that
  is not a whole number of steps.
- :class:`DelayPeriod`: that map at one depth, as a ``LinearOperator`` for ARPACK, or formed;
  :meth:`DelayPeriod.leading` its critical multiplier.
- :func:`modal_exponentials`: the step exponentials in closed form in A's eigenbasis, for
  schedules whose steps change at every depth.

The depth enters nonlinearly with a helix (the depth sets the top edge's lag), so a map is
built per depth; the critical-depth search is the one of :mod:`lobes.stability.sdm_search`
(:class:`HelixSearch` for one lag equal to the period, :class:`DelaySearch` otherwise).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse
import scipy.sparse.linalg
from numpy.typing import NDArray

from lobes.cutting import Cutting
from lobes.engagement import engagement, tooth_matrices, tooth_offsets
from lobes.stability.sdm_map import (
    CERT_RADIUS,
    DENSE_MAX_DIM,
    Period,
    Schedule,
    characteristic_function,
    modal_basis,
    period_maps,
    radii,
)
from lobes.stability.sdm_search import Search, char_root, combined_search
from lobes.structures import StateSpace

if TYPE_CHECKING:
    from lobes.stability.sdm import Discretization

__all__ = [
    "DelayAssembly",
    "DelayPeriod",
    "DelaySchedule",
    "DelaySearch",
    "HelixSearch",
    "delay_assembly",
    "delay_critical_depth",
    "delay_maps",
    "delay_schedule",
    "modal_exponentials",
    "needs_delays",
    "period_angle",
]

_ARNOLDI_K = 6
_ARNOLDI_TOL = 1e-7
# Interpolation steps of :meth:`DelaySearch._root` before it leaves the cell to brentq.
_INTERP_MAX = 4
# Node angles this close [rad] are one node, and a delayed sample this close to a node is
# that node's value (an exact multiple of the step gives the plain delayed node).
_SNAP = 1e-9


def needs_delays(cutting: Cutting) -> bool:
    """Whether the cut needs this module: a helix, variable pitch or runout."""
    return not cutting.straight


@functools.lru_cache(maxsize=64)
def period_angle(cutting: Cutting) -> float:
    """The cut's period in cutter angle [rad]: the angle of the fewest teeth d after which the
    pitches and runout repeat (d divides N): the pitch 2π/N for a uniform cutter without
    runout (a helix or not), π for pitches alternating on 4 teeth, else one revolution 2π."""
    n = cutting.teeth
    p = cutting.pitches
    r = np.zeros(n) if cutting.runout is None else np.asarray(cutting.runout, dtype=float)
    for d in range(1, n + 1):
        if n % d:
            continue
        if np.allclose(np.roll(p, -d), p, rtol=0.0, atol=1e-12) and np.array_equal(
            np.roll(r, -d), r
        ):
            return 2 * np.pi if d == n else float(np.sum(p[:d]))
    return 2 * np.pi


@dataclass(frozen=True)
class DelaySchedule:
    """One period in cutter angle with several delays, for one depth.

    dtheta : (M,) [rad]          the steps; node i+1 is node i plus dtheta[i], node M is node 0
                                 of the next period
    cut : (M,) bool              cutting step (force interpolated) or free flight
    lag : (L,) [rad]             the delayed terms' lags Δθ (delay τ_ℓ = lag_ℓ/Ω at constant
                                 speed), each ≤ the period
    k_start, k_end : (M, L, 2, 2)   ½·Kt·(depth-averaged matrix of the teeth regenerating at
                                 lag ℓ) just after node i and just before node i+1 [N/m² per
                                 m of depth]
    period : float [rad]         the period in cutter angle (sum of dtheta)
    """

    dtheta: NDArray[np.float64]
    cut: NDArray[np.bool_]
    lag: NDArray[np.float64]
    k_start: NDArray[np.float64]
    k_end: NDArray[np.float64]
    period: float

    @property
    def node_angle(self) -> NDArray[np.float64]:
        """Angle of nodes 0..M [rad] from the period's start, shape (M+1,)."""
        return np.concatenate([[0.0], np.cumsum(self.dtheta)])


def delay_schedule(
    cutting: Cutting, steps: int, depth: float, period: float | None = None
) -> DelaySchedule:
    """The schedule of ``cutting`` at axial depth ``depth`` [m] (it matters with a helix only),
    ``steps`` steps across the cutting part of each tooth pass on average (so a period of one
    revolution has ``N·steps`` cutting steps; a helix adds one step where a top edge enters
    or leaves). ``period`` [rad]: :func:`period_angle` unless given (a whole multiple of it,
    e.g. 2π: the map over several periods)."""
    period = period_angle(cutting) if period is None else float(period)
    eng = engagement(cutting)
    off = tooth_offsets(cutting)[eng.tooth]  # (P,) per piece
    kr = cutting.kr
    psi = 0.0
    if cutting.helix_angle > 0.0:
        assert cutting.tool_diameter is not None
        psi = 2.0 * depth * np.tan(cutting.helix_angle) / cutting.tool_diameter
    if psi <= _SNAP * period:
        # A ramp narrower than a merged breakpoint: straight teeth, within O(ψ_b).
        psi = 0.0
    # With a uniform period every tooth passes once in it: tooth j's bottom edge is at
    # θ + off_j, θ in [0, period). The matrices are smooth between a bottom edge's and (with
    # a helix) a top edge's entry and exit: the breakpoints.
    starts = np.mod(eng.lo - off, period)
    ends = np.mod(eng.hi - off, period)
    breaks = [0.0, period, *starts, *ends]
    if psi > 0.0:
        breaks += [*np.mod(starts + psi, period), *np.mod(ends + psi, period)]
    b = np.unique(np.asarray(breaks))
    b = b[np.concatenate([[True], np.diff(b) > _SNAP * period])]
    b[-1] = period
    lags = np.unique(np.round(eng.lag, 12))
    onehot = np.searchsorted(lags, np.round(eng.lag, 12))[:, None] == np.arange(lags.size)
    onehot = onehot.astype(float)  # (P, L): the lag of each piece

    def pieces_at(
        theta: NDArray[np.float64], inside: NDArray[np.bool_] | None
    ) -> NDArray[np.float64]:
        """(len(theta), L, 2, 2): the pieces' matrices summed per lag; ``inside`` (len(theta),
        P) decides straight teeth's membership (the segment midpoint's)."""
        mats = tooth_matrices(theta[:, None] + off, eng.lo, eng.hi, kr, psi, inside)
        return np.asarray(np.einsum("qpij,pl->qlij", mats, onehot), dtype=float)

    lo, hi = b[:-1], b[1:]
    mid = 0.5 * (lo + hi)
    if psi == 0.0:
        w = np.mod(mid[:, None] + off, 2 * np.pi)
        inside = (w >= eng.lo) & (w <= eng.hi)  # (segments, P)
        active = inside.any(axis=1)
    else:
        inside = None
        active = np.abs(pieces_at(mid, None)).reshape(mid.size, -1).max(axis=1) > 0.0
    cut_length = float(np.sum((hi - lo)[active]))
    total = steps * cutting.teeth * period / (2 * np.pi)
    m = np.where(active, np.maximum(1, np.round(total * (hi - lo) / cut_length)), 1).astype(int)
    seg = np.repeat(np.arange(lo.size), m)  # the segment of each step
    k = np.arange(seg.size) - np.repeat(np.cumsum(m) - m, m)  # step within its segment
    width = (hi - lo)[seg] / m[seg]
    theta0 = lo[seg] + k * width
    theta1 = np.where(k + 1 == m[seg], hi[seg], theta0 + width)
    cut = active[seg]
    ins = None if inside is None else inside[seg]
    k_start = np.zeros((seg.size, lags.size, 2, 2))
    k_end = np.zeros_like(k_start)
    # Both ends of every cutting step in one call (elementwise: the same values).
    ends_in = None if ins is None else np.concatenate([ins[cut], ins[cut]])
    both = 0.5 * cutting.kt * pieces_at(np.concatenate([theta0[cut], theta1[cut]]), ends_in)
    n_cut = int(cut.sum())
    k_start[cut], k_end[cut] = both[:n_cut], both[n_cut:]
    return DelaySchedule(theta1 - theta0, cut, lags, k_start, k_end, period)


def _delayed_nodes(
    sch: DelaySchedule,
) -> tuple[NDArray[np.int_], NDArray[np.float64]]:
    """For every node p = 0..M and lag ℓ, the node g (global: g < 0 is node g + M of the
    previous period) at or before the delayed angle ``θ_p − lag_ℓ``, and the weight w of
    node g + 1 (linear interpolation). Shapes (M+1, L)."""
    theta = sch.node_angle
    m = sch.dtheta.size
    ext = np.concatenate([theta[:-1] - sch.period, theta])  # global nodes −M .. M
    target = theta[:, None] - sch.lag[None, :]
    idx = np.searchsorted(ext, target + _SNAP, side="right") - 1
    idx = np.clip(idx, 0, ext.size - 2)
    left, right = ext[idx], ext[idx + 1]
    w = np.clip((target - left) / (right - left), 0.0, 1.0)
    w = np.where(w < _SNAP, 0.0, w)
    return idx - m, w


@dataclass(frozen=True)
class DelayPeriod:
    """The one-period map at one depth, ``z ↦ Mz`` with ``z = [x_0 (n); v_0 … v_{M−1} (r
    each)]``, v the displacement at the nodes of the previous period in rank(C) coordinates.

    The node states ``X = [x_1 … x_M]`` solve ``L X = R z`` (L sparse block lower-triangular:
    each step's own implicit term, the previous node, and earlier nodes of this period that a
    short delay reaches); the map is ``z ↦ [x_M; C x_0; C x_1 … C x_{M−1}]``.

    period : float [s], the period's duration
    """

    lower: scipy.sparse.csc_matrix
    rhs: scipy.sparse.csr_matrix
    c: NDArray[np.float64]
    period: float

    @property
    def dim(self) -> int:
        return int(self.rhs.shape[1])

    def _lu(self) -> scipy.sparse.linalg.SuperLU:
        # L is block lower-triangular with near-identity diagonal blocks: natural order and
        # no pivoting factor it without fill-in (pivoting filled it, 30× slower).
        return scipy.sparse.linalg.splu(self.lower, permc_spec="NATURAL", diag_pivot_thresh=0.0)

    def operator(self) -> scipy.sparse.linalg.LinearOperator:
        lu = self._lu()
        r, n = self.c.shape
        m = self.lower.shape[0] // n
        dim = self.dim

        def apply(z: NDArray[np.float64]) -> NDArray[np.float64]:
            z = np.ravel(z)
            xs = lu.solve(self.rhs @ z).reshape(m, n)
            out = np.empty(dim)
            out[:n] = xs[-1]
            out[n : n + r] = self.c @ z[:n]
            out[n + r :] = (xs[:-1] @ self.c.T).ravel()
            return out

        return scipy.sparse.linalg.LinearOperator((dim, dim), matvec=apply, dtype=float)

    def formed(self) -> NDArray[np.float64]:
        """The map as a dense (dim, dim) matrix."""
        lu = self._lu()
        r, n = self.c.shape
        m = self.lower.shape[0] // n
        xs = lu.solve(self.rhs.toarray()).reshape(m, n, self.dim)
        out = np.empty((self.dim, self.dim))
        out[:n] = xs[-1]
        out[n : n + r] = 0.0
        out[n : n + r, :n] = self.c
        out[n + r :] = np.einsum("rn,mnd->mrd", self.c, xs[:-1]).reshape(-1, self.dim)
        return out

    def leading(self, route: str = "auto") -> complex:
        """Largest-modulus multiplier (dense ``eigvals`` for a small map, else ARPACK with a
        seeded start vector, so serial and parallel sweeps agree bit for bit)."""
        dim = self.dim
        if route == "dense" or (route == "auto" and dim <= DENSE_MAX_DIM):
            mu = np.linalg.eigvals(self.formed())
            return complex(mu[np.argmax(np.abs(mu))])
        v0 = np.random.default_rng(dim).standard_normal(dim)
        try:
            mu = scipy.sparse.linalg.eigs(
                self.operator(), k=min(_ARNOLDI_K, dim - 2), which="LM", tol=_ARNOLDI_TOL,
                v0=v0, return_eigenvectors=False,
            )  # fmt: skip
        except scipy.sparse.linalg.ArpackNoConvergence:
            mu = np.linalg.eigvals(self.formed())
        return complex(mu[np.argmax(np.abs(mu))])


def _compressed(
    rows: NDArray[np.int_], cols: NDArray[np.int_], shape: tuple[int, int], by_column: bool
) -> tuple[NDArray[np.int_], NDArray[np.int32], NDArray[np.int32]]:
    """For entries (rows, cols) with repeats: each entry's slot in the compressed (CSC if
    ``by_column``, else CSR) data, and the indices and pointers of that matrix."""
    major, minor = (cols, rows) if by_column else (rows, cols)
    size = shape[0] if by_column else shape[1]
    keys, slot = np.unique(major.astype(np.int64) * size + minor, return_inverse=True)
    n_major = shape[1] if by_column else shape[0]
    ptr = np.searchsorted(keys // size, np.arange(n_major + 1)).astype(np.int32)
    return slot, (keys % size).astype(np.int32), ptr


@dataclass(frozen=True)
class DelayBound:
    """A norm bound on the one-period map's multipliers, for any depth without a solve.

    Step i's equation is ``Σ_g (B⁰_ig + b·B_ig) x_g = 0`` over global nodes g ≤ i + 1 (the
    previous period's g < 0), with ``B⁰`` the identity at g = i + 1 and ``−Φ_i`` at g = i. A
    multiplier μ's eigenvector has ``x_g = x_{g+M}/μ``, so ``y_i = μ^{−i/M} x_i`` is
    M-periodic and ``y_{i+1} = μ^{−1/M} D_i⁻¹ [(Φ_i − b B_ii) y_i − b Σ_g μ^{(g−i)/M} B_ig
    y_{g mod M}]`` with ``D_i = I + b B_{i,i+1}``. In the eigenbasis of A with the max norm
    (``‖Φ_i‖ = e^{σ h_i}``), for |μ| ≥ R the norms ``η_i = ‖y_i‖`` satisfy ``η ≤ Γη``
    elementwise, Γ ≥ 0 (M×M, from ``‖B_ig‖`` and ``1/(1 − b‖B_{i,i+1}‖)``). If a sweep in
    node order (earlier nodes' new values, later ones' old: ``(I − Γ_<) w' = Γ_≥ w``) gives
    ``w' < w`` elementwise for some w > 0, then η = 0 (η ≤ t·w implies η ≤ t·w', so t = 0):
    no multiplier with |μ| ≥ R. The same R as :func:`~lobes.stability.sdm_map.
    certified_stable`; it only certifies depths well below the lobes.

    phi, p, q : (M,)          ``‖Φ_i‖``, ``‖B_ii‖``, ``‖B_{i,i+1}‖`` (per m of depth)
    row, col : (K,) int       the other terms' sweep positions (node i + 1 and node g mod M,
                              node 0 last: position M − 1)
    step, w : (K,)            their step i and ``‖B_ig‖·R^{−(i−g)/M}`` (per m of depth)
    """

    phi: NDArray[np.float64]
    p: NDArray[np.float64]
    q: NDArray[np.float64]
    row: NDArray[np.int_]
    col: NDArray[np.int_]
    step: NDArray[np.int_]
    w: NDArray[np.float64]

    @staticmethod
    def build(
        a: NDArray[np.float64],
        phi: NDArray[np.float64],
        step: NDArray[np.int_],
        node: NDArray[np.int_],
        lin: NDArray[np.float64],
    ) -> DelayBound | None:
        """From the per-depth blocks ``lin`` (K, n, n) of step ``step`` on global node
        ``node``; None if A's eigenbasis is not trusted (``modal_basis``)."""
        v, v_inv = modal_basis(a)
        if not np.isfinite(v_inv).all():
            return None
        m = phi.shape[0]

        def norm(x: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.asarray(np.abs(v_inv @ x @ v).sum(axis=-1).max(axis=-1), dtype=float)

        key, inverse = np.unique(step * (2 * m + 2) + (node + m + 1), return_inverse=True)
        summed = np.zeros((key.size, *lin.shape[1:]))
        np.add.at(summed, inverse, lin)
        i = key // (2 * m + 2)
        g = key % (2 * m + 2) - m - 1
        size = norm(summed)
        p, q = np.zeros(m), np.zeros(m)
        p[i[g == i]] = size[g == i]
        q[i[g == i + 1]] = size[g == i + 1]
        other = (g != i) & (g != i + 1) & (size > 0.0)
        i, g = i[other], g[other]
        pos = (np.arange(m) - 1) % m  # node ↦ sweep position (node 0 last)
        return DelayBound(
            norm(phi), p, q, pos[(i + 1) % m], pos[np.mod(g, m)], i,
            size[other] * CERT_RADIUS ** (-(i - g) / m),
        )  # fmt: skip

    def certified(self, depth: NDArray[np.float64], sweeps: int = 4) -> NDArray[np.bool_]:
        """Whether the bound proves ρ < R at each depth [m] (ascending; after the first
        depth it cannot certify it stops: the bound grows with the depth)."""
        m = self.phi.size
        out = np.zeros(np.shape(depth), dtype=bool)
        chain_col = (np.arange(m) + m - 1) % m  # node i's position; the row is node i + 1's
        rows = np.concatenate([np.arange(m), self.row])
        cols = np.concatenate([chain_col, self.col])
        step = np.concatenate([np.arange(m), self.step])
        lower = cols < rows
        # Fixed patterns, filled per depth: I − Γ_< (CSC) and Γ_≥ (CSR).
        diag = np.arange(m)
        slot_l, *pat_l = _compressed(
            np.concatenate([diag, rows[lower]]), np.concatenate([diag, cols[lower]]), (m, m),
            by_column=True,
        )  # fmt: skip
        slot_u, *pat_u = _compressed(rows[~lower], cols[~lower], (m, m), by_column=False)
        ones = np.ones(m)
        w = np.ones(m)
        flat = np.asarray(depth, dtype=float).ravel()
        for j in np.argsort(flat, kind="stable"):
            b = float(flat[j])
            den = 1.0 - b * self.q
            if not np.all(den > 0.0):
                break
            f = (CERT_RADIUS ** (-1.0 / m) / den)[step]
            data = f * np.concatenate([self.phi + b * self.p, b * self.w])
            dl = np.bincount(slot_l, np.concatenate([ones, -data[lower]]), minlength=pat_l[0].size)
            du = np.bincount(slot_u, data[~lower], minlength=pat_u[0].size)
            lo = scipy.sparse.csc_matrix((dl, *pat_l), shape=(m, m))
            up = scipy.sparse.csr_matrix((du, *pat_u), shape=(m, m))
            lu = scipy.sparse.linalg.splu(lo, permc_spec="NATURAL", diag_pivot_thresh=0.0)
            # From the last depth's vector: the Perron vectors of nearby depths are close.
            for _ in range(sweeps):
                new = lu.solve(up @ w)
                if np.all(new < w):
                    out.flat[j] = True
                    break
                if not np.all(new > 0.0):
                    break
                w = new / np.max(new)
            if not out.flat[j]:
                break
            w = new / np.max(new)
        return out


@dataclass(frozen=True)
class DelayAssembly:
    """The one-period map's sparse system at one speed, affine in the depth: the entries of
    ``L`` and ``R`` are ``const + b·lin`` (the exponentials do not depend on b, every cutting
    term is proportional to it), summed into fixed compressed patterns.
    :meth:`at` gives the :class:`DelayPeriod` at a depth without rebuilding anything."""

    shape_l: tuple[int, int]
    shape_r: tuple[int, int]
    slot_l: NDArray[np.int_]
    pattern_l: tuple[NDArray[np.int32], NDArray[np.int32]]
    const_l: NDArray[np.float64]
    lin_l: NDArray[np.float64]
    slot_r: NDArray[np.int_]
    pattern_r: tuple[NDArray[np.int32], NDArray[np.int32]]
    const_r: NDArray[np.float64]
    lin_r: NDArray[np.float64]
    c: NDArray[np.float64]
    period: float
    # (A, Φ, step, node, block): the per-depth blocks of each step's equation on x at
    # global node g (negative: the previous period), for :attr:`bound`.
    bound_terms: tuple[NDArray[np.float64], ...] | None = None

    @functools.cached_property
    def bound(self) -> DelayBound | None:
        """The norm bound (:class:`DelayBound`), built on first use (the island check's
        map needs it, the others do not)."""
        if self.bound_terms is None:
            return None
        a, phi, step, node, lin = self.bound_terms
        return DelayBound.build(a, phi, step.astype(int), node.astype(int), lin)

    def at(self, depth: float) -> DelayPeriod:
        size_l, size_r = self.pattern_l[0].size, self.pattern_r[0].size
        dl = np.bincount(self.slot_l, self.const_l + depth * self.lin_l, minlength=size_l)
        dr = np.bincount(self.slot_r, self.const_r + depth * self.lin_r, minlength=size_r)
        lower = scipy.sparse.csc_matrix((dl, *self.pattern_l), shape=self.shape_l)
        rhs = scipy.sparse.csr_matrix((dr, *self.pattern_r), shape=self.shape_r)
        return DelayPeriod(lower, rhs, self.c, self.period)


def delay_assembly(
    ss: StateSpace,
    sch: DelaySchedule,
    durations: NDArray[np.float64],
    exponentials: tuple[NDArray[np.float64], ...] | None = None,
) -> DelayAssembly:
    """The one-period map of ``ss`` on schedule ``sch`` whose steps last ``durations`` [s]
    (``sch.dtheta/Ω`` at constant speed), shape (M,), for any depth (:class:`DelayAssembly`).

    Step i of the full discretization, the force interpolated linearly between the step's
    ends, ``f = b·Σ_ℓ K_ℓ (u − ũ_ℓ)`` with ``ũ_ℓ`` the displacement ``lag_ℓ`` earlier:
    ``D_i x_{i+1} − E_i x_i + b·G0 Σ_ℓ K⁺_ℓ ũ_ℓ(θ_i) + b·G1 Σ_ℓ K⁻_ℓ ũ_ℓ(θ_{i+1}) = 0``,
    ``D_i = I − b·G1 K⁻ C``, ``E_i = Φ_i + b·G0 K⁺ C`` (``K = Σ_ℓ K_ℓ``); each ``ũ`` is
    interpolated linearly between the two nodes around its delayed angle. ``exponentials``:
    the steps' ``(Φ, g0, g1)`` if the caller has them (e.g. :func:`modal_exponentials`).
    """
    h = np.asarray(durations, dtype=float)
    # The step exponentials as sdm_map computes them (the schedule's matrices unused).
    m = h.size
    blank = Schedule(h, sch.cut, np.zeros((m, 2, 2)), np.zeros((m, 2, 2)))
    per = period_maps(ss, blank, 1.0, exponentials=exponentials)
    phi, g0, g1, c = per.phi, per.g0, per.g1, per.c
    r, n = c.shape
    u, _, _ = np.linalg.svd(np.asarray(ss.c, float))
    ur = u[:, :r]
    cfull = ur @ c  # (2, n) = C
    eye = np.broadcast_to(np.eye(n), (m, n, n))
    diag_lin = -(g1 @ sch.k_end.sum(axis=1) @ cfull)  # D_i per unit depth, minus I
    prev_lin = g0 @ sch.k_start.sum(axis=1) @ cfull  # E_i per unit depth, minus Φ
    g, w = _delayed_nodes(sch)  # (M+1, L)
    q_start = (g0[:, None] @ sch.k_start) @ ur  # (M, L, n, r) per unit depth
    q_end = (g1[:, None] @ sch.k_end) @ ur
    rows_l: list[NDArray[np.int_]] = []
    cols_l: list[NDArray[np.int_]] = []
    const_l: list[NDArray[np.float64]] = []
    lin_l: list[NDArray[np.float64]] = []
    rows_r: list[NDArray[np.int_]] = []
    cols_r: list[NDArray[np.int_]] = []
    const_r: list[NDArray[np.float64]] = []
    lin_r: list[NDArray[np.float64]] = []
    # Per unit depth, the coefficient block of each step's equation on x at global node g
    # (negative: the previous period), for the norm bound (:class:`DelayBound`).
    bound_i: list[NDArray[np.int_]] = []
    bound_g: list[NDArray[np.int_]] = []
    bound_lin: list[NDArray[np.float64]] = []
    steps = np.arange(m)
    ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    ir, jr = np.meshgrid(np.arange(n), np.arange(r), indexing="ij")

    def add_x(
        i: NDArray[np.int_], node: NDArray[np.int_], const: NDArray[np.float64] | None,
        lin: NDArray[np.float64],
    ) -> None:  # fmt: skip
        """Blocks const + b·lin (k, n, n) at row block i, on x at global node ``node`` ≥ 0:
        in L for node ≥ 1, moved to R (negated) for node 0 (x_0, an unknown of z)."""
        cst = np.zeros_like(lin) if const is None else const
        bound_i.append(i)
        bound_g.append(node)
        bound_lin.append(lin)
        inner = node >= 1
        if inner.any():
            rows_l.append((i[inner, None, None] * n + ii).ravel())
            cols_l.append(((node[inner] - 1)[:, None, None] * n + jj).ravel())
            const_l.append(cst[inner].ravel())
            lin_l.append(lin[inner].ravel())
        first = node == 0
        if first.any():
            rows_r.append((i[first, None, None] * n + ii).ravel())
            cols_r.append(np.broadcast_to(jj, (int(first.sum()), n, n)).ravel())
            const_r.append(-cst[first].ravel())
            lin_r.append(-lin[first].ravel())

    add_x(steps, steps + 1, eye, diag_lin)
    add_x(steps, steps, -phi, -prev_lin)
    for side, q in ((0, q_start), (1, q_end)):
        at, wt = (g[:-1], w[:-1]) if side == 0 else (g[1:], w[1:])
        for ell in range(sch.lag.size):
            for node, weight in ((at[:, ell], 1.0 - wt[:, ell]), (at[:, ell] + 1, wt[:, ell])):
                use = sch.cut & (weight != 0.0)
                if not use.any():
                    continue
                # A node up to i + 1 keeps L block lower-triangular (a delay shorter than
                # a step reaches the implicit node itself).
                blk = weight[use, None, None] * q[use, ell]  # (k, n, r)
                i, nd = steps[use], node[use]
                past = nd < 0  # the previous period: v at node nd + M, in R
                if past.any():
                    bound_i.append(i[past])
                    bound_g.append(nd[past])
                    bound_lin.append(blk[past] @ c)
                    rows_r.append((i[past, None, None] * n + ir).ravel())
                    cols_r.append((n + (nd[past] + m)[:, None, None] * r + jr).ravel())
                    const_r.append(np.zeros(blk[past].size))
                    lin_r.append(-blk[past].ravel())
                if (~past).any():
                    add_x(i[~past], nd[~past], None, blk[~past] @ c)
    shape_l = (n * m, n * m)
    shape_r = (n * m, n + r * m)
    rl, cl = np.concatenate(rows_l), np.concatenate(cols_l)
    rr, cr = np.concatenate(rows_r), np.concatenate(cols_r)
    slot_l, *pattern_l = _compressed(rl, cl, shape_l, by_column=True)
    slot_r, *pattern_r = _compressed(rr, cr, shape_r, by_column=False)
    return DelayAssembly(
        shape_l, shape_r,
        slot_l, (pattern_l[0], pattern_l[1]), np.concatenate(const_l), np.concatenate(lin_l),
        slot_r, (pattern_r[0], pattern_r[1]), np.concatenate(const_r), np.concatenate(lin_r),
        c, float(h.sum()),
        (
            np.asarray(ss.a, float), phi, np.concatenate(bound_i), np.concatenate(bound_g),
            np.concatenate(bound_lin),
        ),
    )  # fmt: skip


def delay_maps(
    ss: StateSpace, sch: DelaySchedule, durations: NDArray[np.float64], depth: float
) -> DelayPeriod:
    """The one-period map of ``ss`` cutting at ``depth`` [m] on schedule ``sch`` whose steps
    last ``durations`` [s], shape (M,) (:func:`delay_assembly` at that depth)."""
    return delay_assembly(ss, sch, durations).at(depth)


class _Maps:
    """The maps of one cut at one speed, built per depth (cached): with a helix the schedule
    itself depends on the depth, without one only the cutting terms do."""

    def __init__(self, ss: StateSpace, cutting: Cutting, steps: int, spindle_speed: float) -> None:
        self.ss, self.cutting, self.steps, self.speed = ss, cutting, steps, spindle_speed
        self.fixed = None if cutting.helix_angle > 0.0 else delay_schedule(cutting, steps, 0.0)
        self.modal: tuple[NDArray[np.complex128], NDArray[np.complex128]] | None = None
        self.assembly = (
            None
            if self.fixed is None
            else delay_assembly(ss, self.fixed, self.fixed.dtheta / spindle_speed)
        )

    def schedule(self, depth: float) -> DelaySchedule:
        if self.fixed is not None:
            return self.fixed
        return delay_schedule(self.cutting, self.steps, depth)

    def at(self, depth: float) -> DelayPeriod:
        if self.assembly is not None:
            return self.assembly.at(depth)
        # A helix: the steps move with the depth; their exponentials in the eigenbasis.
        sch = self.schedule(depth)
        h = sch.dtheta / self.speed
        a, b = np.asarray(self.ss.a, float), np.asarray(self.ss.b, float)
        if self.modal is None:
            self.modal = modal_basis(a)
        exps = modal_exponentials(a, b, self.modal, h)
        return delay_assembly(self.ss, sch, h, exps).at(depth)


class DelaySearch(Search):
    """:class:`~lobes.stability.sdm_search.Search` on the several-delay maps: the same depth
    grid, bracket, island check and Richardson, with each depth's map built afresh and its
    crossing solved by ``brentq`` on ρ − 1 (the n×n characteristic function needs a single
    delay equal to the period)."""

    def __init__(self, maps: _Maps, depth_max: float, method: Discretization, rtol: float) -> None:
        self.maps = maps
        sch = maps.schedule(depth_max)
        r = np.linalg.matrix_rank(np.asarray(maps.ss.c, float))
        self._grid(depth_max, method, rtol, maps.ss.a.shape[0] + r * sch.cut.size)
        self.dense = False  # each depth has its own map: no batch to speculate in

    def _radii(
        self, depth: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
        mu = np.array([self.maps.at(float(a)).leading(self.route) for a in depth], dtype=complex)
        return np.abs(mu), mu

    def _root(self, lo: float, hi: float, k: int) -> tuple[float, complex] | None:
        """The crossing of ρ = 1 in the cell by interpolation of log ρ: a secant from the
        cell's ends, then inverse quadratic interpolation through the nearest three points,
        each a map evaluation, until the next estimate moves by less than ``rtol/10``; its
        multiplier is the evaluated one nearest the root. None (then ``brentq``) if that
        does not settle in a few steps or leaves the cell."""
        if k < 0:
            return None
        pts = [(lo, float(np.log(self.cache[k][0])), self.cache[k][1])]
        pts.append((hi, float(np.log(self.cache[k + 1][0])), self.cache[k + 1][1]))
        if not (np.isfinite(pts[0][1]) and np.isfinite(pts[1][1])) or pts[0][1] >= 0.0:
            return None
        guess = lo - pts[0][1] * (hi - lo) / (pts[1][1] - pts[0][1])
        for _ in range(_INTERP_MAX):
            if not lo < guess < hi:
                return None
            rho, mu = self._at(guess)
            pts.append((guess, float(np.log(rho)), mu))
            near = sorted(pts, key=lambda p: abs(p[0] - guess))[:3]
            (x0, f0, _), (x1, f1, _), (x2, f2, _) = near
            if len({f0, f1, f2}) < 3:
                return None
            new = (
                x0 * f1 * f2 / ((f0 - f1) * (f0 - f2))
                + x1 * f0 * f2 / ((f1 - f0) * (f1 - f2))
                + x2 * f0 * f1 / ((f2 - f0) * (f2 - f1))
            )
            if abs(new - guess) <= 0.1 * self.rtol * guess and lo <= new <= hi:
                nearest = min(pts, key=lambda p: abs(p[0] - new))
                return float(new), complex(nearest[2])
            guess = new
        return None

    def _stable(self, depth: NDArray[np.float64]) -> bool:
        bound = None if self.maps.assembly is None else self.maps.assembly.bound
        if bound is not None:
            depth = depth[~bound.certified(depth)]
        # The scan that follows a "no" evaluates the same depths: cache them.
        return bool(np.all(self.rho([self.index_of(float(a)) for a in depth]) < 1.0))


# Eigenbases this well conditioned give the step exponentials in closed form to ~1e-13 of
# expm (measured on modal and AMB loop structures, cond 1e3–1e4)
# (:func:`modal_exponentials`); a worse one takes expm.
_MODAL_COND = 1e6


def _phi2(z: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """``(e^z − 1 − z)/z²``, by its series where the difference would cancel."""
    small = np.abs(z) < 0.1
    out = np.empty_like(z)
    zs = z[small]
    term, total = np.full(zs.shape, 0.5, dtype=complex), np.zeros(zs.shape, dtype=complex)
    for k in range(14):  # Σ z^k/(k+2)!, to 1e-17 for |z| < 0.1
        total += term
        term = term * zs / (k + 3)
    out[small] = total
    zb = z[~small]
    out[~small] = (np.expm1(zb) - zb) / zb**2
    return out


def modal_exponentials(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    modal: tuple[NDArray[np.complex128], NDArray[np.complex128]],
    h_all: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None:
    """:func:`~lobes.stability.sdm_map.step_exponentials` in the eigenbasis ``A = VΛV⁻¹``:
    ``Φ = V e^{Λh} V⁻¹``, ``∫₀ʰ e^{A(h−s)} ds B = V h φ1(Λh) V⁻¹ B`` and ``∫₀ʰ e^{A(h−s)}(s/h)
    ds B = V h φ2(Λh) V⁻¹ B`` with ``φ1(z) = (e^z − 1)/z``, ``φ2(z) = (e^z − 1 − z)/z²``: no
    expm per depth where a helix changes the steps at every depth. None if the eigenbasis is
    not conditioned well enough (``_MODAL_COND``)."""
    v, v_inv = modal
    if not np.isfinite(v_inv).all() or not np.linalg.cond(v) < _MODAL_COND:
        return None
    lam = np.einsum("ij,jk,ki->i", v_inv, a, v)
    h_unique, inverse = np.unique(np.round(h_all, 15), return_inverse=True)
    z = h_unique[:, None] * lam[None, :]  # (H, n); A is stable: z ≠ 0
    e = np.exp(z)
    phi1 = np.expm1(z) / z
    vb = v_inv @ b
    phi = np.einsum("ij,hj,jk->hik", v, e, v_inv).real
    gamma0 = (np.einsum("ij,hj,jk->hik", v, h_unique[:, None] * phi1, vb)).real
    gamma1 = (np.einsum("ij,hj,jk->hik", v, h_unique[:, None] * _phi2(z), vb)).real
    return phi[inverse], (gamma0 - gamma1)[inverse], gamma1[inverse]


class HelixSearch(Search):
    """:class:`~lobes.stability.sdm_search.Search` for a single delay equal to the period (a
    helix on a uniform cutter without runout): the straight-tooth map of
    :mod:`lobes.stability.sdm_map` on each depth's own schedule, with its characteristic
    function and norm certificate evaluated on the map of the depth they are asked at."""

    def __init__(self, maps: _Maps, depth_max: float, method: Discretization, rtol: float) -> None:
        self.maps = maps
        self.secant = True
        self.pers: dict[float, Period] = {}
        self.per = self.per_at(depth_max)
        dim = self.per.c.shape[1] + self.per.c.shape[0] * self.per.schedule.cut.size
        self._grid(depth_max, method, rtol, dim)
        self.dense = False  # each depth has its own map: no batch to speculate in

    def per_at(self, depth: float) -> Period:
        if depth not in self.pers:
            sch = self.maps.schedule(depth)
            single = Schedule(sch.dtheta, sch.cut, sch.k_start.sum(axis=1), sch.k_end.sum(axis=1))
            if not self.pers:
                self.pers[depth] = period_maps(self.maps.ss, single, self.maps.speed)
                return self.pers[depth]
            modal = self.per.modal  # the structure's: shared
            ss = self.maps.ss
            a, b = np.asarray(ss.a, float), np.asarray(ss.b, float)
            exps = modal_exponentials(a, b, modal, single.dtheta / self.maps.speed)
            self.pers[depth] = period_maps(ss, single, self.maps.speed, modal, exps)
        return self.pers[depth]

    def _radii(
        self, depth: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
        out = [radii(self.per_at(float(a)), np.array([a]), self.route) for a in depth]
        return np.array([r[0][0] for r in out]), np.array([r[1][0] for r in out])

    def _root(self, lo: float, hi: float, k: int) -> tuple[float, complex] | None:
        def char(depth: NDArray[np.float64], theta: NDArray[np.float64]) -> NDArray[np.complex128]:
            return np.array(
                [
                    characteristic_function(self.per_at(float(a)), np.array([a]), np.array([t]))[0]
                    for a, t in zip(depth, theta, strict=True)
                ]
            )

        found = self.cache[k + 1], self.cache.get(k)
        return char_root(char, lo, hi, *found, self.rtol, depth_secant=self.secant)

    def _stable(self, depth: NDArray[np.float64]) -> bool:
        for a in depth:
            per = self.per_at(float(a))
            one = np.array([a])
            if not _certified(per, float(a)) and not radii(per, one, self.route)[0][0] < 1.0:
                return False
        return True


def _certified(per: Period, depth: float) -> bool:
    """:func:`~lobes.stability.sdm_map.certified_stable` at one depth [m] of a map built for
    that depth alone (a helix), with its norms in closed form instead of batched SVDs: in the
    eigenbasis Φ is diagonal up to round-off (``‖D + E‖ ≤ max|D| + ‖E‖_F``), and the cutting
    terms ``X·Y`` (X = V⁻¹G K U, n×r; Y = cV, r×n) have ``‖XY‖₂² = λ_max(Lᴴ XᴴX L)`` with
    ``YYᴴ = LLᴴ`` (r×r). The same bound, at a fifth of the cost."""
    v, v_inv = per.modal
    if not np.isfinite(v_inv).all() or per.e0 is not None:
        return False
    d = v_inv @ per.phi @ v  # (M, n, n)
    diag = np.abs(np.diagonal(d, axis1=-2, axis2=-1))
    off = d - np.einsum("mi,ij->mij", np.diagonal(d, axis1=-2, axis2=-1), np.eye(d.shape[-1]))
    phi = diag.max(axis=-1) + np.sqrt(np.sum(np.abs(off) ** 2, axis=(-2, -1)))
    y = per.c @ v  # (r, n)
    chol = np.linalg.cholesky(y @ y.conj().T)

    def norms(g: NDArray[np.float64]) -> NDArray[np.float64]:
        x = v_inv @ g  # (M, n, r)
        s = chol.conj().T @ (x.conj().transpose(0, 2, 1) @ x) @ chol
        return np.sqrt(np.maximum(np.linalg.eigvalsh(s)[:, -1], 0.0))

    p, q = norms(per.g0k), norms(per.g1k)
    s_ = depth * (1.0 + 1.0 / CERT_RADIUS)
    den = 1.0 - s_ * q
    if not np.all(den > 0.0):
        return False
    return bool(np.sum(np.log(phi + s_ * p) - np.log(den)) < np.log(CERT_RADIUS))


def delay_critical_depth(
    ss: StateSpace,
    cutting: Cutting,
    spindle_speed: float,
    depth_max: float,
    method: Discretization,
    rtol: float,
    guess: float | None,
) -> tuple[float, complex, float, str]:
    """:func:`~lobes.stability.sdm_search.search_critical_depth` for a cut with a helix,
    variable pitch or runout: the critical depth [m], its multiplier, the period [s], a
    note."""

    if cutting.process_damping > 0.0:
        raise ValueError("process damping is not modelled with a helix, variable pitch or runout")
    # One lag, the period itself: the straight-tooth map and its characteristic function.
    single = bool(np.allclose(engagement(cutting).lag, period_angle(cutting), rtol=1e-12))

    def search(steps: int) -> Search:
        maps = _Maps(ss, cutting, steps, spindle_speed)
        kind = HelixSearch if single else DelaySearch
        return kind(maps, depth_max, method, rtol)

    fine = search(method.steps)
    coarse = search(method.steps // 2) if method.richardson else None
    check = search(method.island_steps) if method.island_steps else None
    period = period_angle(cutting) / spindle_speed

    # The nominal step ratio: a helix's one-step ramps at the top edges' entry and exit are
    # not resolution (they shrink with ψ_b), so they must not shift the extrapolation.
    ratio = method.steps / (method.steps // 2)
    return combined_search(fine, coarse, check, lambda _: ratio, period, depth_max, method, guess)
