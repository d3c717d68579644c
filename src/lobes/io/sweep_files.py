"""The files of ``lobes sweep``: boundary.csv, lobes.csv (ZOA), recommendations.csv,
lobes.png and run.json with its per-case limits, in rpm, mm and Hz (the CSV columns of the
README); written as one set (:mod:`lobes.io.output_set`)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.io.output_set import Warn, run_record, write_set
from lobes.io.plain import save_figure, write_table
from lobes.progress import Progress
from lobes.units import HZ, MM, RPM

if TYPE_CHECKING:
    from lobes.stability.recommend import Recommendations
    from lobes.stability.results import CaseResult, SweepResult

__all__ = [
    "BOUNDARY_COLUMNS",
    "CONSTANT_SPEED_COLUMN",
    "LOBES_COLUMNS",
    "RECOMMENDATION_COLUMNS",
    "limits_record",
    "lobes_ceiling",
    "write_sweep",
]

_RAD_S_TO_RPM = 1 / RPM
_RAD_S_TO_HZ = 1 / HZ


RECOMMENDATION_COLUMNS = (
    "controller", "rotor_speed_rpm", "spindle_speed_rpm", "depth_mm", "radial_immersion",
    "removal_rate_cm3_per_min", "power_kw", "torque_nm", "margin",
)  # fmt: skip


def _write_recommendations(path: Path, rec: Recommendations) -> None:
    # Q [m³/s] → [cm³/min]: 1e6 cm³/m³ × 60 s/min
    write_table(
        path,
        RECOMMENDATION_COLUMNS,
        [
            np.array(rec.controller, dtype=object),
            np.array(rec.rotor_speed_label, dtype=object),
            rec.spindle_speed * _RAD_S_TO_RPM,
            rec.depth / MM,
            rec.radial_immersion,
            rec.removal_rate * 6e7,
            rec.power / 1e3,
            rec.torque,
            rec.margin,
        ],
    )


BOUNDARY_COLUMNS = (
    "controller",
    "rotor_speed_rpm",
    "spindle_speed_rpm",
    "b_lim_mm",
    "chatter_freq_hz",
    "lobe",
)
LOBES_COLUMNS = (
    "controller",
    "rotor_speed_rpm",
    "lobe",
    "branch",
    "chatter_freq_hz",
    "spindle_speed_rpm",
    "b_lim_mm",
)


def _mm(depth: float | None) -> float | None:
    return None if depth is None or not np.isfinite(depth) else float(depth) / MM


def limits_record(result: SweepResult) -> list[dict[str, Any]]:
    """run.json's ``limits``: per case the figures of its summary line, in mm, rpm and Hz
    (None where there is none); see the README's run.json section."""
    out = []
    for case in result.cases:
        b, lim, a = case.boundary, case.limits(), case.absolute
        rpm = b.spindle_speed * _RAD_S_TO_RPM
        out.append(
            {
                "controller": case.controller,
                "rotor_speed_rpm": case.rotor_speed_label,
                "absolute_limit_mm": None if a is None else _mm(a.depth),
                "absolute_limit_chatter_freq_hz": None if a is None else a.chatter_freq / HZ,
                "absolute_limit_spindle_speeds_rpm": (
                    [] if a is None else (a.spindle_speeds * _RAD_S_TO_RPM).tolist()
                ),
                "absolute_limit_rotor_speed_rpm": (
                    None if a is None or a.rotor_speed is None else a.rotor_speed / RPM
                ),
                "absolute_limit_at_chatter_grid_end": None
                if a is None or not a.grid_end
                else a.grid_end,
                "lowest_limit_mm": None if lim.lowest is None else _mm(b.depth_limit[lim.lowest]),
                "lowest_limit_spindle_speed_rpm": (
                    None if lim.lowest is None else float(rpm[lim.lowest])
                ),
                "lowest_limit_at_range_edge": lim.lowest_edge or None,
                "best_pocket_mm": None if lim.pocket is None else _mm(b.depth_limit[lim.pocket]),
                "best_pocket_spindle_speed_rpm": (
                    None if lim.pocket is None else float(rpm[lim.pocket])
                ),
                "above_depth_max_speeds": lim.above_depth_max,
                **_harmonics_record(case),
            }
        )
    return out


def _harmonics_record(case: CaseResult) -> dict[str, Any]:
    """run.json's multi-frequency harmonics of one case (nothing for ZOA and SDM): the H
    used per speed range and the convergence check behind them."""
    from lobes.stability.results import harmonics_ranges

    check, used = case.harmonics, case.boundary.harmonics
    if check is None or used is None:
        return {}
    runs = harmonics_ranges(used, case.boundary.spindle_speed)
    return {
        "harmonics": [
            {"from_rpm": lo * _RAD_S_TO_RPM, "to_rpm": hi * _RAD_S_TO_RPM, "harmonics": h}
            for lo, hi, h in runs
        ],
        "harmonics_start": check.start,
        "harmonics_tolerance": check.tolerance,
        "harmonics_max": check.cap,
        "harmonics_checked_speeds": int(check.checked.sum()),
        "harmonics_unconverged_speeds": int(check.unconverged.sum()),
    }


CONSTANT_SPEED_COLUMN = "b_lim_constant_speed_mm"
"""boundary.csv's last column under a spindle speed variation: the limit at the constant
mean speed, beside ``b_lim_mm`` under the variation about it."""


