"""The sweep: problem → method → result, with the wall time of the solve."""

from __future__ import annotations

import time

from lobes.problem import Problem
from lobes.stability.methods import Method, Progress, method_named
from lobes.stability.results import SweepResult

__all__ = ["run_sweep"]


def run_sweep(
    problem: Problem,
    method: Method | str | None = None,
    progress: Progress | None = None,
) -> SweepResult:
    """Compute every case of ``problem``.

    method : a method value (``ZeroOrder(lobes=30)``, ``SemiDiscretization(steps=160)``),
        a method name ('zoa' | 'sdm', with the problem's settings), or None for the
        problem's default method.
    progress : receives a short label per stage.
    """
    t0 = time.perf_counter()
    if method is None or isinstance(method, str):
        method = method_named(method or problem.settings.method, problem.settings)
    cases = method.solve(problem, progress)
    return SweepResult(
        name=problem.name,
        method=method.name,
        cases=tuple(cases),
        warnings=problem.warnings + tuple(w for c in cases for w in c.warnings),
        timings={"solve": time.perf_counter() - t0},
    )
