"""All file output of the commands: CSV, JSON, PNG and YAML under plain names (the FRF
reader is io/frf.py).

Each ``write_*`` writes one command's set of files into ``out_dir`` through
:func:`lobes.io.output_set.write_set`: every file is rendered to a temporary name in the
folder first, then renamed over its name, ``run.json`` last. A failed or interrupted run
leaves the previous files byte-identical, and nothing outside ``out_dir`` is ever written or
removed, whatever links it holds.

``run.json`` (from ``sweep``, ``simulate`` and ``design``) describes the last of these
commands run into the folder: its ``"command"``, and ``"files"``, every file of its set
with its SHA-256 and size, so a reader can tell a complete set from files of two runs, and
which files in the folder it describes (``boundary.csv`` beside the ``run.json`` of a later
``design`` is not among them). ``frf``, ``campbell`` and ``verify`` write no record and
leave ``run.json`` as it is.

Every writer takes ``progress`` (one step per file written, :mod:`lobes.progress`) and
``warn`` (one line per warning, e.g. about an old-version output folder left as it is;
default :func:`warnings.warn`).
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.errors import InputError
from lobes.io.frf import read_frf_csv  # re-exported: the reader moved to io/frf.py
from lobes.io.output_set import Warn, write_set
from lobes.progress import Progress
from lobes.units import HZ, MM, RPM

if TYPE_CHECKING:
    from lobes.amb.modal_rotor import ModalRotor
    from lobes.amb.modes import Campbell
    from lobes.design.results import DesignResult, SearchHistory
    from lobes.reports import CheckCurves
    from lobes.sim.amb_loop import SimulationResult
    from lobes.sim.milling import MillingSimulation
    from lobes.stability.recommend import Recommendations
    from lobes.stability.results import CaseResult, FrfResult, SweepResult

__all__ = [
    "atomic_write",
    "check_writable",
    "read_frf_csv",
    "run_record",
    "write_campbell",
    "write_check",
    "write_design",
    "write_frf",
    "write_json",
    "write_modal_file",
    "write_simulation",
    "write_sweep",
    "write_table",
    "write_verify",
]


@contextlib.contextmanager
def atomic_write(path: Path, mode: str = "w") -> Iterator[Any]:
    """One file on its own: write to a temporary file beside ``path``, then rename it into
    place (the command writers put whole sets in place instead, :mod:`lobes.io.output_set`)."""
    from lobes.io.output_set import temporary_name

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_name(path.parent, path.name)
    try:
        with tmp.open(mode, newline="" if "b" not in mode else None) as fh:
            yield fh
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def _column_text(col: Any, n: int) -> np.ndarray:
    a = np.asarray(col)
    if a.ndim == 0:
        a = np.full(n, a.item(), dtype=object)
    if a.dtype.kind in "fc":
        text = np.char.mod("%.10g", a.real.astype(float))
        return np.where(np.isfinite(a.real), text, "")
    if a.dtype.kind in "iub":
        return np.char.mod("%d", a)
    if not a.size:
        return a.astype(str)
    # Text columns repeat a few values (controller names, labels): quote each value once.
    values, inverse = np.unique(a.astype(str), return_inverse=True)
    return np.array([_quote(v) for v in values.tolist()], dtype=str)[inverse.ravel()]


def _quote(text: str) -> str:
    if any(ch in text for ch in ',"\n\r'):
        return '"' + text.replace('"', '""') + '"'
    return text


def write_table(path: Path, header: Sequence[str], columns: Sequence[Any]) -> None:
    """Write equal-length columns (arrays or scalars) as CSV at ``path``; non-finite numbers
    are empty. The file is written where it is named (the set writers name a temporary).

    Each row is one ``%`` format of native Python values (4× faster than formatting every
    cell on its own); only columns that need it (text, non-finite numbers) are
    pre-formatted per cell.
    """
    n = max((np.size(c) for c in columns if np.ndim(c) > 0), default=0)
    formats, values = [], []
    for c in columns:
        fmt, val = _column_values(c, n)
        formats.append(fmt)
        values.append(val)
    with path.open("w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(_quote(h) for h in header) + "\n")
        if n:
            row = ",".join(formats)
            fh.write("\n".join([row % r for r in zip(*values, strict=True)]))
            fh.write("\n")


def _column_values(col: Any, n: int) -> tuple[str, list[Any]]:
    """A column's ``%`` format and its n values as Python objects."""
    a = np.asarray(col)
    if a.ndim == 0:
        a = np.full(n, a.item())
    if a.dtype.kind in "fc" and np.isfinite(a.real).all():
        return "%.10g", a.real.astype(float).tolist()
    if a.dtype.kind in "iub":
        return "%d", a.astype(np.int64).tolist()
    return "%s", _column_text(a, n).tolist()


