"""Measure how the lobes of configs/qiao2020_amb_spindle.yaml move with rotor speed.

Prints, per controller and rotor speed, the lowest limit in the speed range (at a fixed rotor
speed on this config it is also the absolute limit: a lobe minimum lies inside the range) and
the dominant pocket (the highest interior maximum of the boundary). Run: python docs/lobe_shift.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import lobes

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "qiao2020_amb_spindle.yaml"


def main() -> None:
    cfg, folder = lobes.load_config(CONFIG)
    result = lobes.run_sweep(lobes.build_problem(cfg, folder))
    print("controller | rotor speed | lowest limit [mm] at [rpm] | dominant pocket [rpm, mm]")
    for case in result.cases:
        b = case.boundary
        rpm = b.spindle_speed * 60 / (2 * np.pi)
        depth_mm = b.depth_limit * 1e3
        top = b.pocket()  # the highest interior local maximum, as `lobes sweep` prints
        pocket = f"{rpm[top]:.0f}, {depth_mm[top]:.3f}" if top is not None else "none"
        i = int(np.argmin(depth_mm))
        print(
            f"{case.controller} | {case.rotor_speed_label} | {depth_mm[i]:.4f} at {rpm[i]:.0f} | "
            f"{pocket}"
        )


if __name__ == "__main__":
    main()
