"""The one pydantic base of every config model, its strict, bounded number types, and the
ranges the schema's fields share.

Numbers in a config are strict: a boolean is not a number (``teeth: true`` is an error, not
one tooth), a float must be finite (no ``.inf``, ``.nan`` or ``1e400``), an integer field
takes an integer or an integral float (``points: 2e3``). Every float field states its range
with :func:`bounded`, which also writes the range into the field's description.
"""

from __future__ import annotations

import math
import numbers
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, Strict

__all__ = [
    "F_MAX",
    "F_MIN",
    "K_MAX",
    "K_MIN",
    "RPM_MAX",
    "X_MAX",
    "ZETA_MIN",
    "ConfigModel",
    "Count",
    "FieldError",
    "Flag",
    "Real",
    "bounded",
]

# Ranges shared by many fields: wide enough for any machine tool, narrow enough that the
# products and squares in the library stay finite and well above round-off.
F_MIN, F_MAX = 1e-3, 1e6  # frequency [Hz]
RPM_MAX = 1e6  # speed [rpm]; RangeConfig's F_MAX bounds the spindle speeds alike
K_MIN, K_MAX = 1e-3, 1e12  # stiffness [N/m], [N m/rad]
X_MAX = 10.0  # axial position from the centre of mass [m]
ZETA_MIN = 1e-10  # damping ratio: light damping (issue of ζ = 1e-9) stays representable


class ConfigModel(BaseModel):
    """Base of every config model: unknown keys are errors, values are immutable and finite."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class FieldError(ValueError):
    """A validator's error about ``field``, a dotted path below the model that raises it
    (``""``: the model itself); the loader extends the error's location with it."""

    def __init__(self, field: str, what: str) -> None:
        super().__init__(what)
        self.field = field


def _real(value: Any) -> Any:
    # numpy scalars from a Python mapping: float64 is a float already, int64 is not an int.
    if isinstance(value, bool | int | float):
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    return value


def _count(value: Any) -> Any:
    value = _real(value)
    if isinstance(value, float) and math.isfinite(value) and value.is_integer():
        return int(value)  # 2e3 from YAML: the loader reads exponents as floats
    return value


Real = Annotated[float, BeforeValidator(_real), Strict()]
"""A finite float; ints are accepted, booleans and strings are not."""

Count = Annotated[int, BeforeValidator(_count), Strict()]
"""An integer; integral floats (``2e3``) are accepted, booleans and strings are not."""

Flag = Annotated[bool, Strict()]
"""A boolean: ``true`` or ``false``, not 1 or "yes"."""


def bounded(
    lo: float | None,
    hi: float | None,
    description: str,
    *,
    default: Any = ...,
    open_lo: bool = False,
    open_hi: bool = False,
) -> Any:
    """A ``Field`` with the range ``lo``..``hi`` (closed unless ``open_*``), stated in its
    description so that users read the bounds where they read the unit."""
    parts = []
    if lo is not None:
        parts.append(f"{'>' if open_lo else '≥'} {lo:g}")
    if hi is not None:
        parts.append(f"{'<' if open_hi else '≤'} {hi:g}")
    text = f"{description}; {', '.join(parts)}" if parts else description
    kwargs: dict[str, Any] = {}
    if lo is not None:
        kwargs["gt" if open_lo else "ge"] = lo
    if hi is not None:
        kwargs["lt" if open_hi else "le"] = hi
    return Field(default, description=text, **kwargs)
