"""The search: differential evolution over a family's parameters, then a local polish.

Candidates are judged by :func:`lobes.design.evaluate.evaluate` a population at a time
(scipy's ``vectorized`` interface), split over local processes or a Dask cluster. The
cost is ``−objective [mm]`` for a feasible candidate and ``1000 + violation`` for one
that breaks a constraint, so every feasible design beats every infeasible one and the
infeasible are ranked by how far they miss.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from lobes._threads import end_process_pool, process_pool, usable_cores
from lobes.design.evaluate import DesignProblem, Evaluation, evaluate
from lobes.design.results import SearchHistory
from lobes.errors import InputError

__all__ = ["PopulationEvaluator", "SearchSettings", "search"]

_PENALTY = 1000.0
_GENERAL_PENALTY = 1.0


@dataclass(frozen=True)
class SearchSettings:
    """popsize : population per parameter (scipy's ``popsize``) [-]
    maxiter : generations after the initial population [-]
    tol : relative spread of the population's costs at which the search stops [-]
    polish_evaluations : Nelder–Mead evaluations of the local polish [-]"""

    popsize: int = 8
    maxiter: int = 40
    tol: float = 0.01
    polish_evaluations: int = 80


_workers = usable_cores  # a module global, so that tests can set it

WORKER_WAIT_S = 30.0
"""How long a search waits for the first worker of a Dask scheduler [s]; a worker that is
being started joins within seconds."""


def _concat(parts: list[Evaluation]) -> Evaluation:
    return Evaluation(
        *(np.concatenate([getattr(p, f) for p in parts]) for f in Evaluation.__dataclass_fields__)
    )


@dataclass
class PopulationEvaluator:
    """Evaluate a population in ``workers`` parts on local processes (one part each, and a
    single candidate on one of them; the pool of :func:`lobes._threads.process_pool`, kept
    for the next search), on a Dask cluster (``scheduler`` address), or in this process
    (``workers=1``). Use as a context manager: an error or Ctrl-C inside ends the local
    workers."""

    workers: int = 0  # 0: one per core this process may use
    scheduler: str | None = None
    _pool: Executor | None = None
    _client: Any = None

    def __enter__(self) -> PopulationEvaluator:
        self.workers = self.workers or _workers()
        if self.scheduler is not None:
            from distributed import Client  # optional extra `dask`

            try:
                # untyped where dask is installed, Any where it is not (CI)
                self._client = Client(self.scheduler, timeout=5)  # type: ignore[no-untyped-call,unused-ignore]
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError("--scheduler", f"cannot reach {self.scheduler}: {exc}") from None
            try:
                # A scheduler without workers takes the tasks and never runs them.
                self._client.wait_for_workers(1, timeout=WORKER_WAIT_S)
            except (OSError, TimeoutError):
                self._client.close()
                self._client = None
                raise InputError(
                    "--scheduler",
                    f"no Dask worker joined {self.scheduler} within {WORKER_WAIT_S:g} s: "
                    f"start one with `dask worker {self.scheduler}`",
                ) from None
            self.workers = max(1, sum(self._client.nthreads().values()))
        elif self.workers > 1:
            self._pool = process_pool(self.workers)
        return self

    def __exit__(self, kind: object, *exc: object) -> None:
        if self._pool is not None and kind is not None:
            end_process_pool()  # do not wait for the parts still running
        if self._client is not None:
            self._client.close()

    def __call__(self, problem: DesignProblem, x: NDArray[np.float64]) -> Evaluation:
        parts = [p for p in np.array_split(x, min(self.workers, len(x))) if len(p)]
        if self._client is not None:
            futures = self._client.map(evaluate, [problem] * len(parts), parts, pure=False)
            return _concat(self._client.gather(futures))
        if self._pool is None:
            return evaluate(problem, x)
        if len(parts) < 2:  # the polish's one candidate: on a worker, which has its
            # structure solves (this process would solve them again, ~2 s)
            return self._pool.submit(evaluate, problem, x).result()
        return _concat(list(self._pool.map(evaluate, [problem] * len(parts), parts)))


@dataclass(frozen=True)
class _Scale:
    """Unit cube ↔ parameters: logarithmic where ``lo > 0`` and ``hi/lo ≥ 10``."""

    lo: NDArray[np.float64]
    hi: NDArray[np.float64]

    @property
    def log(self) -> NDArray[np.bool_]:
        return (self.lo > 0) & (self.hi >= 10 * self.lo)

    def params(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        u = np.clip(u, 0.0, 1.0)
        lin = self.lo + u * (self.hi - self.lo)
        with np.errstate(divide="ignore", invalid="ignore"):
            geo = self.lo * (self.hi / self.lo) ** u
        return np.where(self.log, geo, lin)


def cost(problem: DesignProblem, ev: Evaluation) -> NDArray[np.float64]:
    """Cost of each candidate (to minimize): ``−objective [mm]`` if feasible, else
    ``1000 + violation`` (relative shortfall of damping plus log excess of sensitivity;
    an unstable loop adds 10). On the general kernel (a flexible rotor, filters) the
    offset is 1 instead of 1000: scipy's convergence test compares the population's spread
    with its mean cost, and against 1000 it ends a search that has not yet found a
    feasible candidate; any offset above 0 keeps every feasible design ahead."""
    zr, sr = problem.min_damping_ratio, problem.max_sensitivity
    short = np.maximum(0.0, zr - ev.min_damping_ratio) / max(zr, 1e-3)
    if problem.general:  # the bending class's shortfall, relative to its own floor
        zb = problem.min_bending_damping_ratio
        short = short + np.maximum(0.0, zb - ev.min_bending_damping_ratio) / max(zb, 1e-4)
    excess = np.where(
        np.isfinite(ev.max_sensitivity),
        np.log(np.maximum(ev.max_sensitivity, sr) / sr),
        10.0,
    )
    penalty = _GENERAL_PENALTY if problem.general else _PENALTY
    return np.where(ev.feasible, -ev.objective * 1e3, penalty + short + excess)


Progress = Callable[[int, int, float, float], None]
"""progress(generation, of generations, best objective so far [m] or nan, ETA [s])."""


@dataclass
class _Recorder:
    """One search's bookkeeping: every evaluation with its generation, the best objective
    after each generation, and the progress report. Its methods are the search's cost
    function, population cost function and per-generation callback."""

    problem: DesignProblem
    scale: _Scale
    evaluator: Callable[[DesignProblem, NDArray[np.float64]], Evaluation]
    settings: SearchSettings
    progress: Progress | None
    log: list[tuple[Evaluation, int]] = field(default_factory=list)
    generations: int = 0  # generations completed
    calls: int = 0  # population evaluations: 0 the initial one, g that of generation g
    best_per_gen: list[float] = field(default_factory=list)
    evaluated: list[int] = field(default_factory=list)
    t0: float = field(default_factory=time.perf_counter)

    def run(self, u: NDArray[np.float64], generation: int) -> NDArray[np.float64]:
        ev = self.evaluator(self.problem, self.scale.params(np.atleast_2d(u)))
        self.log.append((ev, generation))
        return cost(self.problem, ev)

    def population(self, u_t: NDArray[np.float64]) -> NDArray[np.float64]:
        self.calls += 1
        return self.run(u_t.T, self.calls - 1)

    def best_so_far(self) -> float:
        obj = np.concatenate([e.objective for e, _ in self.log])
        return float(np.nanmax(obj)) if np.isfinite(obj).any() else float("nan")

    # scipy passes the state by this parameter name
    def callback(self, intermediate_result: Any) -> None:
        self.generations += 1
        self.best_per_gen.append(self.best_so_far())
        self.evaluated.append(sum(len(e.objective) for e, _ in self.log))
        if self.progress is not None:
            gen, of = self.generations, self.settings.maxiter
            per_gen = (time.perf_counter() - self.t0) / gen
            self.progress(gen, of, self.best_per_gen[-1], per_gen * (of - gen))

    def history(self, names: tuple[str, ...]) -> SearchHistory:
        evs = [e for e, _ in self.log]
        return SearchHistory(
            names=names,
            parameters=np.concatenate([e.parameters for e in evs]),
            min_damping_ratio=np.concatenate([e.min_damping_ratio for e in evs]),
            min_bending_damping_ratio=np.concatenate([e.min_bending_damping_ratio for e in evs]),
            max_sensitivity=np.concatenate([e.max_sensitivity for e in evs]),
            feasible=np.concatenate([e.feasible for e in evs]),
            objective=np.concatenate([e.objective for e in evs]),
            generation=np.concatenate([np.full(len(e.objective), g) for e, g in self.log]),
            best_per_generation=np.array(self.best_per_gen),
            evaluated_after_generation=np.array(self.evaluated, dtype=int),
        )


def search(
    problem: DesignProblem,
    bounds: NDArray[np.float64],
    names: tuple[str, ...],
    seed: int,
    evaluator: Callable[[DesignProblem, NDArray[np.float64]], Evaluation] = evaluate,
    settings: SearchSettings | None = None,
    progress: Progress | None = None,
) -> SearchHistory:
    """Differential evolution (scipy, ``vectorized``, seeded) over ``bounds`` (n_p, 2),
    then a bounded Nelder–Mead polish from the best candidate; every evaluation is kept."""
    from scipy.optimize import differential_evolution, minimize

    settings = settings or SearchSettings()
    n_p = bounds.shape[0]
    rec = _Recorder(problem, _Scale(bounds[:, 0], bounds[:, 1]), evaluator, settings, progress)
    de = differential_evolution(
        rec.population,
        [(0.0, 1.0)] * n_p,
        popsize=settings.popsize,
        maxiter=settings.maxiter,
        tol=settings.tol,
        rng=np.random.default_rng(seed),
        polish=False,
        vectorized=True,
        updating="deferred",
        callback=rec.callback,
    )
    if settings.polish_evaluations > 0:
        minimize(
            lambda u: float(rec.run(u, -1)[0]),
            de.x,
            method="Nelder-Mead",
            bounds=[(0.0, 1.0)] * n_p,
            options={"maxfev": settings.polish_evaluations, "xatol": 1e-4, "fatol": 1e-5},
        )
    return rec.history(names)
