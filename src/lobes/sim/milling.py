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
linearized is ``F = ½ a Kt A(t) (u(t) − u(t − T))``. Before the start the workpiece surface
is the ideal one and the tool is at rest.

Verdict from the once-per-tooth samples ``u(t_i)``, ``t_i = i T`` (a stable cut settles on a
tooth-periodic response, so they converge): the spread of the samples (RMS distance from
their mean) in the last quarter of the run over that in the third quarter. In the linear
regime the ratio is ``ρ^(n/4)`` (``ρ`` the per-tooth spectral radius, ``n`` tooth passes);
saturated chatter (teeth leaving the cut) keeps it near 1. The cut is 'chatter' when the ratio
exceeds ``growth_threshold`` (default 0.9), unless the spread is negligible (below 1e-9 of
the mean deflection, fully settled). A cut that does not grow is 'stable' only when it
has also settled: it is 'not settled' when the mean of the once-per-tooth samples moves by
more than ``settle_tolerance`` (default 1 %) of the mean deflection between the third and
the last quarter of the run, and by more than those samples spread about their
straight-line trend in the last quarter (a drift, not a decaying oscillation, whose decay
the spread ratio judges). A slow structure (an AMB loop of a few Hz bandwidth) can still be
drifting to its static deflection when the run ends; such a run, like a cut close to the
boundary, needs more revolutions.

Chatter frequency: from the last half of the run (a whole number of tooth periods), subtract
the tooth-periodic part (the mean over periods at each phase, which holds every tooth-passing
harmonic), then take the peak of the Hann-windowed power spectrum of the rest, summed over
``x`` and ``y``, refined by a parabola through the peak bin and its neighbours.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from lobes._discretize import hold_integrals
from lobes._threads import single_blas_thread
from lobes.cutting import Cutting
from lobes.structures import StateSpace

__all__ = ["MillingSimulation", "simulate_milling"]

Verdict = Literal["stable", "chatter", "not settled"]


@dataclass(frozen=True)
class MillingSimulation:
    """Result of :func:`simulate_milling` (n = revolutions·N·m + 1 samples).

    time : ndarray, shape (n,)                [s]
    displacement : ndarray, shape (n, 2)      tool displacement (x, y), milling frame [m]
    force : ndarray, shape (n, 2)             cutting force on the tool, held over
                                              [time[k], time[k+1]) [N]
    tooth_pass_index : ndarray of int, shape (n_pass,)   indices of t = i·T (once per tooth)
    verdict : 'stable' | 'chatter' | 'not settled' (no growth, but the mean still moves)
    chatter_freq : float                      [rad/s], dominant non-tooth-passing frequency
                                              of the displacement; nan when stable
    spread_ratio : float                      spread of the once-per-tooth samples, last
                                              quarter over third quarter [-]
    drift : float                             change of the mean of the once-per-tooth
                                              samples from the third to the last quarter,
                                              over the last quarter's mean deflection [-]
    probe : ndarray, shape (n, n_probe) or None   ``probe @ state`` per sample (the
                                              ``probe`` argument), e.g. rotor displacements
    """

    time: NDArray[np.float64]
    displacement: NDArray[np.float64]
    force: NDArray[np.float64]
    tooth_pass_index: NDArray[np.int_]
    verdict: Verdict
    chatter_freq: float
    spread_ratio: float
    drift: float = 0.0
    probe: NDArray[np.float64] | None = None


def _spread(samples: NDArray[np.float64]) -> float:
    return float(np.sqrt(np.mean(np.sum((samples - samples.mean(axis=0)) ** 2, axis=1))))


def _drift(samples: NDArray[np.float64], quarter: int) -> tuple[float, float]:
    """How far the once-per-tooth samples still move: (the change of their mean from the
    third to the last quarter over the last quarter's mean deflection [-], that change over
    the spread of the last quarter about its straight-line trend [-]).

    A decaying oscillation moves the quarter means by less than it spreads about its trend
    (its decay is judged by the spread ratio); a slow drift moves them by more.
    """
    late, mid = samples[-quarter:], samples[-2 * quarter : -quarter]
    scale = float(np.linalg.norm(late.mean(axis=0)))
    moved = float(np.linalg.norm(late.mean(axis=0) - mid.mean(axis=0)))
    t = np.arange(quarter) - (quarter - 1) / 2
    centred = late - late.mean(axis=0)
    slope = (t @ centred) / float(t @ t)
    about_trend = _spread(centred - t[:, None] * slope[None, :])
    drift = moved / scale if scale > 0 else 0.0
    trend = moved / about_trend if about_trend > 0 else (np.inf if moved > 0 else 0.0)
    return drift, float(trend)


