"""`lobes design` on a flexible rotor: the batch kernel against the one-at-a-time route.

    python benchmarks/design_flexible.py            # 24 candidates, ~1 min on 2 cores
    python benchmarks/design_flexible.py --quick    # 8 candidates

On `configs/qiao2020_flexible_design.yaml`'s search grids (7 rotor speeds for the roots,
13 for the sensitivity and the speed-consistent nodes, 600 sensitivity and 1,200 chatter
frequencies; 40 modal coordinates, 132 closed-loop states with the notch and low pass),
the same candidates, one process, one BLAS thread each:
`lobes.design.evaluate.evaluate` (`lobes.design.station_kernel`) against
`evaluate_serial` (`AmbSpindle.check_stable`, `closed_loop_modes`, `sensitivity_peaks`,
`tool_frf` and `speed_consistent_boundary`, one candidate at a time). The candidates:
half random inside the config's bounds (most of them unstable, as early in a search), half
within ±15 % of the bundled design (as late in a search, most of them stable, some
feasible, so that the tool FRF and boundary are timed too). The batch is timed warm: its
structure receptances, solved once per problem and process, are reported apart. Exits 1
if the two routes disagree on feasibility, on a damping ratio by more than 1e-6 (roots
that are nearly double at rest move by ~√eps between two eigensolvers) or on a peak
sensitivity or objective by more than 1e-8, or if the ratio is below 5.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

import lobes
from lobes.config.design_build import build_design
from lobes.design import station_kernel as sk
from lobes.design.evaluate import evaluate, evaluate_serial
from lobes.design.run import design_problem

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "qiao2020_flexible_design.yaml"
NEAR = np.array(
    [
        [55.566, 0.435434, 110.954, 0.724783, 8638.46, 4060.07, 194.922, 20.531, 1261.71, 0.1614],
        [56.0, 0.44, 112.0, 0.72, 8600.0, 4050.0, 190.0, 20.0, 1260.0, 0.16],
        [60.0, 0.5, 95.0, 0.85, 8000.0, 3800.0, 150.0, 4.0, 1250.0, 0.16],
    ]
)
FLOOR = 5.0


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    n = 8 if args.quick else 24
    spec = build_design(*lobes.load_config(CONFIG))
    problem = design_problem(spec)
    rng = np.random.default_rng(0)
    lo, hi = spec.bounds[:, 0], spec.bounds[:, 1]
    n_near = n // 2 - NEAR.shape[0]
    near = NEAR[0] * np.exp(rng.uniform(-0.15, 0.15, (n_near, lo.size)))
    near = np.clip(near, lo, hi)
    far = lo + (hi - lo) * rng.random((n - n // 2, lo.size))
    x = np.vstack([NEAR, near, far])
    with threadpool_limits(limits=1, user_api="blas"):
        t0 = time.perf_counter()
        sk.station_receptances(problem.spindle, problem.sensitivity_freq, problem.rotor_speeds)
        t_structure = time.perf_counter() - t0
        evaluate(problem, x[:1])  # the chatter grid's receptances, once
        t0 = time.perf_counter()
        a = evaluate(problem, x)
        t_batch = time.perf_counter() - t0
        t0 = time.perf_counter()
        b = evaluate_serial(problem, x)
        t_serial = time.perf_counter() - t0
    ok = bool(np.array_equal(a.feasible, b.feasible))
    stable = b.min_damping_ratio > -1

    def rel(name: str, sel: np.ndarray) -> float:
        u, v = getattr(a, name)[sel], getattr(b, name)[sel]
        return float(np.max(np.abs(u / v - 1))) if sel.any() else 0.0

    f = b.feasible
    err_z = max(rel("min_damping_ratio", stable), rel("min_bending_damping_ratio", stable))
    err = max(rel("max_sensitivity", stable), rel("objective", f))
    ratio = t_serial / t_batch
    print(
        f"{n} candidates ({int(stable.sum())} stable, {int(f.sum())} feasible): batch "
        f"{t_batch / n * 1e3:.1f} ms per candidate, one at a time {t_serial / n * 1e3:.1f} ms, "
        f"ratio {ratio:.1f}× (target ≥ {FLOOR:g}×); structure receptances once "
        f"{t_structure:.2f} s; largest relative difference: damping {err_z:.1e}, "
        f"sensitivity and objective {err:.1e}"
    )
    return 0 if ok and err_z <= 1e-6 and err <= 1e-8 and ratio >= FLOOR else 1


if __name__ == "__main__":
    sys.exit(main())
