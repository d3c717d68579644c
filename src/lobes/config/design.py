"""The ``design:`` section of a config: what `lobes design` searches and how it judges."""

from __future__ import annotations

import math
import numbers
from typing import Annotated, Any, Literal

import annotated_types
from pydantic import (
    AfterValidator,
    BaseModel,
    Field,
    PlainSerializer,
    PlainValidator,
    model_validator,
)

from lobes.config import schema_controller
from lobes.config.base import ConfigModel, FieldError, Real, bounded

__all__ = [
    "BoundsConfig",
    "ConstraintsConfig",
    "DesignConfig",
    "FilterSearchConfig",
    "WindowConfig",
]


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

    @model_validator(mode="after")
    def _in_field_range(self) -> BoundsConfig:
        # Every value searched becomes a field of design.yaml's controller: a bound outside
        # that field's range would be refused only after the search, by a sampled value.
        for key, pair in self:
            if pair is None:
                continue
            model, field = _CONTROLLER_FIELD[key]
            info = _controller_model(model).model_fields[field]
            text = info.description or field
            what, span = text.partition(";")[0], text.rpartition("; ")[2]
            for end, value in zip(("min", "max"), pair, strict=True):
                if not _in_range(value, info.metadata):
                    raise FieldError(
                        key,
                        f"{end} {value:g} lies outside the range of the designed controller's "
                        f"{what} ({span})",
                    )
        return self


_CONTROLLER_FIELD = {
    "translation_hz": ("TargetConfig", "frequency_hz"),
    "translation_damping": ("TargetConfig", "damping_ratio"),
    "tilt_hz": ("TargetConfig", "frequency_hz"),
    "tilt_damping": ("TargetConfig", "damping_ratio"),
    "kp_a_per_m": ("DecentralizedConfig", "kp_a_per_m"),
    "kd_as_per_m": ("DecentralizedConfig", "kd_as_per_m"),
    "ki_a_per_ms": ("DecentralizedConfig", "ki_a_per_ms"),
    "derivative_filter_hz": ("ModalConfig", "derivative_filter_hz"),
}
"""The controller field (model and key in lobes.config.schema_controller) each bound's values
fill."""


def _controller_model(name: str) -> type[BaseModel]:
    model: type[BaseModel] = getattr(schema_controller, name)
    return model


def _in_range(value: float, metadata: list[Any]) -> bool:
    """Whether ``value`` meets the bounds (annotated_types Gt, Ge, Lt, Le) of a field."""
    for m in metadata:
        if isinstance(m, annotated_types.Gt) and not value > m.gt:  # type: ignore[operator]
            return False
        if isinstance(m, annotated_types.Ge) and not value >= m.ge:  # type: ignore[operator]
            return False
        if isinstance(m, annotated_types.Lt) and not value < m.lt:  # type: ignore[operator]
            return False
        if isinstance(m, annotated_types.Le) and not value <= m.le:  # type: ignore[operator]
            return False
    return True


def _searched(value: Any) -> float | tuple[float, float]:
    """A number (held fixed) or ``[min, max]`` (searched), finite, min below max."""

    def number(v: Any) -> float:
        # numpy scalars count as numbers; booleans do not
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
            raise ValueError("expected a finite number or [min, max]")
        return float(v)

    if isinstance(value, list | tuple):
        if len(value) != 2:
            raise ValueError(f"a range is [min, max], got {len(value)} values")
        return _ordered((number(value[0]), number(value[1])))
    return number(value)


Searched = Annotated[
    float | tuple[float, float],
    PlainValidator(_searched),
    PlainSerializer(lambda v: list(v) if isinstance(v, tuple) else v, return_type=Any),
]
"""A filter field of ``design.filters``: ``[min, max]`` searched, or a number held fixed."""


