"""A design run: search, verify the design on the sweep's own grids, and assemble
design.yaml's content (docs/theory.md §3–5)."""

from __future__ import annotations

import copy
import dataclasses
import time
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from lobes._threads import end_process_pool, process_pool, usable_cores
from lobes.amb.cases import amb_problem
from lobes.amb.controllers import Controller
from lobes.amb.spindle import AmbSpindle
from lobes.chatter_grid import design_search_band
from lobes.design import station_kernel as sk
from lobes.design.candidates import (
    Family,
    FilterSearch,
    controller_config,
    controller_of,
    parameter_names,
)
from lobes.design.evaluate import DesignProblem
from lobes.design.optimize import PopulationEvaluator, Progress, SearchSettings, search
from lobes.design.results import ControllerFigures, DesignResult, SearchHistory
from lobes.design.rigid_band import rigid_plant_band, rigid_rotor_warning
from lobes.design.spec import DesignSpec
from lobes.errors import InputError, UnstableLoopError
from lobes.problem import Case, Problem
from lobes.stability.methods import ZeroOrder
from lobes.stability.results import CaseResult
from lobes.units import HZ, RPM

__all__ = ["DESIGNED", "SETTINGS", "design_problem", "run_design"]

DESIGNED = "designed"

# Grids of the search. The constraint grid is checked again, finer, on the design.
ROTOR_SPEEDS = 13  # 0 .. top speed: constraint grid and speed-consistent nodes
# The damping constraints of the general kernel (a flexible rotor, filters): its stacked
# eigenproblems (~66 complex states) are ~95 % of a candidate's cost; the bending roots
# move smoothly with speed and the fine check runs on FINE_ROTOR_SPEEDS.
GENERAL_ROOT_SPEEDS = 7
FINE_ROTOR_SPEEDS = 49
CHATTER_POINTS = 1200  # log-spaced: 0.4 % steps over a 20 Hz – 5 kHz band
SENSITIVITY_POINTS = 600  # 1.1 % steps: a ζ = 0.05 peak is sampled to ~0.5 %
FINE_SENSITIVITY_POINTS = 2000
SENSITIVITY_BAND_HZ = (5.0, 10_000.0)
MAX_SPINDLE_POINTS = 300
FINE_PADE_ORDER = 6  # that of AmbSpindle.check_stable and closed_loop_ports by default
# Designs tried, best first, until one passes the fine check.
_TRIES = 30
# Relative objective difference below which two designs are equally deep (rounding).
_TIE = 1e-9
SETTINGS = SearchSettings()
"""The search settings `lobes design` uses (population, generations, polish)."""


def design_problem(spec: DesignSpec, rotor_speeds: int = ROTOR_SPEEDS) -> DesignProblem:
    """The search's problem: the spec's hardware and constraints on the search grids
    (``rotor_speeds`` from 0 to the top speed)."""
    speed = spec.spindle_speed
    grid = np.linspace(speed[0], speed[-1], min(speed.size, MAX_SPINDLE_POINTS))
    if spec.window is not None and not np.any((grid >= spec.window[0]) & (grid <= spec.window[1])):
        lo, hi = (w / RPM for w in spec.window)
        raise InputError(
            "design.objective.window_rpm",
            f"{lo:g}–{hi:g} rpm holds none of the design's {grid.size} spindle speeds "
            f"({np.diff(grid[:2]).item() / RPM:.4g} rpm apart): widen it",
        )
    lo_w, hi_w = design_search_band(spec.spindle, spec.layout.chatter_freq)
    return DesignProblem(
        spindle=spec.spindle,
        cutting=spec.cutting,
        family=spec.family,
        chatter_freq=np.geomspace(lo_w, hi_w, CHATTER_POINTS),
        sensitivity_freq=np.geomspace(*SENSITIVITY_BAND_HZ, SENSITIVITY_POINTS) * HZ,
        spindle_speed=grid,
        rotor_speeds=np.linspace(0.0, spec.top_speed, rotor_speeds),
        lobes=spec.sweep.lobes,
        window=spec.window,
        min_damping_ratio=spec.constraints.min_damping_ratio,
        max_sensitivity=spec.constraints.max_sensitivity,
        min_bending_damping_ratio=spec.constraints.min_bending_damping_ratio,
        filters=spec.filters,
        root_speeds=np.linspace(0.0, spec.top_speed, GENERAL_ROOT_SPEEDS)
        if spec.spindle.flexible or spec.filters is not None
        else None,
    )


_Fine = tuple[bool, float, float, NDArray[np.float64]]
"""Stable?, least damping ratio of the main and of the bending class, per-frequency peak
|S_jj| (n_ws, 4) over rotor speeds."""

