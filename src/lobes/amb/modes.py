"""Closed-loop modes of an AMB spindle and their grading: whirl data and ISO 14839-3 zones."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["ISO_14839_LIMITS", "Campbell", "ClosedLoopModes", "iso_zone"]

ISO_14839_LIMITS = (3.0, 4.0, 5.0)
"""Peak output sensitivity bounds of zones A/B, B/C, C/D (ISO 14839-3; 9.5, 12, 14 dB)."""


@dataclass(frozen=True)
class ClosedLoopModes:
    """Closed-loop modes (roots with Im λ > 0, ζ < 0.99) at one rotor speed, sorted by
    natural frequency.

    rotor_speed : float                 [rad/s]
    eigenvalue : ndarray (n_mode,)      complex roots with Im λ > 0 [rad/s]
    natural_frequency : ndarray         |λ| [rad/s]
    damped_frequency : ndarray          Im λ [rad/s] (the whirl frequency)
    damping_ratio : ndarray             −Re λ/|λ| [-]
    whirl : tuple of str                'forward' | 'backward' per mode
    whirl_sense : ndarray               orbit angular momentum of the mode, normalized to
                                        [−1, 1], positive with the spin (sign of Ω; +z at 0)
    shape : ndarray (n_mode, 4)         rotor part ``q = [x, y, θx, θy]`` of each
                                        eigenvector (rotor frame), unit 2-norm; the motion
                                        is ``Re(shape e^{λt})``
    """

    rotor_speed: float
    eigenvalue: NDArray[np.complex128]
    natural_frequency: NDArray[np.float64]
    damped_frequency: NDArray[np.float64]
    damping_ratio: NDArray[np.float64]
    whirl: tuple[str, ...]
    whirl_sense: NDArray[np.float64]
    shape: NDArray[np.complex128]


@dataclass(frozen=True)
class Campbell:
    """Closed-loop whirl modes against rotor speed; NaN / '' pad speeds with fewer modes.

    rotor_speed : ndarray (n_speed,)             [rad/s]
    frequency : ndarray (n_speed, n_mode)        damped (whirl) frequency Im λ [rad/s]
    natural_frequency : ndarray (n_speed, n_mode) |λ| [rad/s]
    damping_ratio : ndarray (n_speed, n_mode)    [-]
    whirl : ndarray of str (n_speed, n_mode)     'forward' | 'backward' | ''
    Modes are sorted by natural frequency at each speed, not tracked across speeds.
    """

    rotor_speed: NDArray[np.float64]
    frequency: NDArray[np.float64]
    natural_frequency: NDArray[np.float64]
    damping_ratio: NDArray[np.float64]
    whirl: NDArray[np.str_]


def iso_zone(peak: float, limits: tuple[float, float, float] = ISO_14839_LIMITS) -> str:
    """ISO 14839-3 zone of a peak sensitivity ``|S|max`` [-]: 'A' < 3 ≤ 'B' < 4 ≤ 'C' < 5 ≤ 'D'."""
    if not np.isfinite(peak) or peak < 0:
        raise ValueError(f"sensitivity peak must be a non-negative number, got {peak}")
    for zone, bound in zip("ABC", limits, strict=True):
        if peak < bound:
            return zone
    return "D"
