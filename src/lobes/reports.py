"""Analyses besides the sweep: tool FRFs, Campbell diagrams and AMB loop reports."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from lobes.amb.spindle import AmbSpindle, Campbell, iso_zone
from lobes.config.build import RPM, Model
from lobes.errors import InputError
from lobes.stability.results import FrfResult, ModeReport

__all__ = ["campbell_data", "check_report", "frf_data"]


def _fixed_speeds(model: Model, rotor_speed_rpm: float | None) -> list[tuple[str, float]]:
    """Rotor speeds to report: the one asked for, else the config's fixed speeds and, for
    'spindle', the ends of the spindle-speed range."""
    if rotor_speed_rpm is not None:
        return [(f"{rotor_speed_rpm:g}", rotor_speed_rpm * RPM)]
    out: list[tuple[str, float]] = []
    for label, speed in model.rotor_speeds:
        if speed is not None:
            out.append((label, speed))
        else:
            for end in (model.spindle_speed[0], model.spindle_speed[-1]):
                out.append((f"{end / RPM:g}", float(end)))
    unique: dict[float, str] = {}
    for label, speed in out:
        unique.setdefault(speed, label)
    return [(unique[speed], speed) for speed in sorted(unique)]


def frf_data(model: Model, rotor_speed_rpm: float | None = None) -> FrfResult:
    """The tool FRF on the model's chatter-frequency grid, per controller and rotor speed."""
    w = model.chatter_freq
    if not isinstance(model.structure, AmbSpindle):
        if rotor_speed_rpm is not None:
            raise InputError("--rotor-speed-rpm", "only an amb_spindle structure has a rotor speed")
        return FrfResult(model.config.name, w, model.structure.frf(w), (("", ""),))
    speeds = _fixed_speeds(model, rotor_speed_rpm)
    if rotor_speed_rpm is not None:
        for name, ctrl in model.controllers:
            model.structure.check_stable(ctrl, np.array([speeds[0][1]]), name)
    blocks, cases = [], []
    for name, ctrl in model.controllers:
        blocks.append(model.structure.tool_frf(ctrl, w, np.array([s for _, s in speeds])))
        cases += [(name, label) for label, _ in speeds]
    return FrfResult(model.config.name, w, np.concatenate(blocks), tuple(cases))


def campbell_data(
    model: Model, rotor_speed: NDArray[np.float64] | None = None
) -> list[tuple[str, Campbell]]:
    """Closed-loop whirl modes per controller from 0 to the top spindle speed [rad/s]."""
    spindle = _amb(model, "campbell")
    speeds = np.linspace(0.0, model.spindle_speed[-1], 61) if rotor_speed is None else rotor_speed
    return [(name, spindle.campbell(ctrl, speeds)) for name, ctrl in model.controllers]


def check_report(
    model: Model, limits: tuple[float, float, float] = (3.0, 4.0, 5.0)
) -> list[ModeReport]:
    """Modes and sensitivity peaks per controller and reported rotor speed (AMB only).

    The sensitivity is evaluated on 4000 log-spaced frequencies from 1 Hz to 10 kHz.
    """
    spindle = _amb(model, "check")
    w = 2 * np.pi * np.logspace(0, 4, 4000)
    out = []
    for name, ctrl in model.controllers:
        for _, speed in _fixed_speeds(model, None):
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


def _amb(model: Model, command: str) -> AmbSpindle:
    if not isinstance(model.structure, AmbSpindle):
        raise InputError("structure", f"`lobes {command}` needs an amb_spindle structure")
    return model.structure