def write_json(path: Path, data: Any) -> None:
    """``data`` as indented JSON at ``path`` (non-JSON values as their str())."""
    with path.open("w", encoding="utf-8") as fh:
        json.dump(data, fh, indent=2, default=str)
        fh.write("\n")


_RAD_S_TO_RPM = 1 / RPM
_RAD_S_TO_HZ = 1 / HZ


def run_record(
    name: str,
    config: dict[str, Any],
    warnings: tuple[str, ...] | list[str],
    wall_time: dict[str, float],
    **extra: Any,
) -> dict[str, Any]:
    """The content of run.json, for every command that writes one: the package version,
    the name, the resolved config (provenance), warnings, wall time per stage [s], and
    the command's own ``extra`` entries. The writer adds ``command`` and ``files``."""
    from lobes import __version__

    return {
        "version": __version__,
        "name": name,
        **{k: v for k, v in extra.items() if k in ("method", "method_note")},
        "config": config,
        "warnings": list(warnings),
        "wall_time_s": wall_time,
        **{k: v for k, v in extra.items() if k not in ("method", "method_note")},
    }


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


def check_writable(out_dir: Path, where: str) -> None:
    """Fail early, before anything is computed, if ``out_dir`` cannot be written.

    Leaves nothing behind: the nearest existing ancestor must be a folder in which a probe
    folder can really be made (and is removed at once). ``os.access`` alone is not enough:
    root passes it on read-only file systems such as /sys and /proc.
    """
    probe = out_dir.absolute()
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise InputError(where, f"cannot write to {out_dir}: {probe} is not a folder")
    try:
        os.rmdir(tempfile.mkdtemp(dir=probe, prefix=".lobes-probe-"))
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise InputError(where, f"cannot write to {out_dir}: {reason} in {probe}") from None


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


def _save_figure(fig: Any, path: Path) -> None:
    """Save a figure made for this file, then close it (saved or not)."""
    try:
        with path.open("wb") as fh:
            fig.savefig(fh, format="png", dpi=130)
    finally:
        # lobes.plot makes bare Figures, which nothing else holds; one that pyplot
        # registered is released from pyplot too.
        if getattr(fig.canvas, "manager", None) is not None:
            import matplotlib.pyplot as plt

            plt.close(fig)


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
    writers["lobes.png"] = lambda p: _save_figure(
        lobes_figure(result, overlay, ceiling, recommendations=recommendations), p
    )
    return write_set(out_dir, "sweep", writers, run, progress, warn)


FRF_COLUMNS = (
    "controller", "rotor_speed_rpm", "frequency_hz",
    "xx_re", "xx_im", "xy_re", "xy_im", "yx_re", "yx_im", "yy_re", "yy_im",
)  # fmt: skip
CAMPBELL_COLUMNS = (
    "controller", "rotor_speed_rpm", "mode", "frequency_hz", "damping_ratio", "whirl",
)  # fmt: skip


