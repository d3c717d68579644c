"""SDM work split over a process pool: the spindle speeds are independent."""

from __future__ import annotations

import collections
import itertools
import multiprocessing
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from lobes._threads import usable_cores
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


# Below this many spindle speeds a process pool costs more than it saves: it takes ≈1 s to
# start on an idle 2-core machine (3–4 s on a loaded one), while one speed now costs
# 10–80 ms (benchmarks/README.md, "Fast SDM").
_PARALLEL_MIN_SPEEDS = 48


_workers = usable_cores  # a module global, so that tests can set it
# Tapered chunks (:func:`_tapered`) are halved down to n/32 speeds, never below this many
# (each chunk starts its search afresh from the ZOA estimate).
_TAPER_MIN = 4


def _split(ss: StateSpace, n: int, near: float) -> list[_Task]:
    """Contiguous chunks of one structure's speeds: the search continues each speed from
    its neighbour's depth, which a contiguous chunk keeps (interleaved chunks needed 40 %
    more evaluations). With more than two cores, a few equal chunks per worker even out
    the costlier low speeds; with two, see :func:`_tapered`."""
    if n < _PARALLEL_MIN_SPEEDS:
        return [_Task(ss, np.arange(n), near)]
    cores = _workers()
    if cores == 2:
        sizes = _tapered(n)
        edges = np.concatenate(([0], np.cumsum(sizes)))
        return [_Task(ss, np.arange(a, b), near) for a, b in itertools.pairwise(edges)]
    parts = max(1, 3 * cores)
    return [_Task(ss, idx, near) for idx in np.array_split(np.arange(n), min(parts, n))]


def _tapered(n: int) -> list[int]:
    """Chunk sizes for this process and one worker, which take chunks from opposite ends
    (:func:`_share`): halving from both ends towards the middle, where they meet, so that
    the one still running when the other runs out of work is short. Measured on the 1-DOF
    slotting sweep (200 speeds): 1.92–2.08 s against 2.16–2.28 s for six equal chunks."""
    small = max(_TAPER_MIN, n // 32)
    sides = []
    for m in (n // 2, n - n // 2):
        sizes = []
        while m > small:
            sizes.append(m - m // 2)
            m -= sizes[-1]
        sides.append([*sizes, m] if m else sizes)
    return sides[0] + sides[1][::-1]


def _run_sdm(
    tasks: list[_Task],
    model: Problem,
    method: SemiDiscretizationMethod,
    progress: Callable[[int, int], None] | None = None,
) -> list[Any]:
    """sdm_boundary for every task, on a process pool when there is enough work: the speeds
    are independent, and each process runs one BLAS thread. ``progress(done, total)`` is
    called as tasks complete.

    Ctrl-C (KeyboardInterrupt) stops the pool at once: queued tasks are cancelled and the
    workers terminated (spawned workers would otherwise finish their tasks, ~40 s), then
    the interrupt propagates. The workers ignore SIGINT themselves, so only this process
    handles it.
    """
    import functools
    import signal

    from lobes.stability.sdm import Discretization

    sdm = Discretization(method.steps)
    args = [
        (t.ss, model.cutting, model.spindle_speed[t.index], method.depth_max, sdm, guess)
        for t, guess in zip(tasks, _zoa_guesses(tasks, model), strict=True)
    ]
    n_speeds = sum(t.index.size for t in tasks)
    workers = min(_workers(), len(tasks))
    if workers < 2 or n_speeds < _PARALLEL_MIN_SPEEDS:
        out = []
        for a in args:
            out.append(_sdm_task(*a))
            if progress is not None:
                progress(len(out), len(args))
        return out
    # spawn, not fork: forking a process that has BLAS threads can deadlock. This process
    # computes too, so cores − 1 workers: it works while they start (≈0.8 s each, mostly
    # imports), instead of every core waiting for them.
    pool = ProcessPoolExecutor(
        workers - 1,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=functools.partial(signal.signal, signal.SIGINT, signal.SIG_IGN),
    )
    try:
        results = _share(pool, workers - 1, args, _sdm_task, progress)
    except BaseException:
        # Interrupted (or a task failed): the processes are private to the executor, so
        # take them before shutdown forgets them, then end them without waiting.
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            proc.terminate()
        for proc in procs:
            proc.join(timeout=1.0)
        raise
    pool.shutdown()
    return results


def _zoa_guesses(tasks: list[_Task], model: Problem) -> list[NDArray[np.float64]]:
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


def _sdm_task(
    ss: StateSpace,
    cutting: Any,
    speeds: NDArray[np.float64],
    depth_max: float,
    method: Any,
    zoa_depth: NDArray[np.float64],
) -> Any:
    """One task's SDM boundary (module level, so that a spawned worker can import it)."""
    from lobes.stability.sdm import sdm_boundary

    return sdm_boundary(ss, cutting, speeds, depth_max, method, zoa_depth=zoa_depth)


def _share(
    pool: ProcessPoolExecutor,
    workers: int,
    args: list[tuple[Any, ...]],
    func: Callable[..., Any],
    progress: Callable[[int, int], None] | None,
) -> list[Any]:
    """``func(*a)`` for every ``a`` in ``args``, shared between ``pool`` and this process.

    Each worker holds one task at a time, taken from the front; this process takes tasks
    from the back whenever no worker has finished, so it never waits while work is left
    and a worker waits at most for the end of the task this process is running. Every
    task's result is its own (independent speeds), so the split changes nothing in it.
    """
    results: list[Any] = [None] * len(args)
    pending = collections.deque(range(len(args)))
    running: dict[Future[Any], int] = {}
    done = 0
    while pending or running:
        while pending and len(running) < workers:
            i = pending.popleft()
            running[pool.submit(func, *args[i])] = i
        finished = [f for f in running if f.done()]
        if not finished and pending:
            i = pending.pop()
            results[i] = func(*args[i])
            finished_here = 1
        else:
            if not finished:
                finished = list(wait(running, return_when=FIRST_COMPLETED)[0])
            for f in finished:
                results[running.pop(f)] = f.result()
            finished_here = len(finished)
        for _ in range(finished_here):
            done += 1
            if progress is not None:
                progress(done, len(args))
    return results
