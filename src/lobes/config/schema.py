"""Config models (pydantic, ``extra="forbid"``) and safe YAML loading with field paths.

Every key carries its unit in its name at this edge; the library below works in SI.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from lobes.config.design import DesignConfig
from lobes.config.simulation import OutputFeedbackConfig, SimulationConfig
from lobes.errors import InputError

__all__ = [
    "AmbSpindleConfig",
    "Config",
    "ControllerConfig",
    "CuttingConfig",
    "ModeConfig",
    "StructureConfig",
    "SweepConfig",
    "load_config",
    "parse_config",
]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


PositiveFloat = Annotated[float, Field(gt=0)]


class ModeConfig(_Model):
    frequency_hz: float = Field(gt=0, description="natural frequency [Hz]")
    damping_ratio: float = Field(gt=0, lt=1, description="modal damping ratio ζ [-]")
    stiffness_n_per_m: float = Field(gt=0, description="modal stiffness k at the tool [N/m]")


class ModesConfig(_Model):
    x: list[ModeConfig] = Field(default=[], description="modes in the feed direction x")
    y: list[ModeConfig] = Field(default=[], description="modes in the normal direction y")

    @model_validator(mode="after")
    def _some_mode(self) -> ModesConfig:
        if not self.x and not self.y:
            raise ValueError("give at least one mode in x or y")
        return self


class RotorConfig(_Model):
    mass_kg: float = Field(gt=0, description="rotor mass m [kg]")
    transverse_inertia_kgm2: float = Field(
        gt=0,
        description="transverse moment of inertia about the centre of mass J [kg m²]",
    )
    polar_inertia_kgm2: float = Field(
        gt=0, description="polar moment of inertia about the spin axis Jz [kg m²]"
    )


class BearingsConfig(_Model):
    a_position_m: float = Field(
        description="axial position of bearing A from the centre of mass [m]"
    )
    b_position_m: float = Field(
        description="axial position of bearing B from the centre of mass [m]"
    )
    displacement_stiffness_n_per_m: float | None = Field(
        default=None, gt=0, description="ks, magnitude of the negative stiffness per axis [N/m]"
    )
    current_stiffness_n_per_a: float | None = Field(
        default=None, gt=0, description="ki, force per control current per axis [N/A]"
    )
    air_gap_m: float | None = Field(default=None, gt=0, description="nominal air gap g0 [m]")
    bias_current_a: float | None = Field(default=None, gt=0, description="bias current i0 [A]")
    turns: int | None = Field(default=None, gt=0, description="coil turns per magnet N [-]")
    pole_area_m2: float | None = Field(default=None, gt=0, description="pole face area A [m²]")
    pole_angle_deg: float = Field(
        default=22.5, ge=0, lt=90, description="half angle between a pole pair and the axis α [deg]"
    )

    @model_validator(mode="after")
    def _one_form(self) -> BearingsConfig:
        given = (
            self.displacement_stiffness_n_per_m is not None,
            self.current_stiffness_n_per_a is not None,
        )
        physical = (self.air_gap_m, self.bias_current_a, self.turns, self.pole_area_m2)
        if any(given) and any(p is not None for p in physical):
            raise ValueError("give either ks and ki or the physical parameters, not both")
        if any(given) and not all(given):
            raise ValueError(
                "give both displacement_stiffness_n_per_m and current_stiffness_n_per_a"
            )
        if not any(given) and any(p is None for p in physical):
            raise ValueError(
                "give displacement_stiffness_n_per_m and current_stiffness_n_per_a, or "
                "air_gap_m, bias_current_a, turns and pole_area_m2"
            )
        if self.a_position_m == self.b_position_m:
            raise ValueError("bearings A and B are at the same position")
        return self


class SensorsConfig(_Model):
    a_position_m: float = Field(
        description="axial position of sensor A from the centre of mass [m]"
    )
    b_position_m: float = Field(
        description="axial position of sensor B from the centre of mass [m]"
    )

    @model_validator(mode="after")
    def _distinct(self) -> SensorsConfig:
        if self.a_position_m == self.b_position_m:
            raise ValueError("sensors A and B are at the same position")
        return self


class AmbSpindleConfig(_Model):
    rotor: RotorConfig
    bearings: BearingsConfig
    sensors: SensorsConfig | None = Field(
        default=None, description="sensor positions; default collocated with the bearings"
    )
    tool_position_m: float = Field(description="axial position of the tool point [m]")
    amplifier_bandwidth_hz: float | None = Field(
        default=None,
        gt=0,
        description="current-amplifier bandwidth (first order) [Hz]; none: ideal",
    )
    sensor_bandwidth_hz: float | None = Field(
        default=None,
        gt=0,
        description="displacement-sensor bandwidth (first order) [Hz]; none: ideal",
    )
    loop_delay_s: float = Field(default=0.0, ge=0, description="control-loop delay τ [s]")
    tool_modes: ModesConfig | None = Field(
        default=None,
        description="tool and holder modes relative to the spindle nose, milling frame, in "
        "series with the spindle (a light tool, rigidly clamped) [Hz, -, N/m]",
    )


class StructureConfig(_Model):
    modes: ModesConfig | None = Field(default=None, description="modal parameters at the tool")
    frf_file: str | None = Field(
        default=None, description="measured FRF CSV, relative to the config's folder [m/N]"
    )
    amb_spindle: AmbSpindleConfig | None = Field(default=None, description="AMB spindle model")

    @model_validator(mode="after")
    def _exactly_one(self) -> StructureConfig:
        n = sum(v is not None for v in (self.modes, self.frf_file, self.amb_spindle))
        if n != 1:
            raise ValueError(f"give exactly one of modes, frf_file, amb_spindle (got {n})")
        return self


class TargetConfig(_Model):
    frequency_hz: float = Field(gt=0, description="target natural frequency [Hz]")
    damping_ratio: float = Field(gt=0, lt=1.5, description="target damping ratio [-]")


class DecentralizedConfig(_Model):
    kp_a_per_m: float | None = Field(default=None, gt=0, description="proportional gain [A/m]")
    kd_as_per_m: float | None = Field(default=None, ge=0, description="derivative gain [A s/m]")
    ki_a_per_ms: float = Field(default=0.0, ge=0, description="integral gain [A/(m s)]")
    derivative_filter_hz: float | None = Field(
        default=None, gt=0, description="derivative roll-off frequency [Hz]; none: pure derivative"
    )
    translation: TargetConfig | None = Field(
        default=None, description="place the translational mode here instead of giving kp, kd"
    )

    @model_validator(mode="after")
    def _gains_or_target(self) -> DecentralizedConfig:
        explicit = self.kp_a_per_m is not None or self.kd_as_per_m is not None
        if explicit == (self.translation is not None):
            raise ValueError("give either kp_a_per_m and kd_as_per_m, or translation")
        if explicit and (self.kp_a_per_m is None or self.kd_as_per_m is None):
            raise ValueError("give both kp_a_per_m and kd_as_per_m")
        return self


class ModalGainsConfig(_Model):
    stiffness: float = Field(
        gt=0, description="modal stiffness [N/m] (translation) or [N m/rad] (tilt)"
    )
    damping: float = Field(ge=0, description="modal damping [N s/m] or [N m s/rad]")


class ModalConfig(_Model):
    translation: TargetConfig | ModalGainsConfig = Field(
        description="translational mode: {frequency_hz, damping_ratio} or {stiffness, damping}"
    )
    tilt: TargetConfig | ModalGainsConfig = Field(
        description="tilt mode: target {frequency_hz, damping_ratio} or {stiffness, damping}"
    )
    derivative_filter_hz: float | None = Field(
        default=None, gt=0, description="derivative roll-off frequency [Hz]; none: pure derivative"
    )


class ControllerConfig(_Model):
    name: str = Field(min_length=1, description="unique name, used in CSV and plots")
    decentralized: DecentralizedConfig | None = Field(default=None, description="decentralized PID")
    modal: ModalConfig | None = Field(default=None, description="modal decoupling")
    output_feedback_decoupling: OutputFeedbackConfig | None = Field(
        default=None,
        description="linear output-feedback decoupling (Li & Zeng (2023)) with a PD, fuzzy-PD or "
        "sliding-mode law per channel",
    )

    @model_validator(mode="after")
    def _one_kind(self) -> ControllerConfig:
        kinds = (self.decentralized, self.modal, self.output_feedback_decoupling)
        if sum(k is not None for k in kinds) != 1:
            raise ValueError("give exactly one of decentralized, modal, output_feedback_decoupling")
        return self


class CuttingConfig(_Model):
    teeth: int = Field(ge=1, description="number of teeth N [-]")
    kt_n_per_mm2: float = Field(gt=0, description="tangential cutting coefficient Kt [N/mm²]")
    kr: float = Field(ge=0, description="radial-to-tangential coefficient ratio Kr = Kn/Kt [-]")
    radial_immersion: float = Field(gt=0, le=1, description="radial depth over diameter a_e/D [-]")
    milling: Literal["down", "up"] = Field(default="down", description="down | up")


class RangeConfig(_Model):
    min: float = Field(gt=0, description="lowest value")
    max: float = Field(gt=0, description="highest value")
    points: int = Field(ge=2, description="number of grid points")

    @model_validator(mode="after")
    def _ordered(self) -> RangeConfig:
        if self.min >= self.max:
            raise ValueError(f"min ({self.min:g}) must be below max ({self.max:g})")
        return self


RotorSpeed = Annotated[float, Field(ge=0)] | Literal["spindle"]


class SweepConfig(_Model):
    method: Literal["zoa", "sdm"] = Field(default="zoa", description="zoa | sdm")
    spindle_speed_rpm: RangeConfig = Field(description="spindle-speed grid [rpm]")
    chatter_freq_hz: RangeConfig | None = Field(
        default=None, description="chatter-frequency grid [Hz] (zoa); default follows the structure"
    )
    lobes: int = Field(default=30, ge=1, description="zoa: lobe numbers k = 0 .. lobes-1")
    rotor_speeds_rpm: list[RotorSpeed] = Field(
        default=["spindle"],
        min_length=1,
        description="amb only: fixed rotor speeds [rpm], or 'spindle' (rotor = spindle speed)",
    )
    speed_consistent_nodes: int = Field(
        default=81,
        ge=2,
        description="amb with 'spindle': rotor speeds across the spindle range at which the "
        "FRF is computed; the boundary is interpolated between them [-]",
    )
    depth_max_mm: float = Field(
        default=10.0, gt=0, description="sdm: critical-depth search range [mm]"
    )
    sdm_steps: int = Field(
        default=160,
        ge=4,
        description="sdm: steps per tooth period, with Richardson extrapolation from half as "
        "many; 160 keeps the 1-DOF benchmark within 0.5% of the converged boundary [-]",
    )


class OutputConfig(_Model):
    dir: str = Field(default="out", description="output folder, relative to the working directory")
    lobes_depth_max_mm: float | None = Field(
        default=None,
        gt=0,
        description="deepest lobe point written to lobes.csv [mm]; default 3× the highest "
        "boundary value",
    )


class CheckConfig(_Model):
    sensitivity_zone_limits: tuple[float, float, float] = Field(
        default=(3.0, 4.0, 5.0),
        description="peak sensitivity |S| bounds of ISO 14839-3 zones A/B, B/C, C/D [-]",
    )

    @model_validator(mode="after")
    def _increasing(self) -> CheckConfig:
        a, b, c = self.sensitivity_zone_limits
        if not 1 <= a < b < c:
            raise ValueError("limits must increase and be at least 1")
        return self


class Config(_Model):
    name: str = Field(default="lobes", description="free text, used in titles")
    structure: StructureConfig
    controllers: list[ControllerConfig] | None = Field(
        default=None, description="amb_spindle only: one or more named controllers"
    )
    cutting: CuttingConfig
    sweep: SweepConfig
    output: OutputConfig = Field(default_factory=OutputConfig)
    check: CheckConfig = Field(default_factory=CheckConfig, description="`lobes check` options")
    simulation: SimulationConfig | None = Field(
        default=None, description="`lobes simulate`: the time-domain AMB scenario"
    )
    design: DesignConfig | None = Field(default=None, description="`lobes design`: the search")

    @model_validator(mode="after")
    def _controllers_match_structure(self) -> Config:
        amb = self.structure.amb_spindle is not None
        if amb and not self.controllers:
            raise ValueError("controllers: an amb_spindle needs at least one controller")
        if not amb and self.controllers:
            raise ValueError("controllers: only an amb_spindle structure takes controllers")
        names = [c.name for c in self.controllers or []]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"controllers: duplicate name {dup[0]!r}")
        if not amb and self.sweep.rotor_speeds_rpm != ["spindle"]:
            raise ValueError(
                "sweep.rotor_speeds_rpm: only an amb_spindle structure has a rotor speed"
            )
        return self


# --- YAML -------------------------------------------------------------------------------


class _Loader(yaml.SafeLoader):
    """Safe loader that reads ``2.5e5`` and ``1e-3`` as floats (YAML 1.1 wants a dot)."""


_FLOAT = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)
_Loader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:float"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))


def _node_lines(node: yaml.Node, path: tuple[Any, ...], out: dict[tuple[Any, ...], int]) -> None:
    """Record the 1-based line of every mapping key and sequence item under ``node``."""
    out[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            sub = (*path, key.value)
            _node_lines(value, sub, out)
            out[sub] = key.start_mark.line + 1
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _node_lines(item, (*path, i), out)


def _format_loc(loc: tuple[Any, ...]) -> str:
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += ("." if text else "") + str(part)
    return text or "config"


def _field_loc(loc: tuple[Any, ...], data: Any) -> tuple[Any, ...]:
    """Drop pydantic's union-member tags (e.g. ``TargetConfig``) from an error location."""
    out: list[Any] = []
    node = data
    for part in loc:
        if (isinstance(node, dict) and part in node) or (
            isinstance(node, list) and isinstance(part, int) and part < len(node)
        ):
            out.append(part)
            node = node[part]
        elif isinstance(node, dict | list) and not isinstance(part, int) and part[:1].isupper():
            continue  # a union member's name
        else:
            out.append(part)
            node = None
    return tuple(out)


