"""Frozen result containers, in SI: lobes, boundaries, cases, sweeps, FRFs, loop reports."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from lobes.units import HZ, MM, RPM

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "ABOVE_DEPTH_MAX",
    "METHOD_TITLES",
    "AbsoluteLimit",
    "Boundary",
    "CaseLimits",
    "CaseResult",
    "FrfResult",
    "HarmonicsCheck",
    "LobeSet",
    "MethodName",
    "ModeReport",
    "SweepResult",
    "case_speed_text",
    "harmonics_ranges",
    "harmonics_text",
    "interior_maxima",
    "speed_ranges",
]

MethodName = Literal["zoa", "sdm", "multi_frequency"]

ABOVE_DEPTH_MAX = "above_depth_max"
"""SDM's ``kind`` (boundary.csv's ``lobe``) where the cut is stable up to ``depth_max``: the
limit lies above the searched range, not nowhere."""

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

    def absolute_limit(self) -> AbsoluteLimit | None:
        """The lowest limit of any lobe: ``min over ωc and branch of 2π/(N·Kt·Re λ)``, which
        does not depend on the lobe number k, so no spindle speed chatters below it. None
        where no chatter frequency of the grid has a positive limit."""
        depth = np.where(np.isfinite(self.depth_limit), self.depth_limit, np.inf)
        if not np.isfinite(depth).any():
            return None
        i, j = np.unravel_index(np.argmin(depth), depth.shape)
        w = self.chatter_freq
        end = "lower" if i == 0 else "upper" if i == w.size - 1 else ""
        # Ω = 2π/(N·T), T = (ε + 2kπ)/ωc (as spindle_speed), at this one point only
        period = (self.phase[i, j] + 2 * np.pi * np.arange(self.n_lobes)) / w[i]
        speeds = 2 * np.pi / (self.teeth * period)
        return AbsoluteLimit(
            float(depth[i, j]), float(w[i]), (float(w[0]), float(w[-1])), end, speeds
        )


@dataclass(frozen=True)
class AbsoluteLimit:
    """The zero-order absolute limit: the depth no spindle speed chatters below.

    depth : float                 [m], ``min over ωc of 2π/(N·Kt·Re λ(ωc))`` (docs/theory.md §5)
    chatter_freq : float          [rad/s], where the minimum lies
    band : (float, float)         [rad/s], the chatter-frequency grid it is taken over
    grid_end : '' | 'lower' | 'upper'   the minimum lies on that end of the grid: the
                                  structure's modes may lie beyond it, the limit lower still
    spindle_speeds : ndarray (n_lobes,) [rad/s], the speed at which lobe k = 0, 1, … reaches
                                  it (fixed rotor speed only; empty otherwise)
    rotor_speed : float | None    speed-consistent case: the rotor speed [rad/s] whose own
                                  absolute limit is the lowest (the figure is the minimum over
                                  the rotor speeds solved in the range); None otherwise
    rotor_speeds : int            how many rotor speeds that minimum is taken over (0: fixed)
    """

    depth: float
    chatter_freq: float
    band: tuple[float, float]
    grid_end: str = ""
    spindle_speeds: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    rotor_speed: float | None = None
    rotor_speeds: int = 0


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
                    'hopf' | 'flip' | '' (no limit found); SDM: ``ABOVE_DEPTH_MAX`` where the
                    cut is stable up to ``depth_max``; None for ZOA, except with process
                    damping: ``ABOVE_DEPTH_MAX`` or ''
    multiplier    : ndarray complex, shape (n_speed,) or None; SDM: the critical Floquet
                    multiplier μ (|μ| ≈ 1), nan where no limit; None for ZOA
    depth_max     : float or None; SDM, ZOA with process damping: the top of the depth
                    search [m]
    harmonics     : ndarray of int, shape (n_speed,) or None; multi-frequency: the harmonics
                    H used at each speed (:class:`HarmonicsCheck`); None for ZOA and SDM
    """

    spindle_speed: NDArray[np.float64]
    depth_limit: NDArray[np.float64]
    chatter_freq: NDArray[np.float64]
    lobe: NDArray[np.int_]
    kind: NDArray[np.str_] | None = None
    multiplier: NDArray[np.complex128] | None = None
    depth_max: float | None = None
    harmonics: NDArray[np.int_] | None = None

    def above_depth_max(self) -> NDArray[np.bool_]:
        """Where the limit lies above the searched ``depth_max`` (SDM), shape (n_speed,)."""
        if self.kind is None:
            return np.zeros(self.spindle_speed.size, dtype=bool)
        return np.asarray(self.kind == ABOVE_DEPTH_MAX)

    def pocket(self) -> int | None:
        """Grid index of the best pocket: the highest interior local maximum of the depth
        limit (see :func:`interior_maxima`); None where the boundary has none."""
        peaks = interior_maxima(self.depth_limit)
        if not peaks.size:
            return None
        return int(peaks[np.argmax(self.depth_limit[peaks])])

    def label(self) -> NDArray[np.str_]:
        """Per spindle speed: 'hopf' | 'flip' | 'above_depth_max' (SDM), the lobe number
        (ZOA), or ''."""
        lobe = np.where(self.lobe >= 0, self.lobe.astype(str), "")
        if self.kind is not None:
            return np.where(self.kind == "", lobe, self.kind)
        return lobe


