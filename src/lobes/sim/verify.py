"""One cutting point checked in the time domain, beside the frequency-domain prediction."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from lobes.amb.tool_point import ControlledSpindle
from lobes.problem import Problem
from lobes.progress import Progress
from lobes.sim.milling import MIN_FORCED_PERIODS, MillingSimulation, simulate_milling
from lobes.stability.zoa import lobe_boundary, zoa_lobes
from lobes.stability.zoa_damped import process_damped_boundary
from lobes.structures import StateSpace, Structure
from lobes.units import MM

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["PLAUSIBLE_DEFLECTION", "VerifyResult", "verify_point"]

PLAUSIBLE_DEFLECTION = 1e-3
"""Largest displacement [m] a run is taken at face value for, where no air gap is known: a
tool deflection, or a rotor displacement at a magnetic bearing, beyond 1 mm is outside any
milling tool's elastic range and beyond the air gap of radial AMBs (typically 0.2–1 mm)."""

_AXES = ("xA", "xB", "yA", "yB")

ZOA_METHOD = "zero-order"
SDM_METHOD = "semi-discretization"
SSV_METHOD = "semi-discretization with speed variation"

DEFAULT_FEED_PER_TOOTH = 1e-4
"""Feed per tooth [m] of a run whose config gives none (``cutting.feed_per_tooth_mm``): the
linear boundary does not depend on it, only how far a vibration lifts teeth out of the cut."""


@dataclass(frozen=True)
class VerifyResult:
    """A time-domain milling simulation at one point of a problem.

    simulation : MillingSimulation
    spindle_speed : float               [rad/s]
    depth : float                       axial depth of cut [m]
    controller : str                    '' unless an AMB spindle
    rotor_speed : float | None          [rad/s]; the rotor turns with the cutter (AMB only)
    predicted_depth : float             boundary at this spindle speed [m] by
                                        ``predicted_by`` (inf: no zero-order lobe computed
                                        reaches it, or no SDM limit up to ``depth_max``)
    absolute_depth : float              ZOA absolute limit [m]: the smallest lobe depth over
                                        the chatter-frequency grid, stable at any speed
    lobes : int                         lobes computed (k = 0 .. lobes − 1)
    teeth : int                         teeth of the cutter
    warnings : tuple of str             the run is implausible for the structure (the rotor
                                        beyond a bearing's air gap, a deflection beyond
                                        :data:`PLAUSIBLE_DEFLECTION`)
    predicted_by : str                  the method behind ``predicted_depth``: 'zero-order'
                                        for straight teeth at uniform pitch (and with process
                                        damping); 'semi-discretization' with a helix,
                                        variable pitch or runout, whose time-varying force
                                        the zero-order average cannot see; for straight
                                        teeth under a speed variation 'semi-discretization
                                        with speed variation'
    depth_max : float                   the SDM's search range [m]
                                        (``sweep.depth_max_mm``)
    notes : tuple of str                what the prediction leaves out (a cut feature it does
                                        not model), and how the run was lengthened
    """

    simulation: MillingSimulation
    spindle_speed: float
    depth: float
    controller: str
    rotor_speed: float | None
    predicted_depth: float
    absolute_depth: float
    lobes: int
    teeth: int
    warnings: tuple[str, ...] = ()
    predicted_by: str = ZOA_METHOD
    notes: tuple[str, ...] = ()
    depth_max: float = float("inf")

    def plot(self, title: str = "", *, axes: Any = None) -> Figure:
        """:func:`lobes.plot.verify_figure` of this run (``axes``: its two Axes)."""
        from lobes.plot import verify_figure

        return verify_figure(self.simulation, self.teeth, self.spindle_speed, title, axes=axes)

    @property
    def depth_ratio(self) -> float:
        """Asked depth over the predicted boundary depth [-]."""
        return self.depth / self.predicted_depth


def _bearing_probe(problem: Problem, ss: StateSpace) -> NDArray[np.float64]:
    """Rotor displacements at the bearings ``[xA, xB, yA, yB]`` (rotor frame) from the
    closed-loop state, whose first four entries are the rotor coordinates ``q``
    (:meth:`lobes.amb.spindle.AmbSpindle.state_space`)."""
    assert problem.spindle is not None
    probe = np.zeros((4, ss.a.shape[0]))
    probe[:, :4] = problem.spindle.bearings.station_map()
    return probe


def _plausibility(problem: Problem, sim: MillingSimulation) -> tuple[str, ...]:
    out = []
    tool = float(np.max(np.linalg.norm(sim.displacement, axis=1)))
    if tool > PLAUSIBLE_DEFLECTION:
        out.append(
            f"the tool deflection reaches {tool / MM:.3g} mm, beyond the "
            f"{PLAUSIBLE_DEFLECTION / MM:g} mm taken as plausible: the linear structure has "
            "no such range, so the run says little about the real cut"
        )
    if problem.spindle is not None and sim.probe is not None:
        peak = np.max(np.abs(sim.probe), axis=0)
        k = int(np.argmax(peak))
        magnet = problem.spindle.bearings.magnet
        gap, what = (
            (magnet.air_gap, "the air gap")
            if magnet is not None
            else (PLAUSIBLE_DEFLECTION, "the plausibility limit (no air gap given)")
        )
        if peak[k] >= gap:
            out.append(
                f"the rotor moves {peak[k] / MM:.3g} mm at bearing axis {_AXES[k]}, beyond "
                f"{what} of {gap / MM:g} mm: the rotor would touch down"
            )
    return tuple(out)