_T = TypeVar("_T")


def _on_cores(fn: Callable[..., _T], calls: list[tuple[Any, ...]], workers: int) -> list[_T]:
    """``fn(*args)`` for each of ``calls``: the first in this process while the others run
    on the process pool (:func:`lobes._threads.process_pool`, the search's workers, which
    keep their structure solves), all here with one worker or one call. Each result is
    what this process would compute; an error or Ctrl-C ends the workers."""
    if workers < 2 or len(calls) < 2:
        return [fn(*args) for args in calls]
    pool = process_pool(min(workers, len(calls)) - 1)
    try:
        futures = [pool.submit(fn, *args) for args in calls[1:]]
        first = fn(*calls[0])
        return [first, *(f.result() for f in futures)]
    except BaseException:
        end_process_pool()
        raise


def _fine_general(
    spindle: AmbSpindle, ctrl: Controller, speeds: NDArray[np.float64], w: NDArray[np.float64]
) -> _Fine:
    """:func:`_fine_figures` of the general kernel at rotor ``speeds`` and frequencies
    ``w`` [rad/s]: the sensitivity only where stable."""
    a0, a1, *_ = spindle.closed_loop_ports(ctrl)
    classes = sk.class_damping(spindle, a0[None], a1, speeds, FINE_PADE_ORDER)
    if not classes.stable[0]:
        return False, float("nan"), float("nan"), np.full((w.size, 4), np.inf)
    rec = sk.station_receptances(spindle, w, speeds)
    sens = sk.sensitivity_curves(spindle, [spindle.law(ctrl)], rec)[0]
    return True, float(classes.main[0]), float(classes.bending[0]), sens


def _fine_figures(
    spindle: AmbSpindle,
    ctrl: Controller,
    top_speed: float,
    general: bool = False,
    workers: int = 1,
) -> _Fine:
    """Stable?, least damping ratio of the main and of the bending class (inf: none) and
    per-frequency peak |S_jj| (n_ws, 4) over rotor speeds, on the fine grids.

    Rigid rotor, plain law: the one-at-a-time AmbSpindle route (``check_stable``,
    ``campbell``, ``output_sensitivity``). ``general`` (a flexible rotor, filters): the
    classes and the sensitivity by :mod:`lobes.design.station_kernel` on the fine grids
    (equal to ``closed_loop_modes`` and ``output_sensitivity`` to round-off, the tests;
    ~6× faster here, and its structure solves are shared by every controller checked),
    the rotor speeds split in contiguous parts over ``workers`` cores: every speed's
    figures are independent, and the least and peak over the parts are those over all."""
    speeds = np.linspace(0.0, top_speed, FINE_ROTOR_SPEEDS)
    w = np.geomspace(*SENSITIVITY_BAND_HZ, FINE_SENSITIVITY_POINTS) * HZ
    nan = float(np.nan)
    unstable = (False, nan, nan, np.full((FINE_SENSITIVITY_POINTS, 4), np.inf))
    if general:
        calls = [(spindle, ctrl, part, w) for part in np.array_split(speeds, max(workers, 1))]
        parts = _on_cores(_fine_general, calls, workers)
        if not all(stable for stable, *_ in parts):
            return unstable
        main = min(p[1] for p in parts)
        bending = min(p[2] for p in parts)
        return True, main, bending, np.maximum.reduce([p[3] for p in parts])
    try:
        spindle.check_stable(ctrl, speeds, "candidate")
    except UnstableLoopError:
        return unstable
    zeta = float(np.nanmin(spindle.campbell(ctrl, speeds).damping_ratio))
    s = spindle.output_sensitivity(ctrl, w, speeds)
    return True, zeta, float("inf"), np.abs(np.diagonal(s, axis1=-2, axis2=-1)).max(axis=0)


def _infeasible(problem: DesignProblem, h: SearchHistory) -> InputError:
    """Name the constraint that no candidate met and the best value reached."""
    zr, sr = problem.min_damping_ratio, problem.max_sensitivity
    zb = problem.min_bending_damping_ratio
    bend = f", min_bending_damping_ratio {zb:g}" if problem.general else ""
    if h.feasible.any():
        return InputError(
            "design.constraints",
            f"the {_TRIES} best designs of the search miss min_damping_ratio {zr:g}{bend} or "
            f"max_sensitivity {sr:g} on the fine check grids ({FINE_ROTOR_SPEEDS} rotor speeds, "
            f"{FINE_SENSITIVITY_POINTS} frequencies): widen the bounds or relax the limits",
        )
    damped = h.min_damping_ratio >= zr
    if not damped.any():
        return InputError(
            "design.constraints.min_damping_ratio",
            f"no design inside the bounds reaches {zr:g}: the best least damping ratio "
            f"reached was {np.max(h.min_damping_ratio):.4g}",
        )
    if problem.general:
        damped &= h.min_bending_damping_ratio >= zb
        if not damped.any():
            best = np.max(h.min_bending_damping_ratio[h.min_damping_ratio >= zr])
            return InputError(
                "design.constraints.min_bending_damping_ratio",
                f"no design inside the bounds with the main class damped at {zr:g} keeps the "
                f"bending class at {zb:g}: the best reached was {best:.4g}",
            )
    return InputError(
        "design.constraints.max_sensitivity",
        f"no design inside the bounds with enough damping stays below {sr:g}: the lowest "
        f"peak sensitivity reached was {np.min(h.max_sensitivity[damped]):.4g}",
    )


