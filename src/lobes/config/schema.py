"""Config models (pydantic): strict, bounded numbers with the unit in every key's name.

Every key carries its unit in its name at this edge; the library below works in SI. Every
number has a range where the arithmetic below holds (written into its description); sizes
that cannot fit are refused here, for every command (:mod:`lobes.config.limits`). YAML
loading lives in :mod:`lobes.config.load`; ``load_config`` and ``parse_config`` are
re-exported here.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, PrivateAttr, model_validator

from lobes.config import limits
from lobes.config.base import ConfigModel, Count, FieldError, Real, bounded
from lobes.config.design import DesignConfig
from lobes.config.measured import FitConfig, FrfBySpeed, FrfFilesConfig
from lobes.config.simulation import OutputFeedbackConfig, SimulationConfig

__all__ = [
    "AmbSpindleConfig",
    "Config",
    "ControllerConfig",
    "CuttingConfig",
    "FilterConfig",
    "MachineConfig",
    "ModeConfig",
    "StructureConfig",
    "SweepConfig",
    "TransferFunctionConfig",
    "load_config",
    "parse_config",
]

# Ranges shared by many fields: wide enough for any machine tool, narrow enough that the
# products and squares below stay finite and well above round-off.
F_MIN, F_MAX = 1e-3, 1e6  # frequency [Hz]
RPM_MAX = 1e6  # speed [rpm]; RangeConfig's F_MAX bounds the spindle speeds alike
K_MIN, K_MAX = 1e-3, 1e12  # stiffness [N/m], [N m/rad]
X_MAX = 10.0  # axial position from the centre of mass [m]
MODAL_DAMPING = 0.005  # of a flexible rotor's bending modes: steel shafts with fits, 0.5–2%
ZETA_MIN = 1e-10  # damping ratio: light damping (issue of ζ = 1e-9) stays representable


class ModeConfig(ConfigModel):
    frequency_hz: Real = bounded(F_MIN, F_MAX, "natural frequency [Hz]")
    damping_ratio: Real = bounded(ZETA_MIN, 1, "modal damping ratio ζ [-]", open_hi=True)
    stiffness_n_per_m: Real = bounded(K_MIN, K_MAX, "modal stiffness k at the tool [N/m]")


class ModesConfig(ConfigModel):
    x: list[ModeConfig] = Field(default=[], description="modes in the feed direction x")
    y: list[ModeConfig] = Field(default=[], description="modes in the normal direction y")

    @model_validator(mode="after")
    def _some_mode(self) -> ModesConfig:
        if not self.x and not self.y:
            raise ValueError("give at least one mode in x or y")
        return self


class MaterialConfig(ConfigModel):
    youngs_modulus_pa: Real = bounded(1e6, 1e13, "Young's modulus E of the shaft [Pa]")
    density_kg_m3: Real = bounded(1, 1e5, "density ρ of the shaft [kg/m³]")
    poisson_ratio: Real = bounded(
        -1,
        0.5,
        "Poisson's ratio ν [-] (shear modulus and shear coefficient)",
        open_lo=True,
        open_hi=True,
    )


class SectionConfig(ConfigModel):
    z_start_m: Real = bounded(-X_MAX, X_MAX, "axial start of the section along the shaft [m]")
    z_end_m: Real = bounded(-X_MAX, X_MAX, "axial end of the section along the shaft [m]")
    outer_diameter_m: Real = bounded(0, 10, "outer diameter [m]", open_lo=True)
    inner_diameter_m: Real = bounded(0, 10, "bore diameter [m]; 0: solid", default=0.0)

    @model_validator(mode="after")
    def _shape(self) -> SectionConfig:
        if self.z_end_m <= self.z_start_m:
            raise FieldError(
                "z_end_m", f"must be beyond z_start_m ({self.z_start_m:g} m), got {self.z_end_m:g}"
            )
        if self.inner_diameter_m >= self.outer_diameter_m:
            raise FieldError(
                "inner_diameter_m",
                f"must be below outer_diameter_m ({self.outer_diameter_m:g} m), got "
                f"{self.inner_diameter_m:g}",
            )
        return self


class ShaftConfig(ConfigModel):
    material: MaterialConfig = Field(description="shaft material {E [Pa], ρ [kg/m³], ν [-]}")
    sections: list[SectionConfig] = Field(
        min_length=1,
        description="cylindrical sections, contiguous, from the rear end to the nose [m]",
    )

    @model_validator(mode="after")
    def _contiguous(self) -> ShaftConfig:
        secs = self.sections
        span = secs[-1].z_end_m - secs[0].z_start_m
        for k in range(1, len(secs)):
            gap = secs[k].z_start_m - secs[k - 1].z_end_m
            if abs(gap) > 1e-9 * abs(span):
                what = "overlaps" if gap < 0 else "leaves a gap after"
                raise FieldError(
                    f"sections[{k}].z_start_m",
                    f"{secs[k].z_start_m:g} m {what} sections[{k - 1}] (ends at "
                    f"{secs[k - 1].z_end_m:g} m); sections must be contiguous, rear to nose",
                )
        return self

    @property
    def ends(self) -> tuple[float, float]:
        """Rear and nose end along the shaft [m]."""
        return self.sections[0].z_start_m, self.sections[-1].z_end_m

    def off(self, position: float) -> str | None:
        """Why ``position`` [m] is off the shaft, or None."""
        lo, hi = self.ends
        tol = 1e-9 * (hi - lo)
        if lo - tol <= position <= hi + tol:
            return None
        return f"{position:g} m is off the shaft, which spans {lo:g}..{hi:g} m"


class DiskConfig(ConfigModel):
    position_m: Real = bounded(
        -X_MAX, X_MAX, "axial position of the disk's centre along the shaft [m]"
    )
    mass_kg: Real = bounded(0, 1e5, "disk mass [kg]")
    transverse_inertia_kgm2: Real = bounded(
        0, 1e5, "transverse moment of inertia about the disk's own centre [kg m²]"
    )
    polar_inertia_kgm2: Real = bounded(
        0, 1e5, "polar moment of inertia about the spin axis [kg m²]"
    )


class RotorConfig(ConfigModel):
    mass_kg: Real | None = bounded(1e-3, 1e5, "rigid rotor: mass m [kg]", default=None)
    transverse_inertia_kgm2: Real | None = bounded(
        1e-9,
        1e5,
        "rigid rotor: transverse moment of inertia about the centre of mass J [kg m²]",
        default=None,
    )
    polar_inertia_kgm2: Real | None = bounded(
        1e-9,
        1e5,
        "rigid rotor: polar moment of inertia about the spin axis Jz [kg m²]",
        default=None,
    )
    shaft: ShaftConfig | None = Field(
        default=None,
        description="flexible rotor: the shaft's geometry and material (instead of mass_kg "
        "and the inertias); every axial position is then along the shaft's own axis",
    )
    disks: list[DiskConfig] | None = Field(
        default=None, description="with shaft: rigid bodies fixed on it (motor rotor, holder)"
    )
    modal_file: str | None = Field(
        default=None,
        min_length=1,
        description="flexible rotor from another FE code: a modal rotor file (YAML: rigid-body "
        "mass properties, stations, bending modes with their shapes there, optional "
        "gyroscopic matrix), relative to the config's folder; every axial position is then "
        "along the file's axis and must be one of its stations",
    )
    modal_damping_ratio: Real | None = bounded(
        0,
        1,
        f"with shaft: damping ratio ζ of every bending mode [-]; with modal_file: of each mode "
        f"the file gives none; default {MODAL_DAMPING:g}",
        default=None,
        open_hi=True,
    )

    @property
    def bending_damping_ratio(self) -> float:
        """``modal_damping_ratio`` or its default [-]."""
        z = self.modal_damping_ratio
        return MODAL_DAMPING if z is None else z

    @model_validator(mode="after")
    def _one_form(self) -> RotorConfig:
        rigid = {
            k: getattr(self, k)
            for k in ("mass_kg", "transverse_inertia_kgm2", "polar_inertia_kgm2")
        }
        given = [k for k, v in rigid.items() if v is not None]
        if self.modal_file is not None:
            if given or self.shaft is not None:
                raise FieldError(
                    "modal_file",
                    "give one of mass_kg and the inertias (a rigid rotor), shaft (a flexible "
                    "one) or modal_file (modal data), not several",
                )
            if self.disks is not None:
                raise FieldError("disks", "belongs to a shaft: a modal rotor file has its disks")
            return self
        if self.shaft is not None:
            if given:
                raise FieldError(
                    given[0],
                    "give either mass_kg, transverse_inertia_kgm2 and polar_inertia_kgm2 (a rigid "
                    "rotor) or shaft (a flexible one), not both",
                )
            for k, d in enumerate(self.disks or []):
                why = self.shaft.off(d.position_m)
                if why is not None:
                    raise FieldError(f"disks[{k}].position_m", f"the disk at {why}")
            return self
        for key, needs in (("disks", "shaft"), ("modal_damping_ratio", "shaft or modal_file")):
            if getattr(self, key) is not None:
                raise FieldError(key, f"belongs to a flexible rotor: give rotor.{needs} too")
        missing = [k for k, v in rigid.items() if v is None]
        if missing:
            raise FieldError(
                missing[0],
                "give mass_kg, transverse_inertia_kgm2 and polar_inertia_kgm2 (a rigid rotor), "
                "shaft (a flexible one) or modal_file (modal data)",
            )
        return self


class BearingsConfig(ConfigModel):
    a_position_m: Real = bounded(
        -X_MAX,
        X_MAX,
        "axial position of bearing A from the centre of mass (with rotor.shaft: on the shaft) [m]",
    )
    b_position_m: Real = bounded(
        -X_MAX,
        X_MAX,
        "axial position of bearing B from the centre of mass (with rotor.shaft: on the shaft) [m]",
    )
    displacement_stiffness_n_per_m: Real | None = bounded(
        K_MIN, K_MAX, "ks, magnitude of the negative stiffness per axis [N/m]", default=None
    )
    current_stiffness_n_per_a: Real | None = bounded(
        1e-3, 1e6, "ki, force per control current per axis [N/A]", default=None
    )
    air_gap_m: Real | None = bounded(1e-6, 0.1, "nominal air gap g0 [m]", default=None)
    bias_current_a: Real | None = bounded(1e-3, 1e3, "bias current i0 [A]", default=None)
    turns: Count | None = Field(
        default=None, ge=1, le=100_000, description="coil turns per magnet N [-]; 1 to 1e5"
    )
    pole_area_m2: Real | None = bounded(1e-8, 1.0, "pole face area A [m²]", default=None)
    pole_angle_deg: Real = bounded(
        0, 90, "half angle between a pole pair and the axis α [deg]", default=22.5, open_hi=True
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


class SensorsConfig(ConfigModel):
    a_position_m: Real = bounded(
        -X_MAX,
        X_MAX,
        "axial position of sensor A from the centre of mass (with rotor.shaft: on the shaft) [m]",
    )
    b_position_m: Real = bounded(
        -X_MAX,
        X_MAX,
        "axial position of sensor B from the centre of mass (with rotor.shaft: on the shaft) [m]",
    )

    @model_validator(mode="after")
    def _distinct(self) -> SensorsConfig:
        if self.a_position_m == self.b_position_m:
            raise ValueError("sensors A and B are at the same position")
        return self


class AmbSpindleConfig(ConfigModel):
    rotor: RotorConfig
    bearings: BearingsConfig
    sensors: SensorsConfig | None = Field(
        default=None, description="sensor positions; default collocated with the bearings"
    )
    tool_position_m: Real = bounded(
        -X_MAX,
        X_MAX,
        "axial position of the tool point from the centre of mass (with rotor.shaft: along "
        "the shaft) [m]",
    )
    amplifier_bandwidth_hz: Real | None = bounded(
        F_MIN, F_MAX, "current-amplifier bandwidth (first order) [Hz]; none: ideal", default=None
    )
    sensor_bandwidth_hz: Real | None = bounded(
        F_MIN,
        F_MAX,
        "displacement-sensor bandwidth (first order) [Hz]; none: ideal",
        default=None,
    )
    loop_delay_s: Real = bounded(0, 1, "control-loop delay τ [s]", default=0.0)
    tool_modes: ModesConfig | None = Field(
        default=None,
        description="tool and holder modes relative to the spindle nose, milling frame, in "
        "series with the spindle (a light tool, rigidly clamped) [Hz, -, N/m]",
    )

    @model_validator(mode="after")
    def _on_the_shaft(self) -> AmbSpindleConfig:
        shaft = self.rotor.shaft
        if shaft is None:
            return self
        b, s = self.bearings, self.sensors
        places = [
            ("bearings.a_position_m", "bearing A", b.a_position_m),
            ("bearings.b_position_m", "bearing B", b.b_position_m),
            ("tool_position_m", "the tool point", self.tool_position_m),
        ]
        if s is not None:
            places += [
                ("sensors.a_position_m", "sensor A", s.a_position_m),
                ("sensors.b_position_m", "sensor B", s.b_position_m),
            ]
        for field, name, z in places:
            why = shaft.off(z)
            if why is not None:
                raise FieldError(field, f"{name} at {why}")
        return self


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


class TargetConfig(ConfigModel):
    frequency_hz: Real = bounded(F_MIN, F_MAX, "target natural frequency [Hz]")
    damping_ratio: Real = bounded(ZETA_MIN, 1.5, "target damping ratio [-]", open_hi=True)


class DecentralizedConfig(ConfigModel):
    kp_a_per_m: Real | None = bounded(1e-6, 1e12, "proportional gain [A/m]", default=None)
    kd_as_per_m: Real | None = bounded(0, 1e9, "derivative gain [A s/m]", default=None)
    ki_a_per_ms: Real = bounded(0, 1e15, "integral gain [A/(m s)]", default=0.0)
    derivative_filter_hz: Real | None = bounded(
        F_MIN, F_MAX, "derivative roll-off frequency [Hz]; none: pure derivative", default=None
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


class ModalGainsConfig(ConfigModel):
    stiffness: Real = bounded(
        K_MIN, K_MAX, "modal stiffness [N/m] (translation) or [N m/rad] (tilt)"
    )
    damping: Real = bounded(0, 1e9, "modal damping [N s/m] or [N m s/rad]")


class ModalConfig(ConfigModel):
    translation: TargetConfig | ModalGainsConfig = Field(
        description="translational mode: {frequency_hz, damping_ratio} or {stiffness, damping}"
    )
    tilt: TargetConfig | ModalGainsConfig = Field(
        description="tilt mode: target {frequency_hz, damping_ratio} or {stiffness, damping}"
    )
    derivative_filter_hz: Real | None = bounded(
        F_MIN, F_MAX, "derivative roll-off frequency [Hz]; none: pure derivative", default=None
    )


class NotchConfig(ConfigModel):
    frequency_hz: Real = bounded(F_MIN, F_MAX, "centre frequency [Hz]")
    width_hz: Real = bounded(
        0,
        F_MAX,
        "−3 dB width [Hz] (of the infinitely deep notch), below 2×frequency_hz",
        open_lo=True,
    )
    depth_db: Real = bounded(0, 300, "attenuation at the centre [dB]", open_lo=True)

    @model_validator(mode="after")
    def _width_below_twice_frequency(self) -> NotchConfig:
        if self.width_hz >= 2 * self.frequency_hz:
            raise FieldError(
                "width_hz",
                f"must be below 2×frequency_hz ({2 * self.frequency_hz:g} Hz: pole damping "
                f"ratio width/(2·frequency) below 1), got {self.width_hz:g}",
            )
        return self


class LowPassConfig(ConfigModel):
    frequency_hz: Real = bounded(F_MIN, F_MAX, "corner (natural) frequency [Hz]")
    damping_ratio: Real = bounded(0, 100, "damping ratio ζ [-]", open_lo=True)


class LeadLagConfig(ConfigModel):
    zero_hz: Real = bounded(F_MIN, F_MAX, "zero frequency [Hz]")
    pole_hz: Real = bounded(F_MIN, F_MAX, "pole frequency [Hz]")


class FilterConfig(ConfigModel):
    notch: NotchConfig | None = Field(
        default=None, description="notch {frequency_hz, width_hz, depth_db}"
    )
    low_pass: LowPassConfig | None = Field(
        default=None, description="second-order low pass {frequency_hz, damping_ratio}"
    )
    lead_lag: LeadLagConfig | None = Field(default=None, description="lead-lag {zero_hz, pole_hz}")

    @model_validator(mode="after")
    def _one_kind(self) -> FilterConfig:
        if sum(k is not None for k in (self.notch, self.low_pass, self.lead_lag)) != 1:
            raise ValueError("give exactly one of notch, low_pass, lead_lag per filter")
        return self


# Degree at most 20 and |coefficient| at most 1e30: s^20 at 1e6 rad/s times 1e30 is 1e150,
# far from overflow.
MAX_TF_COEFFICIENTS = 21
TF_COEFFICIENT_MAX = 1e30
Coefficient = Annotated[Real, Field(ge=-TF_COEFFICIENT_MAX, le=TF_COEFFICIENT_MAX)]


class TransferFunctionConfig(ConfigModel):
    numerator: list[Coefficient] = Field(
        min_length=1,
        max_length=MAX_TF_COEFFICIENTS,
        description="coefficients of the numerator in powers of s, highest first [A/m s^k]; "
        f"1 to {MAX_TF_COEFFICIENTS}, each ≥ -1e30, ≤ 1e30",
    )
    denominator: list[Coefficient] = Field(
        min_length=1,
        max_length=MAX_TF_COEFFICIENTS,
        description="coefficients of the denominator in powers of s, highest first [s^k]; "
        f"1 to {MAX_TF_COEFFICIENTS}, each ≥ -1e30, ≤ 1e30",
    )

    @model_validator(mode="after")
    def _proper(self) -> TransferFunctionConfig:
        if self.denominator[0] == 0:
            raise FieldError(
                "denominator", "the leading coefficient is zero: drop it (highest power first)"
            )
        num = self.numerator
        first = next((k for k, v in enumerate(num) if v != 0), len(num) - 1)
        deg_num, deg_den = len(num) - 1 - first, len(self.denominator) - 1
        if deg_num > deg_den:
            raise FieldError(
                "numerator",
                f"improper transfer function: numerator degree {deg_num} above denominator "
                f"degree {deg_den} (a controller must be proper)",
            )
        return self


class ControllerConfig(ConfigModel):
    name: str = Field(min_length=1, description="unique name, used in CSV and plots")
    decentralized: DecentralizedConfig | None = Field(default=None, description="decentralized PID")
    modal: ModalConfig | None = Field(default=None, description="modal decoupling")
    output_feedback_decoupling: OutputFeedbackConfig | None = Field(
        default=None,
        description="linear output-feedback decoupling (Li & Zeng (2023)) with a PD, fuzzy-PD or "
        "sliding-mode law per channel",
    )
    transfer_function: TransferFunctionConfig | None = Field(
        default=None,
        description="C(s) [A/m] on each bearing axis: {numerator, denominator}, proper",
    )
    filters: list[FilterConfig] = Field(
        default=[],
        description="in series with each bearing axis's output, in list order: notch, low_pass, "
        "lead_lag",
    )

    @model_validator(mode="after")
    def _one_kind(self) -> ControllerConfig:
        kinds = (
            self.decentralized,
            self.modal,
            self.output_feedback_decoupling,
            self.transfer_function,
        )
        if sum(k is not None for k in kinds) != 1:
            raise ValueError(
                "give exactly one of decentralized, modal, output_feedback_decoupling, "
                "transfer_function"
            )
        return self


PitchAngle = Annotated[Real, Field(gt=0, lt=360)]
RunoutOffset = Annotated[Real, Field(ge=-1e4, le=1e4)]


class CuttingConfig(ConfigModel):
    teeth: Count = Field(ge=1, le=100, description="number of teeth N [-]; 1 to 100")
    kt_n_per_mm2: Real = bounded(1e-3, 1e5, "tangential cutting coefficient Kt [N/mm²]")
    kr: Real = bounded(0, 1e3, "radial-to-tangential coefficient ratio Kr = Kn/Kt [-]")
    radial_immersion: Real = bounded(1e-6, 1, "radial depth over diameter a_e/D [-]")
    milling: Literal["down", "up"] = Field(default="down", description="down | up")
    tool_diameter_mm: Real | None = bounded(
        0,
        1e4,
        "tool diameter D [mm]; needed with feed_per_tooth_mm and process_damping_n_per_m",
        default=None,
        open_lo=True,
    )
    feed_per_tooth_mm: Real | None = bounded(
        0,
        100,
        "feed per tooth f_z [mm]; with tool_diameter_mm, `lobes sweep` writes recommendations.csv",
        default=None,
        open_lo=True,
    )

    process_damping_n_per_m: Real = bounded(
        0,
        1e12,
        "process-damping coefficient C [N/m]: force −C·b·v_n/V on each engaged tooth, "
        "V = π·D·n the cutting speed; needs tool_diameter_mm; 0 (default) switches it off",
        default=0.0,
    )

    helix_angle_deg: Real = bounded(
        0,
        60,
        "helix angle β [deg]; needs tool_diameter_mm; 0 (default): straight teeth",
        default=0.0,
        open_hi=True,
    )
    pitch_angles_deg: list[PitchAngle] | None = Field(
        default=None,
        description="pitch angle of each tooth [deg], from tooth j to tooth j+1 in the "
        "direction of rotation; one per tooth, each > 0 and < 360, summing to 360; default uniform "
        "360/teeth",
    )
    runout_um: list[RunoutOffset] | None = Field(
        default=None,
        description="radial offset of each tooth's edge [µm], one per tooth, each within "
        "±10000; needs tool_diameter_mm and feed_per_tooth_mm; default none",
    )

    @model_validator(mode="after")
    def _feed_with_diameter(self) -> CuttingConfig:
        if self.feed_per_tooth_mm is not None and self.tool_diameter_mm is None:
            raise FieldError(
                "tool_diameter_mm", "missing: feed_per_tooth_mm needs the tool diameter"
            )
        if self.helix_angle_deg > 0 and self.tool_diameter_mm is None:
            raise FieldError("tool_diameter_mm", "missing: helix_angle_deg needs the tool diameter")
        if self.pitch_angles_deg is not None:
            p = self.pitch_angles_deg
            if len(p) != self.teeth:
                raise FieldError(
                    "pitch_angles_deg", f"{len(p)} angles given for {self.teeth} teeth"
                )
            if abs(sum(p) - 360.0) > 1e-6:
                raise FieldError(
                    "pitch_angles_deg", f"the pitch angles sum to {sum(p):g} deg, not 360"
                )
        if self.runout_um is not None:
            r = self.runout_um
            if len(r) != self.teeth:
                raise FieldError("runout_um", f"{len(r)} offsets given for {self.teeth} teeth")
            if self.tool_diameter_mm is None:
                raise FieldError("tool_diameter_mm", "missing: runout_um needs the tool diameter")
            if self.feed_per_tooth_mm is None:
                raise FieldError(
                    "feed_per_tooth_mm",
                    "missing: runout_um needs the feed per tooth (it decides which tooth cuts)",
                )
        return self


class SpeedVariationConfig(ConfigModel):
    amplitude_ratio: Real = bounded(0, 1, "speed amplitude over the mean speed [-]", open_hi=True)
    frequency_ratio: Real = bounded(
        0, 1, "modulation frequency over the mean spindle speed (rev/s) [-]", open_lo=True
    )
    waveform: Literal["sine", "triangle"] = Field(default="sine", description="sine | triangle")


class RangeConfig(ConfigModel):
    min: Real = bounded(F_MIN, F_MAX, "lowest value [Hz] or [rpm]")
    max: Real = bounded(F_MIN, F_MAX, "highest value [Hz] or [rpm]")
    points: Count = Field(
        ge=2, description=f"number of grid points; 2 to {limits.MAX_GRID_POINTS:g}"
    )

    @model_validator(mode="after")
    def _ordered(self) -> RangeConfig:
        if self.min >= self.max:
            raise ValueError(f"min ({self.min:g}) must be below max ({self.max:g})")
        return self


RotorSpeed = Annotated[Real, Field(ge=0, le=RPM_MAX)] | Literal["spindle"]


class SweepConfig(ConfigModel):
    method: Literal["auto", "zoa", "sdm", "multi_frequency"] = Field(
        default="auto",
        description="auto | zoa | sdm | multi_frequency (Budak & Altintas 1998; Merdol & "
        "Altintas 2004); auto: zoa at cutting.radial_immersion 0.2 and above, sdm below "
        "(multi_frequency for a measured FRF without structure.fit)",
    )
    spindle_speed_rpm: RangeConfig = Field(description="spindle-speed grid [rpm]")
    chatter_freq_hz: RangeConfig | None = Field(
        default=None, description="chatter-frequency grid [Hz] (zoa); default follows the structure"
    )
    lobes: Count = Field(
        default=30,
        ge=1,
        description=f"zoa: lobe numbers k = 0 .. lobes-1; 1 to {limits.MAX_LOBES}",
    )
    rotor_speeds_rpm: list[RotorSpeed] = Field(
        default=["spindle"],
        min_length=1,
        description="amb only: fixed rotor speeds [rpm], 0 to 1e6, or 'spindle' (rotor = "
        "spindle speed)",
    )
    speed_consistent_nodes: Count = Field(
        default=81,
        ge=2,
        description="amb with 'spindle': rotor speeds across the spindle range at which the "
        "FRF is computed; the boundary is interpolated between them [-]; 2 to "
        f"{limits.MAX_CONSISTENT_NODES}",
    )
    depth_max_mm: Real = bounded(
        1e-6,
        1e4,
        "sdm, and zoa with cutting.process_damping_n_per_m: critical-depth search range [mm]",
        default=10.0,
    )
    sdm_steps: Count = Field(
        default=160,
        ge=4,
        description="sdm: steps per tooth period, at least (raised at speeds where a chatter "
        "period would span fewer than 12), with Richardson extrapolation from half as "
        "many; 160 keeps the 1-DOF benchmark within 0.5% of the converged boundary [-]; 4 to "
        f"{limits.MAX_SDM_STEPS}",
    )

    harmonics: Count = Field(
        default=10,
        ge=1,
        description="multi_frequency: the starting harmonics -H .. H of the time-varying "
        "directional matrix; H is raised (up to "
        f"{limits.MAX_HARMONICS}) where the limit with H is not within 0.5% of that with "
        f"1.5 H [-]; 1 to {limits.MAX_HARMONICS}",
    )
    spindle_speed_variation: SpeedVariationConfig | None = Field(
        default=None,
        description="spindle speed variation Ω(t) = Ω0·(1 + amplitude_ratio·w(t)), w a unit "
        "sine or triangle of angular frequency frequency_ratio·Ω0; spindle_speed_rpm is Ω0; "
        "default: constant speed",
    )
    depth_safety_factor: Real = bounded(
        0,
        1,
        "recommendations: the recommended depth is at most this times the boundary [-]",
        default=0.8,
        open_lo=True,
    )

    @property
    def chatter_points(self) -> int:
        """Points of the chatter grid, given or default."""
        c = self.chatter_freq_hz
        return limits.DEFAULT_CHATTER_POINTS if c is None else c.points

    @model_validator(mode="after")
    def _sizes(self) -> SweepConfig:
        limits.check_grid_points(
            "spindle_speed_rpm.points", self.spindle_speed_rpm.points, limits.SPEED_BYTES
        )
        limits.check_grid_points(
            "chatter_freq_hz.points",
            self.chatter_points,
            limits.FRF_BYTES + 2 * limits.LOBE_BYTES * min(self.lobes, limits.MAX_LOBES),
        )
        limits.check_lobes(self.lobes, self.chatter_points)
        limits.check_consistent_nodes(self.speed_consistent_nodes)
        limits.check_sdm_steps(self.sdm_steps, self.spindle_speed_rpm.points)
        limits.check_harmonics(self.harmonics)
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