def verify_point(
    problem: Problem,
    spindle_speed: float,
    depth: float,
    controller: str | None = None,
    revolutions: int = 60,
    progress: Progress | None = None,
) -> VerifyResult:
    """Simulate the cut at ``spindle_speed`` [rad/s] and ``depth`` [m].

    For an AMB spindle the rotor turns with the cutter, so the closed loop (controller
    ``controller``, default the first) is taken at rotor speed = spindle speed and checked
    for stability there. Raises KeyError for an unknown controller name,
    :class:`~lobes.errors.UnstableLoopError` for an unstable loop,
    :class:`~lobes.structures.NoStateSpaceError` for a measured structure.
    ``progress`` receives the simulation's steps (:mod:`lobes.progress`).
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
    ss = tool.state_space()
    probe = None if problem.spindle is None else _bearing_probe(problem, ss)
    cut, variation = problem.cutting, problem.speed_variation
    sim = simulate_milling(
        ss,
        cut,
        spindle_speed,
        depth,
        revolutions=revolutions,
        feed_per_tooth=cut.feed_per_tooth or DEFAULT_FEED_PER_TOOTH,
        probe=probe,
        progress=None
        if progress is None
        else lambda done, total: progress(done, total, "milling simulation: steps"),
        speed_variation=variation,
    )
    notes = []
    ran = (sim.time.size - 1) // (cut.teeth * sim.steps_per_tooth)
    if ran > revolutions:
        notes.append(
            f"the run was lengthened to {ran} revolutions: the verdict samples once per "
            f"modulation period of the speed variation and needs {MIN_FORCED_PERIODS} of them"
        )
    w = problem.chatter_freq
    lobes = zoa_lobes(tool.frf(w), w, problem.cutting, problem.settings.lobes)
    if problem.cutting.process_damping > 0.0:
        # The lobes above are without process damping: their absolute limit stays a lower
        # bound (the added damping only raises limits); the prediction at the speed has it.
        predicted = float(
            process_damped_boundary(
                tool.frf(w),
                w,
                problem.cutting,
                problem.settings.lobes,
                np.array([spindle_speed]),
                problem.settings.depth_max,
            ).depth_limit[0]
        )
    else:
        predicted = float(lobe_boundary(lobes, np.array([spindle_speed])).depth_limit[0])
    depths = lobes.depth_limit[np.isfinite(lobes.depth_limit)]
    absolute = float(depths.min()) if depths.size else float("inf")
    by = ZOA_METHOD
    runout = cut.runout is not None and any(r != 0.0 for r in cut.runout)
    # The several-delay SDM has no process damping; the zero-order solution takes it (and a
    # helix leaves its average unchanged).
    if not cut.straight and cut.process_damping == 0.0:
        predicted = _sdm_prediction(problem, ss, tool, spindle_speed, predicted, absolute)
        by = SDM_METHOD
    elif variation is not None and cut.straight:
        from lobes.stability.ssv import ssv_boundary

        guess = predicted if np.isfinite(predicted) else absolute
        predicted = float(
            ssv_boundary(
                ss, cut, variation, np.array([spindle_speed]), problem.settings.depth_max,
                problem.settings.sdm_steps, np.array([guess]),
            ).depth_limit[0]
        )  # fmt: skip
        by = SSV_METHOD
    unmodelled = [
        name
        for name, used in (
            ("the helix", cut.helix_angle > 0.0 and by == ZOA_METHOD),
            ("the variable pitch", not cut.uniform_pitch and by == ZOA_METHOD),
            ("the runout", runout and by == ZOA_METHOD),
            ("the speed variation", variation is not None and by != SSV_METHOD),
        )
        if used
    ]
    if unmodelled:
        left_out = " and ".join(unmodelled)
        if by == ZOA_METHOD:
            what = f"{by}'s for straight teeth at uniform pitch"
        else:
            what = f"{by}'s at constant speed"
        notes.append(
            f"the predicted boundary is {what}: it leaves out {left_out}, which the simulation has"
        )
    return VerifyResult(
        sim,
        spindle_speed,
        depth,
        name,
        rotor_speed,
        predicted,
        absolute,
        lobes.n_lobes,
        problem.cutting.teeth,
        _plausibility(problem, sim),
        by,
        tuple(notes),
        problem.settings.depth_max,
    )


def _sdm_prediction(
    problem: Problem,
    ss: StateSpace,
    tool: Structure,
    spindle_speed: float,
    zoa_depth: float,
    absolute: float,
) -> float:
    """The SDM limit [m] at ``spindle_speed`` [rad/s] of a cut with a helix, variable pitch or
    runout (inf: stable up to ``depth_max``), as `lobes sweep` with ``sweep.method: sdm``
    finds it: the same steps, depth range, first guess and dominant frequency."""
    from lobes.stability.methods import dominant_frequency
    from lobes.stability.sdm import Discretization, sdm_boundary

    w = problem.chatter_freq
    guess = zoa_depth if np.isfinite(zoa_depth) else absolute
    b = sdm_boundary(
        ss,
        problem.cutting,
        np.array([spindle_speed]),
        problem.settings.depth_max,
        Discretization(problem.settings.sdm_steps),
        zoa_depth=None if not np.isfinite(guess) else np.array([guess]),
        near=dominant_frequency(w, tool.frf(w)),
    )
    return float(b.depth_limit[0])
