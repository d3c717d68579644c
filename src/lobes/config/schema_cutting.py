"""Config of the cut: teeth, cutting coefficients, immersion and direction, the tool's
diameter and feed, process damping, helix, pitch angles and runout."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from lobes.config.base import ConfigModel, Count, FieldError, Real, bounded

__all__ = [
    "CuttingConfig",
    "PitchAngle",
    "RunoutOffset",
]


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
