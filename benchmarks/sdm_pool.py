"""The SDM process pool: one fresh process per call, so that another tree can be timed too.

    PYTHONPATH=src python benchmarks/sdm_pool.py [repeats]
    PYTHONPATH=/tmp/other-tree/src python benchmarks/sdm_pool.py [repeats]

``run_sweep`` on the 1-DOF slotting grid of benchmarks/run.py (200 speeds, 160 steps,
Richardson, the pool on): the first call, which starts the workers, then ``repeats`` more in
the same process (the run.py row is the median of three such calls). Prints one JSON line:
wall seconds, the median of the repeats, the CPU seconds of each call in this process and
its workers (Linux: ``/proc``; steadier than wall time on a shared machine, but blind to
idle cores), and the boundary's depths (to check two trees agree). Only the public API is
used, so any tree with ``run_sweep`` runs it.
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as benchmarks/run.py

import lobes

ONE_DOF = Path(__file__).resolve().parents[1] / "configs" / "benchmark_1dof_slot.yaml"


def cpu_seconds() -> float:
    """CPU time [s] of this process, of its ended children and of the running ones."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    ended = resource.getrusage(resource.RUSAGE_CHILDREN)
    total = own.ru_utime + own.ru_stime + ended.ru_utime + ended.ru_stime
    tick = os.sysconf("SC_CLK_TCK")
    for task in Path(f"/proc/{os.getpid()}/task").iterdir():
        for kid in (task / "children").read_text().split():
            try:
                fields = Path(f"/proc/{kid}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:  # ended meanwhile
                continue
            total += (int(fields[11]) + int(fields[12])) / tick  # utime, stime
    return total


def main(repeats: int) -> None:
    cfg, folder = lobes.load_config(ONE_DOF)
    grid = cfg.sweep.spindle_speed_rpm.model_copy(update={"points": 200})
    sweep = cfg.sweep.model_copy(update={"method": "sdm", "spindle_speed_rpm": grid})
    problem = lobes.build_problem(cfg.model_copy(update={"sweep": sweep}), folder)
    times, cpu = [], []
    result = None
    for _ in range(repeats + 1):
        c0, t0 = cpu_seconds(), time.perf_counter()
        result = lobes.run_sweep(problem)
        times.append(time.perf_counter() - t0)
        cpu.append(cpu_seconds() - c0)
    assert result is not None
    print(
        json.dumps(
            {
                "first": times[0],
                "repeats": times[1:],
                "median": statistics.median(times[1:]) if repeats else None,
                "cpu": cpu,
                "depth": result.cases[0].boundary.depth_limit.tolist(),
            }
        )
    )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
