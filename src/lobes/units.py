"""Unit conversions at the edges: the only place 2π/60 and 2π are written.

Inside the library everything is SI (rad/s, m, N); configs, CSV files, plots and messages
speak rpm, Hz and mm. Multiply by a factor to go to SI, divide to come back.
"""

from __future__ import annotations

import math

__all__ = ["HZ", "MM", "RPM", "hz", "rpm"]

RPM = 2 * math.pi / 60
"""rad/s per rpm."""

HZ = 2 * math.pi
"""rad/s per Hz."""

MM = 1e-3
"""m per mm."""


def rpm(omega: float) -> float:
    """``omega`` [rad/s] in rpm."""
    return omega / RPM


def hz(omega: float) -> float:
    """``omega`` [rad/s] in Hz."""
    return omega / HZ
