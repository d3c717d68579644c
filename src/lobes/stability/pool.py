"""SDM work split over a process pool: the spindle speeds are independent."""

from __future__ import annotations

import collections
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from lobes._threads import end_process_pool, process_pool, single_blas_thread, usable_cores
from lobes.structures import StateSpace

if TYPE_CHECKING:
    from lobes.problem import Problem
    from lobes.stability.methods import SemiDiscretization as SemiDiscretizationMethod

__all__ = [
    "SdmTask",
    "run_sdm_task",
    "split_speeds",
]


@dataclass(frozen=True)
class SdmTask:
    """One SDM job: the structure, the grid indices it covers, the dominant FRF peak [rad/s]
    (to unfold the aliased chatter frequency)."""

    ss: StateSpace
    index: NDArray[np.int_]
    near: float


# Below this many spindle speeds the workers' start (a fresh interpreter importing scipy,
# several tens of speeds' worth of work) costs more than the pool saves.
_PARALLEL_MIN_SPEEDS = 48

_workers = usable_cores  # a module global, so that tests can set it
# Equal chunks per core: more even out the costlier low speeds, fewer keep more speeds
# continued from their neighbour (each chunk starts its search afresh from the ZOA limit).
_CHUNKS_PER_CORE = 3


def split_speeds(ss: StateSpace, n: int, near: float) -> list[SdmTask]:
    """Contiguous chunks of one structure's speeds: the search continues each speed from
    its neighbour's depth, which a contiguous chunk keeps (interleaved chunks needed 40 %
    more evaluations)."""
    if n < _PARALLEL_MIN_SPEEDS:
        return [SdmTask(ss, np.arange(n), near)]
    parts = min(n, _CHUNKS_PER_CORE * _workers())
    return [SdmTask(ss, idx, near) for idx in np.array_split(np.arange(n), parts)]


def run_sdm_task(
    tasks: list[SdmTask],
    model: Problem,
    method: SemiDiscretizationMethod,
    progress: Callable[[int, int], None] | None = None,
) -> list[Any]:
    """sdm_boundary for every task, on a process pool when there is enough work: the speeds
    are independent, and each process runs one BLAS thread. ``progress(done, total)`` is
    called as tasks complete.

    Ctrl-C (KeyboardInterrupt) kills the workers without waiting for their tasks, then
    propagates.
    """
    from lobes.stability.sdm import Discretization

    sdm = Discretization(method.steps)
    args = [
        (t.ss, model.cutting, model.spindle_speed[t.index], method.depth_max, sdm, guess, t.near)
        for t, guess in zip(tasks, _zoa_guesses(tasks, model), strict=True)
    ]
    n_speeds = sum(t.index.size for t in tasks)
    workers = min(_workers(), len(tasks))
    out: list[Any] = [None] * len(args)
    done = 0

    def finished(i: int, result: Any) -> None:
        nonlocal done
        out[i], done = result, done + 1
        if progress is not None:
            progress(done, len(args))

    if workers < 2 or n_speeds < _PARALLEL_MIN_SPEEDS:
        for i, a in enumerate(args):
            finished(i, _sdm_task(*a))
        return out
    from joblib.externals.loky import FIRST_COMPLETED, wait

    # cores − 1 workers take the chunks from the front, one at a time each; this process
    # takes one from the back whenever no worker has finished, so it computes while the
    # workers start (a fresh interpreter each) instead of waiting, and a worker waits at
    # most for the end of the chunk this process is on.
    pool = process_pool(workers - 1)
    pending = collections.deque(range(len(args)))
    running: dict[Any, int] = {}
    try:
        while pending or running:
            while pending and len(running) < workers - 1:
                i = pending.popleft()
                running[pool.submit(_sdm_task, *args[i])] = i
            if pending and not any(f.done() for f in running):
                i = pending.pop()
                finished(i, _sdm_task(*args[i]))
                continue
            for f in wait(running, return_when=FIRST_COMPLETED)[0]:
                finished(running.pop(f), f.result())
    except BaseException:
        end_process_pool()
        raise
    return out


def _zoa_guesses(tasks: list[SdmTask], model: Problem) -> list[NDArray[np.float64]]:
    """Each task's first guesses: the ZOA limit [m] at its speeds, computed once per
    structure over all its speeds rather than once per chunk (the depth found does not
    depend on the guess, only the search's length)."""
    from lobes.stability.sdm import zoa_estimate

    whole: dict[int, NDArray[np.float64]] = {}
    out = []
    for t in tasks:
        key = id(t.ss)
        if key not in whole:
            mine = np.concatenate([u.index for u in tasks if u.ss is t.ss])
            depth = np.full(model.spindle_speed.size, np.nan)
            depth[mine] = zoa_estimate(t.ss, model.cutting, model.spindle_speed[mine])
            whole[key] = depth
        out.append(whole[key][t.index])
    return out


@single_blas_thread  # many small matrices: BLAS threads only add synchronisation
def _sdm_task(
    ss: StateSpace,
    cutting: Any,
    speeds: NDArray[np.float64],
    depth_max: float,
    method: Any,
    zoa_depth: NDArray[np.float64],
    near: float,
) -> Any:
    """One task's SDM boundary (module level, so that a worker can import it)."""
    from lobes.stability.sdm import sdm_boundary

    return sdm_boundary(ss, cutting, speeds, depth_max, method, zoa_depth=zoa_depth, near=near)