@dataclass(frozen=True)
class HarmonicsCheck:
    """How a multi-frequency boundary's harmonics were chosen: the depth limit with H
    against ≈ 1.5 H at check speeds, H raised where they differ by more than ``tolerance``
    (:func:`lobes.stability.multi_frequency.converged_boundary`).

    start : int                     the harmonics every speed started from (``sweep.harmonics``)
    tolerance : float | None        [-] the error allowed (the limits with H and ≈ 1.5 H may
                                    differ by half of it); None: H was not checked
    cap : int                       the most harmonics H is raised to
    checked : ndarray of bool, shape (n_speed,)      speeds where H was compared with more
    unconverged : ndarray of bool, shape (n_speed,)  speeds solved at ``cap`` harmonics whose
                                    check still failed there (the limit is not confirmed)
    worst : float                   [-] the largest difference of those failed checks (0 if none)
    """

    start: int
    tolerance: float | None
    cap: int
    checked: NDArray[np.bool_]
    unconverged: NDArray[np.bool_]
    worst: float = 0.0


def harmonics_ranges(
    harmonics: NDArray[np.int_], spindle_speed: NDArray[np.float64]
) -> list[tuple[float, float, int]]:
    """The runs of equal harmonics (n_speed,): (first, last speed [rad/s], H) per run."""
    edges = np.flatnonzero(np.diff(harmonics)) + 1
    starts = np.concatenate(([0], edges))
    ends = np.concatenate((edges - 1, [harmonics.size - 1]))
    return [
        (float(spindle_speed[a]), float(spindle_speed[z]), int(harmonics[a]))
        for a, z in zip(starts, ends, strict=True)
    ]


