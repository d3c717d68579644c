"""Metrics of a simulated AMB scenario: settling, overshoot, deviation, tracking error.

Each metric's definition is in docs/simulation.md; keys carry their units.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from lobes.sim.amb_loop import SimulationSettings

__all__ = ["scenario_metrics", "settling_time"]


def settling_time(
    time: NDArray[np.float64], signal: NDArray[np.float64], target: float, band: float
) -> float:
    """Time [s] after which ``|signal − target| ≤ band`` for good; ``inf`` if it never
    settles, ``time[0]`` if it always was. time (n,) [s], signal (n,), target, band [same]."""
    out = np.abs(signal - target) > band
    if not out.any():
        return float(time[0])
    last = int(np.flatnonzero(out)[-1])
    if last == time.size - 1:
        return float("inf")
    return float(time[last + 1])


def scenario_metrics(
    sim: SimulationSettings,
    time: NDArray[np.float64],
    disp: NDArray[np.float64],
    axial: NDArray[np.float64],
    ref: NDArray[np.float64],
    tool: NDArray[np.float64],
) -> dict[str, float]:
    """Scenario metrics [SI, units in the keys]; docs/simulation.md defines each."""
    y = np.column_stack([disp, axial])  # (n, 5)
    err = y - ref
    tail = time >= time[-1] - 0.05 * (time[-1] - time[0])
    out: dict[str, float] = {}
    if sim.scenario == "step":
        step = sim.step_size
        out["settling_time_s"] = settling_time(time, y[:, 0], step, 0.02 * abs(step))
        # Li & Zeng's (2023) 0.497 s for PD is the 1% settling time of s² + 20 s + 150: give both
        out["settling_time_1pct_s"] = settling_time(time, y[:, 0], step, 0.01 * abs(step))
        out["overshoot_pct"] = float(max(0.0, (y[:, 0].max() - step) / step * 100.0))
        out["steady_state_error_m"] = float(abs(err[tail, 0].mean()))
        cross = float(np.abs(err[:, 1:4]).max())
        out["cross_axis_peak_m"] = cross
        out["cross_axis_peak_ratio"] = cross / abs(step)
        if sim.axial_step:
            out["axial_settling_time_s"] = settling_time(
                time, y[:, 4], sim.axial_step, 0.02 * abs(sim.axial_step)
            )
        else:
            out["axial_peak_m"] = float(np.abs(err[:, 4]).max())
    elif sim.scenario == "disturbance":
        after = time >= sim.disturbance_time
        out["peak_deviation_m"] = float(np.abs(err[after, 0]).max())
        band = 0.02 * sim.disturbance_displacement
        out["recovery_time_s"] = (
            settling_time(time[after], y[after, 0], ref[-1, 0], band) - sim.disturbance_time
        )
        out["cross_axis_peak_m"] = float(np.abs(err[after, 1:4]).max())
        out["steady_state_error_m"] = float(abs(err[tail, 0].mean()))
    elif sim.scenario == "tracking":
        out["tracking_rms_error_m"] = float(np.sqrt(np.mean(err[:, 1] ** 2)))
        out["cross_axis_peak_m"] = float(np.abs(err[:, [0, 2, 3]]).max())
    else:
        on = time >= sim.switch_on_time
        mag = np.hypot(tool[:, 0], tool[:, 1])
        peak = float(mag[on].max())
        out["tool_peak_m"] = peak
        out["tool_at_switch_on_m"] = float(mag[on][0])
        out["tool_settling_time_s"] = (
            settling_time(time[on], mag[on], 0.0, 0.02 * peak) - sim.switch_on_time
        )
        out["tool_residual_m"] = float(mag[tail].max())
        out["bearing_peak_m"] = float(np.abs(disp).max())
    return out
