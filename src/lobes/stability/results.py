"""Frozen result containers, in SI: lobes, boundaries, cases, sweeps, FRFs, loop reports."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from lobes.units import MM, RPM

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "METHOD_TITLES",
    "Boundary",
    "CaseResult",
    "FrfResult",
    "LobeSet",
    "MethodName",
    "ModeReport",
    "SweepResult",
    "interior_maxima",
]

MethodName = Literal["zoa", "sdm", "multi_frequency"]

METHOD_TITLES: dict[str, str] = {"zoa": "ZOA", "sdm": "SDM", "multi_frequency": "multi-frequency"}
"""How each method is named in plots and messages."""


@dataclass(frozen=True)
class LobeSet:
    """Every lobe and eigenvalue branch of one case, on the chatter-frequency grid.

    chatter_freq  : ndarray, shape (n_freq,)                  [rad/s]
    depth_limit   : ndarray, shape (n_freq, 2)                [m], nan where not positive
    phase         : ndarray, shape (n_freq, 2)                ε [rad]
    eigenvalues   : ndarray, shape (n_freq, 2) complex        λ of [α]G [m/N]
    teeth         : int
    n_lobes       : int                                       lobes k = 0 .. n_lobes − 1
    """

    chatter_freq: NDArray[np.float64]
    depth_limit: NDArray[np.float64]
    phase: NDArray[np.float64]
    eigenvalues: NDArray[np.complex128]
    teeth: int
    n_lobes: int

    def spindle_speed(self, lobes: NDArray[np.int_] | None = None) -> NDArray[np.float64]:
        """Spindle speed of every point, shape (n_lobe, n_freq, 2) [rad/s].

        ``Ω = 2π/(N·T)`` with ``T = (ε + 2kπ)/ωc``.
        """
        k = np.arange(self.n_lobes) if lobes is None else np.asarray(lobes)
        period = (self.phase[None] + 2 * np.pi * k[:, None, None]) / self.chatter_freq[
            None, :, None
        ]
        return 2 * np.pi / (self.teeth * period)


def interior_maxima(values: NDArray[np.float64]) -> NDArray[np.int_]:
    """Indices of the interior local maxima of ``values`` (n,): runs of equal finite values
    with a strictly lower finite neighbour on both sides; the middle index of each run.

    A maximum at either end of the array is not interior (the range cuts it off); a run next
    to a non-finite value (no limit there) is not a maximum either.
    """
    v = np.where(np.isfinite(values), values, np.inf)
    if v.size < 3:
        return np.empty(0, dtype=int)
    # Runs of equal values: starts and (inclusive) ends.
    change = np.flatnonzero(v[1:] != v[:-1]) + 1
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change - 1, [v.size - 1]))
    inner = (starts > 0) & (ends < v.size - 1)
    starts, ends = starts[inner], ends[inner]
    run = v[starts]
    peak = np.isfinite(run) & (v[starts - 1] < run) & (v[ends + 1] < run)
    return np.asarray((starts[peak] + ends[peak]) // 2, dtype=int)


@dataclass(frozen=True)
class Boundary:
    """Stability boundary on a spindle-speed grid: the lowest limit over lobes and branches.

    spindle_speed : ndarray, shape (n_speed,)   [rad/s]
    depth_limit   : ndarray, shape (n_speed,)   [m], inf where no lobe reaches
    chatter_freq  : ndarray, shape (n_speed,)   [rad/s], nan where no lobe reaches
    lobe          : ndarray of int, shape (n_speed,), ZOA lobe number k; −1 where no lobe
                    reaches, and for SDM
    kind          : ndarray of str, shape (n_speed,) or None; SDM and multi-frequency:
                    'hopf' | 'flip' | '' (no limit found); None for ZOA
    multiplier    : ndarray complex, shape (n_speed,) or None; SDM: the critical Floquet
                    multiplier μ (|μ| ≈ 1), nan where no limit; None for ZOA
    """

    spindle_speed: NDArray[np.float64]
    depth_limit: NDArray[np.float64]
    chatter_freq: NDArray[np.float64]
    lobe: NDArray[np.int_]
    kind: NDArray[np.str_] | None = None
    multiplier: NDArray[np.complex128] | None = None

    def pocket(self) -> int | None:
        """Grid index of the best pocket: the highest interior local maximum of the depth
        limit (see :func:`interior_maxima`); None where the boundary has none."""
        peaks = interior_maxima(self.depth_limit)
        if not peaks.size:
            return None
        return int(peaks[np.argmax(self.depth_limit[peaks])])

    def label(self) -> NDArray[np.str_]:
        """Per spindle speed: 'hopf' | 'flip' (SDM), the lobe number (ZOA), or ''."""
        if self.kind is not None:
            return self.kind
        return np.where(self.lobe >= 0, self.lobe.astype(str), "")


@dataclass(frozen=True)
class CaseResult:
    """Lobes and boundary of one case (a controller at a rotor speed, or a fixed structure).

    controller : str                  empty unless the structure is an AMB spindle
    rotor_speed : float | None        [rad/s]; None for non-AMB structures or the
                                      speed-consistent case
    rotor_speed_label : str           '' (non-AMB), a number in rpm, or 'spindle'
    boundary : Boundary               on the sweep's spindle-speed grid
    lobes : LobeSet | None            ZOA lobes (fixed rotor speed only)
    warnings : tuple of str           what the method could not do as asked for this case
    """

    controller: str
    rotor_speed: float | None
    rotor_speed_label: str
    boundary: Boundary
    lobes: LobeSet | None = None
    warnings: tuple[str, ...] = ()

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

    name : str                   the problem's name (titles)
    method : 'zoa' | 'sdm'
    cases : tuple of CaseResult
    warnings : tuple of str
    timings : dict of stage → wall time [s]
    notes : tuple of str, the problem's information lines (e.g. the fit error per term)
    """

    name: str
    method: MethodName
    cases: tuple[CaseResult, ...]
    warnings: tuple[str, ...] = ()
    timings: dict[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    def summary(self) -> list[str]:
        """Per case: the absolute limit and the best pocket (the highest interior local
        maximum of the boundary, :meth:`Boundary.pocket`), as lines of text."""
        lines = []
        for case in self.cases:
            b = case.boundary
            rpm = b.spindle_speed / RPM
            head = f"{case.title}: " if case.title else ""
            finite = np.isfinite(b.depth_limit)
            if not finite.any():
                lines.append(f"{head}no stability limit in the searched range")
                continue
            i_min = int(np.argmin(np.where(finite, b.depth_limit, np.inf)))
            i_top = b.pocket()
            pocket = (
                "no pocket inside the speed range"
                if i_top is None
                else f"best pocket {b.depth_limit[i_top] / MM:.4g} mm at {rpm[i_top]:.0f} rpm"
            )
            lines.append(
                f"{head}absolute limit {b.depth_limit[i_min] / MM:.4g} mm at "
                f"{rpm[i_min]:.0f} rpm; {pocket}"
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

    def plot(self, *, axes: Any = None) -> Figure:
        """:func:`lobes.plot.frf_figure` of this result (``axes``: its panels' Axes)."""
        from lobes.plot import frf_figure

        return frf_figure(self, axes=axes)


@dataclass(frozen=True)
class ModeReport:
    """Closed-loop modes and bearing-axis sensitivity of one controller at one rotor speed.

    rotor_speed : float [rad/s]
    natural_frequency, damped_frequency : ndarray (n_mode,) [rad/s]
    damping_ratio : ndarray (n_mode,) [-]
    whirl : tuple of 'forward' | 'backward'
    sensitivity_peak : ndarray (4,) [-], peak |S| per bearing axis [xA, xB, yA, yB]
    zone : tuple of str, ISO 14839-3 zone per axis
    poles : ndarray (n_state,) complex [rad/s], every closed-loop root (filters, delay and
        over-damped roots included), sorted by magnitude; shows a loop with only real poles
    open_loop_poles : ndarray (n,) [rad/s], the unstable open-loop poles of the negative
        bearing stiffness, ``sqrt`` of the eigenvalues of ``M⁻¹ ks T_bᵀ T_b``, sorted
    structural : ndarray (n_mode,) bool, the mode is mainly of the rotor (rotor
        participation ≥ ½), not of the controller, filters or delay approximation; all
        True where the whirl analysis was left out
    """

    controller: str
    rotor_speed: float
    natural_frequency: NDArray[np.float64]
    damped_frequency: NDArray[np.float64]
    damping_ratio: NDArray[np.float64]
    whirl: tuple[str, ...]
    sensitivity_peak: NDArray[np.float64]
    zone: tuple[str, ...]
    poles: NDArray[np.complex128] = field(default_factory=lambda: np.empty(0, dtype=complex))
    open_loop_poles: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    structural: NDArray[np.bool_] = field(default_factory=lambda: np.empty(0, dtype=bool))
