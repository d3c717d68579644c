"""Time-domain milling simulation: a nonlinear check of the stability boundary (docs/theory.md §7).

Fixed step ``dt = T/m`` (``T = 2π/(N Ω)`` the tooth period, ``m`` steps per tooth). The
structure ``ẋ = A x + B f``, ``u = C x`` is advanced exactly over a step with the force held
(zero-order hold): ``x⁺ = e^{A dt} x + ∫₀^dt e^{As} ds B f``, both from one ``expm``. The held
force is the one at the step's midpoint, from the state predicted there with the previous
force (explicit midpoint rule): a force taken at the step start lags by ``dt/2``, a phase
error ``ω dt/2`` that moved the boundary by more than 15 % at 64 steps per tooth.

Chip and force per tooth j at angle ``φ_j = Ω t + 2πj/N`` inside ``[φst, φex]``: with
``n = (sin φ, cos φ)`` and the tool centre at ``p(t) = (f_t t/T + u_x, u_y)``, the chip is
``h = n·p(t) − s(φ)`` where ``s`` is the surface left at that cutter angle, kept in a ring
buffer with one slot per step of a revolution. When the previous tooth cut there,
``h = f_t sin φ + n·(u(t) − u(t − T))``, the chip of docs/theory.md §5; a tooth whose chip would be
negative has left the cut: its force is 0 and the surface slot keeps the older surface, so a
later tooth sees the multiple regeneration. ``F_t = Kt a h``, ``F_r = Kr F_t``,
``F_x = −F_t cos φ − F_r sin φ``, ``F_y = F_t sin φ − F_r cos φ`` (force on the tool), which
linearized is ``F = ½ a Kt A(t) (u(t) − u(t − T))``. With process damping, an engaged
tooth's radial force gains ``C·a·(n·u̇)/V`` (``V`` the cutting speed, ``u̇`` at the midpoint),
the force ``−C·a·(n·u̇)/V·n`` of docs/theory.md §5. Before the start the workpiece surface
is the ideal one and the tool is at rest. The run stops early, as 'diverged', once the tool
displacement passes :data:`~lobes.sim.milling_verdict.DIVERGED_DEFLECTION` or the state is
no longer finite.
The verdict on a complete run is :func:`lobes.sim.milling_verdict.judge`.

A helix, variable pitch, runout or a spindle speed variation run a second march
(:func:`_march_general`, docs/theory.md §7, "Milling beyond straight teeth and constant
speed"): steps of equal cutter angle (their durations follow Ω(t)), each tooth at its own
angle and radius, a helical edge in axial slices, and the surface each (tooth, slice) left one
revolution ago raised by the other teeth's passes since. The verdict then samples once per
period of the forced response: a tooth period, a revolution (pitch, runout) or the
modulation period (speed variation).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from lobes._discretize import hold_integrals
from lobes._threads import single_blas_thread
from lobes.cutting import Cutting, SpeedVariation
from lobes.sim.milling_verdict import (
    DIVERGED_DEFLECTION,
    SETTLE_TOLERANCE,
    Verdict,
    chatter_freq,
    judge,
    spectrum,
    tooth_envelope,
)
from lobes.spindle_speed import SpeedProfile, speed_profile
from lobes.structures import StateSpace
from lobes.units import HZ

__all__ = ["MillingSimulation", "simulate_milling"]


@dataclass(frozen=True)
class MillingSimulation:
    """Result of :func:`simulate_milling`: n = revolutions·N·m + 1 samples, fewer when the
    run stopped as 'diverged' (the last sample is the first beyond the bound).

    time : ndarray, shape (n,)                [s]
    displacement : ndarray, shape (n, 2)      tool displacement (x, y), milling frame [m]
    force : ndarray, shape (n, 2)             cutting force on the tool, held over
                                              [time[k], time[k+1]) [N]
    tooth_pass_index : ndarray of int, shape (n_pass,)   indices of t = i·T (once per tooth)
    verdict : 'stable' | 'chatter' | 'not settled' | 'diverged'
              (:mod:`lobes.sim.milling_verdict`; the measures below are taken from the last
              half of the run and are nan when it diverged)
    chatter_freq : float                      [rad/s], dominant non-tooth-passing frequency
                                              of the displacement; nan unless 'chatter'
    decay : float                             per-tooth-period ratio of the once-per-tooth
                                              samples' increments [-] (< 1: converging)
    forced_amplitude : float                  RMS of the tooth-periodic response [m]
    non_harmonic : float                      RMS of the rest over ``forced_amplitude`` [-]
    unsettled : float                         distance still to go to the forced response
                                              over ``forced_amplitude`` [-]
    out_of_cut : float                        share of the engaged teeth's nominal chip
                                              ``f_t sin φ`` whose tooth is out of the cut,
                                              over the last quarter of the run [-]
    settle_revolutions : float                'not settled': estimated revolutions for a run
                                              to settle; nan otherwise
    teeth : int                               N
    probe : ndarray, shape (n, n_probe) or None   ``probe @ state`` per sample (the
                                              ``probe`` argument), e.g. rotor displacements
    period_steps : int                        steps of the forced response's period, over
                                              which the verdict samples: a tooth period, a
                                              revolution (variable pitch, runout) or a
                                              modulation period (speed variation); 0: a
                                              tooth period
    """

    time: NDArray[np.float64]
    displacement: NDArray[np.float64]
    force: NDArray[np.float64]
    tooth_pass_index: NDArray[np.int_]
    verdict: Verdict
    chatter_freq: float
    decay: float
    forced_amplitude: float
    non_harmonic: float
    unsettled: float
    out_of_cut: float
    settle_revolutions: float
    teeth: int
    probe: NDArray[np.float64] | None = None
    period_steps: int = 0

    @property
    def period_name(self) -> str:
        """The forced response's period in words: 'tooth period', 'revolution' or
        'modulation period'."""
        p, m = self.period_steps or self.steps_per_tooth, self.steps_per_tooth
        if p == m:
            return "tooth period"
        return "revolution" if p == m * self.teeth else "modulation period"

    @property
    def verdict_label(self) -> str:
        """The verdict in words: 'stable', 'chatter at F Hz', 'not settled', 'diverged'."""
        if self.verdict == "chatter":
            return f"chatter at {self.chatter_freq / HZ:.1f} Hz"
        return self.verdict

    @property
    def steps_per_tooth(self) -> int:
        """Steps m per tooth period."""
        ip = self.tooth_pass_index
        return int(ip[1] - ip[0]) if ip.size > 1 else self.time.size

    def spectrum(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Amplitude spectrum of the displacement over the last half of the run: frequency
        [rad/s], shape (n_f,), and amplitude [m], shape (n_f, 2)
        (:func:`lobes.sim.milling_verdict.spectrum`)."""
        # Under a speed variation the samples are even in angle: the mean step in time.
        dt = (
            float(self.time[-1] - self.time[0]) / (self.time.size - 1)
            if self.time.size > 1
            else 1.0
        )
        return spectrum(self.displacement, self.steps_per_tooth, dt)

    def envelope(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Smallest and largest displacement over each tooth period [m], each (n_pass − 1, 2);
        period i runs from ``time[tooth_pass_index[i]]``."""
        return tooth_envelope(self.displacement, self.steps_per_tooth)


class _Hold(NamedTuple):
    """The structure advanced over a step ``dt`` and half a step with the force held
    (zero-order hold): ``x⁺ = phi x + gamma f``; ``phi`` (n, n), ``gamma`` (n, 2) [SI]."""

    c: NDArray[np.float64]  # (2, n) displacement output
    phi: NDArray[np.float64]
    gamma: NDArray[np.float64]
    phi_half: NDArray[np.float64]
    gamma_half: NDArray[np.float64]
    ca: NDArray[np.float64]  # (2, n) velocity output u̇ = C A x + C B f
    cb: NDArray[np.float64]  # (2, 2)


def _hold(ss: StateSpace, dt: float) -> _Hold:
    """The hold maps of ``ss`` over a step ``dt`` [s] and over half of it."""
    a_mat, b_mat, c_mat = (np.asarray(m, dtype=float) for m in (ss.a, ss.b, ss.c))
    phi_step, gamma = hold_integrals(a_mat, b_mat, dt)
    phi_half, gamma_half = hold_integrals(a_mat, b_mat, 0.5 * dt)
    return _Hold(c_mat, phi_step, gamma, phi_half, gamma_half, c_mat @ a_mat, c_mat @ b_mat)


class _Cut(NamedTuple):
    """The cutter tabulated per step of a revolution: slot q (of N·m) is the step's
    midpoint angle; tooth j sits ``tooth_offset[j] = m·j`` slots ahead of tooth 0."""

    sin: NDArray[np.float64]  # (N·m,) sin of the slot angle [-]
    cos: NDArray[np.float64]  # (N·m,)
    engaged: NDArray[np.bool_]  # (N·m,) slot angle inside [φst, φex]
    tooth_offset: NDArray[np.int_]  # (N,)
    surface: NDArray[np.float64]  # (N·m,) surface n·p at the start [m]
    feed_step: float  # feed per step [m]
    kt_a: float  # Kt times the axial depth [N/m]
    kr: float  # Kr [-]
    damp: float  # process damping C·a/V per engaged tooth [N·s/m]


def _cut(
    cutting: Cutting, m: int, feed_per_tooth: float, depth: float, spindle_speed: float
) -> _Cut:
    """The tables for ``m`` steps per tooth, feed [m] per tooth, axial depth [m] and spindle
    speed [rad/s] (the cutting speed of the process damping)."""
    per_rev = cutting.teeth * m
    theta = 2 * np.pi * (np.arange(per_rev) + 0.5) / per_rev  # midpoints of the steps
    sin_t, cos_t = np.sin(theta), np.cos(theta)
    phi_st, phi_ex = cutting.angles
    engaged = (theta >= phi_st) & (theta <= phi_ex)
    tooth_offset = m * np.arange(cutting.teeth)
    # Surface slot per cutter angle: n·p at the last cut there. Slot q is first reached in
    # step q mod m; before that, the ideal surface left one tooth period (one feed) earlier.
    surface = feed_per_tooth * sin_t * ((np.arange(per_rev) % m + 0.5) / m - 1.0)
    return _Cut(
        sin_t,
        cos_t,
        engaged,
        tooth_offset,
        surface,
        feed_per_tooth / m,
        cutting.kt * depth,
        cutting.kr,
        _damping_per_tooth(cutting, depth, spindle_speed),
    )


def _damping_per_tooth(cutting: Cutting, depth: float, spindle_speed: float) -> float:
    """``C·a/V`` [N·s/m], V = D·Ω/2 the cutting speed; 0 without process damping."""
    if cutting.process_damping == 0.0:
        return 0.0
    assert cutting.tool_diameter is not None
    return cutting.process_damping * depth / (0.5 * cutting.tool_diameter * spindle_speed)


class _Run(NamedTuple):
    """What :func:`_march` records per sample (n ≤ n_steps + 1 of them)."""

    displacement: NDArray[np.float64]  # (n, 2) [m]
    force: NDArray[np.float64]  # (n, 2) held force [N]
    probe: NDArray[np.float64]  # (n, n_probe)
    chip_out: NDArray[np.float64]  # (n,) Σ sin φ of the engaged teeth out of the cut [-]
    diverged: bool


def _march(
    hold: _Hold,
    cut: _Cut,
    n_steps: int,
    probe: NDArray[np.float64] | None,
    progress: Callable[[int, int], None] | None,
) -> _Run:
    """The run from rest (explicit midpoint force), stopped at the first sample whose tool
    displacement passes DIVERGED_DEFLECTION or whose state is not finite."""
    c_mat, phi_step, gamma, phi_half, gamma_half, ca, cb = hold
    sin_t, cos_t, engaged, tooth_offset, surface, ft_per_step, kt_a, kr, damp = cut
    surface = surface.copy()  # the teeth cut it
    n, per_rev = phi_step.shape[0], sin_t.size
    disp = np.empty((n_steps + 1, 2))
    probe_map = np.zeros((0, n)) if probe is None else np.asarray(probe, dtype=float)
    probed = np.empty((n_steps + 1, probe_map.shape[0]))
    force = np.zeros((n_steps + 1, 2))
    lost = np.zeros(n_steps + 1)
    x = np.zeros(n)
    held = np.zeros(2)
    bound = DIVERGED_DEFLECTION
    for k in range(n_steps + 1):
        if progress is not None and k % per_rev == 0:
            progress(k, n_steps)
        disp[k] = c_mat @ x
        if probe is not None:
            probed[k] = probe_map @ x
        # `not (… <= bound)` also catches nan
        if not (abs(disp[k, 0]) <= bound and abs(disp[k, 1]) <= bound) or not math.isfinite(
            float(x.sum())
        ):
            k_end = k + 1 if np.isfinite(disp[k]).all() else k
            return _Run(disp[:k_end], force[:k_end], probed[:k_end], lost[:k_end], True)
        mid = phi_half @ x + gamma_half @ held
        u = c_mat @ mid
        vel = ca @ mid + cb @ held if damp else u
        px = ft_per_step * (k + 0.5) + u[0]
        slots = (k + tooth_offset) % per_rev
        fx = fy = out = 0.0
        for q in slots[engaged[slots]]:
            s, c = sin_t[q], cos_t[q]
            edge = s * px + c * u[1]
            h = edge - surface[q]
            if h > 0.0:
                surface[q] = edge
                f_t = kt_a * h
                # process damping: −C·a·v_n/V along n, the chip-thickness direction
                f_r = kr * f_t + (damp * (s * vel[0] + c * vel[1]) if damp else 0.0)
                fx -= f_t * c + f_r * s
                fy += f_t * s - f_r * c
            else:
                out += s
        held = np.array([fx, fy])
        force[k] = held
        lost[k] = out
        x = phi_step @ x + gamma @ held
    if progress is not None:
        progress(n_steps, n_steps)
    return _Run(disp, force, probed, lost, False)


class _Edges(NamedTuple):
    """The cutter beyond straight teeth at uniform pitch and constant speed, tabulated per
    step of a revolution (docs/theory.md §7): slot q (of S = N·m) is the step's midpoint
    angle; each tooth j at ``α_j`` (the sum of the pitches before it) is cut into ``L``
    axial slices whose edge lags by ``ψ_l = 2 z_l tan β / D``. Per slot, the engaged (tooth,
    slice) pairs: their ``sin φ``, ``cos φ``, tooth and slice.

    The surface a pair meets is the highest edge of every earlier pass at its angle and
    height (the deepest cut there): the surface it left itself one revolution ago (kept per
    tooth, slice and slot), raised by whatever the other teeth cut since. Tooth i passed
    there ``d_ji = ((α_i − α_j) mod 2π)/dθ`` steps earlier (fewer than a revolution); the
    tool centre at that fractional step is interpolated linearly in the recorded history.
    """

    sin: tuple[NDArray[np.float64], ...]  # per slot: (E_q,) of the engaged pairs
    cos: tuple[NDArray[np.float64], ...]
    tooth: tuple[NDArray[np.int_], ...]
    slice: tuple[NDArray[np.int_], ...]
    sin_all: NDArray[np.float64]  # (S, N, L) sin φ of every pair
    nominal: NDArray[np.float64]  # (S,) Σ sin φ / L over the engaged pairs [-]
    lag_lo: NDArray[np.int_]  # (N, N − 1) whole steps back to each other tooth's pass
    lag_w: NDArray[np.float64]  # (N, N − 1) weight of the step after (fractional delay)
    other: NDArray[np.int_]  # (N, N − 1) the other teeth
    runout: NDArray[np.float64]  # (N,) r_j [m]
    depth_share: float  # 1/L [-]


def _slices(cutting: Cutting, depth: float, step_angle: float) -> int:
    """Axial slices for a helix: the lag across the depth split into steps of at most half
    the step angle, so the edge's engagement is resolved as finely as the time."""
    if cutting.helix_angle == 0.0 or depth == 0.0:
        return 1
    assert cutting.tool_diameter is not None
    lag = 2 * depth * np.tan(cutting.helix_angle) / cutting.tool_diameter
    return int(min(_MAX_SLICES, max(2, np.ceil(2 * lag / step_angle))))


_MAX_SLICES = 400


def _edges(cutting: Cutting, m: int, depth: float, slices: int | None) -> _Edges:
    """The tables of :class:`_Edges` for ``m`` steps per mean tooth period."""
    n_teeth = cutting.teeth
    per_rev = n_teeth * m
    step = 2 * np.pi / per_rev
    n_sl = _slices(cutting, depth, step) if slices is None else int(slices)
    alpha = np.concatenate([[0.0], np.cumsum(cutting.pitches)[:-1]])
    psi = np.zeros(n_sl)
    if cutting.helix_angle > 0.0:
        assert cutting.tool_diameter is not None
        z = (np.arange(n_sl) + 0.5) / n_sl * depth
        psi = 2 * z * np.tan(cutting.helix_angle) / cutting.tool_diameter
    theta = step * (np.arange(per_rev) + 0.5)
    phi = theta[:, None, None] + alpha[None, :, None] - psi[None, None, :]  # (S, N, L)
    phi_st, phi_ex = cutting.angles
    wrapped = np.mod(phi, 2 * np.pi)
    engaged = (wrapped >= phi_st) & (wrapped <= phi_ex)
    tooth = np.broadcast_to(np.arange(n_teeth)[None, :, None], phi.shape)
    sl = np.broadcast_to(np.arange(n_sl)[None, None, :], phi.shape)
    sin_all, cos_all = np.sin(phi), np.cos(phi)
    sins, coss, teeth, slcs = [], [], [], []
    for q in range(per_rev):
        sel = engaged[q]
        sins.append(sin_all[q][sel])
        coss.append(cos_all[q][sel])
        teeth.append(tooth[q][sel])
        slcs.append(sl[q][sel])
    nominal = np.where(engaged, sin_all, 0.0).sum(axis=(1, 2)) / n_sl
    idx = np.arange(n_teeth)
    other = np.array([[i for i in idx if i != j] for j in idx], dtype=int).reshape(n_teeth, -1)
    gap = np.mod(alpha[other] - alpha[:, None], 2 * np.pi)  # [j, i]: in (0, 2π)
    lag = gap / step
    whole = np.round(lag)
    lag = np.where(np.abs(lag - whole) < 1e-9, whole, lag)  # uniform pitch: whole steps
    lo = np.ceil(lag).astype(int)  # steps back to the sample at or before the pass
    runout = np.zeros(n_teeth) if cutting.runout is None else np.asarray(cutting.runout, float)
    return _Edges(
        tuple(sins), tuple(coss), tuple(teeth), tuple(slcs), sin_all, nominal, lo, lo - lag,
        other, runout, 1.0 / n_sl,
    )  # fmt: skip


# Steps of history kept before the start, in revolutions: the rigid surface that the first
# revolution meets is built from the tool at rest over the revolution before it.
_BACK_REVOLUTIONS = 2


class _Clock(NamedTuple):
    """Stepping in cutter angle: the time of every step's midpoint angle from
    ``_BACK_REVOLUTIONS`` revolutions before the start, and per step of the forced period
    (P steps; one at constant speed) the hold maps over the step and from its start to its
    midpoint, (P, n, n) and (P, n, 2), and the speed at the midpoint."""

    t_mid: NDArray[np.float64]  # (back + n_steps + 1,) [s]
    phi: NDArray[np.float64]
    gamma: NDArray[np.float64]
    phi_half: NDArray[np.float64]
    gamma_half: NDArray[np.float64]
    speed_mid: NDArray[np.float64]  # (P,) Ω at each step's midpoint [rad/s]


def _clock(
    ss: StateSpace,
    per_rev: int,
    n_steps: int,
    spindle_speed: float,
    profile: SpeedProfile | None,
) -> _Clock:
    """Step durations and hold maps, stepping in cutter angle (constant speed: one map)."""
    a_mat, b_mat = np.asarray(ss.a, float), np.asarray(ss.b, float)
    step = 2 * np.pi / per_rev
    back = _BACK_REVOLUTIONS * per_rev
    k = np.arange(-back, n_steps + 1)
    if profile is None:
        dt = step / spindle_speed
        p_s, g_s = hold_integrals(a_mat, b_mat, dt)
        p_h, g_h = hold_integrals(a_mat, b_mat, 0.5 * dt)
        return _Clock(
            np.asarray((k + 0.5) * dt, dtype=float), p_s[None], g_s[None], p_h[None], g_h[None],
            np.array([spindle_speed]),
        )  # fmt: skip
    period = round(profile.modulation_angle / step)
    j = np.arange(period)
    t0, tm, t1 = (profile.time(step * (j + f)) for f in (0.0, 0.5, 1.0))
    p_s, g_s = hold_integrals(a_mat, b_mat, t1 - t0)
    p_h, g_h = hold_integrals(a_mat, b_mat, tm - t0)
    return _Clock(profile.time(step * (k + 0.5)), p_s, g_s, p_h, g_h, profile.speed(tm))


def _rigid_surface(
    clock: _Clock, edges: _Edges, feed_rate: float, k: NDArray[np.int_]
) -> NDArray[np.float64]:
    """The surface every (tooth, slice) pair meets at steps ``k`` (n,) with a rigid tool,
    shape (n, N, L) [m]: the highest of the last pass of each tooth (its own one
    revolution earlier), for the rigid edges only rise from one revolution to the next."""
    per_rev = edges.nominal.size
    back = _BACK_REVOLUTIONS * per_rev
    s = edges.sin_all[k % per_rev]  # (n, N, L)
    row = back + k
    own = s * feed_rate * clock.t_mid[row - per_rev][:, None, None] + edges.runout[:, None]
    if edges.other.shape[1] == 0:
        return np.asarray(own, dtype=float)
    at = row[:, None, None] - edges.lag_lo[None]  # (n, N, N − 1)
    w = edges.lag_w[None]
    t_past = clock.t_mid[at] * (1.0 - w) + clock.t_mid[at + 1] * w
    others = (
        s[:, :, None, :] * feed_rate * t_past[..., None]
        + edges.runout[edges.other][None, :, :, None]
    )
    return np.asarray(np.maximum(own, others.max(axis=2)), dtype=float)


def _march_general(
    hold: _Hold,
    clock: _Clock,
    edges: _Edges,
    n_steps: int,
    feed_rate: float,
    kt_a: float,
    kr: float,
    damp: float,
    probe: NDArray[np.float64] | None,
    progress: Callable[[int, int], None] | None,
) -> _Run:
    """:func:`_march` for any cutter (:class:`_Edges`) and speed (:class:`_Clock`), each
    tooth's edge offset by its runout; ``feed_rate`` [m/s] the table feed; ``damp`` the
    process damping ``C·a`` [N] (divided by each step's cutting speed)."""
    c_mat, ca, cb = hold.c, hold.ca, hold.cb
    n, per_rev = c_mat.shape[1], edges.nominal.size
    back = _BACK_REVOLUTIONS * per_rev
    hist = np.empty((back + n_steps + 1, 2))
    hist[:back, 0] = feed_rate * clock.t_mid[:back]  # the tool at rest before the start
    hist[:back, 1] = 0.0
    # The surface each pair left one revolution ago: at the start, the rigid one.
    own = np.moveaxis(_rigid_surface(clock, edges, feed_rate, np.arange(per_rev) - per_rev), 0, 2)
    edge0 = edges.sin_all * feed_rate * clock.t_mid[back - per_rev : back][:, None, None]
    left = np.maximum(own, np.moveaxis(edge0, 0, 2) + edges.runout[:, None, None])  # (N, L, S)
    disp = np.empty((n_steps + 1, 2))
    probe_map = np.zeros((0, n)) if probe is None else np.asarray(probe, dtype=float)
    probed = np.empty((n_steps + 1, probe_map.shape[0]))
    force = np.zeros((n_steps + 1, 2))
    lost = np.zeros(n_steps + 1)
    x = np.zeros(n)
    held = np.zeros(2)
    bound = DIVERGED_DEFLECTION
    n_clock = clock.phi.shape[0]
    share = kt_a * edges.depth_share
    radius_damp = damp * edges.depth_share
    has_others = edges.other.shape[1] > 0
    for k in range(n_steps + 1):
        if progress is not None and k % per_rev == 0:
            progress(k, n_steps)
        disp[k] = c_mat @ x
        if probe is not None:
            probed[k] = probe_map @ x
        if not (abs(disp[k, 0]) <= bound and abs(disp[k, 1]) <= bound) or not math.isfinite(
            float(x.sum())
        ):
            k_end = k + 1 if np.isfinite(disp[k]).all() else k
            return _Run(disp[:k_end], force[:k_end], probed[:k_end], lost[:k_end], True)
        c = k % n_clock
        mid = clock.phi_half[c] @ x + clock.gamma_half[c] @ held
        u = c_mat @ mid
        row = back + k
        hist[row, 0] = feed_rate * clock.t_mid[row] + u[0]
        hist[row, 1] = u[1]
        q = k % per_rev
        s, co, tooth, sl = edges.sin[q], edges.cos[q], edges.tooth[q], edges.slice[q]
        fx = fy = 0.0
        if s.size:
            surface = left[tooth, sl, q]
            if has_others:
                at = row - edges.lag_lo[tooth]  # (E, N − 1)
                w = edges.lag_w[tooth]
                past = hist[at] * (1.0 - w)[..., None] + hist[at + 1] * w[..., None]
                passed = s[:, None] * past[..., 0] + co[:, None] * past[..., 1]
                surface = np.maximum(
                    surface, (passed + edges.runout[edges.other[tooth]]).max(axis=1)
                )
            edge = s * hist[row, 0] + co * hist[row, 1] + edges.runout[tooth]
            h = edge - surface
            cutting_now = h > 0.0
            left[tooth, sl, q] = np.where(cutting_now, edge, surface)
            f_t = np.where(cutting_now, share * h, 0.0)
            f_r = kr * f_t
            if damp:
                vel = ca @ mid + cb @ held
                v_n = s * vel[0] + co * vel[1]
                f_r = f_r + np.where(cutting_now, radius_damp * v_n / clock.speed_mid[c], 0.0)
            fx = -float(np.sum(f_t * co + f_r * s))
            fy = float(np.sum(f_t * s - f_r * co))
            lost[k] = float(np.sum(np.where(cutting_now, 0.0, s))) * edges.depth_share
        held = np.array([fx, fy])
        force[k] = held
        x = clock.phi[c] @ x + clock.gamma[c] @ held
    if progress is not None:
        progress(n_steps, n_steps)
    return _Run(disp, force, probed, lost, False)


def _rigid_lost(clock: _Clock, edges: _Edges, feed_rate: float, count: int) -> NDArray[np.float64]:
    """``Σ sin φ / L`` of the engaged pairs out of the cut with a rigid tool at steps
    0 .. count − 1 (a runout's own share, which a settled cut keeps), shape (count,)."""
    per_rev = edges.nominal.size
    back = _BACK_REVOLUTIONS * per_rev
    k = np.arange(count)
    s = edges.sin_all[k % per_rev]
    surface = _rigid_surface(clock, edges, feed_rate, k)
    edge = s * feed_rate * clock.t_mid[back + k][:, None, None] + edges.runout[:, None]
    out = np.zeros(count)
    for i in range(count):
        q = i % per_rev
        tooth, sl = edges.tooth[q], edges.slice[q]
        if tooth.size:
            gone = edge[i, tooth, sl] <= surface[i, tooth, sl]
            out[i] = float(np.sum(np.where(gone, edges.sin[q], 0.0)))
    return out * edges.depth_share


def _nominal_chip(cut: _Cut, n: int) -> NDArray[np.float64]:
    """Sum of ``sin φ`` over the engaged teeth at each of the first ``n`` steps [-]."""
    slots = (np.arange(n)[:, None] + cut.tooth_offset[None, :]) % cut.sin.size
    out: NDArray[np.float64] = np.where(cut.engaged[slots], cut.sin[slots], 0.0).sum(axis=1)
    return out


def _check_inputs(
    spindle_speed: float,
    depth: float,
    revolutions: int,
    steps_per_tooth: int,
    feed_per_tooth: float,
    settle_tolerance: float,
) -> None:
    """Raise ``ValueError`` naming the first argument of :func:`simulate_milling` out of range."""
    if not np.isfinite(spindle_speed) or spindle_speed <= 0:
        raise ValueError(f"spindle_speed must be positive [rad/s], got {spindle_speed}")
    if not np.isfinite(depth) or depth < 0:
        raise ValueError(f"depth must be ≥ 0 [m], got {depth}")
    if int(revolutions) != revolutions or revolutions < 4:
        raise ValueError(f"revolutions must be an integer ≥ 4, got {revolutions}")
    if int(steps_per_tooth) != steps_per_tooth or steps_per_tooth < 8:
        raise ValueError(f"steps_per_tooth must be an integer ≥ 8, got {steps_per_tooth}")
    if not np.isfinite(feed_per_tooth) or feed_per_tooth <= 0:
        raise ValueError(f"feed_per_tooth must be positive [m], got {feed_per_tooth}")
    if not 0 < settle_tolerance < 1:
        raise ValueError(f"settle_tolerance must lie in (0, 1), got {settle_tolerance}")


# Forced periods the verdict needs (four windows of at least two periods each in the last
# half of the run): a run under speed variation is lengthened to hold them.
MIN_FORCED_PERIODS = 16


def forced_period_steps(
    cutting: Cutting, steps_per_tooth: int, variation: SpeedVariation | None
) -> int:
    """Steps of the period of the forced response: a tooth period for straight, uniform teeth
    (a helix keeps it), a revolution with variable pitch or runout, and the modulation period
    (a whole number of those) under a speed variation."""
    per_rev = cutting.teeth * steps_per_tooth
    own = steps_per_tooth if cutting.uniform_pitch and not _has_runout(cutting) else per_rev
    if variation is None:
        return own
    span = 2 * np.pi * own / per_rev
    return own * speed_profile(variation, 1.0, span).periods


def _has_runout(cutting: Cutting) -> bool:
    return cutting.runout is not None and any(r != 0.0 for r in cutting.runout)


@single_blas_thread
def simulate_milling(
    ss: StateSpace,
    cutting: Cutting,
    spindle_speed: float,
    depth: float,
    revolutions: int = 60,
    steps_per_tooth: int = 64,
    feed_per_tooth: float = 1e-4,
    settle_tolerance: float = SETTLE_TOLERANCE,
    probe: NDArray[np.float64] | None = None,
    progress: Callable[[int, int], None] | None = None,
    speed_variation: SpeedVariation | None = None,
    slices: int | None = None,
    route: str = "auto",
) -> MillingSimulation:
    """Simulate milling at ``spindle_speed`` [rad/s] (the mean speed Ω0 under a speed
    variation) and axial ``depth`` [m].

    revolutions : spindle revolutions simulated (≥ 4); under a speed variation at least
        MIN_FORCED_PERIODS modulation periods (the run is lengthened to hold them)
    steps_per_tooth : steps m per mean tooth period (≥ 8)
    feed_per_tooth : f_t [m] > 0 (``cutting.feed_per_tooth`` where given); the table feed
        rate is N·f_t·Ω0/2π
    settle_tolerance : largest ``unsettled`` of a 'stable' cut [-], in (0, 1)
        (:mod:`lobes.sim.milling_verdict`); above it a converging cut is 'not settled'
    probe : optional (n_probe, n_state) map; its outputs are recorded per sample
    progress : optional ``progress(done, total)``, called on every revolution's steps
    speed_variation : Ω(t) = Ω0 (1 + a·w(t)) (:mod:`lobes.spindle_speed`), or None
    slices : axial slices of a helical edge (None: the lag across the depth in steps of at
        most half the step angle)
    route : 'auto' | 'straight' | 'general': the surface kept per angle slot (straight,
        uniform teeth at constant speed) or the surface from the earlier passes' recorded
        tool positions (any cutter, any speed); 'auto' takes the first where it applies
    """
    _check_inputs(
        spindle_speed, depth, revolutions, steps_per_tooth, feed_per_tooth, settle_tolerance
    )
    if route not in ("auto", "straight", "general"):
        raise ValueError(f"route must be auto, straight or general, got {route!r}")
    if slices is not None and (int(slices) != slices or slices < 1):
        raise ValueError(f"slices must be an integer ≥ 1, got {slices}")
    plain = cutting.straight and speed_variation is None
    if route == "straight" and not plain:
        raise ValueError("route 'straight' takes straight, uniform teeth at constant speed")
    general = route == "general" or not plain
    m = int(steps_per_tooth)
    per_rev = cutting.teeth * m
    period_steps = forced_period_steps(cutting, m, speed_variation)
    n_rev = int(revolutions)
    if speed_variation is not None:
        n_rev = max(n_rev, -(-MIN_FORCED_PERIODS * period_steps // per_rev))
    n_steps = n_rev * per_rev
    mean_dt = 2 * np.pi / (per_rev * spindle_speed)
    profile = None
    if speed_variation is not None:
        profile = speed_profile(speed_variation, spindle_speed, _span(cutting, m, per_rev))
    hold = _hold(ss, mean_dt)
    cut = _cut(cutting, m, feed_per_tooth, depth, spindle_speed)
    if not general:
        run = _march(hold, cut, n_steps, probe, progress)
        times = np.arange(run.displacement.shape[0], dtype=float) * mean_dt
        chip = _nominal_chip(cut, run.displacement.shape[0])
        chip_out = run.chip_out
    else:
        edges = _edges(cutting, m, depth, slices)
        clock = _clock(ss, per_rev, n_steps, spindle_speed, profile)
        feed_rate = cutting.teeth * feed_per_tooth * spindle_speed / (2 * np.pi)
        damp = 0.0
        if cutting.process_damping > 0.0:
            assert cutting.tool_diameter is not None
            damp = cutting.process_damping * depth / (0.5 * cutting.tool_diameter)
        run = _march_general(
            hold, clock, edges, n_steps, feed_rate, cutting.kt * depth, cutting.kr, damp,
            probe, progress,
        )  # fmt: skip
        n_run = run.displacement.shape[0]
        # Sample times: the node times of the steps (angle k·dθ).
        times = np.arange(n_run, dtype=float) * mean_dt
        if profile is not None:
            times = profile.time(2 * np.pi / per_rev * np.arange(n_run))
        chip = edges.nominal[np.arange(n_run) % per_rev]
        # The runout's own out-of-cut share, periodic in the forced period, is no vibration.
        base = _rigid_lost(clock, edges, feed_rate, period_steps)
        chip_out = np.maximum(run.chip_out - base[np.arange(n_run) % period_steps], 0.0)
    n = run.displacement.shape[0]
    nan = float("nan")
    if run.diverged:
        verdict: Verdict = "diverged"
        freq = decay = forced = non_harmonic = unsettled = out = settle = nan
    else:
        j = judge(
            run.displacement, period_steps, per_rev / period_steps, chip_out, chip,
            settle_tolerance,
        )  # fmt: skip
        verdict, decay, forced, non_harmonic, unsettled, out, settle = j
        chatter = verdict == "chatter"
        half = run.displacement[n_steps // 2 :]
        freq = chatter_freq(half, period_steps, mean_dt) if chatter else nan
    return MillingSimulation(
        time=times,
        displacement=run.displacement,
        force=run.force,
        tooth_pass_index=np.arange(0, n, m),
        verdict=verdict,
        chatter_freq=freq,
        decay=decay,
        forced_amplitude=forced,
        non_harmonic=non_harmonic,
        unsettled=unsettled,
        out_of_cut=out,
        settle_revolutions=settle,
        teeth=cutting.teeth,
        probe=None if probe is None else run.probe,
        period_steps=period_steps,
    )


def _span(cutting: Cutting, m: int, per_rev: int) -> float:
    """Angle of the cut's own period [rad]: a tooth period, or a revolution."""
    return float(2 * np.pi * forced_period_steps(cutting, m, None) / per_rev)
