"""The sweep: model → FRF → stability solution → result, one case at a time."""

from __future__ import annotations

import multiprocessing
import os
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from lobes.amb.controllers import Controller
from lobes.amb.spindle import AmbSpindle
from lobes.config.build import Model, dominant_frequency, state_space_of
from lobes.stability.results import CaseResult, SweepResult
from lobes.stability.zoa import Boundary, lobe_boundary, speed_consistent_boundary, zoa_lobes
from lobes.structures import StateSpace

__all__ = ["SemiDiscretized", "ZeroOrder", "method_of", "run_sweep"]

Progress = Callable[[str], None]


@dataclass(frozen=True)
class ZeroOrder:
    """Altintas–Budak zero-order solution with ``lobes`` lobe numbers."""

    lobes: int = 30

    def solve(self, model: Model, progress: Progress | None = None) -> list[CaseResult]:
        w, cut, grid = model.chatter_freq, model.cutting, model.spindle_speed
        if not isinstance(model.structure, AmbSpindle):
            lobes = zoa_lobes(model.structure.frf(w)[0], w, cut, self.lobes)
            return [CaseResult("", None, "", lobe_boundary(lobes, grid), lobes)]
        spindle = model.structure
        cases = []
        for name, ctrl in model.controllers:
            fixed = [(label, s) for label, s in model.rotor_speeds if s is not None]
            frf = spindle.tool_frf(ctrl, w, np.array([s for _, s in fixed])) if fixed else None
            for label, speed in model.rotor_speeds:
                if progress:
                    progress(f"{name}, rotor speed {label}")
                if speed is None:
                    assert model.consistent_nodes is not None

                    def frf_at(speed: float, ctrl: Controller = ctrl) -> NDArray[np.complex128]:
                        return spindle.tool_frf(ctrl, w, speed)[0]

                    boundary = speed_consistent_boundary(
                        frf_at,
                        model.consistent_nodes,
                        w,
                        cut,
                        self.lobes,
                        grid,
                    )
                    cases.append(CaseResult(name, None, label, boundary))
                    continue
                assert frf is not None
                g = frf[[s for _, s in fixed].index(speed)]
                lobes = zoa_lobes(g, w, cut, self.lobes)
                cases.append(CaseResult(name, speed, label, lobe_boundary(lobes, grid), lobes))
        return cases


@dataclass(frozen=True)
class SemiDiscretized:
    """Semi-discretization reference (full discretization, :mod:`lobes.stability.sdm`): the critical
    depth per spindle speed up to ``depth_max`` [m], ``steps`` steps per tooth period."""

    steps: int = 160
    depth_max: float = 10e-3

    def solve(self, model: Model, progress: Progress | None = None) -> list[CaseResult]:
        from lobes.stability.sdm import unfold_chatter_freq

        grid, w = model.spindle_speed, model.chatter_freq
        # Per case: its label and a list of (structure, grid indices, dominant frequency).
        plans: list[tuple[str, float | None, str, list[_Task]]] = []
        if not isinstance(model.structure, AmbSpindle):
            near = dominant_frequency(model, model.structure.frf(w)[0])
            plans.append(("", None, "", _split(state_space_of(model), grid.size, near)))
        else:
            spindle = model.structure
            for name, ctrl in model.controllers:
                for label, speed in model.rotor_speeds:
                    if speed is not None:
                        near = dominant_frequency(model, spindle.tool_frf(ctrl, w, speed)[0])
                        ss = state_space_of(model, ctrl, speed)
                        plans.append((name, speed, label, _split(ss, grid.size, near)))
                        continue
                    # Speed-consistent: the structure at each spindle speed is its own.
                    tasks = [
                        _Task(
                            state_space_of(model, ctrl, float(s)),
                            np.array([i]),
                            dominant_frequency(model, spindle.tool_frf(ctrl, w, float(s))[0]),
                        )
                        for i, s in enumerate(grid)
                    ]
                    plans.append((name, None, label, tasks))
        if progress:
            progress(f"sdm: {sum(len(p[3]) for p in plans)} task(s)")
        results = iter(_run_sdm([t for p in plans for t in p[3]], model, self))
        cases = []
        for name, speed, label, tasks in plans:
            depth = np.full(grid.size, np.inf)
            kind = np.full(grid.size, "", dtype="<U4")
            freq = np.full(grid.size, np.nan)
            for task in tasks:
                b = next(results)
                depth[task.index], kind[task.index] = b.depth_limit, b.kind
                unfolded = unfold_chatter_freq(
                    b.chatter_freq, grid[task.index], model.cutting.teeth, task.near
                )
                freq[task.index] = np.where(b.kind != "", unfolded, np.nan)
            boundary = Boundary(grid, depth, freq, np.full(grid.size, -1, dtype=int))
            cases.append(CaseResult(name, speed, label, boundary, kind=kind))
        return cases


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


