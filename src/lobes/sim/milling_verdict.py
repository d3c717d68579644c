"""The verdict on a milling run: its once-per-tooth (Poincaré) samples and its non-harmonic
vibration (docs/theory.md §7, "Milling: `lobes verify`").

A stable cut settles on the tooth-periodic forced response: the tool displacement sampled once
per tooth period, ``p_i = u(iT)``, converges geometrically to a fixed point, at the per-period
rate of the critical Floquet multiplier (SDM's spectral radius). Chatter does not converge:
in the linear regime the samples grow (Hopf: they spiral out; flip: they alternate); once
teeth leave the cut the vibration is bounded, but the samples keep circling or alternating.
Beyond some depth the model has no bound at all and the run is stopped ('diverged').

Where the forced response repeats only over a longer period (a revolution under variable
pitch or runout, the modulation period under a spindle speed variation), "tooth period"
below reads that period: the samples are taken once per it, and its periodic part is the
forced response (docs/theory.md §7).

Every measure is taken on the last half of the run, split into four windows of ``w`` tooth
periods, so that the start-up transient has had half the run to decay:

- ``decay``: the per-period ratio of the increments ``|p_{i+1} − p_i|``, from a straight-line
  fit of the log of their RMS per window. In the linear regime it is the spectral radius.
- ``forced``: the RMS of the tooth-periodic part of ``u`` over the last two windows (its mean
  over periods at each phase, DC included): the forced response.
- ``non_harmonic``: the RMS of the rest, less its straight-line trend, over ``forced``. Over a
  whole number of periods the tooth-periodic part carries exactly the DFT bins at the
  multiples of the tooth-passing frequency, so this is the energy in all other bins relative
  to the harmonic energy (Parseval), without any window or band width to choose.
- ``unsettled``: how far the samples still are from the fixed point, over ``forced``: the
  non-harmonic vibration (oscillation about the trend) plus the creep the window means of
  the samples have yet to make, if they keep shrinking at ``decay`` (geometric tail).
- ``out_of_cut``: the share of the nominal chip ``f_t sin φ`` of the engaged teeth whose
  tooth is out of the cut, over the last two windows. A settled cut has none (its chip is
  ``f_t sin φ`` exactly); chatter bounded by the teeth leaving the cut has much.

Verdict, in this order: 'chatter' if ``decay ≥ 1`` (the samples do not converge) or
``non_harmonic > NON_HARMONIC_LIMIT``; 'stable' if ``unsettled ≤ tolerance``; 'chatter' if
``out_of_cut > OUT_OF_CUT_LIMIT`` and ``non_harmonic > tolerance`` (the nonlinear regime of a
vibration: a limit cycle, whose samples shrink so slowly, if at all, that their decay says
nothing; a slow creep of the tool, e.g. an AMB rotor drifting to its static deflection,
also lifts teeth off the surface but is no vibration); else 'not settled'. Samples whose
increments are at round-off (``NOISE``) are 'stable' at once.
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "DIVERGED_DEFLECTION",
    "NON_HARMONIC_LIMIT",
    "OUT_OF_CUT_LIMIT",
    "SETTLE_TOLERANCE",
    "Judgement",
    "Verdict",
    "chatter_freq",
    "judge",
    "spectrum",
    "tooth_envelope",
]

Verdict = Literal["stable", "chatter", "not settled", "diverged"]

DIVERGED_DEFLECTION = 0.1
"""Tool displacement [m] at which a run is stopped as 'diverged': 100 times the 1 mm taken
as plausible for any tool (:data:`lobes.sim.verify.PLAUSIBLE_DEFLECTION`), far beyond any
elastic range, and far below where the arithmetic would overflow."""

SETTLE_TOLERANCE = 0.05
"""Largest ``unsettled`` [-] of a 'stable' cut: the samples within 5 % (RMS) of the forced
response, the usual settling band."""

NON_HARMONIC_LIMIT = 2.0
"""``non_harmonic`` [-] above which a run is 'chatter' whatever its samples do. A transient
from rest starts at the size of the forced response (the tool at rest is one forced
response away from it) and a stable one only shrinks, so twice the forced response is
self-excited vibration (bursts included)."""

OUT_OF_CUT_LIMIT = 0.01
"""``out_of_cut`` [-] above which an unsettled run is 'chatter' (bounded by the teeth leaving
the cut), not 'not settled'. A converging transient can only lift the thinnest chips, at the
ends of the arc, off the surface: measured at most 0.05 % of the nominal chip up to the
boundary on the 1- and 2-direction benchmarks, while saturated chatter loses 7-50 %."""

NOISE = 1e-9
"""Increments [-, of ``forced``] below which the samples have reached their fixed point to
round-off: the fit of their decay is then noise."""


class Judgement(NamedTuple):
    """The verdict and the measures it is made from (module docstring; all [-])."""

    verdict: Verdict
    decay: float
    forced: float  # [m]
    non_harmonic: float
    unsettled: float
    out_of_cut: float
    settle_revolutions: float  # estimated total revolutions to settle; nan unless 'not settled'


def _windows(n_inc: int) -> int:
    """Tooth periods per window: four windows cover the last half of ``n_inc`` increments."""
    return max(1, n_inc // 8)


def tooth_periodic(
    u: NDArray[np.float64], per_tooth: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Split ``u`` (n_per·per_tooth, 2) over whole tooth periods into its tooth-periodic part
    (the mean over periods at each phase), shape (per_tooth, 2), and the rest, shape of ``u``."""
    seg = u.reshape(-1, per_tooth, u.shape[1])
    harmonic = seg.mean(axis=0)
    return harmonic, (seg - harmonic).reshape(u.shape)


