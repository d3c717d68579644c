"""Config for measured dynamics: per-term FRF files and a fitted modal model; their build.

``structure.frf_files: {xx|yy|xy|yx: {path, quantity}}`` and ``structure.fit: {modes}``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from lobes.errors import InputError
from lobes.io.measured import TermSource, read_measured_file, read_measured_terms
from lobes.structures import MeasuredFRF

if TYPE_CHECKING:
    from lobes.config.schema import StructureConfig, SweepConfig
    from lobes.fit import FittedStructure

__all__ = ["FitConfig", "FrfFilesConfig", "FrfTermConfig", "build_measured"]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class FrfTermConfig(_Model):
    path: str = Field(
        min_length=1,
        description="FRF file of this term (.uff/.unv UFF 58 or 58b, .frf text), relative to "
        "the config's folder",
    )
    quantity: Literal["receptance", "mobility", "accelerance"] | None = Field(
        default=None,
        description="what the file holds: receptance [m/N], mobility [m/(N s)] or accelerance "
        "[m/(N s²)]; default: what the file declares, else receptance",
    )


class FrfFilesConfig(_Model):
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


class FitConfig(_Model):
    modes: Literal["auto"] | int = Field(
        default="auto",
        description="modes (complex pole pairs) fitted per term, or 'auto': the fewest that "
        "reach the noise floor [-]",
    )
    tolerance: float = Field(
        default=0.1,
        gt=0,
        description="largest rms misfit allowed where Re G is below half its minimum (near the "
        "dominant modes), relative to that minimum [-]",
    )

    @model_validator(mode="after")
    def _count(self) -> FitConfig:
        if isinstance(self.modes, int) and not 1 <= self.modes <= 30:
            raise ValueError(f"modes must be 'auto' or 1..30 (got {self.modes})")
        return self


def _check_range(frf: MeasuredFRF, sweep: SweepConfig, field: str, label: str) -> None:
    r = sweep.chatter_freq_hz
    if r is None:
        return
    hz = 2 * np.pi
    if r.min * hz < frf.freq[0] * (1 - 1e-12) or r.max * hz > frf.freq[-1] * (1 + 1e-12):
        raise InputError(
            "sweep.chatter_freq_hz",
            f"{r.min:g}–{r.max:g} Hz lies outside the measured range "
            f"{frf.freq[0] / hz:g}–{frf.freq[-1] / hz:g} Hz of {label} ({field})",
        )


def build_measured(
    s: StructureConfig, sweep: SweepConfig, base_dir: Path
) -> tuple[MeasuredFRF | FittedStructure, tuple[float, float], tuple[str, ...]]:
    """The measured structure of ``structure.frf_file`` or ``structure.frf_files``.

    Returns the structure (a MeasuredFRF, or its fitted model with ``structure.fit``), the
    measured range [rad/s] that the chatter grid defaults to, and notes for the user (the fit
    error per term).
    """
    if s.frf_files is not None:
        files = s.frf_files
        sources = {
            k: TermSource(base_dir / t.path, t.path, t.quantity)
            for k in ("xx", "yy", "xy", "yx")
            if (t := getattr(files, k)) is not None
        }
        frf = read_measured_terms(sources, "structure.frf_files")
        field, label = "structure.frf_files", ", ".join(t.label for t in sources.values())
    else:
        assert s.frf_file is not None
        frf = read_measured_file(base_dir / s.frf_file, s.frf_file)
        field, label = "structure.frf_file", s.frf_file
    _check_range(frf, sweep, field, label)
    band = (float(frf.freq[0]), float(frf.freq[-1]))
    if s.fit is None:
        return frf, band, ()
    from lobes.fit import fit_structure

    fitted = fit_structure(frf, s.fit.modes, s.fit.tolerance, "structure.fit")
    return fitted, band, fitted.report()
