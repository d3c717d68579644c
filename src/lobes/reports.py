"""Analyses besides the sweep: tool FRFs, Campbell diagrams and AMB loop reports."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from lobes.amb.modes import ISO_14839_LIMITS, Campbell, iso_zone
from lobes.amb.spindle import AmbSpindle
from lobes.amb.tool_point import ControlledSpindle
from lobes.problem import Problem
from lobes.stability.results import FrfResult, ModeReport
from lobes.units import RPM

__all__ = ["NoSpindleError", "campbell_data", "check_report", "frf_data", "report_speeds"]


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


def frf_data(problem: Problem, rotor_speed: float | None = None) -> FrfResult:
    """The tool FRF on the problem's chatter-frequency grid, per controller and rotor speed
    (``rotor_speed`` [rad/s]: that one only; AMB spindles only)."""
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
    for name, ctrl in problem.controllers:
        family = ControlledSpindle(problem.spindle, ctrl)
        blocks.append(family.frf_over(w, np.array([s for _, s in speeds])))
        cases += [(name, label) for label, _ in speeds]
    return FrfResult(problem.name, w, np.concatenate(blocks), tuple(cases))


def campbell_data(
    problem: Problem, rotor_speed: NDArray[np.float64] | None = None
) -> list[tuple[str, Campbell]]:
    """Closed-loop whirl modes per controller from 0 to the top spindle speed [rad/s]."""
    spindle = _spindle(problem)
    speeds = np.linspace(0.0, problem.spindle_speed[-1], 61) if rotor_speed is None else rotor_speed
    return [(name, spindle.campbell(ctrl, speeds)) for name, ctrl in problem.controllers]


def check_report(
    problem: Problem, limits: tuple[float, float, float] = ISO_14839_LIMITS
) -> list[ModeReport]:
    """Modes and sensitivity peaks per controller and reported rotor speed (AMB only).

    The sensitivity is evaluated on 4000 log-spaced frequencies from 1 Hz to 10 kHz.
    """
    spindle = _spindle(problem)
    w = 2 * np.pi * np.logspace(0, 4, 4000)
    out = []
    for name, ctrl in problem.controllers:
        for _, speed in report_speeds(problem):
            modes = spindle.closed_loop_modes(ctrl, speed)
            peaks = np.asarray(spindle.sensitivity_peaks(ctrl, speed, w))
            out.append(
                ModeReport(
                    name,
                    speed,
                    modes.natural_frequency,
                    modes.damped_frequency,
                    modes.damping_ratio,
                    modes.whirl,
                    peaks,
                    tuple(iso_zone(float(p), limits) for p in peaks),
                )
            )
    return out


def _spindle(problem: Problem) -> AmbSpindle:
    if problem.spindle is None:
        raise NoSpindleError("needs an amb_spindle structure")
    return problem.spindle
