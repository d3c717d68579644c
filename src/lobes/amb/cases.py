"""An AMB spindle's sweep problem from objects: the controller × rotor-speed cases, each loop
checked at every rotor speed it is used at, and the chatter grid that resolves them.

The config layer (:func:`lobes.build_problem`) and `lobes design` (which verifies its design
on the sweep's own grids) both build their problems here, so a design's figures are those
that `lobes sweep` of its design.yaml gives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from lobes.amb.controllers import Controller
from lobes.amb.spindle import AmbSpindle
from lobes.amb.tool_point import ControlledSpindle
from lobes.chatter_grid import amb_band, chatter_grid
from lobes.cutting import Cutting
from lobes.problem import Case, Problem, SweepSettings

__all__ = ["AmbLayout", "amb_cases", "amb_problem"]


@dataclass(frozen=True)
class AmbLayout:
    """Which rotor speeds a sweep of an AMB spindle solves, and on which chatter grid.

    rotor_speeds : tuple of float | None   [rad/s]; None: the speed-consistent case, where
                                           the rotor turns at the spindle speed
    labels : tuple of str                  one per rotor speed: rpm as written, or 'spindle'
    consistent_nodes : int                 rotor speeds at which the consistent boundary is
                                           solved (spread over the spindle-speed range)
    chatter_freq : ndarray, shape (n_freq,) [rad/s], or None for the default band
                                           (:func:`lobes.chatter_grid.amb_band`)
    """

    rotor_speeds: tuple[float | None, ...]
    labels: tuple[str, ...]
    consistent_nodes: int
    chatter_freq: NDArray[np.float64] | None = None


def amb_cases(
    spindle: AmbSpindle,
    controllers: tuple[tuple[str, Controller], ...],
    layout: AmbLayout,
    spindle_speed: NDArray[np.float64],
) -> tuple[tuple[Case, ...], NDArray[np.float64] | None]:
    """The controller × rotor-speed cases, expanded once, and the consistent nodes [rad/s]
    (None without a consistent case). Raises :class:`lobes.UnstableLoopError` naming the
    first controller whose loop is unstable at a rotor speed it is used at."""
    nodes = None
    if any(w is None for w in layout.rotor_speeds):
        nodes = np.linspace(spindle_speed[0], spindle_speed[-1], layout.consistent_nodes)
    fixed = {w for w in layout.rotor_speeds if w is not None}
    used = np.array(sorted(fixed | set(nodes if nodes is not None else [])))
    cases = []
    for name, ctrl in controllers:
        spindle.check_stable(ctrl, used, name)
        family = ControlledSpindle(spindle, ctrl)
        for label, w in zip(layout.labels, layout.rotor_speeds, strict=True):
            if w is None:
                cases.append(Case(name, label, None, family=family))
            else:
                cases.append(Case(name, label, w, structure=family.at(w)))
    return tuple(cases), nodes


def amb_problem(
    spindle: AmbSpindle,
    controllers: tuple[tuple[str, Controller], ...],
    cutting: Cutting,
    spindle_speed: NDArray[np.float64],
    layout: AmbLayout,
    settings: SweepSettings,
    name: str = "",
    warnings: tuple[str, ...] = (),
) -> Problem:
    """The sweep problem of ``controllers`` on ``spindle``; ``spindle_speed`` [rad/s]."""
    cases, nodes = amb_cases(spindle, controllers, layout, spindle_speed)
    band = amb_band(spindle, cases, controllers, nodes)
    chatter = chatter_grid(layout.chatter_freq, band, False, cases, nodes)
    return Problem(
        cases=cases,
        cutting=cutting,
        spindle_speed=spindle_speed,
        chatter_freq=chatter,
        consistent_nodes=nodes,
        settings=settings,
        name=name,
        warnings=warnings,
        spindle=spindle,
        controllers=controllers,
    )
