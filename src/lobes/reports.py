"""Analyses besides the sweep: tool FRFs, Campbell diagrams and AMB loop reports and curves."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from lobes.amb.flexible import FlexibleRotor, modal_convergence
from lobes.amb.modal_rotor import ModalRotor
from lobes.amb.modes import ISO_14839_LIMITS, Campbell, iso_zone
from lobes.amb.spindle import AmbSpindle
from lobes.amb.tool_point import ControlledSpindle
from lobes.problem import Problem
from lobes.progress import Progress, report
from lobes.stability.results import FrfResult, ModeReport
from lobes.units import HZ, RPM

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "CHECK_POINTS",
    "MIN_DAMPING",
    "CheckCurves",
    "NoSpindleError",
    "campbell_data",
    "check_curves",
    "check_report",
    "flexible_rotor_lines",
    "frf_data",
    "loop_bandwidth",
    "loop_warnings",
    "report_speeds",
]

MIN_DAMPING = 0.02
"""Damping ratio [-] below which a closed-loop mode is reported as barely stable: ISO
14839-3's zone A/B sensitivity limit of 3 corresponds to ζ ≈ 0.17 for a lone mode; 0.02 is
far below any design target and leaves little margin for an unmodelled phase lag."""


class NoSpindleError(ValueError):
    """The analysis needs an AMB spindle and the problem has none."""


def report_speeds(problem: Problem, rotor_speed: float | None = None) -> list[tuple[str, float]]:
    """(label, rotor speed [rad/s]) to report: ``rotor_speed`` if given, else the fixed
    rotor speeds of the cases and, for a speed-consistent case, the ends of the spindle
    speed range; sorted, without repeats."""
    if rotor_speed is not None:
        return [(f"{rotor_speed / RPM:g}", rotor_speed)]
    unique: dict[float, str] = {}
    for case in problem.cases:
        if case.rotor_speed is not None:
            unique.setdefault(case.rotor_speed, case.rotor_speed_label)
        elif case.consistent:
            for end in (problem.spindle_speed[0], problem.spindle_speed[-1]):
                unique.setdefault(float(end), f"{end / RPM:g}")
    return [(unique[s], s) for s in sorted(unique)]


def frf_data(
    problem: Problem, rotor_speed: float | None = None, progress: Progress | None = None
) -> FrfResult:
    """The tool FRF on the problem's chatter-frequency grid, per controller and rotor speed
    (``rotor_speed`` [rad/s]: that one only; AMB spindles only); ``progress`` per
    controller (:mod:`lobes.progress`)."""
    w = problem.chatter_freq
    if problem.spindle is None:
        if rotor_speed is not None:
            raise NoSpindleError("only an amb_spindle structure has a rotor speed")
        from lobes.fit import frf_overlay  # measured beside fitted; each measured speed

        fixed = [(c.rotor_speed_label, c.structure) for c in problem.cases if c.structure]
        return FrfResult(problem.name, w, *frf_overlay(fixed, w))
    speeds = report_speeds(problem, rotor_speed)
    if rotor_speed is not None:
        for name, ctrl in problem.controllers:
            problem.spindle.check_stable(ctrl, np.array([rotor_speed]), name)
    blocks, cases = [], []
    for k, (name, ctrl) in enumerate(problem.controllers, start=1):
        family = ControlledSpindle(problem.spindle, ctrl)
        blocks.append(family.frf_over(w, np.array([s for _, s in speeds])))
        cases += [(name, label) for label, _ in speeds]
        report(progress, k, len(problem.controllers), "tool FRF: controllers")
    return FrfResult(problem.name, w, np.concatenate(blocks), tuple(cases))


def campbell_data(
    problem: Problem, rotor_speed: NDArray[np.float64] | None = None
) -> list[tuple[str, Campbell]]:
    """Closed-loop whirl modes per controller from 0 to the top spindle speed [rad/s], each
    carrying the cutter's teeth (the figure's tooth-passing line)."""
    spindle = _spindle(problem)
    speeds = np.linspace(0.0, problem.spindle_speed[-1], 61) if rotor_speed is None else rotor_speed
    teeth = problem.cutting.teeth
    return [
        (name, dataclasses.replace(spindle.campbell(ctrl, speeds), teeth=teeth))
        for name, ctrl in problem.controllers
    ]


def check_report(
    problem: Problem,
    limits: tuple[float, float, float] = ISO_14839_LIMITS,
    whirl: bool = True,
) -> list[ModeReport]:
    """Modes, poles and sensitivity peaks per controller and reported rotor speed (AMB only).
    ``whirl=False`` leaves the whirl sense out (``''`` per mode): what the loop warnings of a
    sweep need, at a fraction of the cost.

    The sensitivity is evaluated on 6001 log-spaced frequencies from 0.01 Hz to 10 kHz: a
    loop whose bandwidth lies below the open-loop unstable pole of the bearings has its
    peak at the lowest frequencies (its static sensitivity), which a grid from 1 Hz misses.
    """
    spindle = _spindle(problem)
    w = HZ * np.logspace(-2, 4, 6001)
    tb = spindle.rigid_bearings().station_map()
    stiff = np.linalg.eigvals(
        np.linalg.solve(spindle.rigid_rotor.mass_matrix(), spindle.bearings.ks * tb.T @ tb)
    )
    open_loop = np.sort(np.sqrt(np.abs(stiff.real)))
    out = []
    speeds = [speed for _, speed in report_speeds(problem)]
    for name, ctrl in problem.controllers:
        # One call over the speeds: the controller's frequency response is built once.
        all_peaks = np.asarray(spindle.sensitivity_peaks(ctrl, np.array(speeds), w))
        for speed, peaks in zip(speeds, all_peaks, strict=True):
            bending = np.zeros(0, dtype=bool)
            if whirl or spindle.flexible:  # a flexible rotor's modes need their class
                modes = spindle.closed_loop_modes(ctrl, speed)
                lam = modes.eigenvalue
                sense = modes.whirl if whirl else ("",) * lam.size
                structural = modes.structural if whirl else np.ones(lam.size, dtype=bool)
                bending = modes.bending
            else:
                lam = spindle.oscillatory_roots(ctrl, speed)
                sense = ("",) * lam.size
                structural = np.ones(lam.size, dtype=bool)
            poles = np.linalg.eigvals(spindle.state_space(ctrl, speed).a).astype(complex)
            out.append(
                ModeReport(
                    name,
                    speed,
                    np.abs(lam),
                    lam.imag,
                    -lam.real / np.abs(lam),
                    sense,
                    peaks,
                    tuple(iso_zone(float(p), limits) for p in peaks),
                    poles[np.argsort(np.abs(poles), kind="stable")],
                    open_loop,
                    structural,
                    bending,
                    0.5 * spindle.rotor.modal_damping_ratio,
                    spindle.rotor.max_frequency,
                )
            )
    return out


CHECK_POINTS = 1201
"""Log-spaced frequencies of check.png's curves, 0.01 Hz to 10 kHz (the band of
:func:`check_report`, at 200 points per decade)."""


@dataclass(frozen=True)
class CheckCurves:
    """Bearing-axis loop curves of every controller at the reported rotor speeds (AMB).

    name : str                                  the problem's name (titles)
    controllers : tuple of str (n_c,)
    rotor_speed : ndarray (n_s,) [rad/s]        the speeds of :func:`report_speeds`
    frequency : ndarray (n_w,) [rad/s]
    sensitivity : ndarray (n_c, n_s, n_w, 4) [-]  |S_o[j, j]| per bearing axis
                                                [xA, xB, yA, yB] (ISO 14839-3)
    closed_loop : ndarray (n_c, n_s, n_w, 4) complex [-]  T_o[j, j] = 1 − S_o[j, j], the
                                                closed-loop transfer from a reference (or
                                                sensor noise) at axis j to its sensed
                                                displacement
    zone_limits : (float, float, float)         the |S| bounds of zones A/B, B/C, C/D [-]
    """

    name: str
    controllers: tuple[str, ...]
    rotor_speed: NDArray[np.float64]
    frequency: NDArray[np.float64]
    sensitivity: NDArray[np.float64]
    closed_loop: NDArray[np.complex128]
    zone_limits: tuple[float, float, float] = ISO_14839_LIMITS

    def plot(self, *, axes: Any = None) -> Figure:
        """:func:`lobes.plot.check_figure` of these curves (``axes``: its panels' Axes)."""
        from lobes.plot.check import check_figure

        fig: Figure = check_figure(self, axes=axes)
        return fig


def check_curves(
    problem: Problem, limits: tuple[float, float, float] = ISO_14839_LIMITS
) -> CheckCurves:
    """The output sensitivity and closed-loop transfer per bearing axis, per controller, at
    the reported rotor speeds (:func:`report_speeds`), on :data:`CHECK_POINTS` frequencies
    (AMB only): what `lobes check --out` draws."""
    spindle = _spindle(problem)
    w = HZ * np.logspace(-2, 4, CHECK_POINTS)
    speeds = np.array([speed for _, speed in report_speeds(problem)])
    diag = np.stack(
        [
            np.diagonal(spindle.output_sensitivity(ctrl, w, speeds), axis1=-2, axis2=-1)
            for _, ctrl in problem.controllers
        ]
    )  # (n_c, n_s, n_w, 4)
    return CheckCurves(
        problem.name,
        tuple(name for name, _ in problem.controllers),
        speeds,
        w,
        np.abs(diag),
        1.0 - diag,
        limits,
    )


def loop_bandwidth(report: ModeReport) -> float:
    """A measure of the loop's bandwidth [rad/s]: the geometric mean magnitude of the
    slowest 8 closed-loop roots (the rigid rotor's 4 degrees of freedom; for a decoupled
    PD loop this is ``sqrt(kp)``)."""
    mag = np.abs(report.poles[:8])
    mag = mag[mag > 0]
    return float(np.exp(np.mean(np.log(mag)))) if mag.size else 0.0


def loop_warnings(
    reports: list[ModeReport],
    limits: tuple[float, float, float] = ISO_14839_LIMITS,
    min_damping: float = MIN_DAMPING,
) -> list[str]:
    """What a user of a stable loop should still know: modes damped below ``min_damping``
    (a flexible rotor's bending-class modes: below their ``bending_floor``, half their own
    structural damping, docs/theory.md §9) and sensitivity peaks in ISO 14839-3 zone D
    (``≥ limits[2]``), with, where the loop's bandwidth lies below the open-loop unstable
    pole ``p``, the estimate ``(p/ωc)²`` that shows such a peak is physical (the loop must
    first cancel the negative stiffness)."""
    out = []
    names = list(dict.fromkeys(rep.controller for rep in reports))
    for name in names:
        reps = [rep for rep in reports if rep.controller == name]
        low = list(
            dict.fromkeys(
                f"{rep.natural_frequency[k] / HZ:.1f} Hz (ζ {rep.damping_ratio[k]:.4f}) at "
                f"{rep.rotor_speed / RPM:g} rpm"
                for rep in reps
                for k in np.flatnonzero(~rep.bending_class() & (rep.damping_ratio < min_damping))
            )
        )
        if low:
            out.append(
                f"{name}: barely stable, damping ratio below {min_damping:g}: " + ", ".join(low)
            )
        low_bending = list(
            dict.fromkeys(
                f"{rep.natural_frequency[k] / HZ:.1f} Hz (ζ {rep.damping_ratio[k]:.4f}) at "
                f"{rep.rotor_speed / RPM:g} rpm"
                for rep in reps
                for k in np.flatnonzero(
                    rep.bending_class() & (rep.damping_ratio < rep.bending_floor)
                )
            )
        )
        if low_bending:
            floor = max(rep.bending_floor for rep in reps)
            out.append(
                f"{name}: bending modes barely stable, the loop takes more than half of their "
                f"own damping (ζ below {floor:g}): " + ", ".join(low_bending)
            )
        worst = max(reps, key=lambda rep: float(np.max(rep.sensitivity_peak)))
        peak = float(np.max(worst.sensitivity_peak))
        if peak < limits[2]:
            continue
        text = (
            f"{name}: peak sensitivity {peak:.4g} at {worst.rotor_speed / RPM:g} rpm is in "
            f"ISO 14839-3 zone D (≥ {limits[2]:g}): the loop has no robustness margin"
        )
        wc = loop_bandwidth(worst)
        p = worst.open_loop_poles
        if p.size and wc > 0 and p[0] > wc:
            lo, hi = float(p[0] / wc) ** 2, float(p[-1] / wc) ** 2
            text += (
                f"; this is physical: the loop's bandwidth (about {wc / HZ:.3g} Hz) lies below "
                f"the open-loop unstable poles of the negative bearing stiffness "
                f"({p[0] / HZ:.3g}–{p[-1] / HZ:.3g} Hz, sqrt(ks/m)), which forces a static "
                f"sensitivity of about (p/ωc)² = {lo:.3g}–{hi:.3g}"
            )
        out.append(text)
    return out


def _spindle(problem: Problem) -> AmbSpindle:
    if problem.spindle is None:
        raise NoSpindleError("needs an amb_spindle structure")
    return problem.spindle


def flexible_rotor_lines(
    rotor: FlexibleRotor, stations: dict[str, float], band: float, top_speed: float
) -> list[str]:
    """`lobes check`'s report of a flexible rotor: mass properties, the free-free bending
    modes at rest with their shapes at ``stations`` (name → shaft position [m]), and the
    modal convergence (:func:`lobes.amb.flexible.modal_convergence`) over 1%..100% of
    ``band`` [rad/s] at rest and at ``top_speed`` [rad/s]."""
    p = rotor.properties
    shaft = rotor.shaft
    lines = [
        f"flexible rotor: mass {p.mass:.4g} kg, centre of mass at {p.centre_of_mass:+.5f} m along "
        f"the shaft, transverse inertia {p.transverse_inertia:.4g} kg m² about it, polar "
        f"inertia {p.polar_inertia:.4g} kg m²",
        f"  {shaft.nodes.size - 1} Timoshenko elements; bending modes kept up to "
        f"{rotor.cutoff / HZ / 1e3:.3g} kHz, modal damping ratio {rotor.damping_ratio:g}, "
        "plus the static flexibility of the rest at the bearings and the tool",
    ]
    modes = rotor.bending_modes(list(stations.values()))
    names = list(stations)
    width = max(9, *(len(n) for n in names))
    lines.append(
        "  free-free bending modes at rest (each in both planes); shape x(z), 1 at its "
        "largest along the shaft:"
    )
    lines.append("  mode  frequency_hz  " + "  ".join(f"{n:>{width}}" for n in names))
    for k, f in enumerate(modes.frequency):
        shape = "  ".join(f"{v:>{width}.3f}" for v in modes.shape[k])
        lines.append(f"  {k + 1:4d}  {f / HZ:12.1f}  {shape}")
    w = np.linspace(0.01, 1.0, 200) * band
    positions = sorted(set(stations.values()))
    change = max(modal_convergence(rotor, w, positions, s) for s in (0.0, top_speed))
    lines.append(
        f"  doubling the bending modes kept changes the receptance between these stations by "
        f"at most {change:.2g} (relative, {w[0] / HZ:.3g}–{w[-1] / HZ:.4g} Hz, at 0 and "
        f"{top_speed / RPM:g} rpm)"
    )
    return lines


def modal_rotor_lines(rotor: ModalRotor, label: str) -> list[str]:
    """`lobes check`'s report of a rotor read from a modal rotor file ``label``: mass
    properties, what the file carries, and its bending modes with their shapes at its
    stations (mass-normalised, each scaled to 1 at its largest station value)."""
    p = rotor.properties
    gyro = (
        "with its gyroscopic matrix"
        if rotor.modal_gyroscopic is not None
        else "without a gyroscopic matrix: only the rigid block spins, bending pairs do not "
        "split with speed"
    )
    true = ~rotor.residual
    lines = [
        f"flexible rotor from {label}: mass {p.mass:.4g} kg, centre of mass at "
        f"{p.centre_of_mass:+.5f} m, transverse inertia {p.transverse_inertia:.4g} kg m² about "
        f"it, polar inertia {p.polar_inertia:.4g} kg m²",
        f"  {int(true.sum())} bending modes and {int((~true).sum())} residual pseudo-modes, "
        f"{gyro}; model band up to {rotor.band / HZ / 1e3:.4g} kHz",
    ]
    names = list(rotor.stations)
    width = max(9, *(len(n) for n in names))
    lines.append(
        "  free-free bending modes at rest (each in both planes); shape x at the stations:"
    )
    lines.append("  mode  frequency_hz  damping  " + "  ".join(f"{n:>{width}}" for n in names))
    for k in np.flatnonzero(true):
        shape = rotor.shape[k]
        peak = shape[int(np.argmax(np.abs(shape)))] or 1.0
        values = "  ".join(f"{v / peak:>{width}.3f}" for v in shape)
        lines.append(
            f"  {k + 1:4d}  {rotor.frequency[k] / HZ:12.1f}  {rotor.damping[k]:7.4f}  {values}"
        )
    return lines
