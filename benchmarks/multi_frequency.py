"""Multi-frequency lobes against ZOA (time) and the converged SDM (accuracy), issue 12.

    python benchmarks/multi_frequency.py            # 200 speeds, from harmonics 10 (the default)
    python benchmarks/multi_frequency.py --fixed    # harmonics 10 everywhere, no convergence check
    python benchmarks/multi_frequency.py --speeds 2000 --harmonics 6
    python benchmarks/multi_frequency.py --against-sdm 101   # also SDM(320) on 101 speeds

Workload: the 1-DOF benchmark at a_e/D = 0.05 (``configs/benchmark_1dof_ae005.yaml``: 20,000
chatter frequencies, 600–1600 Hz) on ``--speeds`` spindle speeds from 5000 to 25000 rpm. Both
methods start from the same FRF callable; ZOA is ``zoa_lobes`` + ``lobe_boundary`` (the
config's 30 lobes), the multi-frequency method ``MultiFrequency(harmonics).solve`` on the same
problem (the harmonics raised by its convergence check where needed; ``--fixed``: not).
Times are medians of ``--repeats`` runs after one warm-up, in this process, one BLAS
thread. Accuracy: the relative error against ``benchmarks/results/accuracy_reference.json``
(converged SDM) at its seven a_e/D = 0.05 speeds.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
from timing import median_time  # benchmarks/ is on the path of a script run from it

import lobes
from lobes.stability.methods import MultiFrequency, SemiDiscretization
from lobes.stability.multi_frequency import HARMONICS_TOLERANCE
from lobes.stability.results import harmonics_text
from lobes.stability.zoa import lobe_boundary, zoa_lobes
from lobes.units import RPM

ROOT = Path(__file__).resolve().parents[1]
REF_SPEEDS = (6000, 9000, 12000, 15000, 18000, 21000, 24000)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--speeds", type=int, default=200)
    parser.add_argument("--harmonics", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--against-sdm", type=int, default=0, metavar="N")
    parser.add_argument("--fixed", action="store_true", help="no convergence check")
    args = parser.parse_args()
    method = MultiFrequency(args.harmonics, tolerance=None if args.fixed else HARMONICS_TOLERANCE)
    if args.against_sdm:
        against_sdm(args.against_sdm, method)
        return
    cfg, folder = lobes.load_config(ROOT / "configs/benchmark_1dof_ae005.yaml")
    problem = lobes.build_problem(cfg, folder)
    grid = np.linspace(5000, 25000, args.speeds) * RPM
    problem = problem.with_(spindle_speed=grid)
    tool = problem.cases[0].at(0.0)
    w, cut = problem.chatter_freq, problem.cutting

    t_zoa = median_time(
        lambda: lobe_boundary(zoa_lobes(tool.frf(w), w, cut, 30), grid), args.repeats
    )
    t_mf, cpu_mf = _wall_and_cpu(lambda: method.solve(problem), args.repeats)
    print(f"{args.speeds} speeds × {w.size} chatter frequencies, harmonics {args.harmonics}")
    print(f"ZOA {t_zoa * 1e3:.1f} ms, multi-frequency {t_mf * 1e3:.0f} ms: {t_mf / t_zoa:.0f}× ZOA")
    print(
        f"  multi-frequency CPU time of this process {cpu_mf:.2f} s (steadier on a shared machine)"
    )
    print("  " + lobes.run_sweep(problem, method=method).summary()[0].split("; ")[-1])

    ref = json.loads((ROOT / "benchmarks/results/accuracy_reference.json").read_text())["depth_m"]
    at = problem.with_(spindle_speed=np.array(REF_SPEEDS, dtype=float) * RPM)
    (case,) = method.solve(at)
    b = case.boundary
    assert b.kind is not None
    for i, rpm in enumerate(REF_SPEEDS):
        sdm = ref[f"1dof_ae005@{rpm}rpm"]
        err = b.depth_limit[i] / sdm - 1
        print(
            f"  {rpm} rpm: {b.kind[i]:4s} {b.depth_limit[i] * 1e3:.4f} mm, "
            f"SDM {sdm * 1e3:.4f} mm, {err:+.2%}"
        )


def _wall_and_cpu(fn: Callable[[], object], repeats: int) -> tuple[float, float]:
    """Median wall time and median CPU time of this process [s] of ``repeats`` calls after a
    warm-up call (one BLAS thread, so CPU time is the work, whatever else the machine runs)."""
    fn()
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return float(np.median(wall)), float(np.median(cpu))


def against_sdm(n: int, method: MultiFrequency) -> None:
    """Both methods on n speeds, 5000–25000 rpm; SDM(320 steps, Richardson) as reference,
    searched up to its default 10 mm (where it finds none, the multi-frequency depth is
    printed: it should lie above 10 mm)."""
    cfg, folder = lobes.load_config(ROOT / "configs/benchmark_1dof_ae005.yaml")
    problem = lobes.build_problem(cfg, folder)
    problem = problem.with_(spindle_speed=np.linspace(5000, 25000, n) * RPM)
    t0 = time.perf_counter()
    (mf,) = method.solve(problem)
    t1 = time.perf_counter()
    (sdm,) = SemiDiscretization(320).solve(problem)
    t2 = time.perf_counter()
    a, b = mf.boundary, sdm.boundary
    both = np.isfinite(b.depth_limit)
    err = np.abs(a.depth_limit[both] / b.depth_limit[both] - 1)
    rpm = problem.spindle_speed / RPM
    print(f"{n} speeds: multi-frequency {t1 - t0:.1f} s, SDM(320) {t2 - t1:.1f} s")
    print(f"  |error| median {np.median(err):.3%}, max {err.max():.2%}; kind agrees at "
          f"{np.mean(a.kind[both] == b.kind[both]):.0%} of {both.sum()} speeds")  # fmt: skip
    for i in np.flatnonzero(both)[err > HARMONICS_TOLERANCE]:
        print(f"  > 0.5%: {rpm[i]:.0f} rpm {a.depth_limit[i] / b.depth_limit[i] - 1:+.2%}")
    if mf.harmonics is not None:
        print("  " + harmonics_text(a, mf.harmonics))
    print(f"  SDM none up to 10 mm at {rpm[~both].round()} rpm; multi-frequency there "
          f"{(a.depth_limit[~both] * 1e3).round(2)} mm")  # fmt: skip


if __name__ == "__main__":
    main()
