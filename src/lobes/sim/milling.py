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
from lobes.cutting import Cutting
from lobes.sim.milling_verdict import (
    DIVERGED_DEFLECTION,
    SETTLE_TOLERANCE,
    Verdict,
    chatter_freq,
    judge,
    spectrum,
    tooth_envelope,
)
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
        dt = float(self.time[1] - self.time[0]) if self.time.size > 1 else 1.0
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
) -> MillingSimulation:
    """Simulate milling at ``spindle_speed`` [rad/s] and axial ``depth`` [m].

    revolutions : spindle revolutions simulated (≥ 4)
    steps_per_tooth : steps m per tooth period (≥ 8)
    feed_per_tooth : f_t [m] > 0
    settle_tolerance : largest ``unsettled`` of a 'stable' cut [-], in (0, 1)
        (:mod:`lobes.sim.milling_verdict`); above it a converging cut is 'not settled'
    probe : optional (n_probe, n_state) map; its outputs are recorded per sample
    progress : optional ``progress(done, total)``, called on every revolution's steps
    """
    _check_inputs(
        spindle_speed, depth, revolutions, steps_per_tooth, feed_per_tooth, settle_tolerance
    )
    m = int(steps_per_tooth)
    period = 2 * np.pi / (cutting.teeth * spindle_speed)
    dt = period / m
    cut = _cut(cutting, m, feed_per_tooth, depth, spindle_speed)
    n_steps = int(revolutions) * cut.sin.size
    run = _march(_hold(ss, dt), cut, n_steps, probe, progress)
    n = run.displacement.shape[0]
    nan = float("nan")
    if run.diverged:
        verdict: Verdict = "diverged"
        freq = decay = forced = non_harmonic = unsettled = out = settle = nan
    else:
        chip = _nominal_chip(cut, n)
        j = judge(run.displacement, m, cutting.teeth, run.chip_out, chip, settle_tolerance)
        verdict, decay, forced, non_harmonic, unsettled, out, settle = j
        chatter = verdict == "chatter"
        freq = chatter_freq(run.displacement[n_steps // 2 :], m, dt) if chatter else nan
    return MillingSimulation(
        time=np.arange(n, dtype=float) * dt,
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
    )
