"""A config's design run: check the input, search, verify the design on the sweep's own
grids, and assemble design.yaml's content (docs/theory.md §3–5)."""

from __future__ import annotations

import copy
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from lobes.amb.controllers import Controller
from lobes.amb.spindle import AmbSpindle
from lobes.config.build import build_controller, build_problem, build_spindle
from lobes.config.schema import Config, parse_config
from lobes.cutting import Cutting
from lobes.design.candidates import (
    DEFAULT_BOUNDS,
    PARAMETERS,
    Family,
    controller_config,
    controller_of,
)
from lobes.design.evaluate import DesignProblem
from lobes.design.optimize import PopulationEvaluator, Progress, SearchSettings, search
from lobes.design.results import ControllerFigures, DesignResult, SearchHistory
from lobes.errors import InputError, UnstableLoopError
from lobes.stability.methods import ZeroOrder
from lobes.units import HZ, RPM

__all__ = ["DESIGNED", "design_controller", "design_problem", "run_design"]

DESIGNED = "designed"

# Grids of the search. The constraint grid is checked again, finer, on the design.
ROTOR_SPEEDS = 13  # 0 .. top speed: constraint grid and speed-consistent nodes
FINE_ROTOR_SPEEDS = 49
CHATTER_POINTS = 1200  # log-spaced: 0.4 % steps over a 20 Hz – 5 kHz band
SENSITIVITY_POINTS = 600  # 1.1 % steps: a ζ = 0.05 peak is sampled to ~0.5 %
FINE_SENSITIVITY_POINTS = 2000
SENSITIVITY_BAND_HZ = (5.0, 10_000.0)
MAX_SPINDLE_POINTS = 300
# Designs tried, best first, until one passes the fine check.
_TRIES = 30
# Relative objective difference below which two designs are equally deep (rounding).
_TIE = 1e-9
SETTINGS = SearchSettings()
"""The search settings `lobes design` uses (population, generations, polish)."""


def _cutting(cfg: Config) -> Cutting:
    c = cfg.cutting
    return Cutting(c.teeth, c.kt_n_per_mm2 * 1e6, c.kr, c.radial_immersion, c.milling)


def _check(cfg: Config) -> tuple[Family, list[str]]:
    """Reject what `lobes design` cannot do; return the family and the warnings."""
    d = cfg.design
    if d is None:
        raise InputError("design", "`lobes design` needs a design section")
    amb = cfg.structure.amb_spindle
    if amb is None:
        raise InputError("design", "needs a structure.amb_spindle: only an AMB has a controller")
    if "spindle" not in cfg.sweep.rotor_speeds_rpm:
        raise InputError(
            "sweep.rotor_speeds_rpm",
            "`lobes design` maximizes the speed-consistent limit: include 'spindle'",
        )
    family: Family = d.controller
    for key, value in d.bounds.model_dump().items():
        if value is not None and key not in PARAMETERS[family]:
            raise InputError(f"design.bounds.{key}", f"is no parameter of controller {family}")
    if any(c.name == DESIGNED for c in cfg.controllers or []):
        raise InputError("controllers", f"the name {DESIGNED!r} is kept for the design")
    warnings = []
    ideal = [
        name
        for name, v in (
            ("amplifier_bandwidth_hz", amb.amplifier_bandwidth_hz),
            ("sensor_bandwidth_hz", amb.sensor_bandwidth_hz),
            ("loop_delay_s", amb.loop_delay_s or None),
        )
        if v is None
    ]
    if ideal:
        warnings.append(
            f"structure.amb_spindle: designing with ideal {', '.join(ideal)}: no real loop "
            "realizes such gains; give the hardware's figures"
        )
    return family, warnings


