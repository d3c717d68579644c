"""Metrics of a simulated AMB scenario: settling, overshoot, deviation, tracking error; and
the checks of a run against the range of its bearing model.

Each metric's definition is in docs/simulation.md; keys carry their units.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from lobes.sim.amb_loop import SimulationSettings

__all__ = ["LINEAR_BEARING", "bearing_checks", "scenario_metrics", "settling_time"]

LINEAR_BEARING = (
    "the linear bearing model takes the force as ks·u + ki·i, linear in current and "
    "displacement about the bias point: valid for |i| well below the bias current i0 and "
    "|u| well below the air gap g0"
)
"""What the linearized bearing assumes (docs/theory.md §3), said with every warning about it."""

_AXES = ("xA", "xB", "yA", "yB")


def bearing_checks(
    controller: str,
    time: NDArray[np.float64],
    current: NDArray[np.float64],
    displacement: NDArray[np.float64],
    bias_current: float | None,
    air_gap: float | None,
    current_limit: float | None,
    nonlinear: bool,
) -> tuple[list[str], list[str]]:
    """Warnings and notes on one controller's run where it leaves the bearing model's range.

    time (n,) [s]; current (n, 4) coil control currents [A] and displacement (n, 4) of the
    rotor at the bearings [m], axes ``[xA, xB, yA, yB]``; bias_current i0 [A] and air_gap
    g0 [m] (None: not known, the bearings given by ks and ki alone); current_limit [A] or
    None; nonlinear: the exact magnet force was simulated (else the linear one).
    Past i0 one coil of the differential pair would carry i0 − |i| < 0: its force reverses,
    which no magnet does, and the linear model does not hold there either.
    """
    warnings: list[str] = []
    notes: list[str] = []
    mag = np.abs(current)
    k, axis = np.unravel_index(int(np.argmax(mag)), mag.shape)
    peak, at = float(mag[k, axis]), f"at bearing axis {_AXES[axis]} (t = {time[k]:.4g} s)"
    model = "" if nonlinear else f"; {LINEAR_BEARING}"
    if bias_current is None:
        notes.append(
            f"{controller}: the coil current peaks at {peak:.3g} A {at}; the bias current i0 is "
            "not known (bearings given by ks and ki; give air_gap_m, bias_current_a, turns and "
            f"pole_area_m2 to check it){model}"
        )
    elif peak > bias_current:
        warnings.append(
            f"{controller}: the coil current reaches {peak:.3g} A {at}, {peak / bias_current:.3g}× "
            f"the bias current i0 = {bias_current:g} A: past i0 one coil's current i0 − |i| "
            f"would be negative and its force reverse{model}; limit the current "
            f"(simulation.current_limit_a: {bias_current:g})"
        )
    if current_limit is not None:
        if peak > current_limit * (1 + 1e-9):
            warnings.append(
                f"{controller}: the coil current reaches {peak:.3g} A {at}, beyond "
                f"simulation.current_limit_a = {current_limit:g} A (the amplifier's lag carries "
                "it past the limited command)"
            )
        held = float(np.mean(np.any(mag >= current_limit * (1 - 1e-9), axis=1)))
        if held > 0:
            notes.append(
                f"{controller}: the current limit {current_limit:g} A holds a coil current for "
                f"{held:.1%} of the run: the loop is saturated there, beyond its linear design"
            )
    if air_gap is not None:
        u = np.abs(displacement)
        k, axis = np.unravel_index(int(np.argmax(u)), u.shape)
        if u[k, axis] >= air_gap:
            warnings.append(
                f"{controller}: the rotor moves {u[k, axis] * 1e3:.3g} mm at bearing axis "
                f"{_AXES[axis]} (t = {time[k]:.4g} s), beyond the air gap g0 = "
                f"{air_gap * 1e3:g} mm: it would touch down{model}"
            )
    return warnings, notes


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