class _FilterFields(ConfigModel):
    @model_validator(mode="after")
    def _in_filter_range(self) -> _FilterFields:
        # Every value searched becomes a field of design.yaml's filter: one outside that
        # field's range would be refused only after the search.
        info = _controller_model(_FILTER_MODEL[type(self).__name__]).model_fields
        for key, value in self:
            ends = value if isinstance(value, tuple) else (value,)
            text = info[key].description or key
            span = text.rpartition("; ")[2] if "; " in text else text
            for end, v in zip(("min", "max") if len(ends) == 2 else ("value",), ends, strict=True):
                if not _in_range(v, info[key].metadata):
                    raise FieldError(
                        key, f"{end} {v:g} lies outside the filter field's range ({span})"
                    )
        return self


def _ends(value: float | tuple[float, float]) -> tuple[float, float]:
    return value if isinstance(value, tuple) else (value, value)


class NotchSearchConfig(_FilterFields):
    frequency_hz: Searched = Field(description="centre frequency [Hz]: [min, max] or fixed")
    width_hz: Searched = Field(
        description="−3 dB width [Hz]: [min, max] or fixed; its max below 2× the least frequency_hz"
    )
    depth_db: Searched = Field(description="attenuation at the centre [dB]: [min, max] or fixed")

    @model_validator(mode="after")
    def _width_below_twice_frequency(self) -> NotchSearchConfig:
        f_lo, w_hi = _ends(self.frequency_hz)[0], _ends(self.width_hz)[1]
        if w_hi >= 2 * f_lo:
            raise FieldError(
                "width_hz",
                f"its largest value {w_hi:g} must be below 2× the least frequency_hz "
                f"({2 * f_lo:g} Hz): every notch searched must have a pole damping ratio below 1",
            )
        return self


class LowPassSearchConfig(_FilterFields):
    frequency_hz: Searched = Field(description="corner frequency [Hz]: [min, max] or fixed")
    damping_ratio: Searched = Field(description="damping ratio ζ [-]: [min, max] or fixed")


class LeadLagSearchConfig(_FilterFields):
    zero_hz: Searched = Field(description="zero frequency [Hz]: [min, max] or fixed")
    pole_hz: Searched = Field(description="pole frequency [Hz]: [min, max] or fixed")


_FILTER_MODEL = {
    "NotchSearchConfig": "NotchConfig",
    "LowPassSearchConfig": "LowPassConfig",
    "LeadLagSearchConfig": "LeadLagConfig",
}
"""The controller filter model (lobes.config.schema_controller) whose field ranges each one
keeps."""


class FilterSearchConfig(ConfigModel):
    notch: NotchSearchConfig | None = Field(
        default=None, description="notch {frequency_hz, width_hz, depth_db}"
    )
    low_pass: LowPassSearchConfig | None = Field(
        default=None, description="second-order low pass {frequency_hz, damping_ratio}"
    )
    lead_lag: LeadLagSearchConfig | None = Field(
        default=None, description="lead-lag {zero_hz, pole_hz}"
    )

    @model_validator(mode="after")
    def _one_kind(self) -> FilterSearchConfig:
        if sum(k is not None for k in (self.notch, self.low_pass, self.lead_lag)) != 1:
            raise ValueError("give exactly one of notch, low_pass, lead_lag per filter")
        return self

    @property
    def kind(self) -> tuple[str, ConfigModel]:
        """``(kind, its fields)``."""
        for name in ("notch", "low_pass", "lead_lag"):
            value = getattr(self, name)
            if value is not None:
                return name, value
        raise AssertionError("validated: one kind")


class ConstraintsConfig(ConfigModel):
    min_damping_ratio: Real = bounded(
        0,
        1,
        "least damping ratio of every closed-loop mode (on a flexible rotor: of the main "
        "class) at every rotor speed from 0 to the top speed [-]",
        default=0.05,
        open_hi=True,
    )
    min_bending_damping_ratio: Real | None = bounded(
        0,
        1,
        "least damping ratio of every closed-loop root of the bending class (flexible rotor) "
        "at every rotor speed [-]; default: half of rotor.modal_damping_ratio",
        default=None,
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
    filters: list[FilterSearchConfig] = Field(
        default=[],
        description="filters in series with the designed controller, searched with its gains: "
        "the syntax of controllers[].filters with [min, max] in place of a number to search it",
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