def design_problem(
    cfg: Config, spindle: AmbSpindle, cutting: Cutting, rotor_speeds: int = ROTOR_SPEEDS
) -> tuple[DesignProblem, NDArray[np.float64]]:
    """The search's problem and bounds (n_p, 2) of a checked config."""
    d = cfg.design
    assert d is not None
    family: Family = d.controller
    given = d.bounds.model_dump()
    bounds = np.array(
        [
            given[p] if given[p] is not None else DEFAULT_BOUNDS[family][p]
            for p in PARAMETERS[family]
        ],
        dtype=float,
    )
    sw = cfg.sweep
    if sw.chatter_freq_hz is not None:
        lo_hz, hi_hz = sw.chatter_freq_hz.min, sw.chatter_freq_hz.max
    else:
        tool = spindle.tool_modes
        top = 0.0 if tool is None else float(tool.natural_freqs().max()) / HZ
        lo_hz, hi_hz = 20.0, 2.0 * max(top, 1000.0)
    r = sw.spindle_speed_rpm
    grid = np.linspace(r.min, r.max, min(r.points, MAX_SPINDLE_POINTS)) * RPM
    fixed = [float(s) for s in sw.rotor_speeds_rpm if s != "spindle"]
    top_speed = max([r.max, *fixed]) * RPM
    window = None
    if not isinstance(d.objective, str):
        window = (d.objective.window_rpm[0] * RPM, d.objective.window_rpm[1] * RPM)
        if window[0] > grid[-1] or window[1] < grid[0]:
            raise InputError(
                "design.objective.window_rpm",
                f"lies outside the sweep's spindle speeds {r.min:g}–{r.max:g} rpm",
            )
    problem = DesignProblem(
        spindle=spindle,
        cutting=cutting,
        family=family,
        chatter_freq=np.geomspace(lo_hz, hi_hz, CHATTER_POINTS) * HZ,
        sensitivity_freq=np.geomspace(*SENSITIVITY_BAND_HZ, SENSITIVITY_POINTS) * HZ,
        spindle_speed=grid,
        rotor_speeds=np.linspace(0.0, top_speed, rotor_speeds),
        lobes=sw.lobes,
        window=window,
        min_damping_ratio=d.constraints.min_damping_ratio,
        max_sensitivity=d.constraints.max_sensitivity,
    )
    return problem, bounds


def _fine_figures(
    spindle: AmbSpindle, ctrl: Controller, top_speed: float
) -> tuple[bool, float, NDArray[np.float64]]:
    """Stable?, least damping ratio and per-frequency peak |S_jj| (n_ws, 4) over rotor
    speeds, on the fine grids, by the one-at-a-time AmbSpindle route."""
    speeds = np.linspace(0.0, top_speed, FINE_ROTOR_SPEEDS)
    try:
        spindle.check_stable(ctrl, speeds, "candidate")
    except UnstableLoopError:
        return False, float(np.nan), np.full((FINE_SENSITIVITY_POINTS, 4), np.inf)
    zeta = float(np.nanmin(spindle.campbell(ctrl, speeds).damping_ratio))
    w = np.geomspace(*SENSITIVITY_BAND_HZ, FINE_SENSITIVITY_POINTS) * HZ
    s = spindle.output_sensitivity(ctrl, w, speeds)
    return True, zeta, np.abs(np.diagonal(s, axis1=-2, axis2=-1)).max(axis=0)


def _infeasible(problem: DesignProblem, h: SearchHistory) -> InputError:
    """Name the constraint that no candidate met and the best value reached."""
    zr, sr = problem.min_damping_ratio, problem.max_sensitivity
    if h.feasible.any():
        return InputError(
            "design.constraints",
            f"the {_TRIES} best designs of the search miss min_damping_ratio {zr:g} or "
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
    seed: int,
    scheduler: str | None,
    settings: SearchSettings | None,
    workers: int | None,
    progress: Progress | None,
) -> SearchHistory:
    """The search, on local processes or a Dask cluster (:class:`PopulationEvaluator`)."""
    kw: dict[str, Any] = {"scheduler": scheduler}
    if workers is not None:
        kw["workers"] = workers
    with PopulationEvaluator(**kw) as evaluator:
        return search(
            problem, bounds, PARAMETERS[family], seed, evaluator, settings or SETTINGS, progress
        )


def _chosen(
    problem: DesignProblem,
    history: SearchHistory,
    family: Family,
    spindle: AmbSpindle,
    tolerance: float,
) -> tuple[NDArray[np.float64], float, NDArray[np.float64]]:
    """The best rounded design that passes the fine check: its parameters, least damping
    ratio and per-frequency peak |S_jj| (n_ws, 4)."""
    top = float(problem.rotor_speeds[-1])
    for i in _ranked(history, tolerance)[:_TRIES]:
        x = _rounded(history.parameters[i])
        ctrl = controller_of(family, x, spindle.rotor)
        stable, zeta, sens = _fine_figures(spindle, ctrl, top)
        if stable and zeta >= problem.min_damping_ratio and sens.max() <= problem.max_sensitivity:
            return x, zeta, sens
    raise _infeasible(problem, history)