def _chatter_freq(u: NDArray[np.float64], per_tooth: int, dt: float) -> float:
    n_per = u.shape[0] // per_tooth
    seg = u[-n_per * per_tooth :].reshape(n_per, per_tooth, 2)
    rest = (seg - seg.mean(axis=0)).reshape(-1, 2)
    rest = rest - rest.mean(axis=0)
    win = np.hanning(rest.shape[0])
    power = np.sum(np.abs(np.fft.rfft(rest * win[:, None], axis=0)) ** 2, axis=1)
    power[0] = 0.0
    k = int(np.argmax(power))
    shift = 0.0
    if 0 < k < power.size - 1 and power[k] > 0:
        lm, l0, lp = np.log(power[k - 1 : k + 2] + 1e-300)
        denom = lm - 2 * l0 + lp
        if denom < 0:
            shift = 0.5 * (lm - lp) / denom
    return float(2 * np.pi * (k + shift) / (rest.shape[0] * dt))


class _Hold(NamedTuple):
    """The structure advanced over a step ``dt`` and half a step with the force held
    (zero-order hold): ``x⁺ = phi x + gamma f``; ``phi`` (n, n), ``gamma`` (n, 2) [SI]."""

    c: NDArray[np.float64]  # (2, n) displacement output
    phi: NDArray[np.float64]
    gamma: NDArray[np.float64]
    phi_half: NDArray[np.float64]
    gamma_half: NDArray[np.float64]


def _hold(ss: StateSpace, dt: float) -> _Hold:
    """The hold maps of ``ss`` over a step ``dt`` [s] and over half of it."""
    a_mat, b_mat, c_mat = (np.asarray(m, dtype=float) for m in (ss.a, ss.b, ss.c))
    phi_step, gamma = hold_integrals(a_mat, b_mat, dt)
    phi_half, gamma_half = hold_integrals(a_mat, b_mat, 0.5 * dt)
    return _Hold(c_mat, phi_step, gamma, phi_half, gamma_half)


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


def _cut(cutting: Cutting, m: int, feed_per_tooth: float, depth: float) -> _Cut:
    """The tables for ``m`` steps per tooth, feed [m] per tooth and axial depth [m]."""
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
    )