def parse_config(text: str, source: str = "config") -> Config:
    """Validate YAML ``text``; errors name ``source``, the line and the field path."""
    try:
        node = yaml.compose(text, Loader=_Loader)
        data = yaml.load(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        line = f":{mark.line + 1}" if mark is not None else ""
        raise InputError(f"{source}{line}", f"YAML syntax: {exc.problem}") from None
    except yaml.YAMLError as exc:
        raise InputError(source, f"YAML: {exc}") from None
    if not isinstance(data, dict):
        raise InputError(source, "the config must be a YAML mapping of keys to values")
    lines: dict[tuple[Any, ...], int] = {}
    if node is not None:
        _node_lines(node, (), lines)
    try:
        return Config.model_validate(data)
    except ValidationError as exc:
        # A misspelled key also makes its correct spelling "missing": report the spelling.
        errors = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")
        err = errors[0]
        loc = _field_loc(tuple(err["loc"]), data)
        msg = err["msg"].removeprefix("Value error, ")
        field = _format_loc(loc)
        if msg.startswith("controllers:") or msg.startswith("sweep.rotor_speeds_rpm:"):
            field, _, msg = msg.partition(": ")
            loc = tuple(field.split("."))
        if err["type"] == "extra_forbidden":
            msg = "unknown key"
        elif "input" in err and not isinstance(err["input"], dict | list) and loc in lines:
            msg = f"{msg} (got {err['input']!r})"
        probe = loc
        while probe and probe not in lines:
            probe = probe[:-1]
        where = f"{source}:{lines[probe]}: {field}" if probe in lines else f"{source}: {field}"
        raise InputError(where, msg) from None


def load_config(path: str | Path) -> tuple[Config, Path]:
    """Read and validate a config file; returns the config and its folder."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(str(p), "config file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(str(p), f"cannot read the config: {exc}") from None
    return parse_config(text, str(p)), p.resolve().parent
