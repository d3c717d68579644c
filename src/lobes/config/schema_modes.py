"""Config of a modal structure at the tool: modes in x and y [Hz, -, N/m]."""

from __future__ import annotations

from pydantic import Field, model_validator

from lobes.config.base import F_MAX, F_MIN, K_MAX, K_MIN, ZETA_MIN, ConfigModel, Real, bounded

__all__ = [
    "ModeConfig",
    "ModesConfig",
]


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