def harmonics_text(b: Boundary, check: HarmonicsCheck) -> str:
    """The harmonics used, per speed range, and the check behind them, in words."""
    assert b.harmonics is not None
    runs = harmonics_ranges(b.harmonics, b.spindle_speed)
    if len(runs) == 1:
        used = f"harmonics {runs[0][2]}"
    else:
        used = "harmonics " + ", ".join(
            f"{h} at {lo / RPM:.0f}–{hi / RPM:.0f} rpm"
            if lo != hi
            else f"{h} at {lo / RPM:.0f} rpm"
            for lo, hi, h in runs
        )
    if check.tolerance is None:
        return f"{used} (not checked)"
    return (
        f"{used} (from {check.start}, checked against 1.5× at {int(check.checked.sum())} "
        f"speeds for a {check.tolerance:.1%} tolerance)"
    )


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
    absolute : AbsoluteLimit | None   ZOA: the depth no spindle speed chatters below; None
                                      for SDM and multi-frequency (no closed form over the
                                      chatter frequency) or where no lobe has a limit
    harmonics : HarmonicsCheck | None multi-frequency: how the harmonics were chosen
    notes : tuple of str              information lines about this case (e.g. how much
                                      runout moves the boundary), printed and in run.json
    constant_speed : Boundary | None  with spindle speed variation (SDM): the boundary at
                                      the constant speed Ω0, while ``boundary`` is the one
                                      under the variation about Ω0; None otherwise
    """

    controller: str
    rotor_speed: float | None
    rotor_speed_label: str
    boundary: Boundary
    lobes: LobeSet | None = None
    warnings: tuple[str, ...] = ()
    absolute: AbsoluteLimit | None = None
    harmonics: HarmonicsCheck | None = None
    notes: tuple[str, ...] = ()
    constant_speed: Boundary | None = None

    def limits(self) -> CaseLimits:
        """What a machinist reads off this case (:class:`CaseLimits`)."""
        b = self.boundary
        finite = np.isfinite(b.depth_limit)
        lowest: int | None = None
        edge = ""
        if finite.any():
            lowest = int(np.argmin(np.where(finite, b.depth_limit, np.inf)))
            # A minimum on an end of the range (and not merely tied with an interior one)
            # may continue to fall outside it.
            if lowest == 0 and b.depth_limit.size > 1:
                edge = "lower"
            elif lowest == b.depth_limit.size - 1 and b.depth_limit.size > 1:
                edge = "upper"
        return CaseLimits(self.absolute, lowest, edge, b.pocket(), int(b.above_depth_max().sum()))

    @property
    def title(self) -> str:
        """The controller and the speed, as the summary heads the case (an AMB spindle's
        fixed rotor speed in short, '6000 rpm'; otherwise :func:`case_speed_text`)."""
        if not self.controller:
            return case_speed_text("", self.rotor_speed_label)
        parts = [self.controller]
        if self.rotor_speed_label == "spindle":
            parts.append("rotor speed = spindle speed")
        elif self.rotor_speed_label:
            parts.append(f"{self.rotor_speed_label} rpm")
        return ", ".join(parts)


@dataclass(frozen=True)
class CaseLimits:
    """The figures of one case's summary, computed once for stdout, run.json and the plot.

    absolute : AbsoluteLimit | None   the depth stable at any spindle speed (ZOA only)
    lowest : int | None               grid index of the lowest limit in the speed range
    lowest_edge : '' | 'lower' | 'upper'   the lowest limit lies on that end of the range:
                                      the lobes may dip lower outside it
    pocket : int | None               grid index of the best pocket (:meth:`Boundary.pocket`)
    above_depth_max : int             SDM: speeds stable up to ``depth_max``
    """

    absolute: AbsoluteLimit | None
    lowest: int | None
    lowest_edge: str
    pocket: int | None
    above_depth_max: int


def lobe_minima_text(a: AbsoluteLimit, speed_range: tuple[float, float], most: int = 3) -> str:
    """The speeds [rpm] where lobes reach the absolute limit: those inside ``speed_range``
    [rad/s] (highest first, at most ``most``), else the nearest above and below it."""
    s = a.spindle_speeds
    lo, hi = speed_range
    inside = np.flatnonzero((s >= lo) & (s <= hi))
    if inside.size:
        picks, tail = inside[:most], ", …" if inside.size > most else ""
    else:  # lobe speeds fall with k: the last above the range, the first below it
        picks = np.concatenate((np.flatnonzero(s > hi)[-1:], np.flatnonzero(s < lo)[:1]))
        tail = ", outside the range"
    return ", ".join(f"{s[k] / RPM:.0f} rpm (lobe {k})" for k in picks) + tail


def speed_ranges(mask: np.ndarray, rpm: np.ndarray, most: int = 3) -> str:
    """'a–b rpm, c rpm, …' for the runs of True in ``mask``."""
    edges = np.flatnonzero(np.diff(np.concatenate(([0], mask.astype(int), [0]))))
    runs = [(rpm[i], rpm[j - 1]) for i, j in zip(edges[::2], edges[1::2], strict=True)]
    text = [f"{a:.0f}–{b:.0f} rpm" if a != b else f"{a:.0f} rpm" for a, b in runs[:most]]
    return ", ".join(text) + (f" and {len(runs) - most} more range(s)" if len(runs) > most else "")


def case_speed_text(controller: str, rotor_speed_label: str) -> str:
    """The speed a case is solved at, in the words of its structure ('' for none).

    An AMB spindle's cases (they have a controller) are at a rotor speed: 'rotor speed 6000
    rpm', or 'rotor speed = spindle speed'. A structure measured at several spindle speeds
    (``structure.frf_by_spindle_speed``, no controller) has no rotor of its own: 'measured at
    15000 rpm', or 'interpolated between the measured spindle speeds'.
    """
    if not rotor_speed_label:
        return ""
    if controller:
        if rotor_speed_label == "spindle":
            return "rotor speed = spindle speed"
        return f"rotor speed {rotor_speed_label} rpm"
    if rotor_speed_label == "spindle":
        return "interpolated between the measured spindle speeds"
    return f"measured at {rotor_speed_label} rpm"


def absolute_text(
    a: AbsoluteLimit, speed_range: tuple[float, float], speeds_word: str = "rotor speeds"
) -> str:
    """The absolute limit in words, as the summary says it; ``speed_range`` [rad/s] is the
    sweep's, for the lobe minima named; ``speeds_word`` names the speeds a speed-consistent
    limit is the lowest over ('rotor speeds', or 'measured spindle speeds')."""
    text = f"absolute limit {a.depth / MM:.4g} mm (stable at any spindle speed"
    if a.rotor_speed is not None:
        lo, hi = speed_range
        text += (
            f" in {lo / RPM:.0f}–{hi / RPM:.0f} rpm: the lowest of the zero-order absolute "
            f"limits at {a.rotor_speeds} {speeds_word} across it, at "
            f"{a.rotor_speed / RPM:.0f} rpm"
        )
    text += f"; chatter at {a.chatter_freq / HZ:.4g} Hz"
    if a.spindle_speeds.size:
        text += f", reached at {lobe_minima_text(a, speed_range)}"
    text += ")"
    if a.grid_end:
        text += (
            f" [on the {a.grid_end} end of the chatter-frequency grid "
            f"{a.band[0] / HZ:.4g}–{a.band[1] / HZ:.4g} Hz: modes beyond it may lower it]"
        )
    return text


def lowest_text(b: Boundary, lim: CaseLimits) -> str:
    """The lowest limit in the speed range in words, naming a range edge it lies on."""
    assert lim.lowest is not None
    rpm = b.spindle_speed / RPM
    text = (
        f"lowest limit in {rpm[0]:.0f}–{rpm[-1]:.0f} rpm {b.depth_limit[lim.lowest] / MM:.4g} mm "
        f"at {rpm[lim.lowest]:.0f} rpm"
    )
    if lim.lowest_edge:
        text += f", the range's {lim.lowest_edge} edge: the lobes may dip lower outside it"
    return text


def _constant_speed_text(constant: Boundary, varied: Boundary) -> str:
    """Under a speed variation: the constant-speed boundary's lowest limit, and the speeds
    where the variation raises or lowers the limit."""
    c, v = constant.depth_limit, varied.depth_limit
    if not np.isfinite(c).any():
        return "at constant speed: no limit up to sweep.depth_max_mm"
    k = int(np.argmin(np.where(np.isfinite(c), c, np.inf)))
    rpm = constant.spindle_speed / RPM
    both = np.isfinite(c) & np.isfinite(v)
    raised = int(np.sum(both & (v > c)) + np.sum(~np.isfinite(v) & np.isfinite(c)))
    return (
        f"at constant speed the lowest limit is {c[k] / MM:.4g} mm at {rpm[k]:.0f} rpm; the "
        f"speed variation raises the limit at {raised} of {c.size} speeds"
    )


@dataclass(frozen=True)
class SweepResult:
    """A whole sweep: every case, plus what a user needs to reproduce it.

    name : str                   the problem's name (titles)
    method : 'zoa' | 'sdm'
    cases : tuple of CaseResult
    warnings : tuple of str
    timings : dict of stage → wall time [s]
    notes : tuple of str, the problem's information lines (e.g. the fit error per term)
    method_note : str, why ``sweep.method: auto`` chose ``method`` ('' when it was named)
    """

    name: str
    method: MethodName
    cases: tuple[CaseResult, ...]
    warnings: tuple[str, ...] = ()
    timings: dict[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    method_note: str = ""

    def plot(
        self, overlay: SweepResult | None = None, *, ax: Any = None, axes: Any = None
    ) -> Figure:
        """:func:`lobes.plot.lobes_figure` of this sweep (``overlay``: another method's
        boundary, dashed; ``ax`` or ``axes``: the caller's Axes)."""
        from lobes.plot import lobes_figure

        return lobes_figure(self, overlay, ax=ax, axes=axes)

    def summary(self) -> list[str]:
        """One line of text per case: the absolute limit (ZOA: the depth stable at any spindle
        speed, :class:`AbsoluteLimit`), the lowest limit in the speed range and where it lies
        (naming a range edge), and the best pocket (:meth:`Boundary.pocket`)."""
        lines = []
        for case in self.cases:
            b = case.boundary
            lim = case.limits()
            head = f"{case.title}: " if case.title else ""
            parts = []
            if lim.absolute is not None:
                speeds = (float(b.spindle_speed[0]), float(b.spindle_speed[-1]))
                measured = not case.controller and case.rotor_speed_label == "spindle"
                word = "measured spindle speeds" if measured else "rotor speeds"
                parts.append(absolute_text(lim.absolute, speeds, word))
            else:
                parts.append(
                    f"no absolute limit from {METHOD_TITLES[self.method]} (it has no closed form "
                    "over the chatter frequency)"
                    if self.method != "zoa"
                    else "no absolute limit"
                )
            cap = f" {b.depth_max / MM:.4g} mm" if b.depth_max is not None else ""
            if lim.lowest is None:
                parts.append(
                    f"stable up to sweep.depth_max_mm{cap} at every speed"
                    if lim.above_depth_max
                    else "no stability limit in the searched range"
                )
            else:
                parts.append(lowest_text(b, lim))
                parts.append(self._pocket_text(b, lim, cap))
            if case.harmonics is not None and b.harmonics is not None:
                parts.append(harmonics_text(b, case.harmonics))
            if case.constant_speed is not None:
                parts.append(_constant_speed_text(case.constant_speed, b))
            lines.append(head + "; ".join(parts))
        return lines

    @staticmethod
    def _pocket_text(b: Boundary, lim: CaseLimits, cap: str) -> str:
        rpm = b.spindle_speed / RPM
        text = (
            "no pocket inside the speed range"
            if lim.pocket is None
            else f"best pocket {b.depth_limit[lim.pocket] / MM:.4g} mm at {rpm[lim.pocket]:.0f} rpm"
        )
        if lim.above_depth_max:
            # Deeper than any pocket found: the speeds SDM found no limit for below its range.
            above = b.above_depth_max()
            text += (
                f"; deeper still: {lim.above_depth_max} speeds ({speed_ranges(above, rpm)}) "
                f"stable up to sweep.depth_max_mm{cap}"
            )
        return text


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
    bending : ndarray (n_mode,) bool, the mode is of a flexible rotor's bending class
        (docs/theory.md §9); empty or all False on a rigid rotor
    bending_floor : float [-], damping ratio below which a bending-class mode is barely
        stable: half the rotor's own modal damping ratio (0 on a rigid rotor)
    model_band : float [rad/s], the band a flexible rotor's model is built for (inf)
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
    bending: NDArray[np.bool_] = field(default_factory=lambda: np.empty(0, dtype=bool))
    bending_floor: float = 0.0
    model_band: float = float("inf")

    def bending_class(self) -> NDArray[np.bool_]:
        """``bending`` with one entry per mode (all False where it was not classified)."""
        if self.bending.size == self.natural_frequency.size:
            return self.bending
        return np.zeros(self.natural_frequency.size, dtype=bool)

    def least_damping(self, bending: bool) -> tuple[float, float]:
        """``(damping ratio [-], natural frequency [rad/s])`` of the least damped mode of
        the bending (``True``) or the main class; ``(nan, nan)`` if the class is empty."""
        sel = self.bending_class() == bending
        if not sel.any():
            return float("nan"), float("nan")
        k = np.flatnonzero(sel)[np.argmin(self.damping_ratio[sel])]
        return float(self.damping_ratio[k]), float(self.natural_frequency[k])