def _starting(
    cfg: Config, spindle: AmbSpindle, top: float, warnings: list[str]
) -> tuple[list[tuple[str, bool, float, float]], list[int]]:
    """The config's own controllers on the same hardware: (name, stable, least damping
    ratio, peak sensitivity) each, and the indices of the stable ones, which stay in
    design.yaml; a warning is appended for each unstable one."""
    figures: list[tuple[str, bool, float, float]] = []
    keep = []
    for i, c in enumerate(cfg.controllers or []):
        ctrl = build_controller(c, spindle, i)
        stable, z, s = _fine_figures(spindle, ctrl, top)
        figures.append((c.name, stable, z, float(s.max())))
        if stable:
            keep.append(i)
        else:
            warnings.append(
                f"controllers[{i}] ({c.name}) is unstable on this hardware: left out of design.yaml"
            )
    return figures, keep


def _verified(
    cfg: Config,
    base_dir: Path,
    out: dict[str, Any],
    window: tuple[float, float] | None,
    rows: list[tuple[str, bool, float, float]],
    warnings: list[str],
) -> list[ControllerFigures]:
    """The verification: design.yaml (``out``) through the `lobes sweep` route, ZOA. Each
    row (name, stable, least damping ratio, peak sensitivity) gets its speed-consistent
    boundary and its limit inside ``window`` [rad/s]; the model's warnings are appended."""
    model = build_problem(
        parse_config(yaml.safe_dump(out, sort_keys=False), "design.yaml"), base_dir
    )
    warnings.extend(model.warnings)
    cases = {
        c.controller: c for c in ZeroOrder(cfg.sweep.lobes).solve(model) if c.rotor_speed is None
    }
    grid = model.spindle_speed
    use = np.ones(grid.size, dtype=bool)
    if window is not None:
        use = (grid >= window[0]) & (grid <= window[1])

    def figures(name: str, stable: bool, z: float, s: float) -> ControllerFigures:
        if not stable:
            return ControllerFigures(name, False, z, float("inf"), float("nan"), float("nan"), None)
        b = cases[name].boundary
        depth = np.where(use, b.depth_limit, np.inf)
        k = int(np.argmin(depth))
        return ControllerFigures(name, True, z, s, float(depth[k]), float(grid[k]), b)

    return [figures(*row) for row in rows]


def design_controller(
    path: str | Path,
    seed: int = 0,
    scheduler: str | None = None,
    progress: Progress | None = None,
) -> DesignResult:
    """``lobes design CONFIG`` from Python: the config file's ``design`` section searched
    and verified, nothing written. ``result.config`` is design.yaml's content (a mapping
    :func:`lobes.parse_config` takes); ``scheduler`` a Dask scheduler address (optional
    extra ``dask``); ``progress(done, total, label)`` as for :func:`lobes.run_sweep`.
    Bad input raises :class:`lobes.InputError` naming the field."""
    from lobes.config.load import load_config, read_mapping

    cfg, base = load_config(path)
    return run_design(cfg, base, read_mapping(path), seed, scheduler, progress=progress)


def run_design(
    cfg: Config,
    base_dir: Path,
    source: dict[str, Any],
    seed: int = 0,
    scheduler: str | None = None,
    settings: SearchSettings | None = None,
    workers: int | None = None,
    progress: Progress | None = None,
) -> DesignResult:
    """Search, verify and assemble. ``source`` is the config as read (its YAML mapping):
    design.yaml is that mapping plus the designed controller, without the starting
    controllers that are unstable on this hardware (`lobes sweep` would reject them)."""
    t0 = time.perf_counter()
    family, warnings = _check(cfg)
    amb = cfg.structure.amb_spindle
    assert amb is not None
    spindle = build_spindle(amb)
    problem, bounds = design_problem(cfg, spindle, _cutting(cfg))
    history = _searched(problem, bounds, family, seed, scheduler, settings, workers, progress)
    t_search = time.perf_counter() - t0

    assert cfg.design is not None
    x, zeta, sens = _chosen(problem, history, family, spindle, cfg.design.depth_tolerance)
    # Unstable starting controllers leave design.yaml.
    starting, keep = _starting(cfg, spindle, float(problem.rotor_speeds[-1]), warnings)
    out = copy.deepcopy(source)
    out["controllers"] = [source["controllers"][i] for i in keep] + [
        {"name": DESIGNED, **controller_config(family, x)}
    ]
    designed, *others = _verified(
        cfg,
        base_dir,
        out,
        problem.window,
        [(DESIGNED, True, zeta, float(sens.max())), *starting],
        warnings,
    )
    return DesignResult(
        family=family,
        best=x,
        designed=designed,
        starting=tuple(others),
        history=history,
        config=out,
        sensitivity_freq=np.geomspace(*SENSITIVITY_BAND_HZ, FINE_SENSITIVITY_POINTS) * HZ,
        sensitivity_designed=sens,
        warnings=tuple(warnings),
        seed=seed,
        timings={"search": t_search, "total": time.perf_counter() - t0},
    )
