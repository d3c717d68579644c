"""All file output of the commands: CSV, JSON, PNG and YAML under plain names (the FRF
reader is io/frf.py). The sweep's set is written by :mod:`lobes.io.sweep_files`, single
files by :mod:`lobes.io.plain`; both are re-exported here, the one module to write from.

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

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.io.frf import read_frf_csv  # re-exported: the reader moved to io/frf.py
from lobes.io.output_set import Warn, run_record, write_set
from lobes.io.plain import atomic_write, check_writable, save_figure, write_json, write_table
from lobes.io.sweep_files import write_sweep
from lobes.progress import Progress
from lobes.units import HZ, MM, RPM

if TYPE_CHECKING:
    from lobes.amb.modal_rotor import ModalRotor
    from lobes.amb.modes import Campbell
    from lobes.design.results import DesignResult, SearchHistory
    from lobes.reports import CheckCurves
    from lobes.sim.amb_loop import SimulationResult
    from lobes.sim.milling import MillingSimulation
    from lobes.stability.results import FrfResult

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

_RAD_S_TO_RPM = 1 / RPM
_RAD_S_TO_HZ = 1 / HZ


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

    writers = {"frf.csv": csv_, "frf.png": lambda p: save_figure(frf_figure(frf), p)}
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
        "campbell.png": lambda p: save_figure(campbell_figure(campbells), p),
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

    writers = {"check.png": lambda p: save_figure(check_figure(curves), p)}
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
        "verify.png": lambda p: save_figure(verify_figure(sim, teeth, spindle_speed, title), p),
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
        "simulation.png": lambda p: save_figure(plot_simulation(result, title), p),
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
        "design.png": lambda p: save_figure(design_figure(result), p),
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