def write_frf(
    frf: FrfResult, out_dir: Path, progress: Progress | None = None, warn: Warn | None = None
) -> list[Path]:
    """frf.csv and frf.png of a :class:`~lobes.stability.results.FrfResult`."""
    from lobes.plot import frf_figure

    def csv_(path: Path) -> None:
        cols: list[list[Any]] = [[] for _ in FRF_COLUMNS]
        n = frf.frequency.size
        for c, (controller, label) in enumerate(frf.cases):
            g = frf.frf[c]
            parts = [
                np.full(n, controller, dtype=object),
                np.full(n, label, dtype=object),
                frf.frequency * _RAD_S_TO_HZ,
            ]
            for i, j in ((0, 0), (0, 1), (1, 0), (1, 1)):
                parts += [g[:, i, j].real, g[:, i, j].imag]
            for col, p in zip(cols, parts, strict=True):
                col.append(p)
        write_table(path, FRF_COLUMNS, [np.concatenate(c) for c in cols])

    writers = {"frf.csv": csv_, "frf.png": lambda p: _save_figure(frf_figure(frf), p)}
    return write_set(out_dir, "frf", writers, None, progress, warn)


def write_campbell(
    campbells: list[tuple[str, Campbell]],
    out_dir: Path,
    progress: Progress | None = None,
    warn: Warn | None = None,
) -> list[Path]:
    """campbell.csv and campbell.png of ``[(controller, lobes.amb.spindle.Campbell), ...]``."""
    from lobes.plot import campbell_figure

    def csv_(path: Path) -> None:
        cols: list[list[Any]] = [[] for _ in CAMPBELL_COLUMNS]
        for controller, cb in campbells:
            n_speed, n_mode = cb.frequency.shape
            speed = np.repeat(cb.rotor_speed * _RAD_S_TO_RPM, n_mode)
            mode = np.tile(np.arange(n_mode), n_speed)
            keep = np.isfinite(cb.frequency.ravel())
            parts = [
                np.full(int(keep.sum()), controller, dtype=object),
                np.char.mod("%g", speed[keep]),
                mode[keep],
                cb.frequency.ravel()[keep] * _RAD_S_TO_HZ,
                cb.damping_ratio.ravel()[keep],
                cb.whirl.ravel()[keep].astype(object),
            ]
            for col, p in zip(cols, parts, strict=True):
                col.append(p)
        write_table(path, CAMPBELL_COLUMNS, [np.concatenate(c) for c in cols])

    writers = {
        "campbell.csv": csv_,
        "campbell.png": lambda p: _save_figure(campbell_figure(campbells), p),
    }
    return write_set(out_dir, "campbell", writers, None, progress, warn)


def write_check(
    curves: CheckCurves,
    out_dir: Path,
    progress: Progress | None = None,
    warn: Warn | None = None,
) -> list[Path]:
    """check.png of a :class:`lobes.reports.CheckCurves` (`lobes check --out`)."""
    from lobes.plot.check import check_figure

    writers = {"check.png": lambda p: _save_figure(check_figure(curves), p)}
    return write_set(out_dir, "check", writers, None, progress, warn)


VERIFY_COLUMNS = ("time_s", "x_mm", "y_mm", "fx_n", "fy_n", "tooth_pass")


def write_verify(
    sim: MillingSimulation,
    teeth: int,
    spindle_speed: float,
    title: str,
    out_dir: Path,
    progress: Progress | None = None,
    warn: Warn | None = None,
) -> list[Path]:
    """verify.csv (columns VERIFY_COLUMNS; ``tooth_pass`` is 1 on the once-per-tooth
    samples) and verify.png of a :class:`lobes.sim.milling.MillingSimulation`."""
    from lobes.plot import verify_figure

    mark = np.zeros(sim.time.size, dtype=int)
    mark[sim.tooth_pass_index] = 1
    cols = [
        sim.time,
        sim.displacement[:, 0] / MM,
        sim.displacement[:, 1] / MM,
        sim.force[:, 0],
        sim.force[:, 1],
        mark,
    ]
    writers = {
        "verify.csv": lambda p: write_table(p, VERIFY_COLUMNS, cols),
        "verify.png": lambda p: _save_figure(verify_figure(sim, teeth, spindle_speed, title), p),
    }
    return write_set(out_dir, "verify", writers, None, progress, warn)


