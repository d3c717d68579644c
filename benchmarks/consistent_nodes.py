"""Accuracy and cost of the speed-consistent boundary against its nodes.

The exact speed-consistent ZOA boundary at a spindle speed n uses the FRF at rotor speed n
itself; `lobes` interpolates between rotor-speed nodes instead: every one of
`sweep.speed_consistent_nodes` (``refine=None``), or, as `lobes sweep` does, a coarse subset
refined where the end nodes of an interval disagree (``refine``: a relative tolerance).
This compares both with the exact solution at every speed of
configs/qiao2020_amb_spindle.yaml, both controllers (about a minute):

    python benchmarks/consistent_nodes.py [CONFIG]
"""

from __future__ import annotations

import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time
from pathlib import Path

import numpy as np

import lobes
from lobes.stability.consistent import speed_consistent_boundary
from lobes.stability.methods import CONSISTENT_REFINE
from lobes.stability.zoa import lobe_boundary, zoa_lobes
from lobes.units import RPM

ROOT = Path(__file__).resolve().parents[1]
SETTINGS = [(41, None), (81, None), (161, None), (81, 0.05), (81, 0.02), (81, 0.01), (161, 0.02)]


def main() -> None:
    path = (
        Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "configs" / "qiao2020_amb_spindle.yaml"
    )
    cfg, base = lobes.load_config(path)
    problem = lobes.build_problem(cfg, base)
    w, grid, cut = problem.chatter_freq, problem.spindle_speed, problem.cutting
    n_lobes = cfg.sweep.lobes
    print(f"{grid.size} speeds, {w.size} chatter frequencies; lobes sweep uses "
          f"refine = {CONSISTENT_REFINE} on {cfg.sweep.speed_consistent_nodes} nodes")  # fmt: skip
    for case in problem.cases:
        if case.family is None:
            continue
        family = case.family
        exact = np.concatenate(
            [
                [
                    lobe_boundary(
                        zoa_lobes(g, w, cut, n_lobes), grid[i + k : i + k + 1]
                    ).depth_limit[0]
                    for k, g in enumerate(family.frf_over(w, grid[i : i + 8]))
                ]
                for i in range(0, grid.size, 8)
            ]
        )
        for n_nodes, refine in SETTINGS:
            nodes = np.linspace(grid[0], grid[-1], n_nodes)
            calls: list[int] = []

            def frf_over(s: np.ndarray, calls: list[int] = calls, f: object = family) -> np.ndarray:
                calls.append(s.size)
                return f.frf_over(w, s)  # type: ignore[attr-defined]

            t0 = time.perf_counter()
            approx = speed_consistent_boundary(
                frf_over, nodes, w, cut, n_lobes, grid, refine=refine
            )
            dt = time.perf_counter() - t0
            err = np.abs(approx.depth_limit / exact - 1)
            print(
                f"{case.controller}, {n_nodes} nodes, refine {refine}: {sum(calls)} solved, "
                f"{dt * 1e3:.0f} ms; worst {err.max():.3%} at {grid[err.argmax()] / RPM:.0f} rpm, "
                f"99th percentile {np.percentile(err, 99):.4%}, median {np.median(err):.5%}"
            )


if __name__ == "__main__":
    main()
