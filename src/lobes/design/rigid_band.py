"""The frequency above which a design on a rigid rotor relies on there being no structural
mode (docs/theory.md §9).

A rigid-rotor design says nothing about a bending mode that the loop still drives. The
rule: the loop broken at the coil-current command, ``L(iω) = ki H K_c T_s Z_ol⁻¹ T_bᵀ``
(4×4, ``Z_ol = −ω²M + iωΩG − ks T_bᵀT_b`` the rigid rotor on its bearings, the loop filter
``H`` of amplifier, sensor and delay), has gain ``σ_max(L)`` falling as ``1/ω`` or faster
above the suspension; :data:`GAIN_LEVEL` = 0.1 (−20 dB) is where a lightly damped mode of
the real rotor, whose receptance at the sensors can exceed the rigid one's tenfold
(``1/(2ζ)`` = 100 at ζ = 0.005 against a modal mass comparable to the rotor's), can still
close an unstable loop. The band is the highest frequency, over rotor speeds 0 and the
top speed, where ``σ_max(L) ≥`` :data:`GAIN_LEVEL`.
"""

from __future__ import annotations

import numpy as np

from lobes.amb.controllers import Controller
from lobes.amb.spindle import AmbSpindle
from lobes.units import HZ

__all__ = ["GAIN_LEVEL", "rigid_plant_band", "rigid_rotor_warning"]

GAIN_LEVEL = 0.1
"""Loop gain [-] (−20 dB) down to which the designed loop is taken to act (module doc)."""

_BAND_HZ = (1.0, 1.0e6)
_POINTS = 2400


def rigid_plant_band(spindle: AmbSpindle, controller: Controller, top_speed: float) -> float:
    """The highest frequency [rad/s] where the loop gain ``σ_max(L(iω))`` of
    ``controller`` on the rigid rotor of ``spindle`` is at least :data:`GAIN_LEVEL`, at
    rotor speed 0 or ``top_speed`` [rad/s] (module doc); log-interpolated between the
    points of a 1 Hz – 1 MHz grid. 0 if the gain is below the level everywhere."""
    w = np.geomspace(*_BAND_HZ, _POINTS) * HZ
    rotor = spindle.rigid_rotor
    tb, ts = spindle.bearing_map(), spindle.sensor_map()
    ks, ki = spindle.bearings.ks, spindle.bearings.ki
    kc = spindle.law(controller).transfer(w)
    h = spindle.loop_filter(w)[:, None, None]
    gain = np.zeros(w.size)
    for speed in (0.0, float(top_speed)):
        z = (
            -(w**2)[:, None, None] * rotor.mass_matrix()
            + 1j * (w * speed)[:, None, None] * rotor.gyroscopic(1.0)
            - ks * tb.T @ tb
        )
        plant = ts @ np.linalg.solve(z, np.broadcast_to(tb.T, (w.size, *tb.T.shape)))
        loop = ki * h * kc @ plant
        gain = np.maximum(gain, np.linalg.svd(loop, compute_uv=False)[:, 0])
    above = np.flatnonzero(gain >= GAIN_LEVEL)
    if not above.size:
        return 0.0
    k = int(above[-1])
    if k == w.size - 1:
        return float(w[-1])
    # log-linear between the last point at or above the level and the next one
    g0, g1 = np.log(gain[k]), np.log(gain[k + 1])
    t = (g0 - np.log(GAIN_LEVEL)) / (g0 - g1)
    return float(np.exp(np.log(w[k]) + t * (np.log(w[k + 1]) - np.log(w[k]))))


def rigid_rotor_warning(band: float) -> str:
    """The warning of a design on a rigid rotor whose loop acts up to ``band`` [rad/s]."""
    return (
        "structure.amb_spindle.rotor is rigid: the design relies on there being no structural "
        f"(bending) mode below {band / HZ:.0f} Hz, where the designed loop's gain on the rigid "
        f"rotor is still ≥ {GAIN_LEVEL:g} (−20 dB); give rotor.shaft to design on the "
        "flexible rotor"
    )
