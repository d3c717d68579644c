"""Draw docs/variable_pitch.png: uniform against variable pitch on configs/variable_pitch.yaml.

The config's 4-flute cutter at 70/110/70/110 pitch and the same cutter at uniform 90° pitch,
each by the semi-discretization (solid) and the zero-order solution (dashed; for the variable
pitch, the extension of Altintas, Engin & Budak 1999). Prints the lowest limit of each and the
largest gap between the two methods. Run: python docs/variable_pitch.py
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import lobes
from lobes.stability.results import speed_ranges
from lobes.units import MM, RPM

HERE = Path(__file__).resolve().parent
CONFIG = HERE.parent / "configs" / "variable_pitch.yaml"


def main() -> None:
    cfg, folder = lobes.load_config(CONFIG)
    variable = lobes.build_problem(cfg, folder)
    uniform = variable.with_(cutting=dataclasses.replace(variable.cutting, pitch_angles=None))
    fig, ax = plt.subplots(figsize=(9, 4.8), layout="constrained")
    sdm_of = {}
    for label, problem, colour in (
        ("uniform 90°", uniform, "tab:blue"),
        ("variable 70/110°", variable, "tab:red"),
    ):
        sdm = lobes.run_sweep(problem, method="sdm").cases[0].boundary
        sdm_of[label] = sdm
        zoa = lobes.run_sweep(problem, method="zoa").cases[0].boundary
        rpm = sdm.spindle_speed / RPM
        ax.plot(rpm, sdm.depth_limit / MM, color=colour, lw=1.6, label=f"{label}, SDM")
        ax.plot(rpm, zoa.depth_limit / MM, color=colour, lw=1.0, ls="--", label=f"{label}, ZOA")
        both = np.isfinite(sdm.depth_limit) & np.isfinite(zoa.depth_limit)
        gap = np.abs(zoa.depth_limit[both] / sdm.depth_limit[both] - 1)
        i = int(np.argmin(sdm.depth_limit))
        print(
            f"{label}: SDM lowest {sdm.depth_limit[i] / MM:.3f} mm at {rpm[i]:.0f} rpm; ZOA "
            f"lowest {np.nanmin(zoa.depth_limit) / MM:.3f} mm; ZOA against SDM: median "
            f"{np.median(gap):.1%}, largest {gap.max():.1%}"
        )
    uni, var = sdm_of["uniform 90°"], sdm_of["variable 70/110°"]
    rpm = uni.spindle_speed / RPM
    above = var.depth_limit > uni.depth_limit
    print(f"variable pitch above uniform (SDM) at: {speed_ranges(above, rpm, 6)}")
    flips = var.kind == "flip" if var.kind is not None else np.zeros(rpm.size, dtype=bool)
    print(f"variable pitch, SDM flip speeds: {speed_ranges(flips, rpm, 6)}")
    ax.set_xlabel("spindle speed [rpm]")
    ax.set_ylabel("limit depth b_lim [mm]")
    ax.set_ylim(0, 12)
    ax.set_title(f"{cfg.name}: a_e/D = {cfg.cutting.radial_immersion:g}, down milling")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.savefig(HERE / "variable_pitch.png", dpi=110)


if __name__ == "__main__":
    main()
