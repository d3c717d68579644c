"""Is the design an optimum? Two seeds, and the best of 2000 random feasible candidates.

    python benchmarks/design_check.py      # ~2 min on 2 cores

On `configs/qiao2020_design.yaml`: `lobes design` with seeds 1 and 2 must reach
limits within 2% of each other, and the search must beat the best of 2000 random feasible
candidates drawn uniformly in the same (default) bounds, evaluated by the same batch kernel
on the same grids: the returned design itself, evaluated on those search grids, must be at
least as deep. Exits 1 if any fails.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import lobes
from lobes.config.design_build import build_design
from lobes.design.candidates import DEFAULT_BOUNDS, PARAMETERS
from lobes.design.evaluate import evaluate
from lobes.design.run import design_problem, run_design

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "qiao2020_design.yaml"


def main() -> int:
    spec = build_design(*lobes.load_config(CONFIG))
    problem = design_problem(spec)
    limits, searched, deepest = [], [], []
    for seed in (1, 2):
        t0 = time.perf_counter()
        result = run_design(spec, seed)
        limits.append(result.designed.limit)
        # The same kernel and grids as the random candidates below: a fair comparison
        # (the reported limit is re-checked on finer grids, which moves it by ~0.1%).
        searched.append(float(evaluate(problem, result.best[None]).objective[0]))
        h = result.history
        deepest.append(float(h.objective[h.feasible].max()))
        print(f"seed {seed}: limit {result.designed.limit * 1e3:.6g} mm (fine grids), "
              f"{searched[-1] * 1e3:.6g} mm on the search grids "
              f"({time.perf_counter() - t0:.1f} s)")  # fmt: skip
    spread = abs(limits[0] - limits[1]) / max(limits)
    family = spec.family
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
    # The design returned (rounded, checked on finer grids) against random search, both on
    # the search grids; also the search's own deepest candidate, for the record.
    beats = min(searched) >= best_random
    depths = ", ".join(f"{d * 1e3:.6g}" for d in deepest)
    print(f"seeds agree to {spread:.3%} (target ≤ 2%); the designs "
          f"{', '.join(f'{v * 1e3:.6g}' for v in searched)} mm on the search grids beat the "
          f"best random: {beats} (deepest candidates of the searches {depths} mm)")  # fmt: skip
    return 0 if spread <= 0.02 and beats else 1


if __name__ == "__main__":
    sys.exit(main())
