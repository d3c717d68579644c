"""The ``design:`` section of a config: what `lobes design` searches and how it judges."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, Field

from lobes.config.base import ConfigModel, Real, bounded

__all__ = ["BoundsConfig", "ConstraintsConfig", "DesignConfig", "WindowConfig"]


def _ordered(pair: tuple[float, float]) -> tuple[float, float]:
    if not pair[0] < pair[1]:
        raise ValueError(f"min ({pair[0]:g}) must be below max ({pair[1]:g})")
    return pair


Bound = Annotated[tuple[Real, Real], AfterValidator(_ordered)]


class BoundsConfig(ConfigModel):
    """Search range ``[min, max]`` of each parameter; unset: a default that covers any
    sensible design (``lobes.design.candidates.DEFAULT_BOUNDS``)."""

    translation_hz: Bound | None = Field(
        default=None, description="modal: translational target frequency [Hz]"
    )
    translation_damping: Bound | None = Field(
        default=None, description="modal: translational target damping ratio [-]"
    )
    tilt_hz: Bound | None = Field(default=None, description="modal: tilt target frequency [Hz]")
    tilt_damping: Bound | None = Field(
        default=None, description="modal: tilt target damping ratio [-]"
    )
    kp_a_per_m: Bound | None = Field(
        default=None, description="decentralized: proportional gain [A/m]"
    )
    kd_as_per_m: Bound | None = Field(
        default=None, description="decentralized: derivative gain [A s/m]"
    )
    ki_a_per_ms: Bound | None = Field(
        default=None, description="decentralized: integral gain [A/(m s)]"
    )
    derivative_filter_hz: Bound | None = Field(
        default=None,
        description="derivative low-pass corner [Hz]; the default's upper end, 9 kHz, is "
        "practically no filter",
    )


class ConstraintsConfig(ConfigModel):
    min_damping_ratio: Real = bounded(
        0,
        1,
        "least damping ratio of every closed-loop mode at every rotor speed from 0 to the "
        "top speed [-]",
        default=0.05,
        open_hi=True,
    )
    max_sensitivity: Real = bounded(
        1,
        None,
        "largest peak |S_o| per bearing axis [-] (ISO 14839-3 zone A: 3)",
        default=3.0,
        open_lo=True,
    )


class WindowConfig(ConfigModel):
    window_rpm: Bound = Field(
        description="spindle-speed window [rpm]: maximize the lowest limit inside it"
    )


class DesignConfig(ConfigModel):
    controller: Literal["modal", "decentralized"] = Field(
        description="controller family to design: modal | decentralized"
    )
    bounds: BoundsConfig = Field(
        default_factory=BoundsConfig, description="search range per parameter"
    )
    constraints: ConstraintsConfig = Field(
        default_factory=ConstraintsConfig, description="limits every design must meet"
    )
    objective: WindowConfig | Literal["absolute_limit"] = Field(
        default="absolute_limit",
        description="absolute_limit (the lowest speed-consistent limit over the sweep's "
        "spindle-speed range) or {window_rpm: [min, max]}; maximized [mm]",
    )
    depth_tolerance: Real = bounded(
        0,
        0.05,
        "relative depth [-] within which designs count as equally deep; among those the one "
        "with the lowest peak sensitivity is returned (0: the deepest design; 0.001 trades up "
        "to 0.1 % of depth for sensitivity margin)",
        default=0.0,
    )