def _write_boundary(path: Path, result: SweepResult) -> None:
    varied = any(c.constant_speed is not None for c in result.cases)
    names = BOUNDARY_COLUMNS + ((CONSTANT_SPEED_COLUMN,) if varied else ())
    cols: list[list[Any]] = [[] for _ in names]
    for case in result.cases:
        b = case.boundary
        n = b.spindle_speed.size
        lobe = b.label()
        parts: tuple[Any, ...] = (
            np.full(n, case.controller, dtype=object),
            np.full(n, case.rotor_speed_label, dtype=object),
            b.spindle_speed * _RAD_S_TO_RPM,
            b.depth_limit / MM,
            b.chatter_freq * _RAD_S_TO_HZ,
            np.asarray(lobe, dtype=object),
        )
        if varied:
            const = case.constant_speed
            parts += (np.full(n, np.nan) if const is None else const.depth_limit / MM,)
        for c, p in zip(cols, parts, strict=True):
            c.append(p)
    write_table(path, names, [np.concatenate(c) for c in cols])


def lobes_ceiling(result: SweepResult, depth_max: float | None = None) -> float:
    """Deepest lobe point worth writing [m]: ``depth_max``, or 3× the highest finite
    boundary value of the sweep (lobe ends run off to infinity near resonances)."""
    if depth_max is not None:
        return depth_max
    tops = [
        float(np.max(c.boundary.depth_limit[np.isfinite(c.boundary.depth_limit)]))
        for c in result.cases
        if np.isfinite(c.boundary.depth_limit).any()
    ]
    return 3 * max(tops) if tops else np.inf


def _write_lobes(path: Path, result: SweepResult, ceiling: float) -> None:
    cols: list[list[Any]] = [[] for _ in LOBES_COLUMNS]
    for case in result.cases:
        lobes = case.lobes
        if lobes is None:
            continue
        grid = case.boundary.spindle_speed
        # Only points on the chart: below the ceiling (a property of the frequency and
        # branch alone, so tested first, on (n_freq, 2)) and inside the swept speeds.
        low = np.isfinite(lobes.depth_limit) & (lobes.depth_limit <= ceiling)
        i, br = np.nonzero(low)
        k = np.arange(lobes.n_lobes)[:, None]
        period = (lobes.phase[i, br] + 2 * np.pi * k) / lobes.chatter_freq[i]
        speed = 2 * np.pi / (lobes.teeth * period)  # (n_lobe, n_low), as LobeSet.spindle_speed
        keep = (speed >= grid[0]) & (speed <= grid[-1])
        kk, j = np.nonzero(keep)
        n = kk.size
        parts = (
            np.full(n, case.controller, dtype=object),
            np.full(n, case.rotor_speed_label, dtype=object),
            kk,
            br[j],
            lobes.chatter_freq[i[j]] * _RAD_S_TO_HZ,
            speed[keep] * _RAD_S_TO_RPM,
            lobes.depth_limit[i[j], br[j]] / MM,
        )
        for c, p in zip(cols, parts, strict=True):
            c.append(p)
    if cols[0]:
        write_table(path, LOBES_COLUMNS, [np.concatenate(c) for c in cols])
    else:
        write_table(path, LOBES_COLUMNS, [np.array([]) for _ in LOBES_COLUMNS])


def write_sweep(
    result: SweepResult,
    out_dir: Path,
    config: dict[str, Any] | None = None,
    wall_time: dict[str, float] | None = None,
    lobes_depth_max: float | None = None,
    overlay: SweepResult | None = None,
    progress: Progress | None = None,
    warn: Warn | None = None,
    recommendations: Recommendations | None = None,
) -> list[Path]:
    """Write boundary.csv, lobes.csv (ZOA), recommendations.csv (when given), lobes.png and
    run.json; returns the paths.

    ``config`` is the resolved config, recorded in run.json as provenance.
    ``lobes_depth_max`` [m] caps the depth of the points in lobes.csv (default: 3× the
    highest boundary value). ``overlay``, a second method's result, adds its boundaries to
    lobes.png (dashed). A previous sweep's lobes.csv goes when an SDM sweep has none (if it
    still holds what that sweep's run.json lists).
    """
    from lobes.plot import lobes_figure

    ceiling = lobes_ceiling(result, lobes_depth_max)
    run = run_record(
        result.name,
        config or {},
        result.warnings,
        {**result.timings, **(wall_time or {})},
        method=result.method,
        method_note=result.method_note,
        summary=result.summary(),
        limits=limits_record(result),
        notes=list(result.notes),
        **({} if recommendations is None else {"recommendations": recommendations.summary()}),
    )
    writers: dict[str, Any] = {"boundary.csv": lambda p: _write_boundary(p, result)}
    if result.method == "zoa":
        writers["lobes.csv"] = lambda p: _write_lobes(p, result, ceiling)
    if recommendations is not None:
        rec = recommendations
        writers["recommendations.csv"] = lambda p: _write_recommendations(p, rec)
    writers["lobes.png"] = lambda p: save_figure(
        lobes_figure(result, overlay, ceiling, recommendations=recommendations), p
    )
    return write_set(out_dir, "sweep", writers, run, progress, warn)
