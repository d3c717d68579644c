"""`lobes design` on a shared machine: its CPU time, how it splits over the cores, and the
wall time it would take on the cores idle.

    python benchmarks/design_idle.py [CONFIG]    # default configs/qiao2020_flexible_design.yaml
    python benchmarks/design_idle.py --polish-here    # the code before (commit 2e838d7), with
                                                      # its PYTHONPATH: the polish in this process

Runs `lobes.design.run.run_design` as `lobes design` does (seed 0, one worker per core) and
times the CPU of every part of the work, where it runs:

- the search: per population, the CPU of each worker's part; on idle cores a population
  takes as long as its slowest part;
- the checks after it split over the cores (the fine check's rotor speeds, the
  verification's controllers): per split, its slowest call;
- the rest (imports, config, the search's own bookkeeping, the serial parts of the
  checks): this process's CPU outside those calls.

The polish (Nelder–Mead, one candidate at a time) runs on a worker, as in `lobes design`
(``--polish-here``: in this process, as before); it counts in the search, serially.

The idle-wall estimate is their sum: an estimate, as CPU time on a loaded machine is
inflated by the other jobs' use of the caches, and process start-up waits are not CPU.
Prints one JSON object.
"""

from __future__ import annotations

import json
import resource
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

T_WALL, T_CPU = time.perf_counter(), time.process_time()

import numpy as np  # noqa: E402

import lobes  # noqa: E402
import lobes.design.optimize as optimize  # noqa: E402
import lobes.design.run as design_run  # noqa: E402
from lobes._threads import end_process_pool, process_pool  # noqa: E402
from lobes.config.design_build import build_design  # noqa: E402

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "qiao2020_flexible_design.yaml"
LOG: dict[str, list[list[float]]] = {"search": [], "split": []}
HERE: list[float] = []  # CPU [s] of the search's evaluations in this process (the polish)
POLISH_HERE = "--polish-here" in sys.argv  # as the code before, which polished here


def timed(fn: Callable[..., Any], *args: Any) -> tuple[Any, float]:
    """``fn(*args)`` and the CPU time [s] it took in the process that ran it."""
    c0 = time.process_time()
    out = fn(*args)
    return out, time.process_time() - c0


def _population(
    self: optimize.PopulationEvaluator, problem: Any, x: np.ndarray
) -> optimize.Evaluation:
    """PopulationEvaluator.__call__ on local processes, each part timed."""
    parts = [p for p in np.array_split(x, min(self.workers, len(x))) if len(p)]
    if self._pool is None or (len(parts) < 2 and POLISH_HERE):
        ev, cpu = timed(optimize.evaluate, problem, x)
        LOG["search"].append([cpu])
        HERE.append(cpu)
        return ev
    if len(parts) < 2:
        ev, cpu = self._pool.submit(timed, optimize.evaluate, problem, x).result()
        LOG["search"].append([cpu])
        return ev
    n = len(parts)
    res = list(self._pool.map(timed, [optimize.evaluate] * n, [problem] * n, parts))
    LOG["search"].append([cpu for _, cpu in res])
    return optimize._concat([ev for ev, _ in res])


def _on_cores(fn: Callable[..., Any], calls: list[tuple[Any, ...]], workers: int) -> list[Any]:
    """design.run._on_cores, each call timed."""
    if workers < 2 or len(calls) < 2:
        res = [timed(fn, *args) for args in calls]
    else:
        pool = process_pool(min(workers, len(calls)) - 1)
        futures = [pool.submit(timed, fn, *args) for args in calls[1:]]
        res = [timed(fn, *calls[0]), *(f.result() for f in futures)]
    LOG["split"].append([cpu for _, cpu in res])
    return [out for out, _ in res]


def main() -> int:
    args = [a for a in sys.argv[1:] if a != "--polish-here"]
    config = Path(args[0]) if args else CONFIG
    optimize.PopulationEvaluator.__call__ = _population  # type: ignore[method-assign]
    if hasattr(design_run, "_on_cores"):
        design_run._on_cores = _on_cores
    spec = build_design(*lobes.load_config(config))
    c0 = time.process_time()
    result = design_run.run_design(spec, 0)
    c_design = time.process_time() - c0
    end_process_pool()
    load = c0 - T_CPU
    search = [max(p) for p in LOG["search"]]
    split = [max(p) for p in LOG["split"]]
    # this process's CPU in run_design outside the evaluations and split calls it ran
    serial = c_design - sum(p[0] for p in LOG["split"]) - sum(HERE)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = {
        "config": str(config),
        "candidates": int(result.history.objective.size),
        "cpu_s": {
            "imports_and_config": round(load, 2),
            "search": round(sum(map(sum, LOG["search"])), 2),
            "split_checks": round(sum(map(sum, LOG["split"])), 2),
            "serial_rest": round(serial, 2),
            "polish_in_this_process": round(sum(HERE), 2),
            "all": round(
                load
                + c_design
                - sum(HERE)
                + sum(sum(p[1:]) for p in LOG["split"])
                + sum(map(sum, LOG["search"])),
                2,
            ),
            "workers_by_rusage": round(children.ru_utime + children.ru_stime, 2),
        },
        "idle_wall_estimate_s": {
            "search": round(sum(search), 2),
            "split_checks": round(sum(split), 2),
            "serial": round(load + serial, 2),
            "total": round(load + serial + sum(search) + sum(split), 1),
        },
        "search_balance": round(sum(map(sum, LOG["search"])) / (2 * sum(search)), 3),
        "split_calls_cpu_s": [[round(c, 2) for c in p] for p in LOG["split"]],
        "wall_s": round(time.perf_counter() - T_WALL, 1),
        "timings": {k: round(v, 1) for k, v in result.timings.items()},
        "designed": [float(v) for v in result.best],
    }
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
