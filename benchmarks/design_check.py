"""Is the design an optimum? Two seeds, and the best of 2000 random feasible candidates.

    python benchmarks/design_check.py      # ~2 min on 2 cores

On `configs/qiao2020_design.yaml` (issue 11): `lobes design` with seeds 1 and 2 must reach
limits within 2% of each other, and the design must beat the best of 2000 random feasible
candidates drawn uniformly in the same (default) bounds, evaluated by the same batch kernel.
Exits 1 if either fails.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import lobes
from lobes.config.build import build_spindle
from lobes.config.load import read_mapping
from lobes.design.candidates import DEFAULT_BOUNDS, PARAMETERS
from lobes.design.evaluate import evaluate
from lobes.design.run import _cutting, design_problem, run_design

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "qiao2020_design.yaml"


def main() -> int:
    cfg, base = lobes.load_config(CONFIG)
    source = read_mapping(CONFIG)
    limits = []
    for seed in (1, 2):
        t0 = time.perf_counter()
        result = run_design(cfg, base, source, seed)
        limits.append(result.designed.limit)
        print(f"seed {seed}: limit {result.designed.limit * 1e3:.6g} mm "
              f"({time.perf_counter() - t0:.1f} s)")  # fmt: skip
    spread = abs(limits[0] - limits[1]) / max(limits)
    assert cfg.structure.amb_spindle is not None
    problem, _ = design_problem(cfg, build_spindle(cfg.structure.amb_spindle), _cutting(cfg))
    family = cfg.design.controller if cfg.design is not None else "modal"
    bounds = np.array([DEFAULT_BOUNDS[family][p] for p in PARAMETERS[family]])
    rng = np.random.default_rng(12345)
    feasible: list[float] = []
    drawn = 0
    while len(feasible) < 2000 and drawn < 40_000:
        x = bounds[:, 0] + (bounds[:, 1] - bounds[:, 0]) * rng.random((200, bounds.shape[0]))
        e = evaluate(problem, x)
        drawn += x.shape[0]
        feasible.extend(e.objective[e.feasible].tolist())
    best_random = max(feasible[:2000])
    print(f"random: {drawn} drawn, {min(len(feasible), 2000)} feasible used, best "
          f"{best_random * 1e3:.6g} mm")  # fmt: skip
    print(f"seeds agree to {spread:.2%} (target ≤ 2%); design beats random: "
          f"{min(limits) > best_random}")  # fmt: skip
    return 0 if spread <= 0.02 and min(limits) > best_random else 1


if __name__ == "__main__":
    sys.exit(main())
