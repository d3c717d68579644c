"""Parameter vectors ↔ controllers of one family (docs/theory.md §3).

A candidate is a row of parameters in the config's own units (Hz, damping ratios, A/m …),
in the order of :data:`PARAMETERS` of its family, so that bounds, design.csv and the
designed controller in design.yaml all read the same numbers.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from lobes.amb.controllers import Controller, DecentralizedPID, ModalDecoupling
from lobes.amb.rotor import Rotor
from lobes.units import HZ

__all__ = ["DEFAULT_BOUNDS", "PARAMETERS", "Family", "controller_config", "controller_of"]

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


def controller_of(family: Family, x: NDArray[np.float64], rotor: Rotor) -> Controller:
    """The controller of parameter row ``x`` (units of :data:`PARAMETERS`), in SI."""
    if family == "modal":
        ft, zt, fr, zr, fd = (float(v) for v in x)
        return ModalDecoupling.from_targets(rotor, (ft * HZ, zt), (fr * HZ, zr), fd * HZ)
    kp, kd, ki, fd = (float(v) for v in x)
    return DecentralizedPID(kp, kd, ki, fd * HZ)


def controller_config(family: Family, x: NDArray[np.float64]) -> dict[str, Any]:
    """Parameter row ``x`` as a ``controllers`` entry body in the config's own syntax."""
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
