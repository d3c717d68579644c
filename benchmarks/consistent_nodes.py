"""Accuracy of the speed-consistent boundary against the node count.

The exact speed-consistent ZOA boundary at a spindle speed n uses the FRF at rotor speed n
itself; `lobes` interpolates between `sweep.speed_consistent_nodes` rotor speeds instead.
This compares both at every speed of configs/qiao2020_amb_spindle.yaml (about a minute).
Run: python benchmarks/consistent_nodes.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import lobes
from lobes.stability.zoa import lobe_boundary, speed_consistent_boundary, zoa_lobes

ROOT = Path(__file__).resolve().parents[1]
RPM = 2 * np.pi / 60


def main() -> None:
    cfg, base = lobes.load_config(ROOT / "configs" / "qiao2020_amb_spindle.yaml")
    model = lobes.build_problem(cfg, base)
    spindle, w, grid, cut = model.spindle, model.chatter_freq, model.spindle_speed, model.cutting
    assert spindle is not None
    for name, ctrl in model.controllers:

        def frf_at(speed: float, ctrl: object = ctrl) -> np.ndarray:
            return spindle.tool_frf(ctrl, w, speed)[0]  # type: ignore[arg-type]

        exact = np.array(
            [
                lobe_boundary(
                    zoa_lobes(frf_at(float(n)), w, cut, cfg.sweep.lobes), np.array([n])
                ).depth_limit[0]
                for n in grid
            ]
        )
        for n_nodes in (41, 81, 161):
            nodes = np.linspace(grid[0], grid[-1], n_nodes)
            approx = speed_consistent_boundary(
                lambda s, c=ctrl: spindle.tool_frf(c, w, s), nodes, w, cut, cfg.sweep.lobes, grid
            )
            err = np.abs(approx.depth_limit / exact - 1)
            print(
                f"{name}, {n_nodes} nodes: worst {err.max():.3%} at "
                f"{grid[err.argmax()] / RPM:.0f} rpm, 99th percentile "
                f"{np.percentile(err, 99):.4%}, median {np.median(err):.5%}"
            )


if __name__ == "__main__":
    main()
