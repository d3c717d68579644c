"""One cutting point checked in the time domain, beside the frequency-domain prediction."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lobes.amb.tool_point import ControlledSpindle
from lobes.problem import Problem
from lobes.sim.milling import MillingSimulation, simulate_milling
from lobes.stability.zoa import lobe_boundary, zoa_lobes
from lobes.structures import Structure

__all__ = ["VerifyResult", "verify_point"]


@dataclass(frozen=True)
class VerifyResult:
    """A time-domain milling simulation at one point of a problem.

    simulation : MillingSimulation
    spindle_speed : float               [rad/s]
    depth : float                       axial depth of cut [m]
    controller : str                    '' unless an AMB spindle
    rotor_speed : float | None          [rad/s]; the rotor turns with the cutter (AMB only)
    predicted_depth : float             ZOA boundary at this spindle speed [m] (inf: none)
    """

    simulation: MillingSimulation
    spindle_speed: float
    depth: float
    controller: str
    rotor_speed: float | None
    predicted_depth: float

    @property
    def depth_ratio(self) -> float:
        """Asked depth over the predicted boundary depth [-]."""
        return self.depth / self.predicted_depth


def verify_point(
    problem: Problem,
    spindle_speed: float,
    depth: float,
    controller: str | None = None,
    revolutions: int = 60,
) -> VerifyResult:
    """Simulate the cut at ``spindle_speed`` [rad/s] and ``depth`` [m].

    For an AMB spindle the rotor turns with the cutter, so the closed loop (controller
    ``controller``, default the first) is taken at rotor speed = spindle speed and checked
    for stability there. Raises KeyError for an unknown controller name,
    :class:`~lobes.errors.UnstableLoopError` for an unstable loop,
    :class:`~lobes.structures.NoStateSpaceError` for a measured structure.
    """
    name = ""
    rotor_speed: float | None = None
    if problem.spindle is not None:
        name, ctrl = problem.controller(controller)
        problem.spindle.check_stable(ctrl, np.array([spindle_speed]), name)
        rotor_speed = spindle_speed
        tool: Structure = ControlledSpindle(problem.spindle, ctrl).at(spindle_speed)
    else:
        if controller is not None:
            raise KeyError("only an amb_spindle structure has controllers")
        tool = problem.cases[0].at(0.0)
    sim = simulate_milling(
        tool.state_space(), problem.cutting, spindle_speed, depth, revolutions=revolutions
    )
    w = problem.chatter_freq
    lobes = zoa_lobes(tool.frf(w), w, problem.cutting, problem.settings.lobes)
    predicted = float(lobe_boundary(lobes, np.array([spindle_speed])).depth_limit[0])
    return VerifyResult(sim, spindle_speed, depth, name, rotor_speed, predicted)
