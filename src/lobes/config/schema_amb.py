"""Config of an AMB spindle: the rotor, the magnetic bearings (ks and ki, or the magnets'
physical parameters), the sensors, the tool point, the loop's bandwidths and delay, and
the tool's own modes."""

from __future__ import annotations

from pydantic import Field, model_validator

from lobes.config.base import (
    F_MAX,
    F_MIN,
    K_MAX,
    K_MIN,
    X_MAX,
    ConfigModel,
    Count,
    FieldError,
    Real,
    bounded,
)
from lobes.config.schema_modes import ModesConfig
from lobes.config.schema_rotor import RotorConfig

__all__ = [
    "AmbSpindleConfig",
    "BearingsConfig",
    "SensorsConfig",
]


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
