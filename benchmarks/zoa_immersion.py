"""Zero-order (ZOA) against semi-discretization (SDM) across radial immersion.

    python benchmarks/zoa_immersion.py                 # 201 speeds, down and up milling
    python benchmarks/zoa_immersion.py --speeds 401 --immersions 0.05 0.1 0.2

Workload: the 1-DOF benchmark (``configs/benchmark_1dof_ae005.yaml``: Insperger & Stépán
2004, one mode in x, N = 2) on ``--speeds`` spindle speeds from 5000 to 25000 rpm, with the
radial immersion a_e/D and the milling direction replaced. Both methods solve the same
problem; SDM at its default 160 steps, searched up to its default 10 mm. The figure compared
is what the sweep reports as the lowest limit in the range (the minimum of the boundary over
the grid); the error is ZOA's against SDM's. Also printed: the share of speeds where ZOA is
more than 5% above SDM (a cut ZOA calls stable that chatters) and the flip speeds SDM finds.
The threshold ``lobes.stability.methods.ZOA_MIN_IMMERSION`` is read off this table.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import lobes
from lobes.stability.methods import SemiDiscretization, ZeroOrder
from lobes.units import MM, RPM

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--speeds", type=int, default=201)
    parser.add_argument(
        "--immersions", type=float, nargs="+", default=[0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 1.0]
    )
    parser.add_argument("--milling", nargs="+", default=["down", "up"])
    args = parser.parse_args()
    cfg, folder = lobes.load_config(ROOT / "configs/benchmark_1dof_ae005.yaml")
    base = lobes.build_problem(cfg, folder)
    grid = np.linspace(5000, 25000, args.speeds) * RPM
    print(
        "| milling | a_e/D | ZOA lowest [mm] at [rpm] | SDM lowest [mm] at [rpm] | error "
        "| speeds ZOA > 1.05 SDM | SDM flip speeds |"
    )
    print("|---|---|---|---|---|---|---|")
    for milling in args.milling:
        for ae in args.immersions:
            cut = dataclasses.replace(base.cutting, radial_immersion=ae, milling=milling)
            problem = base.with_(cutting=cut, spindle_speed=grid)
            (zoa,) = ZeroOrder(30).solve(problem)
            (sdm,) = SemiDiscretization().solve(problem)
            bz, bs = zoa.boundary.depth_limit, sdm.boundary.depth_limit
            iz, i_s = int(np.argmin(bz)), int(np.argmin(bs))
            both = np.isfinite(bz) & np.isfinite(bs)
            high = np.mean(bz[both] > 1.05 * bs[both]) if both.any() else np.nan
            kind = sdm.boundary.kind
            flips = int(np.sum(kind == "flip")) if kind is not None else 0
            print(
                f"| {milling} | {ae:g} | {bz[iz] / MM:.4f} at {grid[iz] / RPM:.0f} "
                f"| {bs[i_s] / MM:.4f} at {grid[i_s] / RPM:.0f} | {bz[iz] / bs[i_s] - 1:+.1%} "
                f"| {high:.0%} | {flips} of {grid.size} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
