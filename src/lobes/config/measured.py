"""Config for measured dynamics: per-term FRF files and a fitted modal model; their build.

``structure.frf_files: {xx|yy|xy|yx: {path, quantity, unit}}`` and ``structure.fit: {modes}``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import AfterValidator, Field, model_validator

from lobes.config.base import ConfigModel, Count, Real, bounded
from lobes.config.limits import MAX_FRF_BYTES
from lobes.errors import InputError
from lobes.io.frf import check_frf_path
from lobes.io.frf_formats import response_unit
from lobes.io.measured import TermSource, read_measured_file, read_measured_terms
from lobes.problem import Case
from lobes.structures import MeasuredFRF
from lobes.structures_speed import SpeedDependentFRF
from lobes.units import HZ, RPM

if TYPE_CHECKING:
    from lobes.config.schema import StructureConfig
    from lobes.config.schema_sweep import SweepConfig

__all__ = [
    "FitConfig",
    "FrfAtSpeedConfig",
    "FrfBySpeed",
    "FrfFilesConfig",
    "FrfTermConfig",
    "build_measured",
]


class FrfTermConfig(ConfigModel):
    path: str = Field(
        min_length=1,
        description="FRF file of this term (.uff/.unv UFF 58 or 58b, .frf text, or .csv with "
        "columns frequency_hz, re, im), relative to the config's folder",
    )
    quantity: Literal["receptance", "mobility", "accelerance"] | None = Field(
        default=None,
        description="what the file holds: receptance [m/N], mobility [m/(N s)] or accelerance "
        "[m/(N s²)]; default: what the file declares, else what unit is of, else receptance",
    )
    unit: str | None = Field(
        default=None,
        description="unit of the values, for a file that does not label them (.csv, .frf "
        "without unit labels): m/N, (m/s)/N, (m/s²)/N or g/N (g = 9.80665 m/s²); also mm/N, "
        "(mm/s^2)/N, .../kN; default SI of the quantity",
    )

    @model_validator(mode="after")
    def _unit_fits(self) -> FrfTermConfig:
        if self.unit is None:
            return self
        try:
            of, _ = response_unit(self.unit)
        except ValueError as exc:
            raise ValueError(f"unit: {exc}") from None
        if self.quantity is not None and of != self.quantity:
            article = "an" if of == "accelerance" else "a"
            raise ValueError(
                f"unit {self.unit} is {article} {of} unit, but quantity is {self.quantity}"
            )
        return self


class FrfFilesConfig(ConfigModel):
    xx: FrfTermConfig = Field(description="x response over x force, milling frame")
    yy: FrfTermConfig = Field(description="y response over y force, milling frame")
    xy: FrfTermConfig | None = Field(default=None, description="x response over y force")
    yx: FrfTermConfig | None = Field(default=None, description="y response over x force")

    @model_validator(mode="after")
    def _cross_pair(self) -> FrfFilesConfig:
        if (self.xy is None) != (self.yx is None):
            have, lack = ("xy", "yx") if self.xy is not None else ("yx", "xy")
            raise ValueError(f"{have} is given without {lack}: give both cross terms or neither")
        return self


class FitConfig(ConfigModel):
    modes: Literal["auto"] | Count = Field(
        default="auto",
        description="modes (complex pole pairs) fitted per term, or 'auto': the fewest that "
        "reach the noise floor [-]",
    )
    tolerance: Real = bounded(
        0,
        1,
        "largest rms misfit allowed where Re G is below half its minimum (near the dominant "
        "modes), relative to that minimum [-]",
        default=0.1,
        open_lo=True,
    )

    @model_validator(mode="after")
    def _count(self) -> FitConfig:
        if isinstance(self.modes, int) and not 1 <= self.modes <= 30:
            raise ValueError(f"modes must be 'auto' or 1..30 (got {self.modes})")
        return self


class FrfAtSpeedConfig(ConfigModel):
    spindle_speed_rpm: Real = bounded(0, 1e6, "spindle speed of this measurement [rpm]")
    frf_file: str | None = Field(
        default=None, description="measured FRF by suffix (.csv, .uff/.unv), as structure.frf_file"
    )
    frf_files: FrfFilesConfig | None = Field(
        default=None, description="one file per term, as structure.frf_files"
    )

    @model_validator(mode="after")
    def _one_source(self) -> FrfAtSpeedConfig:
        if (self.frf_file is None) == (self.frf_files is None):
            raise ValueError("give exactly one of frf_file, frf_files")
        return self


def _distinct_speeds(items: list[FrfAtSpeedConfig]) -> list[FrfAtSpeedConfig]:
    speeds = [m.spindle_speed_rpm for m in items]
    for i, s in enumerate(speeds):
        if s in speeds[:i]:
            raise ValueError(
                f"duplicate spindle speed {s:g} rpm (entries {speeds.index(s)} and {i})"
            )
    return items


FrfBySpeed = Annotated[
    list[FrfAtSpeedConfig], Field(min_length=2), AfterValidator(_distinct_speeds)
]


def _check_range(lo: float, hi: float, sweep: SweepConfig, field: str, label: str) -> None:
    r = sweep.chatter_freq_hz
    if r is None:
        return
    hz = HZ
    if r.min * hz < lo * (1 - 1e-12) or r.max * hz > hi * (1 + 1e-12):
        raise InputError(
            "sweep.chatter_freq_hz",
            f"{r.min:g}–{r.max:g} Hz lies outside the measured range "
            f"{lo / hz:g}–{hi / hz:g} Hz of {label} ({field})",
        )


def _read(
    frf_file: str | None,
    frf_files: FrfFilesConfig | None,
    base_dir: Path,
    field: str,
    warnings: list[str],
    notes: list[str],
) -> tuple[MeasuredFRF, str]:
    """The FRF of ``frf_file`` or ``frf_files``; ``field`` is the config key that holds
    them (``structure`` or ``structure.frf_by_spindle_speed[i]``). The readers' warnings
    are appended to ``warnings``, what the reading did to ``notes``."""
    if frf_files is not None:
        where = f"{field}.frf_files"
        sources = {
            k: TermSource(base_dir / t.path, t.path, t.quantity, where, t.unit)
            for k in ("xx", "yy", "xy", "yx")
            if (t := getattr(frf_files, k)) is not None
        }
        for k, src in sources.items():
            check_frf_path(src.path, src.label, f"{where}.{k}.path", MAX_FRF_BYTES)
        frf = read_measured_terms(sources, where, warnings.append, notes)
        return frf, ", ".join(t.label for t in sources.values())
    assert frf_file is not None
    where = f"{field}.frf_file"
    check_frf_path(base_dir / frf_file, frf_file, where, MAX_FRF_BYTES)
    frf = read_measured_file(base_dir / frf_file, frf_file, where, warnings.append, notes)
    return frf, frf_file


def _by_speed(
    s: StructureConfig,
    sweep: SweepConfig,
    base_dir: Path,
    warnings: list[str],
    notes: list[str],
) -> SpeedDependentFRF:
    field = "structure.frf_by_spindle_speed"
    items = sorted(enumerate(s.frf_by_spindle_speed or []), key=lambda e: e[1].spindle_speed_rpm)
    frfs = []
    for i, m in items:
        frf, label = _read(m.frf_file, m.frf_files, base_dir, f"{field}[{i}]", warnings, notes)
        _check_range(float(frf.freq[0]), float(frf.freq[-1]), sweep, f"{field}[{i}]", label)
        frfs.append(frf)
    rpm = np.array([m.spindle_speed_rpm for _, m in items])
    grid = sweep.spindle_speed_rpm
    if grid.min < rpm[0] or grid.max > rpm[-1]:
        raise InputError(
            "sweep.spindle_speed_rpm",
            f"{grid.min:g}–{grid.max:g} rpm reaches outside the measured speeds "
            f"{rpm[0]:g}–{rpm[-1]:g} rpm ({field}): the dynamics there are not known",
        )
    structure = SpeedDependentFRF(rpm * RPM, tuple(frfs))
    lo, hi = structure.freq_range
    if not lo < hi:
        raise InputError(field, "the measurements share no frequency range")
    return structure


def build_measured(
    s: StructureConfig, sweep: SweepConfig, base_dir: Path, warnings: list[str] | None = None
) -> tuple[tuple[Case, ...], tuple[float, float], NDArray[np.float64] | None, tuple[str, ...]]:
    """The cases of ``structure.frf_file``, ``frf_files`` or ``frf_by_spindle_speed``.

    Returns the cases (the MeasuredFRF or, with ``structure.fit``, its fitted model; or one
    case per measurement speed and the speed-consistent case), the measured range [rad/s]
    that the chatter grid defaults to and is clipped to, the speed-consistent nodes (the
    measurement speeds [rad/s], or None), and notes for the user (a dropped 0 Hz point, the
    fit error per term). The file readers' warnings (a UFF record that does not say what it
    holds) are appended to ``warnings``.
    """
    warnings = [] if warnings is None else warnings
    notes: list[str] = []
    if s.frf_by_spindle_speed is not None:
        family = _by_speed(s, sweep, base_dir, warnings, notes)
        cases = [
            Case("", f"{v / RPM:g}", float(v), structure=m)
            for v, m in zip(family.speeds, family.measurements, strict=True)
        ]
        cases.append(Case("", "spindle", None, family=family))
        return tuple(cases), family.freq_range, family.speeds, tuple(notes)
    field = "structure.frf_files" if s.frf_files is not None else "structure.frf_file"
    frf, label = _read(s.frf_file, s.frf_files, base_dir, "structure", warnings, notes)
    _check_range(float(frf.freq[0]), float(frf.freq[-1]), sweep, field, label)
    band = (float(frf.freq[0]), float(frf.freq[-1]))
    if s.fit is None:
        return (Case("", "", None, structure=frf),), band, None, tuple(notes)
    from lobes.fit import fit_structure

    fitted = fit_structure(frf, s.fit.modes, s.fit.tolerance, "structure.fit")
    return (Case("", "", None, structure=fitted),), band, None, (*notes, *fitted.report())
