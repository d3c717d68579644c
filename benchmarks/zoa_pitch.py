"""The zero-order variable-pitch solution (Altintas, Engin & Budak 1999) against SDM.

    PYTHONPATH=src python benchmarks/zoa_pitch.py [--speeds 61] [--immersions 1 0.5 0.25 0.1]

Workload: configs/variable_pitch.yaml (4 flutes at 70/110/70/110°, one mode per direction),
down milling, the radial immersion replaced, ``--speeds`` speeds over its 6000–24000 rpm. SDM
at 160 steps with Richardson, searched to 20 mm. Printed per immersion: both lowest limits,
the median and largest relative gap of ZOA against SDM over the speeds where both have a
limit, the share of speeds where ZOA lies more than 5% above SDM (a cut ZOA calls stable that
chatters), and the speeds SDM labels flip (period doubling of the half-revolution period).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import lobes
from lobes.units import MM, RPM

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--speeds", type=int, default=61)
    parser.add_argument("--immersions", type=float, nargs="+", default=[1.0, 0.5, 0.25, 0.1])
    args = parser.parse_args()
    cfg, folder = lobes.load_config(ROOT / "configs/variable_pitch.yaml")
    base = lobes.build_problem(cfg, folder)
    grid = np.linspace(6000, 24000, args.speeds) * RPM
    print(
        "| a_e/D | ZOA lowest [mm] | SDM lowest [mm] | gap median | gap largest (at rpm) "
        "| speeds ZOA > 1.05 SDM | SDM flip speeds |"
    )
    print("|---|---|---|---|---|---|---|")
    for ae in args.immersions:
        cut = dataclasses.replace(base.cutting, radial_immersion=ae)
        problem = base.with_(cutting=cut, spindle_speed=grid)
        zoa = lobes.run_sweep(problem, method="zoa").cases[0].boundary
        sdm = lobes.run_sweep(problem, method="sdm").cases[0].boundary
        bz, bs = zoa.depth_limit, sdm.depth_limit
        both = np.isfinite(bz) & np.isfinite(bs)
        gap = bz[both] / bs[both] - 1
        k = int(np.argmax(np.abs(gap)))
        flips = int(np.sum(sdm.kind == "flip")) if sdm.kind is not None else 0
        print(
            f"| {ae:g} | {np.nanmin(bz) / MM:.3f} | {np.nanmin(bs) / MM:.3f} "
            f"| {np.median(np.abs(gap)):.1%} | {gap[k]:+.1%} ({grid[both][k] / RPM:.0f}) "
            f"| {np.mean(gap > 0.05):.0%} | {flips} of {grid.size} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
