"""The spindle's angle against time under a speed variation (docs/theory.md §10).

``Ω(t) = Ω0 (1 + a·w(t))`` with ``w`` a unit sine or triangle of angular frequency
``ωm = ρ·Ω0`` (``ρ`` the frequency ratio), both starting at ``w(0) = 0`` and rising. The
cutter angle is ``φ(t) = ∫₀ᵗ Ω = Ω0 (t + a·W(t))``, ``W = ∫ w`` in closed form, and it rises
monotonically for ``a < 1``, so the time at which the cutter reaches an angle is unique and
found by Newton's method. Both the semi-discretization (:mod:`lobes.stability.ssv`) and the
time-domain simulation (:mod:`lobes.sim.milling`) step in cutter angle: the regenerative
delay of a tooth is then a fixed angle (the pitch), whatever the speed, and only the time
each step takes varies.

A periodic problem needs a modulation period that holds a whole number ``k`` of the cut's
own periods (a tooth period for straight, uniform teeth; a revolution otherwise):
``Ω0·Tm = 2π/ρ = k·span``. :func:`speed_profile` rounds ``ρ`` to the nearest such ratio.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lobes.cutting import SpeedVariation

__all__ = ["SpeedProfile", "speed_profile"]

_NEWTON_MAX = 60


@dataclass(frozen=True)
class SpeedProfile:
    """A speed variation about one mean speed, made periodic over whole cut periods.

    mean_speed : float        Ω0 [rad/s]
    amplitude_ratio : float   a [-]
    frequency_ratio : float   ρ [-], the commensurate ratio actually used
    waveform : 'sine' | 'triangle'
    periods : int             cut periods per modulation period (k)
    span : float              angle of one cut period [rad] (2π/N or 2π)
    asked_ratio : float       the frequency ratio asked for [-]
    """

    mean_speed: float
    amplitude_ratio: float
    frequency_ratio: float
    waveform: str
    periods: int
    span: float
    asked_ratio: float

    @property
    def modulation_period(self) -> float:
        """Tm = 2π/(ρ Ω0) [s]."""
        return float(2 * np.pi / (self.frequency_ratio * self.mean_speed))

    @property
    def modulation_angle(self) -> float:
        """Cutter angle turned in one modulation period, k·span [rad]."""
        return self.periods * self.span

    @property
    def rounded(self) -> bool:
        """Whether the asked frequency ratio was moved to make the problem periodic."""
        return abs(self.frequency_ratio - self.asked_ratio) > 1e-9 * self.asked_ratio

    def note(self) -> str:
        """A sentence on the rounding ('' where the asked ratio was already commensurate)."""
        if not self.rounded:
            return ""
        return (
            f"sweep.spindle_speed_variation.frequency_ratio {self.asked_ratio:g} is taken as "
            f"{self.frequency_ratio:.6g}: the modulation period must hold a whole number of "
            f"cut periods ({self.periods} here), so that the cut is periodic"
        )

    def _shape(self, t: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``w(t)`` and ``W(t) = ∫₀ᵗ w`` [s]."""
        wm = self.frequency_ratio * self.mean_speed
        if self.waveform == "sine":
            th = wm * t
            return np.sin(th), (1.0 - np.cos(th)) / wm
        th = np.mod(wm * t, 2 * np.pi)
        pi = np.pi
        w = np.where(
            th < pi / 2, 2 * th / pi, np.where(th < 1.5 * pi, 2 - 2 * th / pi, 2 * th / pi - 4)
        )
        g = np.where(
            th < pi / 2,
            th**2 / pi,
            np.where(
                th < 1.5 * pi,
                pi / 4 + 2 * (th - pi / 2) - (th**2 - pi**2 / 4) / pi,
                pi / 4 + (th**2 - 2.25 * pi**2) / pi - 4 * (th - 1.5 * pi),
            ),
        )
        return w, g / wm

    def speed(self, t: ArrayLike) -> NDArray[np.float64]:
        """Ω(t) [rad/s] at times t [s]."""
        w, _ = self._shape(np.asarray(t, dtype=float))
        return np.asarray(self.mean_speed * (1.0 + self.amplitude_ratio * w), dtype=float)

    def angle(self, t: ArrayLike) -> NDArray[np.float64]:
        """φ(t) = ∫₀ᵗ Ω [rad] at times t [s]."""
        tt = np.asarray(t, dtype=float)
        _, big_w = self._shape(tt)
        return np.asarray(self.mean_speed * (tt + self.amplitude_ratio * big_w), dtype=float)

    def time(self, angle: ArrayLike) -> NDArray[np.float64]:
        """The time t [s] at which φ(t) = ``angle`` [rad] (Newton; φ is monotone)."""
        phi = np.asarray(angle, dtype=float)
        # Whole modulation periods are exact: φ(t + Tm) = φ(t) + k·span.
        turns = np.floor(phi / self.modulation_angle)
        rest = phi - turns * self.modulation_angle
        t = rest / self.mean_speed
        scale = self.modulation_period
        for _ in range(_NEWTON_MAX):
            step = (self.angle(t) - rest) / self.speed(t)
            t = t - step
            if np.all(np.abs(step) <= 1e-15 * scale):
                break
        return np.asarray(t + turns * self.modulation_period, dtype=float)


def speed_profile(variation: SpeedVariation, mean_speed: float, span: float) -> SpeedProfile:
    """The profile of ``variation`` about ``mean_speed`` Ω0 [rad/s], its frequency ratio
    rounded so that a modulation period holds a whole number (≥ 1) of cut periods of angle
    ``span`` [rad]."""
    if not (np.isfinite(mean_speed) and mean_speed > 0):
        raise ValueError(f"mean_speed must be positive [rad/s], got {mean_speed}")
    if not (0 < span <= 2 * np.pi + 1e-12):
        raise ValueError(f"span must lie in (0, 2π] rad, got {span}")
    k = max(1, round(2 * np.pi / (variation.frequency_ratio * span)))
    ratio = 2 * np.pi / (k * span)
    return SpeedProfile(
        float(mean_speed),
        float(variation.amplitude_ratio),
        float(ratio),
        variation.waveform,
        int(k),
        float(span),
        float(variation.frequency_ratio),
    )
