"""Config models of ``lobes simulate`` and of output-feedback-decoupling controllers.

``SimulationConfig`` is the ``simulation:`` section of a config; ``OutputFeedbackConfig``
a controller entry ``output_feedback_decoupling: {law: pd | fuzzy_pd | sliding_mode, ...}``.
Units are in the names; :func:`lobes.sim.amb_loop.settings_from_config` converts to SI.
Defaults are Li & Zeng's (2023) values (and the choices of docs/simulation.md where it has none).
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from lobes.amb.decoupling import (
    ChannelLaw,
    FuzzyPDChannel,
    OutputFeedbackController,
    PDChannel,
    SlidingModeChannel,
)
from lobes.amb.rotor import Rotor

__all__ = [
    "AxialBearingConfig",
    "AxialPDConfig",
    "DisturbanceConfig",
    "OutputFeedbackConfig",
    "SimulationConfig",
    "StartupConfig",
    "StepConfig",
    "TrackingConfig",
    "build_output_feedback_controller",
]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class AxialBearingConfig(_Model):
    displacement_stiffness_n_per_m: float | None = Field(
        default=None, gt=0, description="ksz, magnitude of the axial negative stiffness [N/m]"
    )
    current_stiffness_n_per_a: float | None = Field(
        default=None, gt=0, description="kiz, axial force per control current [N/A]"
    )
    air_gap_m: float | None = Field(default=None, gt=0, description="axial air gap g0 [m]")
    bias_current_a: float | None = Field(default=None, gt=0, description="bias current i0 [A]")
    turns: int | None = Field(default=None, gt=0, description="coil turns per magnet N [-]")
    pole_area_m2: float | None = Field(default=None, gt=0, description="pole face area A [m²]")

    @model_validator(mode="after")
    def _one_form(self) -> AxialBearingConfig:
        lin = (self.displacement_stiffness_n_per_m, self.current_stiffness_n_per_a)
        phys = (self.air_gap_m, self.bias_current_a, self.turns, self.pole_area_m2)
        if any(v is not None for v in lin) and any(v is not None for v in phys):
            raise ValueError("give either ksz and kiz or the physical parameters, not both")
        if all(v is not None for v in lin) or all(v is not None for v in phys):
            return self
        raise ValueError(
            "give displacement_stiffness_n_per_m and current_stiffness_n_per_a, or "
            "air_gap_m, bias_current_a, turns and pole_area_m2"
        )


class AxialPDConfig(_Model):
    frequency_hz: float = Field(
        default=100.0,
        gt=0,
        description="axial mode target of the PD used with radial-only "
        "controllers (PID, modal) [Hz]",
    )
    damping_ratio: float = Field(default=0.7, gt=0, lt=1.5, description="its damping ratio [-]")


class StepConfig(_Model):
    x_a_mm: float = Field(default=0.125, description="desired x_A; the others stay 0 [mm]")
    z_mm: float = Field(default=0.0, description="desired axial position z [mm]")


class DisturbanceConfig(_Model):
    level_mm: float = Field(
        default=0.125, description="desired position of all four radial axes [mm]"
    )
    time_s: float = Field(default=1.0, ge=0, description="start of the disturbance [s]")
    displacement_mm: float = Field(
        default=0.2,
        description="size of the force pulse at bearing A along x: the displacement it alone "
        "would give the free rotor there [mm]",
    )
    duration_s: float = Field(default=0.1, gt=0, description="length of the force pulse [s]")


class TrackingConfig(_Model):
    mean_mm: float = Field(default=0.14, description="square-wave centre on x_B [mm]")
    amplitude_mm: float = Field(
        default=0.03,
        ge=0,
        description="square-wave amplitude ± [mm] (Li & Zeng (2023) prints '0.14 ± 0.3 mm'; see "
        "docs/simulation.md)",
    )
    frequency_rad_per_s: float = Field(
        default=10.0, gt=0, description="square-wave angular frequency [rad/s]"
    )
    others_mm: float = Field(default=0.125, description="desired x_A, y_A, y_B [mm]")


class StartupConfig(_Model):
    offset_mm: tuple[float, float, float, float] = Field(
        default=(0.04, 0.06, 0.0, 0.0),
        description="initial [x_A, x_B, y_A, y_B] at the sensors, rotor at rest [mm]",
    )
    switch_on_s: float = Field(default=0.02, ge=0, description="controller switched on [s]")


class SimulationConfig(_Model):
    scenario: Literal["step", "disturbance", "tracking", "startup"] = Field(
        description="step | disturbance | tracking | startup"
    )
    duration_s: float = Field(gt=0, description="simulated time [s]")
    sample_rate_hz: float = Field(
        default=10_000.0, gt=0, description="controller sample rate, zero-order hold [Hz]"
    )
    rotor_speed_rpm: float = Field(default=0.0, description="constant rotor speed [rpm]")
    nonlinear_bearing: bool = Field(
        default=False,
        description="exact magnet force (Li & Zeng 2023, Eq. (3)); needs the bearings' physical "
        "data",
    )
    current_limit_a: float | None = Field(
        default=None, gt=0, description="limit on each control current |i| [A]; none: unlimited"
    )
    axial_bearing: AxialBearingConfig | None = Field(
        default=None, description="thrust bearing (5th DOF); none: z is not simulated"
    )
    axial_pd: AxialPDConfig = Field(
        default_factory=AxialPDConfig, description="axial loop of radial-only controllers"
    )
    step: StepConfig = Field(default_factory=StepConfig, description="step scenario")
    disturbance: DisturbanceConfig = Field(
        default_factory=DisturbanceConfig, description="disturbance scenario"
    )
    tracking: TrackingConfig = Field(
        default_factory=TrackingConfig, description="tracking scenario"
    )
    startup: StartupConfig = Field(default_factory=StartupConfig, description="startup scenario")
    output_every: int = Field(
        default=1, ge=1, description="keep every n-th sample in simulation.csv [-]"
    )


_PD_FIELDS = {"kp_per_s2", "kd_per_s"}
_FUZZY_FIELDS = _PD_FIELDS | {
    "error_range_m",
    "error_rate_range_m_per_s",
    "delta_kp_range_per_s2",
    "delta_kd_range_per_s",
}
_SMC_FIELDS = {
    "surface_slope_per_s",
    "switching_gain_m_per_s2",
    "reaching_gain_per_s",
    "boundary_layer_m_per_s",
}
_LAW_FIELDS = {"pd": _PD_FIELDS, "fuzzy_pd": _FUZZY_FIELDS, "sliding_mode": _SMC_FIELDS}


class OutputFeedbackConfig(_Model):
    law: Literal["pd", "fuzzy_pd", "sliding_mode"] = Field(
        description="channel law on the decoupled double integrators"
    )
    kp_per_s2: float = Field(
        default=150.0, gt=0, description="pd, fuzzy_pd: (initial) proportional gain [1/s²]"
    )
    kd_per_s: float = Field(
        default=20.0, gt=0, description="pd, fuzzy_pd: (initial) derivative gain [1/s]"
    )
    error_range_m: float = Field(
        default=2.5e-5, gt=0, description="fuzzy_pd: domain of e is ± this [m]"
    )
    error_rate_range_m_per_s: float = Field(
        default=5e-5, gt=0, description="fuzzy_pd: domain of de/dt is ± this [m/s]"
    )
    delta_kp_range_per_s2: float = Field(
        default=30.0, gt=0, description="fuzzy_pd: Δkp output domain ± this [1/s²]"
    )
    delta_kd_range_per_s: float = Field(
        default=20.0, gt=0, description="fuzzy_pd: Δkd output domain ± this [1/s]"
    )
    surface_slope_per_s: float = Field(
        default=100.0, gt=0, description="sliding_mode: v in s = v e + ė [1/s]"
    )
    switching_gain_m_per_s2: float = Field(
        default=1e-3, gt=0, description="sliding_mode: ε of the reaching law [m/s²]"
    )
    reaching_gain_per_s: float = Field(
        default=200.0, gt=0, description="sliding_mode: k of the reaching law [1/s]"
    )
    boundary_layer_m_per_s: float = Field(
        default=1e-3, gt=0, description="sliding_mode: boundary-layer thickness φ on s [m/s]"
    )
    hold_compensation: bool = Field(
        default=True,
        description="sampled loop: decouple on the mean position over the hold interval",
    )

    @model_validator(mode="after")
    def _fields_of_law(self) -> OutputFeedbackConfig:
        allowed = _LAW_FIELDS[self.law] | {"law", "hold_compensation"}
        stray = sorted(self.model_fields_set - allowed)
        if stray:
            raise ValueError(f"{', '.join(stray)}: not a parameter of law {self.law!r}")
        return self


def build_output_feedback_controller(
    cfg: OutputFeedbackConfig, rotor: Rotor
) -> OutputFeedbackController:
    """The controller of a config entry; ``rotor`` is the model the decoupling uses."""
    channel: ChannelLaw
    if cfg.law == "pd":
        channel = PDChannel(cfg.kp_per_s2, cfg.kd_per_s)
    elif cfg.law == "fuzzy_pd":
        channel = FuzzyPDChannel(
            cfg.kp_per_s2,
            cfg.kd_per_s,
            cfg.error_range_m,
            cfg.error_rate_range_m_per_s,
            cfg.delta_kp_range_per_s2,
            cfg.delta_kd_range_per_s,
        )
    else:
        channel = SlidingModeChannel(
            cfg.surface_slope_per_s,
            cfg.switching_gain_m_per_s2,
            cfg.reaching_gain_per_s,
            cfg.boundary_layer_m_per_s,
        )
    return OutputFeedbackController(rotor, channel, cfg.hold_compensation)
