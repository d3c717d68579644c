"""Config of the sweep: the method, the spindle-speed and chatter-frequency grids, rotor
speeds, each method's resolution, a spindle speed variation and the recommendations'
safety factor. Sizes that cannot fit are refused here (:mod:`lobes.config.limits`)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from lobes.config import limits
from lobes.config.base import F_MAX, F_MIN, RPM_MAX, ConfigModel, Count, Real, bounded

__all__ = [
    "RangeConfig",
    "RotorSpeed",
    "SpeedVariationConfig",
    "SweepConfig",
]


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
