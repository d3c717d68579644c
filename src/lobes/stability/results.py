"""Frozen result containers of a sweep, in SI."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from lobes.stability.zoa import Boundary, LobeSet

__all__ = ["CaseResult", "SweepResult"]


@dataclass(frozen=True)
class CaseResult:
    """Lobes and boundary of one case (a controller at a rotor speed, or a fixed structure).

    controller : str                  empty unless the structure is an AMB spindle
    rotor_speed : float | None        [rad/s]; None for non-AMB structures or the
                                      speed-consistent case
    rotor_speed_label : str           '' (non-AMB), a number in rpm, or 'spindle'
    boundary : Boundary               on the sweep's spindle-speed grid
    lobes : LobeSet | None            ZOA lobes (fixed rotor speed only)
    kind : ndarray of str | None      SDM: 'hopf' | 'flip' | '' per spindle speed, shape (n_speed,)
    """

    controller: str
    rotor_speed: float | None
    rotor_speed_label: str
    boundary: Boundary
    lobes: LobeSet | None = None
    kind: NDArray[np.str_] | None = None

    @property
    def title(self) -> str:
        parts = [self.controller] if self.controller else []
        if self.rotor_speed_label == "spindle":
            parts.append("rotor speed = spindle speed")
        elif self.rotor_speed_label:
            parts.append(f"{self.rotor_speed_label} rpm")
        return ", ".join(parts)


@dataclass(frozen=True)
class SweepResult:
    """A whole sweep: every case, plus what a user needs to reproduce it.

    name : str                   the config's name
    method : str                 'zoa' | 'sdm'
    cases : tuple of CaseResult
    warnings : tuple of str
    timings : dict of stage → wall time [s]
    config : dict, the resolved config
    """

    name: str
    method: str
    cases: tuple[CaseResult, ...]
    warnings: tuple[str, ...] = ()
    timings: dict[str, float] = field(default_factory=dict)
    config: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> list[str]:
        """Per case: the absolute limit and the best pocket, as lines of text."""
        lines = []
        for case in self.cases:
            b = case.boundary
            rpm = b.spindle_speed * 60 / (2 * np.pi)
            head = f"{case.title}: " if case.title else ""
            finite = np.isfinite(b.depth_limit)
            if not finite.any():
                lines.append(f"{head}no stability limit in the searched range")
                continue
            i_min = int(np.argmin(np.where(finite, b.depth_limit, np.inf)))
            i_max = int(np.argmax(np.where(finite, b.depth_limit, -np.inf)))
            lines.append(
                f"{head}absolute limit {b.depth_limit[i_min] * 1e3:.4g} mm at "
                f"{rpm[i_min]:.0f} rpm; best pocket {b.depth_limit[i_max] * 1e3:.4g} mm at "
                f"{rpm[i_max]:.0f} rpm"
            )
        return lines


@dataclass(frozen=True)
class FrfResult:
    """Tool-point FRFs in the milling frame.

    frequency : ndarray, shape (n_freq,)                   [rad/s]
    frf : ndarray, shape (n_case, n_freq, 2, 2) complex    [m/N], ``[[xx, xy], [yx, yy]]``
    cases : tuple of (controller, rotor_speed_label) per case ('' for non-AMB)
    """

    name: str
    frequency: NDArray[np.float64]
    frf: NDArray[np.complex128]
    cases: tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class ModeReport:
    """Closed-loop modes and bearing-axis sensitivity of one controller at one rotor speed.

    rotor_speed : float [rad/s]
    natural_frequency, damped_frequency : ndarray (n_mode,) [rad/s]
    damping_ratio : ndarray (n_mode,) [-]
    whirl : tuple of 'forward' | 'backward'
    sensitivity_peak : ndarray (4,) [-], peak |S| per bearing axis [xA, xB, yA, yB]
    zone : tuple of str, ISO 14839-3 zone per axis
    """

    controller: str
    rotor_speed: float
    natural_frequency: NDArray[np.float64]
    damped_frequency: NDArray[np.float64]
    damping_ratio: NDArray[np.float64]
    whirl: tuple[str, ...]
    sensitivity_peak: NDArray[np.float64]
    zone: tuple[str, ...]
