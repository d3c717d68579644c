"""Config models (pydantic): strict, bounded numbers with the unit in every key's name.

Every key carries its unit in its name at this edge; the library below works in SI. Every
number has a range where the arithmetic below holds (written into its description); sizes
that cannot fit are refused here, for every command (:mod:`lobes.config.limits`).

This module holds the top-level :class:`Config`, the structure's choice of model, and the
output, check and machine sections; the other sections live in their own modules:
:mod:`~lobes.config.schema_modes`, :mod:`~lobes.config.schema_rotor`,
:mod:`~lobes.config.schema_amb`, :mod:`~lobes.config.schema_controller`,
:mod:`~lobes.config.schema_cutting`, :mod:`~lobes.config.schema_sweep`,
:mod:`~lobes.config.measured`, :mod:`~lobes.config.simulation` and
:mod:`~lobes.config.design`. YAML loading lives in :mod:`lobes.config.load`;
``load_config`` and ``parse_config`` are re-exported here.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Field, PrivateAttr, model_validator

from lobes.config import limits
from lobes.config.base import ConfigModel, FieldError, Real, bounded
from lobes.config.design import DesignConfig
from lobes.config.measured import FitConfig, FrfBySpeed, FrfFilesConfig
from lobes.config.schema_amb import AmbSpindleConfig
from lobes.config.schema_controller import ControllerConfig
from lobes.config.schema_cutting import CuttingConfig
from lobes.config.schema_modes import ModesConfig
from lobes.config.schema_sweep import SweepConfig
from lobes.config.simulation import SimulationConfig

__all__ = [
    "CheckConfig",
    "Config",
    "MachineConfig",
    "OutputConfig",
    "StructureConfig",
    "load_config",
    "parse_config",
]


class StructureConfig(ConfigModel):
    modes: ModesConfig | None = Field(default=None, description="modal parameters at the tool")
    frf_file: str | None = Field(
        default=None,
        description="measured FRF [m/N] by suffix: .csv, .uff/.unv (UFF 58/58b), relative to "
        "the config's folder",
    )
    frf_files: FrfFilesConfig | None = Field(
        default=None, description="measured FRF, one file per term {xx, yy, xy, yx}"
    )
    fit: FitConfig | None = Field(
        default=None, description="fit a modal model to the measured FRF (for sdm, verify)"
    )
    frf_by_spindle_speed: FrfBySpeed | None = Field(
        default=None, description="measured FRFs at several spindle speeds (speed-consistent)"
    )
    amb_spindle: AmbSpindleConfig | None = Field(default=None, description="AMB spindle model")

    @model_validator(mode="after")
    def _exactly_one(self) -> StructureConfig:
        kinds = (self.modes, self.frf_file, self.frf_files, self.frf_by_spindle_speed)
        n = sum(v is not None for v in (*kinds, self.amb_spindle))
        if n != 1:
            raise ValueError(
                "give exactly one of modes, frf_file, frf_files, frf_by_spindle_speed, "
                f"amb_spindle (got {n})"
            )
        if self.fit is not None and self.frf_file is None and self.frf_files is None:
            raise ValueError("fit needs a measured FRF (frf_file or frf_files)")
        return self


class OutputConfig(ConfigModel):
    dir: str = Field(default="out", description="output folder, relative to the working directory")
    lobes_depth_max_mm: Real | None = bounded(
        1e-6,
        1e6,
        "deepest lobe point written to lobes.csv [mm]; default 3× the highest boundary value",
        default=None,
    )


ZoneLimit = Annotated[Real, Field(ge=1, le=1e6)]


class CheckConfig(ConfigModel):
    sensitivity_zone_limits: tuple[ZoneLimit, ZoneLimit, ZoneLimit] = Field(
        default=(3.0, 4.0, 5.0),
        description="peak sensitivity |S| bounds of ISO 14839-3 zones A/B, B/C, C/D [-]; 1 to 1e6",
    )

    @model_validator(mode="after")
    def _increasing(self) -> CheckConfig:
        a, b, c = self.sensitivity_zone_limits
        if not 1 <= a < b < c:
            raise ValueError("limits must increase and be at least 1")
        return self


class MachineConfig(ConfigModel):
    power_kw: Real | None = bounded(
        0, 1e5, "spindle power available for cutting [kW]", default=None, open_lo=True
    )
    torque_nm: Real | None = bounded(
        0, 1e6, "spindle torque available for cutting [N·m]", default=None, open_lo=True
    )


class Config(ConfigModel):
    name: str = Field(default="lobes", description="free text, used in titles")
    structure: StructureConfig
    controllers: list[ControllerConfig] | None = Field(
        default=None, description="amb_spindle only: one or more named controllers"
    )
    cutting: CuttingConfig
    sweep: SweepConfig
    machine: MachineConfig | None = Field(
        default=None, description="recommendations: the spindle's power and torque limits"
    )
    output: OutputConfig = Field(default_factory=OutputConfig)
    check: CheckConfig = Field(default_factory=CheckConfig, description="`lobes check` options")
    simulation: SimulationConfig | None = Field(
        default=None, description="`lobes simulate`: the time-domain AMB scenario"
    )
    design: DesignConfig | None = Field(default=None, description="`lobes design`: the search")
    # Where the config was read from: the source name and the line of each field path, set
    # by parse_config, so that errors found later name `file:line: field`.
    _origin: tuple[str, dict[tuple[Any, ...], int]] | None = PrivateAttr(default=None)

    def __eq__(self, other: object) -> bool:
        """Equal settings are equal configs, wherever they were read from."""
        if not isinstance(other, Config):
            return NotImplemented
        return self.__dict__ == other.__dict__

    __hash__ = ConfigModel.__hash__

    @model_validator(mode="after")
    def _controllers_match_structure(self) -> Config:
        amb = self.structure.amb_spindle is not None
        if amb and not self.controllers:
            raise FieldError("controllers", "an amb_spindle needs at least one controller")
        if not amb and self.controllers:
            raise FieldError("controllers", "only an amb_spindle structure takes controllers")
        names = [c.name for c in self.controllers or []]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise FieldError("controllers", f"duplicate name {dup[0]!r}")
        if not amb and self.sweep.rotor_speeds_rpm != ["spindle"]:
            raise FieldError(
                "sweep.rotor_speeds_rpm", "only an amb_spindle structure has a rotor speed"
            )
        return self

    @model_validator(mode="after")
    def _machine_needs_feed(self) -> Config:
        if self.machine is not None and self.cutting.feed_per_tooth_mm is None:
            raise FieldError(
                "cutting.feed_per_tooth_mm",
                "missing: machine limits are for recommendations, which need the feed per "
                "tooth and cutting.tool_diameter_mm",
            )
        return self

    @model_validator(mode="after")
    def _fits(self) -> Config:
        sw = self.sweep
        n_ctrl = len(self.controllers or []) or 1
        cases = n_ctrl * len(sw.rotor_speeds_rpm)
        try:
            limits.check_sweep_memory(
                cases, sw.spindle_speed_rpm.points, sw.chatter_points, sw.lobes
            )
        except FieldError as exc:
            raise FieldError("sweep", str(exc)) from None
        if self.simulation is not None:
            try:
                limits.check_simulation_memory(self.simulation.samples, n_ctrl)
            except FieldError as exc:
                raise FieldError(f"simulation.{exc.field}", str(exc)) from None
        return self

    def size_warnings(self, method: str | None = None) -> list[str]:
        """Things that fit but take long: an SDM sweep of more than an hour, a
        multi-frequency sweep of more than ten minutes. ``method``: the method that runs
        (what ``sweep.method: auto`` chose), default ``sweep.method``."""
        sw = self.sweep
        method = method or sw.method
        cases = (len(self.controllers or []) or 1) * len(sw.rotor_speeds_rpm)
        if method == "multi_frequency":
            points = sw.spindle_speed_rpm.points
            low, high = limits.multi_frequency_minutes(points, sw.harmonics, cases)
            if high <= limits.MF_WARN_MINUTES:
                return []
            return [
                f"sweep.method: multi_frequency with {sw.harmonics} harmonics × {points} "
                f"speeds × {cases} case(s) may take {low:.2g}–{high:.3g} min (the cost per "
                "speed depends on the structure); fewer spindle speeds, or sweep.method: zoa "
                "for a first look"
            ]
        if method != "sdm":
            return []
        hours = limits.sdm_hours(sw.spindle_speed_rpm.points, sw.sdm_steps, cases)
        if hours <= limits.SDM_WARN_HOURS:
            return []
        return [
            f"sweep.sdm_steps: {sw.sdm_steps} steps × {sw.spindle_speed_rpm.points} speeds × "
            f"{cases} case(s) may take about {hours:.3g} h on one core"
        ]


# Loading lives in lobes.config.load, which imports this module only when it runs.
from lobes.config.load import load_config, parse_config  # noqa: E402
