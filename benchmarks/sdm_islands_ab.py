"""Issue 12, island check: before/after in one process, interleaved (noise cancels).

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=src python benchmarks/sdm_islands_ab.py [repeats]

``sdm_boundary`` on the 1-DOF slotting grid of benchmarks/run.py (200 speeds, 160 steps,
Richardson) with the island check as before (every scan depth below the bracket on the
80-step map, one Arnoldi solve each), with the shortcut (``Search.stable_below``: a norm
bound, then one batch of formed maps), and without the check; ms per speed, and whether the
first two boundaries are bit-identical.
"""

from __future__ import annotations

import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
from run import ONE_DOF, _sdm_model

from lobes.stability import sdm_search as sdm
from lobes.stability.sdm import Discretization, sdm_boundary


def main(repeats: int) -> None:
    model = _sdm_model(ONE_DOF, 200)
    ss, cut = model.cases[0].at(0.0).state_space(), model.cutting
    fast = sdm.Search.stable_below
    times: dict[str, list[float]] = {"before": [], "now": [], "no island check": []}
    out = {}
    for _ in range(repeats):
        for name in times:
            sdm.Search.stable_below = fast if name == "now" else (lambda self, below: False)  # type: ignore[method-assign]
            t = time.perf_counter()
            method = Discretization(160, islands=name != "no island check")
            out[name] = sdm_boundary(ss, cut, model.spindle_speed, 10e-3, method)
            times[name].append((time.perf_counter() - t) / model.spindle_speed.size * 1e3)
    sdm.Search.stable_below = fast  # type: ignore[method-assign]
    for name, v in times.items():
        print(f"{name}: " + " ".join(f"{x:.1f}" for x in v) + " ms per speed")
    a, b = out["now"], out["before"]
    same = np.array_equal(a.depth_limit, b.depth_limit) and np.array_equal(a.kind, b.kind)
    print("now == before, bit for bit:", same)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2)
