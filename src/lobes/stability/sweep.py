"""The sweep: problem → method → result, with the wall time of the solve."""

from __future__ import annotations

import time

import numpy as np

from lobes.problem import Problem
from lobes.progress import Progress
from lobes.stability.methods import Method, choose_method, low_immersion_warning, method_named
from lobes.stability.results import CaseResult, SweepResult, speed_ranges
from lobes.units import HZ, RPM

__all__ = ["run_sweep"]


def run_sweep(
    problem: Problem,
    method: Method | str | None = None,
    progress: Progress | None = None,
) -> SweepResult:
    """Compute every case of ``problem``.

    Parameters
    ----------
    problem : Problem
        The cases, cutting and grids, in SI (:func:`lobes.build_problem` makes one from a
        config, :meth:`lobes.Problem.single` from one structure).
    method : method value, str or None
        A method value (``ZeroOrder(lobes=30)``, ``SemiDiscretization(steps=160)``), a
        method name ('zoa' | 'sdm' | 'multi_frequency' | 'auto', with the problem's
        settings), or None for the problem's default method. 'auto' is
        :func:`~lobes.stability.methods.choose_method`; the result's ``method_note`` says
        why.
    progress : callable, optional
        ``progress(done, total, label)`` per unit of work (:mod:`lobes.progress`).

    Returns
    -------
    SweepResult
        One :class:`~lobes.CaseResult` per case, each with its boundary
        (``depth_limit`` [m] against ``spindle_speed`` [rad/s]).

    Examples
    --------
    Slotting with a two-flute cutter on one mode in the feed direction: the lowest limit
    on the grid is the closed form ``8kζ(1+ζ)/(N·Kt·Kr)`` of docs/theory.md §5.

    >>> import numpy as np, lobes
    >>> from lobes.units import HZ, MM, RPM
    >>> tool = lobes.ModalStructure(modes_x=(lobes.Mode(922 * HZ, 0.011, 1.34e6),))
    >>> cut = lobes.Cutting(2, 6e8, 1 / 3, 1.0, "down")
    >>> problem = lobes.Problem.single(
    ...     tool, cut, np.linspace(5000, 25000, 200) * RPM, np.linspace(600, 1600, 4000) * HZ
    ... )
    >>> b = lobes.run_sweep(problem).cases[0].boundary
    >>> closed_form = 8 * 1.34e6 * 0.011 * 1.011 / (2 * 6e8 / 3)
    >>> print(f"{b.depth_limit.min() / MM:.4f} mm, closed form {closed_form / MM:.4f} mm")
    0.2981 mm, closed form 0.2980 mm
    """
    t0 = time.perf_counter()
    note = ""
    if method is None or isinstance(method, str):
        name = method or problem.settings.method
        if name == "auto":
            name, note = choose_method(problem)
        elif method is None:
            note = problem.settings.method_note
        method = method_named(name, problem.settings)
    cases = method.solve(problem, progress)
    return SweepResult(
        name=problem.name,
        method=method.name,
        cases=tuple(cases),
        warnings=(
            *problem.warnings,
            *(w for c in cases for w in c.warnings),
            *coverage_warnings(problem, cases, method.name),
        ),
        timings={"solve": time.perf_counter() - t0},
        notes=(*problem.notes, *(n for c in cases for n in c.notes)),
        method_note=note,
    )


def coverage_warnings(problem: Problem, cases: list[CaseResult], method: str) -> list[str]:
    """Post-solve checks of a zero-order sweep: a radial immersion too low for it
    (:func:`~lobes.stability.methods.low_immersion_warning`), and spindle speeds that no
    lobe reaches.

    Lobe k of chatter frequency ωc sits at ``Ω = 2π ωc/(N(ε + 2kπ))`` with the phase ε in
    (π, 2π) where a limit is positive (docs/theory.md §5), so speeds above ``2 ωc_max/N``
    need a higher chatter-frequency grid and speeds below about ``ωc_min/(N·lobes)`` more
    lobes; an empty boundary there is the grid's, not the structure's. (SDM warns about its
    own empty points, the speeds stable up to ``depth_max``.)
    """
    if method != "zoa":
        return []
    low = low_immersion_warning(problem)
    out = [low] if low else []
    w, n_teeth = problem.chatter_freq, problem.cutting.teeth
    grid = f"{w[0] / HZ:.4g}–{w[-1] / HZ:.4g} Hz ({w.size} points), {problem.settings.lobes} lobes"
    for case in cases:
        b = case.boundary
        empty = ~np.isfinite(b.depth_limit) & ~b.above_depth_max()
        if not empty.any():
            continue
        rpm = b.spindle_speed / RPM
        title = case_title(case)
        high = empty & (b.spindle_speed > w[-1] / n_teeth)
        hint = []
        if high.any():
            need = n_teeth * float(b.spindle_speed[high].max()) / 2
            hint.append(f"raise sweep.chatter_freq_hz.max to about {need / HZ:.4g} Hz")
        if (empty & ~high).any():
            hint.append("raise sweep.lobes or widen sweep.chatter_freq_hz")
        out.append(
            f"{title}no lobe reaches {int(empty.sum())} of {empty.size} spindle speeds "
            f"({speed_ranges(empty, rpm)}) with the chatter grid {grid}: the boundary is empty "
            f"there; {' and '.join(hint)}"
        )
    return out


def case_title(case: CaseResult) -> str:
    return f"{case.title}: " if case.title else ""
