"""Parameter vectors ↔ controllers of one family, with filters (docs/theory.md §3, §9).

A candidate is a row of parameters in the config's own units (Hz, damping ratios, A/m …),
in the order of :data:`PARAMETERS` of its family, then the searched fields of
``design.filters`` (:class:`FilterSearch`), so that bounds, design.csv and the designed
controller in design.yaml all read the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from lobes.amb.controllers import Controller, DecentralizedPID, FilteredController, ModalDecoupling
from lobes.amb.filters import LeadLag, LowPass, Notch, SisoDynamics
from lobes.amb.rotor import Rotor
from lobes.units import HZ

__all__ = [
    "DEFAULT_BOUNDS",
    "FILTER_FIELDS",
    "PARAMETERS",
    "Family",
    "FilterSearch",
    "controller_config",
    "controller_of",
    "parameter_names",
]

Family = Literal["modal", "decentralized"]

PARAMETERS: dict[str, tuple[str, ...]] = {
    "modal": (
        "translation_hz",
        "translation_damping",
        "tilt_hz",
        "tilt_damping",
        "derivative_filter_hz",
    ),
    "decentralized": ("kp_a_per_m", "kd_as_per_m", "ki_a_per_ms", "derivative_filter_hz"),
}
"""Names of each family's parameters: target frequencies [Hz], damping ratios [-], PID
gains [A/m, A s/m, A/(m s)], derivative low-pass corner [Hz]."""

DEFAULT_BOUNDS: dict[str, dict[str, tuple[float, float]]] = {
    "modal": {
        "translation_hz": (50.0, 600.0),
        "translation_damping": (0.05, 1.0),
        "tilt_hz": (50.0, 900.0),
        "tilt_damping": (0.05, 1.0),
        "derivative_filter_hz": (300.0, 9000.0),
    },
    # kp from a 50–600 Hz translation target of the Qiao & Tang (2020) rotor on its bearings
    # (kp = (m ω²/2 + ks)/ki) and kd from ζ = 0.05–1 there, widened; ki up to a 50 Hz corner.
    "decentralized": {
        "kp_a_per_m": (1.0e4, 5.0e6),
        "kd_as_per_m": (1.0, 2000.0),
        "ki_a_per_ms": (0.0, 5.0e7),
        "derivative_filter_hz": (300.0, 9000.0),
    },
}
"""Bounds [min, max] when the config gives none, in each parameter's unit. The filter's
upper end, 9 kHz, is far above any loop bandwidth here: practically no filter."""


FILTER_FIELDS: dict[str, tuple[str, ...]] = {
    "notch": ("frequency_hz", "width_hz", "depth_db"),
    "low_pass": ("frequency_hz", "damping_ratio"),
    "lead_lag": ("zero_hz", "pole_hz"),
}
"""The fields of each filter kind, in the order of :class:`FilterSearch` (Hz, dB, [-])."""


@dataclass(frozen=True)
class FilterSearch:
    """The filters of ``design.filters``, in list order: each field held fixed or searched.

    kinds : tuple of 'notch' | 'low_pass' | 'lead_lag'
    fixed : per filter, per field of :data:`FILTER_FIELDS`, its value (config units: Hz,
            dB, [-]) or None where it is searched
    bounds : (n_free, 2)   search range [min, max] of the searched fields, in list order
    """

    kinds: tuple[str, ...]
    fixed: tuple[tuple[float | None, ...], ...]
    bounds: NDArray[np.float64]

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the searched fields, ``filters[k].kind.field``."""
        return tuple(
            f"filters[{k}].{kind}.{name}"
            for k, (kind, values) in enumerate(zip(self.kinds, self.fixed, strict=True))
            for name, v in zip(FILTER_FIELDS[kind], values, strict=True)
            if v is None
        )

    def values(self, free: NDArray[np.float64]) -> list[dict[str, float]]:
        """Each filter's fields (config units) with the searched ones from ``free``."""
        it = iter(float(v) for v in free)
        return [
            {
                name: (next(it) if v is None else float(v))
                for name, v in zip(FILTER_FIELDS[kind], values, strict=True)
            }
            for kind, values in zip(self.kinds, self.fixed, strict=True)
        ]

    def dynamics(self, free: NDArray[np.float64]) -> tuple[SisoDynamics, ...]:
        """The filters in SI (:mod:`lobes.amb.filters`); ValueError if one is invalid."""
        out: list[SisoDynamics] = []
        for kind, v in zip(self.kinds, self.values(free), strict=True):
            if kind == "notch":
                out.append(Notch(v["frequency_hz"] * HZ, v["width_hz"] * HZ, v["depth_db"]))
            elif kind == "low_pass":
                out.append(LowPass(v["frequency_hz"] * HZ, v["damping_ratio"]))
            else:
                out.append(LeadLag(v["zero_hz"] * HZ, v["pole_hz"] * HZ))
        return tuple(out)

    def config(self, free: NDArray[np.float64]) -> list[dict[str, Any]]:
        """The filters as a ``filters:`` list in the config's own syntax."""
        return [
            {kind: {k: float(f"{x:.6g}") for k, x in v.items()}}
            for kind, v in zip(self.kinds, self.values(free), strict=True)
        ]


def parameter_names(family: Family, filters: FilterSearch | None = None) -> tuple[str, ...]:
    """The names of a candidate row's entries: the family's, then the searched filter
    fields."""
    return PARAMETERS[family] + (() if filters is None else filters.names)


def controller_of(
    family: Family, x: NDArray[np.float64], rotor: Rotor, filters: FilterSearch | None = None
) -> Controller:
    """The controller of parameter row ``x`` (units of :func:`parameter_names`), in SI,
    with ``filters`` in series when given."""
    n = len(PARAMETERS[family])
    base = _family_controller(family, x[:n], rotor)
    if filters is None or not filters.kinds:
        return base
    return FilteredController(base, filters.dynamics(x[n:]))


def _family_controller(family: Family, x: NDArray[np.float64], rotor: Rotor) -> Controller:
    if family == "modal":
        ft, zt, fr, zr, fd = (float(v) for v in x)
        return ModalDecoupling.from_targets(rotor, (ft * HZ, zt), (fr * HZ, zr), fd * HZ)
    kp, kd, ki, fd = (float(v) for v in x)
    return DecentralizedPID(kp, kd, ki, fd * HZ)


def controller_config(
    family: Family, x: NDArray[np.float64], filters: FilterSearch | None = None
) -> dict[str, Any]:
    """Parameter row ``x`` as a ``controllers`` entry body in the config's own syntax, with
    its ``filters:`` list when ``filters`` has any."""
    n = len(PARAMETERS[family])
    body = _family_config(family, x[:n])
    if filters is not None and filters.kinds:
        body["filters"] = filters.config(x[n:])
    return body


def _family_config(family: Family, x: NDArray[np.float64]) -> dict[str, Any]:
    v = [float(f"{float(p):.6g}") for p in x]
    if family == "modal":
        return {
            "modal": {
                "translation": {"frequency_hz": v[0], "damping_ratio": v[1]},
                "tilt": {"frequency_hz": v[2], "damping_ratio": v[3]},
                "derivative_filter_hz": v[4],
            }
        }
    return {
        "decentralized": {
            "kp_a_per_m": v[0],
            "kd_as_per_m": v[1],
            "ki_a_per_ms": v[2],
            "derivative_filter_hz": v[3],
        }
    }
