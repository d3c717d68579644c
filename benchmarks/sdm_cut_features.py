"""SDM with a helix or variable pitch against the straight-tooth SDM, in one process.

    PYTHONPATH=src python benchmarks/sdm_cut_features.py [--speeds 200]

Target (issue "The cut as shops run it"): SDM with a helix or variable pitch on 200 speeds at
most 2× the straight-tooth SDM. Each row is ``sdm_boundary`` (160 steps, Richardson, islands
on, one process, one BLAS thread) on ``--speeds`` speeds, its CPU time against the straight
cutter's on the same workload, back to back in this process (CPU time, not wall time: the
machine is shared, and one process keeps CPU time blind to nothing but other processes):

- the 1-DOF benchmark (configs/benchmark_1dof_slot.yaml, N = 2), at a_e/D 1 and 0.5:
  helix 30° on a 16 mm tool; pitch 160°/200° (no symmetry: a period of one revolution);
- configs/variable_pitch.yaml (4 flutes, 2-DOF): its 70/110/70/110 pitch (a period of half
  a revolution), and a 30° helix on the uniform cutter.

Prints a Markdown table: CPU seconds of each, their ratio, the largest relative change of the
boundary against the straight cutter. ``--repeat R`` runs each pair R times, alternating, and
prints the medians (the CPU time of one process still moves with the load of the others: on
the shared machine one pair's ratio varies by ±30 %).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import lobes
from lobes.stability.sdm import Discretization, sdm_boundary
from lobes.units import RPM

ROOT = Path(__file__).resolve().parents[1]


def timed(ss, cut, grid, depth_max):  # type: ignore[no-untyped-def]
    """CPU seconds of this process (steadier than wall time on a shared machine: one
    process, one BLAS thread, nothing idle) and the boundary."""
    t0 = time.process_time()
    b = sdm_boundary(ss, cut, grid, depth_max, Discretization(160))
    return time.process_time() - t0, b.depth_limit


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--speeds", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    rows = []
    cfg, folder = lobes.load_config(ROOT / "configs/benchmark_1dof_slot.yaml")
    one = lobes.build_problem(cfg, folder)
    ss = one.cases[0].at(0.0).state_space()
    grid = np.linspace(5000, 25000, args.speeds) * RPM
    for ae in (1.0, 0.5):
        base = dataclasses.replace(one.cutting, radial_immersion=ae, tool_diameter=0.016)
        features = {
            "helix 30°": dataclasses.replace(base, helix_angle=np.radians(30.0)),
            "pitch 160/200°": dataclasses.replace(
                base, pitch_angles=(np.radians(160.0), np.radians(200.0))
            ),
        }
        rows += [(f"1-DOF, N = 2, a_e/D {ae:g}", name, ss, base, c, grid, 10e-3)
                 for name, c in features.items()]  # fmt: skip
    cfg, folder = lobes.load_config(ROOT / "configs/variable_pitch.yaml")
    vp = lobes.build_problem(cfg, folder)
    ss4 = vp.cases[0].at(0.0).state_space()
    uniform = dataclasses.replace(vp.cutting, pitch_angles=None)
    grid4 = np.linspace(6000, 24000, args.speeds) * RPM
    rows += [
        ("variable_pitch.yaml, N = 4", "pitch 70/110/70/110°",
         ss4, uniform, vp.cutting, grid4, 20e-3),
        ("variable_pitch.yaml, N = 4", "helix 30°",
         ss4, uniform, dataclasses.replace(uniform, helix_angle=np.radians(30.0)), grid4, 20e-3),
    ]  # fmt: skip
    print(
        f"{args.speeds} speeds, 160 steps, Richardson, islands on, one process, "
        f"median of {args.repeat}"
    )
    print("| workload | feature | straight, CPU [s] | feature, CPU [s] | ratio | largest change |")
    print("|---|---|---|---|---|---|")
    for work, name, s, straight, feature, g, depth_max in rows:
        pairs = []
        for _ in range(args.repeat):
            t_s, b_s = timed(s, straight, g, depth_max)
            t_f, b_f = timed(s, feature, g, depth_max)
            pairs.append((t_s, t_f, t_f / t_s))
        t_s, t_f, ratio = (float(np.median(x)) for x in zip(*pairs, strict=True))
        both = np.isfinite(b_s) & np.isfinite(b_f)
        change = np.max(np.abs(b_f[both] / b_s[both] - 1)) if both.any() else np.nan
        print(
            f"| {work} | {name} | {t_s:.1f} | {t_f:.1f} | {ratio:.2f}× | {change:.1%} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
