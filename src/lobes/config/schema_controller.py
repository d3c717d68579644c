"""Config of the AMB controllers: decentralized PID, modal decoupling, output-feedback
decoupling or a transfer function C(s), each with its filters in series (notch, low pass,
lead-lag)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from lobes.config.base import (
    F_MAX,
    F_MIN,
    K_MAX,
    K_MIN,
    ZETA_MIN,
    ConfigModel,
    FieldError,
    Real,
    bounded,
)
from lobes.config.simulation import OutputFeedbackConfig

__all__ = [
    "MAX_TF_COEFFICIENTS",
    "TF_COEFFICIENT_MAX",
    "Coefficient",
    "ControllerConfig",
    "DecentralizedConfig",
    "FilterConfig",
    "LeadLagConfig",
    "LowPassConfig",
    "ModalConfig",
    "ModalGainsConfig",
    "NotchConfig",
    "TargetConfig",
    "TransferFunctionConfig",
]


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