def write_simulation(
    result: SimulationResult,
    title: str,
    out_dir: Path,
    config: dict[str, Any] | None = None,
    warnings: tuple[str, ...] = (),
    wall_time: dict[str, float] | None = None,
    name: str = "",
    progress: Progress | None = None,
    warn: Warn | None = None,
) -> list[Path]:
    """simulation.csv (the README columns, then the extra ones of ``result.table()``),
    simulation.png and run.json of a :class:`lobes.sim.amb_loop.SimulationResult`; its
    warnings follow ``warnings`` in run.json's, its notes are run.json's ``notes``."""
    from lobes.plot import plot_simulation

    header, columns = result.table()
    run = run_record(
        name or title,
        config or {},
        (*warnings, *result.warnings),
        wall_time or {},
        metrics=result.metrics,
        notes=list(result.notes),
    )
    writers = {
        "simulation.csv": lambda p: write_table(p, header, columns),
        "simulation.png": lambda p: _save_figure(plot_simulation(result, title), p),
    }
    return write_set(out_dir, "simulate", writers, run, progress, warn)


def _design_table(h: SearchHistory) -> tuple[list[str], list[Any]]:
    """design.csv's header and columns: one row per evaluated candidate."""
    columns = [
        *(h.parameters[:, j] for j in range(len(h.names))),
        h.min_damping_ratio,
        h.max_sensitivity,
        h.feasible.astype(int),
        h.objective / MM,
    ]
    header = [*h.names, "min_damping_ratio", "max_sensitivity", "feasible", "objective_mm"]
    bending = h.min_bending_damping_ratio
    if bending.size and np.isfinite(bending).any():  # a flexible rotor's bending class
        columns.insert(len(h.names) + 1, bending)
        header.insert(len(h.names) + 1, "min_bending_damping_ratio")
    return header, columns


def write_design(
    result: DesignResult,
    out_dir: Path,
    run: dict[str, Any],
    progress: Progress | None = None,
    warn: Warn | None = None,
) -> list[Path]:
    """design.yaml (``result.config``, the input plus the controller ``designed``),
    design.csv (one row per evaluated candidate), design.png and run.json (``run``, from
    :func:`run_record`) of a :class:`lobes.design.results.DesignResult`; the figure draws
    the result's own sensitivity limit."""
    import yaml

    from lobes.plot import design_figure

    header, columns = _design_table(result.history)

    def yaml_(path: Path) -> None:
        text = yaml.safe_dump(result.config, sort_keys=False, allow_unicode=True)
        path.write_text(text, encoding="utf-8")

    writers = {
        "design.yaml": yaml_,
        "design.csv": lambda p: write_table(p, header, columns),
        "design.png": lambda p: _save_figure(design_figure(result), p),
    }
    return write_set(out_dir, "design", writers, run, progress, warn)


_MODAL_FILE_HEADER = """\
# lobes modal rotor file (README "Modal rotor file"): rigid-body mass properties, stations
# along the rotor's axis [m], free-free bending modes (frequency [Hz], modal mass [kg],
# damping ratio, x of the xz-plane shape at each station; the yz plane has the same y) and
# the gyroscopic matrix per unit speed over [x, y, θx, θy, mode 1 xz, mode 1 yz, ...].
"""


def write_modal_file(rotor: ModalRotor, path: Path) -> Path:
    """Write ``rotor`` as a modal rotor file (YAML) at ``path``, in place at once
    (:func:`atomic_write`); floats written to round-trip exactly. Returns ``path``."""
    import yaml

    from lobes.amb.modal_rotor import modal_rotor_data

    class _Flow(list[Any]):
        """A list written on one line (a shape, a row of the gyroscopic matrix)."""

    class _Dumper(yaml.SafeDumper):
        pass

    def flow(dumper: yaml.SafeDumper, data: _Flow) -> yaml.Node:
        return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=True)

    _Dumper.add_representer(_Flow, flow)
    data = modal_rotor_data(rotor)
    if "gyroscopic" in data:
        data["gyroscopic"] = [_Flow(row) for row in data["gyroscopic"]]
    text = yaml.dump(data, Dumper=_Dumper, sort_keys=False, width=1_000_000, allow_unicode=True)
    with atomic_write(path) as fh:
        fh.write(_MODAL_FILE_HEADER + text)
    return path