def _detrend(r: NDArray[np.float64]) -> NDArray[np.float64]:
    t = np.arange(r.shape[0], dtype=float)
    t -= t.mean()
    centred = r - r.mean(axis=0)
    out: NDArray[np.float64] = centred - np.outer(t, (t @ centred) / float(t @ t))
    return out


def judge(
    displacement: NDArray[np.float64],
    per_tooth: int,
    teeth: float,
    chip_out: NDArray[np.float64],
    chip: NDArray[np.float64],
    tolerance: float = SETTLE_TOLERANCE,
) -> Judgement:
    """Verdict on a complete run (not stopped) from rest.

    displacement : (n_pass·per_tooth + 1, 2) [m], sampled ``per_tooth`` times a period of
        the forced response (a tooth period; a revolution or a modulation period for a cutter
        or a speed whose forced response repeats only over those, docs/theory.md §7)
    teeth : periods of the forced response per revolution [-] (N for a tooth period), for
        the revolutions a 'not settled' run would need
    chip_out, chip : (n_pass·per_tooth + 1,) [-], per step: the sum of ``sin φ`` (the nominal
        chip over ``f_t``) over the engaged teeth out of the cut, and over all engaged teeth
    tolerance : largest ``unsettled`` of a 'stable' cut [-]
    """
    samples = displacement[::per_tooth]
    n_inc = samples.shape[0] - 1
    w = _windows(n_inc)
    inc = np.linalg.norm(np.diff(samples[-4 * w - 1 :], axis=0), axis=1).reshape(4, w)
    rms = np.sqrt(np.mean(inc**2, axis=1))
    quarter = 2 * w * per_tooth
    harmonic, rest = tooth_periodic(displacement[-quarter - 1 : -1], per_tooth)
    forced = float(np.sqrt(np.mean(np.sum(harmonic**2, axis=1))))
    osc = float(np.sqrt(np.mean(np.sum(_detrend(rest) ** 2, axis=1))))
    nominal = float(np.sum(chip[-quarter - 1 :]))
    lost = float(np.sum(chip_out[-quarter - 1 :])) / nominal if nominal > 0 else 0.0
    scale = forced if forced > 0 else 1.0
    if rms[-1] <= NOISE * forced or not rms.any():
        return Judgement("stable", np.nan, forced, osc / scale, osc / scale, lost, np.nan)
    if np.all(rms > 0):
        log_rms = np.log(rms)
        centre = (np.arange(4) - 1.5) * w
        decay = float(np.exp(centre @ (log_rms - log_rms.mean()) / float(centre @ centre)))
    else:  # motion starting from exact rest within the last half: not a decay
        decay = 1.0
    means = samples[-4 * w - 1 : -1].reshape(4, w, 2).mean(axis=1)
    r = decay**w
    creep = float(np.linalg.norm(means[3] - means[2])) * r / (1 - r) if r < 1 else np.inf
    unsettled = (osc + creep) / scale
    non_harmonic = osc / scale
    verdict: Verdict
    settle = np.nan
    if decay >= 1 or non_harmonic > NON_HARMONIC_LIMIT:
        verdict = "chatter"
    elif unsettled <= tolerance:
        verdict = "stable"
    elif lost > OUT_OF_CUT_LIMIT and non_harmonic > tolerance:
        verdict = "chatter"
    else:
        verdict = "not settled"
        more = np.log(tolerance / unsettled) / np.log(decay)  # tooth periods
        settle = float((n_inc + more) / teeth)
    return Judgement(verdict, decay, forced, non_harmonic, unsettled, lost, settle)


def chatter_freq(u: NDArray[np.float64], per_tooth: int, dt: float) -> float:
    """Dominant non-tooth-passing frequency [rad/s] of ``u`` (n, 2), sampled every ``dt`` [s]:
    the peak of the Hann-windowed power spectrum of its non-tooth-periodic part over the last
    whole tooth periods, summed over x and y, refined by a parabola through the peak bin and
    its neighbours (in log power)."""
    n_per = u.shape[0] // per_tooth
    _, rest = tooth_periodic(u[-n_per * per_tooth :], per_tooth)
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


def spectrum(
    u: NDArray[np.float64], per_tooth: int, dt: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Amplitude spectrum of ``u`` (n, 2) [m] over its last half (whole tooth periods), mean
    removed, Hann window: frequency [rad/s], shape (n_f,), and amplitude [m], shape (n_f, 2),
    scaled so that a sinusoid of amplitude X between bins shows a peak of about X."""
    n_per = (u.shape[0] // 2) // per_tooth
    seg = u[-n_per * per_tooth :] if n_per else u
    seg = seg - seg.mean(axis=0)
    win = np.hanning(seg.shape[0])
    amp = 2 * np.abs(np.fft.rfft(seg * win[:, None], axis=0)) / max(float(win.sum()), 1e-300)
    freq = np.asarray(2 * np.pi * np.fft.rfftfreq(seg.shape[0], dt), dtype=np.float64)
    return freq, amp.astype(float)


def tooth_envelope(
    u: NDArray[np.float64], per_tooth: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Smallest and largest value of ``u`` (n, 2) over each whole tooth period: two arrays of
    shape (n_per, 2) [unit of ``u``]."""
    n_per = (u.shape[0] - 1) // per_tooth
    seg = u[: n_per * per_tooth + 1]
    starts = np.arange(n_per) * per_tooth
    # a period's samples include its closing tooth-pass sample
    lo = np.minimum.reduceat(seg[:-1], starts, axis=0)
    hi = np.maximum.reduceat(seg[:-1], starts, axis=0)
    lo = np.minimum(lo, seg[starts + per_tooth])
    hi = np.maximum(hi, seg[starts + per_tooth])
    return lo, hi
