"""Config models of ``lobes simulate`` and of output-feedback-decoupling controllers.

``SimulationConfig`` is the ``simulation:`` section of a config; ``OutputFeedbackConfig``
a controller entry ``output_feedback_decoupling: {law: pd | fuzzy_pd | sliding_mode, ...}``.
Units are in the names; :func:`lobes.sim.amb_loop.settings_from_config` converts to SI.
Defaults are Li & Zeng's (2023) values (and the choices of docs/simulation.md where it has none).
Every number is strict and bounded (:mod:`lobes.config.base`); the number of samples is
capped by :mod:`lobes.config.limits`.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from lobes.amb.decoupling import (
    ChannelLaw,
    FuzzyPDChannel,
    OutputFeedbackController,
    PDChannel,
    SlidingModeChannel,
)
from lobes.amb.rotor import Rotor
from lobes.config import limits
from lobes.config.base import ConfigModel, Count, FieldError, Flag, Real, bounded
from lobes.units import HZ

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

F_MIN, F_MAX = 1e-3, 1e6  # frequency [Hz]
MM_MAX = 1e3  # a rotor position or displacement [mm]: far beyond any air gap
T_MAX = 1e6  # a time [s]


class AxialBearingConfig(ConfigModel):
    displacement_stiffness_n_per_m: Real | None = bounded(
        1e-3, 1e12, "ksz, magnitude of the axial negative stiffness [N/m]", default=None
    )
    current_stiffness_n_per_a: Real | None = bounded(
        1e-3, 1e6, "kiz, axial force per control current [N/A]", default=None
    )
    air_gap_m: Real | None = bounded(1e-6, 0.1, "axial air gap g0 [m]", default=None)
    bias_current_a: Real | None = bounded(1e-3, 1e3, "bias current i0 [A]", default=None)
    turns: Count | None = Field(
        default=None, ge=1, le=100_000, description="coil turns per magnet N [-]; 1 to 1e5"
    )
    pole_area_m2: Real | None = bounded(1e-8, 1.0, "pole face area A [m²]", default=None)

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


class AxialPDConfig(ConfigModel):
    frequency_hz: Real = bounded(
        F_MIN,
        F_MAX,
        "axial mode target of the PD used with radial-only controllers (PID, modal) [Hz]",
        default=100.0,
    )
    damping_ratio: Real = bounded(1e-10, 1.5, "its damping ratio [-]", default=0.7, open_hi=True)


class StepConfig(ConfigModel):
    x_a_mm: Real = bounded(-MM_MAX, MM_MAX, "desired x_A; the others stay 0 [mm]", default=0.125)
    z_mm: Real = bounded(-MM_MAX, MM_MAX, "desired axial position z [mm]", default=0.0)


class DisturbanceConfig(ConfigModel):
    level_mm: Real = bounded(
        -MM_MAX, MM_MAX, "desired position of all four radial axes [mm]", default=0.125
    )
    time_s: Real = bounded(
        0, T_MAX, "start of the disturbance, inside the simulated time [s]", default=1.0
    )
    displacement_mm: Real = bounded(
        -MM_MAX,
        MM_MAX,
        "size of the force pulse at bearing A along x: the displacement it alone would give "
        "the free rotor there [mm]",
        default=0.2,
    )
    duration_s: Real = bounded(1e-9, T_MAX, "length of the force pulse [s]", default=0.1)


class TrackingConfig(ConfigModel):
    mean_mm: Real = bounded(-MM_MAX, MM_MAX, "square-wave centre on x_B [mm]", default=0.14)
    amplitude_mm: Real = bounded(
        0,
        MM_MAX,
        "square-wave amplitude ± [mm] (Li & Zeng (2023) prints '0.14 ± 0.3 mm'; see "
        "docs/simulation.md)",
        default=0.03,
    )
    frequency_rad_per_s: Real = bounded(
        1e-6, HZ * F_MAX, "square-wave angular frequency [rad/s]", default=10.0
    )
    others_mm: Real = bounded(-MM_MAX, MM_MAX, "desired x_A, y_A, y_B [mm]", default=0.125)


Offset = Annotated[Real, Field(ge=-MM_MAX, le=MM_MAX)]


class StartupConfig(ConfigModel):
    offset_mm: tuple[Offset, Offset, Offset, Offset] = Field(
        default=(0.04, 0.06, 0.0, 0.0),
        description="initial [x_A, x_B, y_A, y_B] at the sensors, rotor at rest [mm]; "
        f"each within ±{MM_MAX:g}",
    )
    switch_on_s: Real = bounded(
        0, T_MAX, "controller switched on, inside the simulated time [s]", default=0.02
    )


class SimulationConfig(ConfigModel):
    scenario: Literal["step", "disturbance", "tracking", "startup"] = Field(
        description="step | disturbance | tracking | startup"
    )
    duration_s: Real = bounded(1e-6, T_MAX, "simulated time [s]")
    sample_rate_hz: Real = bounded(
        1.0, F_MAX, "controller sample rate, zero-order hold [Hz]", default=10_000.0
    )
    rotor_speed_rpm: Real = bounded(0, 1e6, "constant rotor speed [rpm]", default=0.0)
    nonlinear_bearing: Flag = Field(
        default=False,
        description="exact magnet force (Li & Zeng 2023, Eq. (3)); needs the bearings' physical "
        "data",
    )
    current_limit_a: Real | None = bounded(
        1e-6, 1e6, "limit on each control current |i| [A]; none: unlimited", default=None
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
    output_every: Count = Field(
        default=1,
        ge=1,
        le=limits.MAX_SIM_SAMPLES,
        description="keep every n-th sample in simulation.csv [-]",
    )

    @model_validator(mode="before")
    @classmethod
    def _samples_fit(cls, data: Any) -> Any:
        # Before the fields' own bounds, so that a huge rate gets the estimate of its cost.
        if isinstance(data, dict):
            rate, duration = data.get("sample_rate_hz", 10_000.0), data.get("duration_s")
            if (
                isinstance(rate, int | float)
                and isinstance(duration, int | float)
                and not isinstance(rate, bool)
                and not isinstance(duration, bool)
                and math.isfinite(rate * duration)
                and rate > 0
                and duration > 0
            ):
                limits.check_simulation_samples(rate * duration)
        return data

    @model_validator(mode="after")
    def _times_inside(self) -> SimulationConfig:
        if self.scenario == "disturbance" and self.disturbance.time_s >= self.duration_s:
            raise FieldError(
                "disturbance.time_s",
                f"the disturbance starts at {self.disturbance.time_s:g} s, after the "
                f"simulated {self.duration_s:g} s (duration_s)",
            )
        if self.scenario == "startup" and self.startup.switch_on_s >= self.duration_s:
            raise FieldError(
                "startup.switch_on_s",
                f"the controller switches on at {self.startup.switch_on_s:g} s, after the "
                f"simulated {self.duration_s:g} s (duration_s)",
            )
        return self

    @property
    def samples(self) -> float:
        """Controller samples of the run, ``sample_rate_hz × duration_s`` [-]."""
        return self.sample_rate_hz * self.duration_s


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


class OutputFeedbackConfig(ConfigModel):
    law: Literal["pd", "fuzzy_pd", "sliding_mode"] = Field(
        description="channel law on the decoupled double integrators"
    )
    kp_per_s2: Real = bounded(
        1e-6, 1e12, "pd, fuzzy_pd: (initial) proportional gain [1/s²]", default=150.0
    )
    kd_per_s: Real = bounded(
        1e-6, 1e9, "pd, fuzzy_pd: (initial) derivative gain [1/s]", default=20.0
    )
    error_range_m: Real = bounded(1e-12, 1.0, "fuzzy_pd: domain of e is ± this [m]", default=2.5e-5)
    error_rate_range_m_per_s: Real = bounded(
        1e-12, 1e3, "fuzzy_pd: domain of de/dt is ± this [m/s]", default=5e-5
    )
    delta_kp_range_per_s2: Real = bounded(
        1e-9, 1e12, "fuzzy_pd: Δkp output domain ± this [1/s²]", default=30.0
    )
    delta_kd_range_per_s: Real = bounded(
        1e-9, 1e9, "fuzzy_pd: Δkd output domain ± this [1/s]", default=20.0
    )
    surface_slope_per_s: Real = bounded(
        1e-6, 1e9, "sliding_mode: v in s = v e + ė [1/s]", default=100.0
    )
    switching_gain_m_per_s2: Real = bounded(
        1e-12, 1e9, "sliding_mode: ε of the reaching law [m/s²]", default=1e-3
    )
    reaching_gain_per_s: Real = bounded(
        1e-6, 1e9, "sliding_mode: k of the reaching law [1/s]", default=200.0
    )
    boundary_layer_m_per_s: Real = bounded(
        1e-12, 1e3, "sliding_mode: boundary-layer thickness φ on s [m/s]", default=1e-3
    )
    hold_compensation: Flag = Field(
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