def _march(
    hold: _Hold,
    cut: _Cut,
    n_steps: int,
    probe: NDArray[np.float64] | None,
    progress: Callable[[int, int], None] | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Displacement (n_steps + 1, 2) [m], held force (n_steps + 1, 2) [N] and probe
    outputs (n_steps + 1, n_probe) of the run from rest (explicit midpoint force)."""
    c_mat, phi_step, gamma, phi_half, gamma_half = hold
    sin_t, cos_t, engaged, tooth_offset, surface, ft_per_step, kt_a, kr = cut
    surface = surface.copy()  # the teeth cut it
    n, per_rev = phi_step.shape[0], sin_t.size
    disp = np.empty((n_steps + 1, 2))
    probe_map = np.zeros((0, n)) if probe is None else np.asarray(probe, dtype=float)
    probed = np.empty((n_steps + 1, probe_map.shape[0]))
    force = np.zeros((n_steps + 1, 2))
    x = np.zeros(n)
    held = np.zeros(2)
    for k in range(n_steps + 1):
        if progress is not None and k % per_rev == 0:
            progress(k, n_steps)
        disp[k] = c_mat @ x
        if probe is not None:
            probed[k] = probe_map @ x
        u = c_mat @ (phi_half @ x + gamma_half @ held)
        px = ft_per_step * (k + 0.5) + u[0]
        slots = (k + tooth_offset) % per_rev
        fx = fy = 0.0
        for q in slots[engaged[slots]]:
            s, c = sin_t[q], cos_t[q]
            edge = s * px + c * u[1]
            h = edge - surface[q]
            if h > 0.0:
                surface[q] = edge
                f_t = kt_a * h
                f_r = kr * f_t
                fx -= f_t * c + f_r * s
                fy += f_t * s - f_r * c
        held = np.array([fx, fy])
        force[k] = held
        x = phi_step @ x + gamma @ held
    if progress is not None:
        progress(n_steps, n_steps)
    return disp, force, probed


def _judge(
    samples: NDArray[np.float64], growth_threshold: float, settle_tolerance: float
) -> tuple[Verdict, float, float]:
    """Verdict, spread ratio and drift [-] from the once-per-tooth samples (n_pass, 2)."""
    quarter = max(2, samples.shape[0] // 4)
    late, mid = _spread(samples[-quarter:]), _spread(samples[-2 * quarter : -quarter])
    scale = float(np.linalg.norm(samples[-quarter:].mean(axis=0)))
    ratio = late / mid if mid > 0 else 0.0
    settled = late <= 1e-9 * max(scale, 1e-300)
    verdict: Verdict = "chatter" if ratio > growth_threshold and not settled else "stable"
    drift, trend = _drift(samples, quarter)
    if verdict == "stable" and drift > settle_tolerance and trend > 1.0:
        verdict = "not settled"
    return verdict, ratio, drift


def _check_inputs(
    spindle_speed: float,
    depth: float,
    revolutions: int,
    steps_per_tooth: int,
    feed_per_tooth: float,
    growth_threshold: float,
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
    if not 0 < growth_threshold <= 1:
        raise ValueError(f"growth_threshold must lie in (0, 1], got {growth_threshold}")
    if not np.isfinite(settle_tolerance) or settle_tolerance <= 0:
        raise ValueError(f"settle_tolerance must be positive, got {settle_tolerance}")


@single_blas_thread
def simulate_milling(
    ss: StateSpace,
    cutting: Cutting,
    spindle_speed: float,
    depth: float,
    revolutions: int = 60,
    steps_per_tooth: int = 64,
    feed_per_tooth: float = 1e-4,
    growth_threshold: float = 0.9,
    settle_tolerance: float = 0.01,
    probe: NDArray[np.float64] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> MillingSimulation:
    """Simulate milling at ``spindle_speed`` [rad/s] and axial ``depth`` [m].

    revolutions : spindle revolutions simulated (≥ 4)
    steps_per_tooth : steps m per tooth period (≥ 8)
    feed_per_tooth : f_t [m] > 0
    growth_threshold : spread ratio above which the cut is judged 'chatter', in (0, 1]
    settle_tolerance : largest drift of the mean (see :class:`MillingSimulation`) of a
        'stable' cut [-] > 0; above it the cut is 'not settled'
    probe : optional (n_probe, n_state) map; its outputs are recorded per sample
    progress : optional ``progress(done, total)``, called on every revolution's steps
    """
    _check_inputs(
        spindle_speed,
        depth,
        revolutions,
        steps_per_tooth,
        feed_per_tooth,
        growth_threshold,
        settle_tolerance,
    )
    m = int(steps_per_tooth)
    period = 2 * np.pi / (cutting.teeth * spindle_speed)
    dt = period / m
    cut = _cut(cutting, m, feed_per_tooth, depth)
    n_steps = int(revolutions) * cut.sin.size
    disp, force, probed = _march(_hold(ss, dt), cut, n_steps, probe, progress)
    passes = np.arange(0, n_steps + 1, m)
    verdict, ratio, drift = _judge(disp[passes], growth_threshold, settle_tolerance)
    freq = _chatter_freq(disp[n_steps // 2 :], m, dt) if verdict == "chatter" else np.nan
    return MillingSimulation(
        time=np.arange(n_steps + 1, dtype=float) * dt,
        displacement=disp,
        force=force,
        tooth_pass_index=passes,
        verdict=verdict,
        chatter_freq=freq,
        spread_ratio=ratio,
        drift=drift,
        probe=None if probe is None else probed,
    )
