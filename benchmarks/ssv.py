"""SDM under spindle speed variation: wall time on a speed grid, and the step convergence.

    python benchmarks/ssv.py                    # 100 speeds, ratio 0.02, 160 steps (Richardson)
    python benchmarks/ssv.py --speeds 20 --steps 80 --ratio 0.1
    python benchmarks/ssv.py --serial           # one process (per-speed cost without the pool)

Workload: ``configs/speed_variation.yaml`` (the 1-DOF slotting benchmark, sine ±10 %) on
``--speeds`` mean speeds from 4000 to 12000 rpm, frequency ratio ``--ratio`` (0.02: 100
tooth passes per modulation period). Times the speed-variation part of the sweep alone
(:func:`lobes.stability.ssv.run_ssv_jobs`, on the process pool unless ``--serial``), each
bracket started from the constant-speed SDM limit as the sweep does (that boundary is
computed first, untimed). Then, at 6000 rpm, the critical depth against the steps per
tooth period, with and without Richardson extrapolation.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import lobes
from lobes.cutting import SpeedVariation
from lobes.stability.sdm import Discretization, sdm_boundary
from lobes.stability.ssv import SsvJob, run_ssv_jobs, ssv_boundary
from lobes.units import MM, RPM

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--speeds", type=int, default=100)
    parser.add_argument("--steps", type=int, default=160)
    parser.add_argument("--ratio", type=float, default=0.02)
    parser.add_argument("--serial", action="store_true")
    args = parser.parse_args()
    problem = lobes.build_problem(*lobes.load_config(ROOT / "configs" / "speed_variation.yaml"))
    ss = problem.cases[0].at(0.0).state_space()
    cut = problem.cutting
    v = SpeedVariation(0.1, args.ratio)
    speeds = np.linspace(4000, 12000, args.speeds) * RPM
    const = sdm_boundary(ss, cut, speeds, 0.01, Discretization(args.steps))
    guess = np.where(np.isfinite(const.depth_limit), const.depth_limit, np.nan)
    if args.serial:
        import lobes.stability.ssv as ssv_mod

        ssv_mod._PARALLEL_MIN_SPEEDS = 10**9
    t0, c0 = time.perf_counter(), time.process_time()
    (b,) = run_ssv_jobs([SsvJob(ss, speeds, guess)], cut, v, 0.01, args.steps)
    wall, cpu_s = time.perf_counter() - t0, time.process_time() - c0
    cpu = os.cpu_count()
    print(
        f"ssv: {args.speeds} speeds, ratio {args.ratio} ({b.notes[0] if b.notes else 'exact'}), "
        f"{args.steps} steps with Richardson: {wall:.1f} s wall "
        f"({1e3 * wall / args.speeds:.0f} ms per speed, {cpu} cores, "
        f"{'serial' if args.serial else 'pool'})"
    )
    if args.serial:  # this process did all the work: its CPU time is the work's
        print(f"  CPU time {cpu_s:.1f} s ({1e3 * cpu_s / args.speeds:.0f} ms per speed)")
    lift = b.depth_limit / const.depth_limit
    print(
        f"  limit with / without variation: median {np.median(lift):.2f}, "
        f"min {lift.min():.2f} at {speeds[np.argmin(lift)] / RPM:.0f} rpm, "
        f"max {lift.max():.2f} at {speeds[np.argmax(lift)] / RPM:.0f} rpm"
    )
    print("convergence at 6000 rpm (critical depth [mm]):")
    omega = 6000 * RPM
    for steps in (40, 80, 160, 320):
        row = []
        for rich in (False, True):
            c = ssv_boundary(ss, cut, v, [omega], 0.01, steps, [1e-3], 1e-8, rich)
            row.append(f"{c.depth_limit[0] / MM:.5f}")
        print(f"  steps {steps:4d}: plain {row[0]}, Richardson {row[1]}")


if __name__ == "__main__":
    main()
