"""SDM work split over a process pool: the spindle speeds are independent."""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from lobes.structures import StateSpace

if TYPE_CHECKING:
    from lobes.problem import Problem
    from lobes.stability.methods import SemiDiscretization as SemiDiscretizationMethod

__all__: list[str] = []


@dataclass(frozen=True)
class _Task:
    """One SDM job: the structure, the grid indices it covers, the dominant FRF peak [rad/s]
    (to unfold the aliased chatter frequency)."""

    ss: StateSpace
    index: NDArray[np.int_]
    near: float


# Below this many spindle speeds a process pool costs more (≈1 s to start) than it saves.
_PARALLEL_MIN_SPEEDS = 16


def _workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _split(ss: StateSpace, n: int, near: float) -> list[_Task]:
    """Interleaved chunks of one structure's speeds, so that every worker gets low and high
    speeds alike (low speeds cost more: more lobes, smaller depths)."""
    parts = max(1, 3 * _workers()) if n >= _PARALLEL_MIN_SPEEDS else 1
    return [_Task(ss, np.arange(i, n, parts), near) for i in range(min(parts, n))]


def _run_sdm(
    tasks: list[_Task],
    model: Problem,
    method: SemiDiscretizationMethod,
    progress: Callable[[int, int], None] | None = None,
) -> list[Any]:
    """sdm_boundary for every task, on a process pool when there is enough work: the speeds
    are independent, and each process runs one BLAS thread. ``progress(done, total)`` is
    called as tasks complete."""
    from lobes.stability.sdm import SemiDiscretization, sdm_boundary

    sdm = SemiDiscretization(method.steps)
    args = [
        (t.ss, model.cutting, model.spindle_speed[t.index], method.depth_max, sdm) for t in tasks
    ]
    n_speeds = sum(t.index.size for t in tasks)
    workers = min(_workers(), len(tasks))
    if workers < 2 or n_speeds < _PARALLEL_MIN_SPEEDS:
        out = []
        for a in args:
            out.append(sdm_boundary(*a))
            if progress is not None:
                progress(len(out), len(args))
        return out
    # spawn, not fork: forking a process that has BLAS threads can deadlock.
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [pool.submit(sdm_boundary, *a) for a in args]
        if progress is not None:
            for done, _ in enumerate(as_completed(futures), start=1):
                progress(done, len(futures))
        return [f.result() for f in futures]