def _workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _split(ss: StateSpace, n: int, near: float) -> list[_Task]:
    """Contiguous chunks of one structure's speeds, a few per worker: the search continues
    each speed from its neighbour's depth, which a contiguous chunk keeps (interleaved
    chunks needed 40 % more evaluations), and several chunks per worker even out the
    costlier low speeds."""
    parts = max(1, 3 * _workers()) if n >= _PARALLEL_MIN_SPEEDS else 1
    return [_Task(ss, idx, near) for idx in np.array_split(np.arange(n), min(parts, n))]


def _run_sdm(tasks: list[_Task], model: Model, method: SemiDiscretized) -> list[Any]:
    """sdm_boundary for every task, on a process pool when there is enough work: the speeds
    are independent, and each process runs one BLAS thread.

    Ctrl-C (KeyboardInterrupt) stops the pool at once: queued tasks are cancelled and the
    workers terminated (spawned workers would otherwise finish their tasks, ~40 s), then
    the interrupt propagates. The workers ignore SIGINT themselves, so only this process
    handles it.
    """
    import functools
    import signal

    from lobes.stability.sdm import SemiDiscretization, sdm_boundary

    sdm = SemiDiscretization(method.steps)
    args = [
        (t.ss, model.cutting, model.spindle_speed[t.index], method.depth_max, sdm) for t in tasks
    ]
    n_speeds = sum(t.index.size for t in tasks)
    workers = min(_workers(), len(tasks))
    if workers < 2 or n_speeds < _PARALLEL_MIN_SPEEDS:
        return [sdm_boundary(*a) for a in args]
    # spawn, not fork: forking a process that has BLAS threads can deadlock.
    pool = ProcessPoolExecutor(
        workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=functools.partial(signal.signal, signal.SIGINT, signal.SIG_IGN),
    )
    try:
        futures = [pool.submit(sdm_boundary, *a) for a in args]
        results = [f.result() for f in futures]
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


def method_of(model: Model) -> ZeroOrder | SemiDiscretized:
    """The solver the config asks for, as a value."""
    sweep = model.config.sweep
    if sweep.method == "sdm":
        return SemiDiscretized(sweep.sdm_steps, sweep.depth_max_mm * 1e-3)
    return ZeroOrder(sweep.lobes)


def run_sweep(
    model: Model,
    progress: Progress | None = None,
    method: ZeroOrder | SemiDiscretized | None = None,
) -> SweepResult:
    """Compute every case of ``model`` with ``method`` (default: the config's);
    ``progress`` receives a short label per case."""
    cfg = model.config
    t0 = time.perf_counter()
    method = method or method_of(model)
    cases = method.solve(model, progress)
    timings = {"solve": time.perf_counter() - t0}
    return SweepResult(
        name=cfg.name,
        method="sdm" if isinstance(method, SemiDiscretized) else "zoa",
        cases=tuple(cases),
        warnings=model.warnings,
        timings=timings,
        config=cfg.model_dump(mode="json"),
    )
