"""A config's ``design`` section to a :class:`~lobes.design.spec.DesignSpec`, and
:func:`design_controller`, `lobes design` from Python."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lobes.config.build import (
    amb_layout,
    analysis_band,
    build_controllers,
    build_cutting,
    build_spindle,
    sweep_settings,
)
from lobes.config.design import FilterSearchConfig
from lobes.config.load import load_config, located
from lobes.config.plausible import unit_warnings
from lobes.config.schema import Config
from lobes.design.candidates import DEFAULT_BOUNDS, FILTER_FIELDS, PARAMETERS, Family, FilterSearch
from lobes.design.optimize import Progress
from lobes.design.results import DesignResult
from lobes.design.run import DESIGNED, run_design
from lobes.design.spec import DesignConstraints, DesignSpec
from lobes.errors import InputError
from lobes.units import RPM

__all__ = ["build_design", "design_controller"]


def _ideal_parts(cfg: Config) -> list[str]:
    """A warning when the loop's dynamic elements are left ideal."""
    amb = cfg.structure.amb_spindle
    assert amb is not None
    ideal = [
        name
        for name, v in (
            ("amplifier_bandwidth_hz", amb.amplifier_bandwidth_hz),
            ("sensor_bandwidth_hz", amb.sensor_bandwidth_hz),
            ("loop_delay_s", amb.loop_delay_s or None),
        )
        if v is None
    ]
    if not ideal:
        return []
    return [
        f"structure.amb_spindle: designing with ideal {', '.join(ideal)}: no real loop "
        "realizes such gains; give the hardware's figures"
    ]


@located
def build_design(cfg: Config, base_dir: Path) -> DesignSpec:
    """Check what `lobes design` cannot do and build its input; InputErrors name the field.
    ``base_dir`` is the config's folder (files are resolved against it)."""
    d = cfg.design
    if d is None:
        raise InputError("design", "`lobes design` needs a design section")
    amb = cfg.structure.amb_spindle
    if amb is None:
        raise InputError("design", "needs a structure.amb_spindle: only an AMB has a controller")
    sw = cfg.sweep
    if "spindle" not in sw.rotor_speeds_rpm:
        raise InputError(
            "sweep.rotor_speeds_rpm",
            "`lobes design` maximizes the speed-consistent limit: include 'spindle'",
        )
    if cfg.cutting.process_damping_n_per_m > 0:
        raise InputError(
            "cutting.process_damping_n_per_m",
            "`lobes design` maximizes the speed-consistent limit, which does not take process "
            "damping: set it to 0",
        )
    c = cfg.cutting
    for key, used in (
        ("cutting.helix_angle_deg", c.helix_angle_deg > 0),
        ("cutting.pitch_angles_deg", c.pitch_angles_deg is not None
         and any(abs(a - 360 / c.teeth) > 1e-9 for a in c.pitch_angles_deg)),
        ("cutting.runout_um", c.runout_um is not None and any(r != 0 for r in c.runout_um)),
        ("sweep.spindle_speed_variation", sw.spindle_speed_variation is not None),
    ):  # fmt: skip
        if used:
            raise InputError(
                key, "`lobes design` maximizes the zero-order speed-consistent limit, which "
                "does not model it: remove it from the design config"
            )  # fmt: skip
    family: Family = d.controller
    given = d.bounds.model_dump()
    for key, value in given.items():
        if value is not None and key not in PARAMETERS[family]:
            raise InputError(f"design.bounds.{key}", f"is no parameter of controller {family}")
    if any(c.name == DESIGNED for c in cfg.controllers or []):
        raise InputError("controllers", f"the name {DESIGNED!r} is kept for the design")
    bounds = np.array(
        [
            given[p] if given[p] is not None else DEFAULT_BOUNDS[family][p]
            for p in PARAMETERS[family]
        ],
        dtype=float,
    )
    r = sw.spindle_speed_rpm
    window = None
    if not isinstance(d.objective, str):
        lo, hi = d.objective.window_rpm
        if lo > r.max or hi < r.min:
            raise InputError(
                "design.objective.window_rpm",
                f"lies outside the sweep's spindle speeds {r.min:g}–{r.max:g} rpm",
            )
        window = (lo * RPM, hi * RPM)
    fixed = [float(s) for s in sw.rotor_speeds_rpm if s != "spindle"]
    spindle = build_spindle(amb, analysis_band(cfg), base_dir)
    filters = _filter_search(d.filters)
    if filters is not None:
        bounds = np.vstack([bounds, filters.bounds])
    zb = d.constraints.min_bending_damping_ratio
    if zb is None:
        # the loop may take at most half of a bending mode's own damping away
        zb = 0.5 * amb.rotor.bending_damping_ratio
    return DesignSpec(
        name=cfg.name,
        spindle=spindle,
        cutting=build_cutting(cfg),
        controllers=build_controllers(cfg, spindle),
        spindle_speed=np.linspace(r.min, r.max, r.points) * RPM,
        layout=amb_layout(cfg),
        sweep=sweep_settings(cfg),
        family=family,
        bounds=bounds,
        constraints=DesignConstraints(
            d.constraints.min_damping_ratio, d.constraints.max_sensitivity, zb
        ),
        window=window,
        depth_tolerance=d.depth_tolerance,
        top_speed=max([r.max, *fixed]) * RPM,
        config=cfg.model_dump(mode="json", exclude_unset=True),
        warnings=tuple(cfg.size_warnings() + unit_warnings(cfg) + _ideal_parts(cfg)),
        filters=filters,
    )


def _filter_search(filters: list[FilterSearchConfig]) -> FilterSearch | None:
    """``design.filters`` as a :class:`FilterSearch` (None without filters)."""
    if not filters:
        return None
    kinds, fixed, bounds = [], [], []
    for f in filters:
        kind, fields = f.kind
        kinds.append(kind)
        values: list[float | None] = []
        for name in FILTER_FIELDS[kind]:
            v = getattr(fields, name)
            if isinstance(v, tuple):
                values.append(None)
                bounds.append(v)
            else:
                values.append(float(v))
        fixed.append(tuple(values))
    return FilterSearch(tuple(kinds), tuple(fixed), np.array(bounds, dtype=float).reshape(-1, 2))


def design_controller(
    path: str | Path,
    seed: int = 0,
    scheduler: str | None = None,
    progress: Progress | None = None,
) -> DesignResult:
    """``lobes design CONFIG`` from Python: the config file's ``design`` section searched
    and verified, nothing written.

    Parameters
    ----------
    path : str or Path
        The config file.
    seed : int
        Seed of the search; the same seed gives the same design.
    scheduler : str, optional
        A Dask scheduler address (optional extra ``dask``); default: local processes.
    progress : callable, optional
        ``progress(generation, generations, best [m], eta [s])``, called per generation.

    Returns
    -------
    DesignResult
        ``result.config`` is design.yaml's content, a mapping :func:`lobes.parse_config`
        takes.

    Raises
    ------
    lobes.InputError
        Bad input, naming the field.
    """
    if seed < 0:
        raise InputError("seed", f"must be a non-negative integer, got {seed}")
    cfg, base = load_config(path)
    spec = build_design(cfg, base)
    return run_design(spec, seed, scheduler, progress=progress)