def _ranked(h: SearchHistory, tolerance: float) -> NDArray[np.int_]:
    """Feasible candidates, deepest first. Those within ``tolerance`` (relative [-]) of the
    deepest count as equals and come first by lowest peak sensitivity: by default
    (``design.depth_tolerance: 0``) only designs equal to rounding, so the depth alone
    decides; a user may trade a little depth for sensitivity margin."""
    feas = np.flatnonzero(h.feasible)
    if not feas.size:
        return feas
    obj = h.objective[feas]
    tied = obj >= (1 - max(tolerance, _TIE)) * obj.max()
    order = np.lexsort((h.max_sensitivity[feas], -np.where(tied, obj.max(), obj)))
    return feas[order]


def _rounded(x: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.array([float(f"{v:.6g}") for v in x])


def _searched(
    problem: DesignProblem,
    bounds: NDArray[np.float64],
    family: Family,
    filters: FilterSearch | None,
    seed: int,
    scheduler: str | None,
    settings: SearchSettings | None,
    workers: int | None,
    progress: Progress | None,
) -> tuple[SearchHistory, int]:
    """The search, on local processes or a Dask cluster (:class:`PopulationEvaluator`),
    and the local processes for the checks after it: the search's, or one per core with a
    cluster."""
    kw: dict[str, Any] = {"scheduler": scheduler}
    if workers is not None:
        kw["workers"] = workers
    with PopulationEvaluator(**kw) as evaluator:
        history = search(
            problem,
            bounds,
            parameter_names(family, filters),
            seed,
            evaluator,
            settings or SETTINGS,
            progress,
        )
        return history, evaluator.workers if scheduler is None else usable_cores()


def _chosen(
    problem: DesignProblem,
    history: SearchHistory,
    family: Family,
    spindle: AmbSpindle,
    tolerance: float,
    workers: int = 1,
) -> tuple[NDArray[np.float64], float, float, NDArray[np.float64]]:
    """The best rounded design that passes the fine check (on ``workers`` cores): its
    parameters, least damping ratio of the main and the bending class and per-frequency
    peak |S_jj| (n_ws, 4)."""
    top = float(problem.rotor_speeds[-1])
    for i in _ranked(history, tolerance)[:_TRIES]:
        x = _rounded(history.parameters[i])
        ctrl = controller_of(family, x, spindle.rigid_rotor, problem.filters)
        stable, zeta, z_bend, sens = _fine_figures(spindle, ctrl, top, problem.general, workers)
        if (
            stable
            and zeta >= problem.min_damping_ratio
            and z_bend >= problem.min_bending_damping_ratio
            and sens.max() <= problem.max_sensitivity
        ):
            return x, zeta, z_bend, sens
    raise _infeasible(problem, history)


def _zoa_case(model: Problem, case: Case, lobes: int) -> CaseResult:
    """ZOA's result of one of ``model``'s cases, on the model's grids."""
    (out,) = ZeroOrder(lobes).solve(dataclasses.replace(model, cases=(case,)))
    return out


_Row = tuple[str, bool, float, float, float]
"""(name, stable, least damping ratio of the main class, peak sensitivity, least damping
ratio of the bending class)"""


def _starting(
    spec: DesignSpec, warnings: list[str], workers: int = 1
) -> tuple[list[_Row], list[int]]:
    """The spec's own controllers on the same hardware: (name, stable, least damping
    ratio, peak sensitivity, least bending damping ratio) each, and the indices of the
    stable ones, which stay in design.yaml; a warning is appended for each unstable one."""
    figures: list[_Row] = []
    keep = []
    general = spec.spindle.flexible
    for i, (name, ctrl) in enumerate(spec.controllers):
        stable, z, zb, s = _fine_figures(spec.spindle, ctrl, spec.top_speed, general, workers)
        figures.append((name, stable, z, float(s.max()), zb))
        if stable:
            keep.append(i)
        else:
            warnings.append(
                f"controllers[{i}] ({name}) is unstable on this hardware: left out of design.yaml"
            )
    return figures, keep


def _verified(
    spec: DesignSpec,
    controllers: tuple[tuple[str, Controller], ...],
    rows: list[_Row],
    workers: int = 1,
) -> list[ControllerFigures]:
    """The verification on the sweep's own grids (the problem `lobes sweep` builds of
    design.yaml), ZOA. Each row (name, stable, least damping ratio, peak sensitivity) gets
    its speed-consistent boundary and its limit inside the spec's window. The controllers'
    speed-consistent cases are independent: they run on ``workers`` cores, each as
    `lobes sweep` solves it."""
    model = amb_problem(
        spec.spindle, controllers, spec.cutting, spec.spindle_speed, spec.layout, spec.sweep
    )
    consistent = [c for c in model.cases if c.family is not None]
    solved = _on_cores(_zoa_case, [(model, c, spec.sweep.lobes) for c in consistent], workers)
    cases = {c.controller: c for c in solved}
    grid = model.spindle_speed
    use = np.ones(grid.size, dtype=bool)
    if spec.window is not None:
        use = (grid >= spec.window[0]) & (grid <= spec.window[1])

    def figures(name: str, stable: bool, z: float, s: float, zb: float) -> ControllerFigures:
        if not stable:
            nan = float("nan")
            return ControllerFigures(name, False, z, float("inf"), nan, nan, None, zb)
        b = cases[name].boundary
        depth = np.where(use, b.depth_limit, np.inf)
        k = int(np.argmin(depth))
        return ControllerFigures(name, True, z, s, float(depth[k]), float(grid[k]), b, zb)

    return [figures(*row) for row in rows]


def run_design(
    spec: DesignSpec,
    seed: int = 0,
    scheduler: str | None = None,
    settings: SearchSettings | None = None,
    workers: int | None = None,
    progress: Progress | None = None,
) -> DesignResult:
    """Search, verify and assemble.

    Parameters
    ----------
    spec : DesignSpec
        What to design (:func:`lobes.config.design_build.build_design` makes one).
    seed : int
        Seed of the search.
    scheduler : str, optional
        A Dask scheduler address; default: local processes.
    settings : SearchSettings, optional
        Population, generations and polish; default :data:`SETTINGS`.
    workers : int, optional
        Local processes of the search and of the checks after it (the fine check's rotor
        speeds and the verification's controllers are split over them); default one per
        usable core (1: this process only).
    progress : callable, optional
        ``progress(generation, generations, best [m], eta [s])``.

    Returns
    -------
    DesignResult
        design.yaml's content is ``spec.config`` plus the designed controller, without the
        starting controllers that are unstable on this hardware (`lobes sweep` would
        reject them).
    """
    t0 = time.perf_counter()
    warnings = list(spec.warnings)
    problem = design_problem(spec)
    history, cores = _searched(
        problem,
        spec.bounds,
        spec.family,
        spec.filters,
        seed,
        scheduler,
        settings,
        workers,
        progress,
    )
    t_search = time.perf_counter() - t0

    family = spec.family
    x, zeta, z_bend, sens = _chosen(
        problem, history, family, spec.spindle, spec.depth_tolerance, cores
    )
    starting, keep = _starting(spec, warnings, cores)
    out = copy.deepcopy(spec.config)
    out["controllers"] = [spec.config["controllers"][i] for i in keep] + [
        {"name": DESIGNED, **controller_config(family, x, spec.filters)}
    ]
    kept = tuple(spec.controllers[i] for i in keep)
    designed_ctrl = controller_of(family, x, spec.spindle.rigid_rotor, spec.filters)
    designed, *others = _verified(
        spec,
        (*kept, (DESIGNED, designed_ctrl)),
        [(DESIGNED, True, zeta, float(sens.max()), z_bend), *starting],
        cores,
    )
    rigid_band = None
    if not spec.spindle.flexible:
        rigid_band = rigid_plant_band(spec.spindle, designed_ctrl, spec.top_speed)
        warnings.append(rigid_rotor_warning(rigid_band))
    return DesignResult(
        family=family,
        best=x,
        designed=designed,
        starting=tuple(others),
        history=history,
        config=out,
        rigid_plant_band=rigid_band,
        sensitivity_freq=np.geomspace(*SENSITIVITY_BAND_HZ, FINE_SENSITIVITY_POINTS) * HZ,
        sensitivity_designed=sens,
        constraints=spec.constraints,
        bounds=np.array(spec.bounds, dtype=float),
        name=spec.name,
        warnings=tuple(warnings),
        seed=seed,
        timings={"search": t_search, "total": time.perf_counter() - t0},
    )
