"""Stability methods as values: each has one job, ``solve(problem) → [CaseResult]``.

``ZeroOrder`` is the Altintas–Budak zero-order solution (docs/theory.md §5);
``SemiDiscretization`` the full-discretization reference (docs/theory.md §6). A method can
also be named: :func:`method_named` builds it from a name and the problem's settings.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import NDArray

from lobes._threads import single_blas_thread
from lobes.problem import Case, Problem, SweepSettings
from lobes.progress import Progress, report
from lobes.stability.consistent import speed_consistent_zoa
from lobes.stability.multi_frequency import HARMONICS_TOLERANCE, MAX_HARMONICS
from lobes.stability.results import (
    ABOVE_DEPTH_MAX,
    Boundary,
    CaseResult,
    HarmonicsCheck,
    MethodName,
    case_speed_text,
    speed_ranges,
)
from lobes.stability.zoa import lobe_boundary, zoa_lobes
from lobes.stability.zoa_damped import process_damped_boundary
from lobes.stability.zoa_pitch import pitch_boundary
from lobes.units import RPM

if TYPE_CHECKING:
    from lobes.cutting import Cutting
    from lobes.stability.multi_frequency import FrfTable
    from lobes.stability.pool import SdmTask
    from lobes.structures import Structure

__all__ = [
    "METHOD_NAMES",
    "ZOA_MIN_IMMERSION",
    "Method",
    "MultiFrequency",
    "SemiDiscretization",
    "ZeroOrder",
    "choose_method",
    "low_immersion_warning",
    "method_named",
]

# Spindle speeds per batched FRF call when the SDM needs each speed's dominant frequency.
_FRF_BATCH = 16

METHOD_NAMES: tuple[MethodName, ...] = ("zoa", "sdm", "multi_frequency")

ZOA_MIN_IMMERSION = 0.2
"""Radial immersion a_e/D [-] below which the zero-order method is warned about and
``sweep.method: auto`` semi-discretizes. On the 1-DOF benchmark (Insperger & Stépán 2004)
ZOA's lowest limit in 5000–25000 rpm lies more than 5% above SDM's at a_e/D ≤ 0.15 in down
milling (+5.3% at 0.15, +66% at 0.05) and ≤ 0.12 in up milling; at 0.16–0.4 it is within 4.5%
(benchmarks/zoa_immersion.py, table in benchmarks/README.md); 0.2 leaves a margin."""


class Method(Protocol):
    """A stability method."""

    @property
    def name(self) -> MethodName: ...

    def solve(self, problem: Problem, progress: Progress | None = None) -> list[CaseResult]: ...


def _title(case: Case) -> str:
    parts = [case.controller] if case.controller else []
    if speed := case_speed_text(case.controller, case.rotor_speed_label):
        parts.append(speed)
    return ", ".join(parts) or "structure"


def _above_warning(
    case: Case,
    method: str,
    grid: NDArray[np.float64],
    above: NDArray[np.bool_],
    depth_max: float,
) -> str:
    """The warning for speeds ``above`` (of ``grid`` [rad/s]) still stable at ``depth_max``
    [m], where a method's depth search stops."""
    return (
        f"{_title(case)}: {method}: {int(above.sum())} of {above.size} spindle speeds are "
        f"stable up to sweep.depth_max_mm = {depth_max * 1e3:g} "
        f"({speed_ranges(above, grid / RPM)}): their limit lies above it (boundary.csv "
        f"lobe '{ABOVE_DEPTH_MAX}', b_lim_mm empty); raise sweep.depth_max_mm to find it"
    )


CONSISTENT_REFINE = 0.02
"""Relative ``1/b`` difference [-] between an interval's end nodes above which the
speed-consistent boundary halves it (:func:`~lobes.stability.consistent.speed_consistent_boundary`);
set by ``benchmarks/consistent_nodes.py``."""


@dataclass(frozen=True)
class ZeroOrder:
    """Altintas–Budak zero-order solution with ``lobes`` lobe numbers k = 0 .. lobes − 1;
    with process damping, the depth search stops at ``depth_max`` [m]
    (:func:`lobes.stability.zoa_damped.process_damped_boundary`)."""

    lobes: int = 30
    depth_max: float = 10e-3

    @property
    def name(self) -> MethodName:
        return "zoa"

    # One BLAS thread: the FRFs' small products gain nothing from BLAS threads, which,
    # woken per product, made the sweep 2–4× slower on a busy 2-core machine (measured).
    @single_blas_thread
    def solve(self, problem: Problem, progress: Progress | None = None) -> list[CaseResult]:
        w, cut, grid = problem.chatter_freq, problem.cutting, problem.spindle_speed
        fixed = [c for c in problem.cases if c.family is None]
        done: dict[int, CaseResult] = {}
        for j, case in enumerate(fixed):
            assert case.structure is not None
            frf = case.structure.frf(w)
            if not cut.uniform_pitch:
                # Variable pitch: no lobe set (no single delay), a root per speed.
                stage = f"zero-order speeds, variable pitch ({j + 1}/{len(fixed)})"
                boundary = pitch_boundary(frf, w, cut, grid, _stage(progress, stage))
                done[id(case)] = CaseResult(
                    case.controller, case.rotor_speed, case.rotor_speed_label, boundary
                )
                report(progress, j + 1, len(fixed), "zero-order cases")
                continue
            if cut.process_damping > 0.0:
                # The lobes depend on the depth: no lobe set, no absolute limit.
                stage = f"zero-order speeds with process damping ({j + 1}/{len(fixed)})"
                boundary = process_damped_boundary(
                    frf, w, cut, self.lobes, grid, self.depth_max, _stage(progress, stage)
                )
                above = boundary.above_depth_max()
                warn = (
                    (_above_warning(case, "zoa with process damping", grid, above, self.depth_max),)
                    if above.any()
                    else ()
                )
                done[id(case)] = CaseResult(
                    case.controller, case.rotor_speed, case.rotor_speed_label, boundary,
                    warnings=warn,
                )  # fmt: skip
                report(progress, j + 1, len(fixed), "zero-order cases")
                continue
            lobes = zoa_lobes(frf, w, cut, self.lobes)
            boundary = lobe_boundary(lobes, grid)
            done[id(case)] = CaseResult(
                case.controller, case.rotor_speed, case.rotor_speed_label, boundary, lobes,
                absolute=lobes.absolute_limit(),
            )  # fmt: skip
            report(progress, j + 1, len(fixed), "zero-order cases")
        consistent = [c for c in problem.cases if c.family is not None]
        for case, result in zip(
            consistent, self._consistent(problem, consistent, progress), strict=True
        ):
            done[id(case)] = result
        return [done[id(c)] for c in problem.cases]

    def _consistent(
        self, problem: Problem, cases: list[Case], progress: Progress | None
    ) -> list[CaseResult]:
        """The speed-consistent cases, one after the other: the per-node work is many small
        numpy calls that hold the GIL, so threads do not shorten it (benchmarks/README.md)."""
        if not cases:
            return []
        assert problem.consistent_nodes is not None
        nodes, w = problem.consistent_nodes, problem.chatter_freq
        solved = [0] * len(cases)  # nodes each case has solved and has still to solve
        out = []
        for k, case in enumerate(cases):
            assert case.family is not None

            def tick(n_done: int, total: int, k: int = k) -> None:
                # One stage for all cases: the later ones are guessed to need as many.
                solved[k] = total
                before = sum(solved[:k])
                guess = total * (len(cases) - k - 1)
                report(progress, before + n_done, before + total + guess, "zero-order nodes")

            boundary, absolute = speed_consistent_zoa(
                functools.partial(case.family.frf_over, w),
                nodes,
                w,
                problem.cutting,
                self.lobes,
                problem.spindle_speed,
                progress=tick if progress is not None else None,
                refine=CONSISTENT_REFINE,
            )
            out.append(
                CaseResult(
                    case.controller, None, case.rotor_speed_label, boundary, absolute=absolute
                )
            )
        return out


def _stage(progress: Progress | None, label: str) -> Callable[[int, int], None] | None:
    """``progress`` for one stage: a callable ``(done, total)``."""
    if progress is None:
        return None
    return lambda done, total: progress(done, total, label)


def dominant_frequency(chatter_freq: NDArray[np.float64], frf: NDArray[np.complex128]) -> float:
    """Grid frequency [rad/s] of the largest direct compliance |Gxx| + |Gyy|."""
    mag = np.abs(frf[..., 0, 0]) + np.abs(frf[..., 1, 1])
    return float(chatter_freq[int(np.argmax(mag))])


@dataclass(frozen=True)
class SemiDiscretization:
    """Full-discretization reference (Ding et al. 2010): the critical depth per spindle
    speed up to ``depth_max`` [m], ``steps`` steps per tooth period."""

    steps: int = 160
    depth_max: float = 10e-3

    @property
    def name(self) -> MethodName:
        return "sdm"

    def solve(self, problem: Problem, progress: Progress | None = None) -> list[CaseResult]:
        out = self._solve(problem, progress)
        cut = problem.cutting
        if cut.runout is None or not any(r != 0.0 for r in cut.runout):
            return out
        # How much the runout moves the linear boundary: the same cut without it.
        plain = self._solve(problem.with_(cutting=dataclasses.replace(cut, runout=None)), progress)
        return [
            dataclasses.replace(r, notes=(*r.notes, runout_note(cut, r, p)))
            for r, p in zip(out, plain, strict=True)
        ]

    def _solve(self, problem: Problem, progress: Progress | None) -> list[CaseResult]:
        from lobes.stability.pool import SdmTask, run_sdm_task, split_speeds
        from lobes.stability.sdm import fallback_warning, resolution_note, unfold_chatter_freq
        from lobes.stability.sdm_delays import period_angle

        grid, w = problem.spindle_speed, problem.chatter_freq
        if problem.speed_variation is not None and not problem.cutting.straight:
            from lobes.errors import InputError

            raise InputError(
                "sweep.spindle_speed_variation",
                "sweep.method sdm does not model it together with a helix, variable pitch or "
                "runout: its map under a speed variation takes straight teeth at uniform "
                "pitch without runout (`lobes verify` simulates them together)",
            )
        # The multiplier's phase fixes the frequency modulo the period's: the tooth
        # frequency, or the spindle's for a period of one revolution.
        passes = round(2 * np.pi / period_angle(problem.cutting))
        # Per case: a list of (state space, grid indices, dominant frequency) tasks.
        plans: list[tuple[Case, list[SdmTask]]] = []
        for case in problem.cases:
            if not case.consistent:
                tool = case.at(0.0)
                near = dominant_frequency(w, tool.frf(w))
                plans.append((case, split_speeds(tool.state_space(), grid.size, near)))
                continue
            # Speed-consistent: the structure at each spindle speed is its own. The FRFs for
            # the dominant frequencies come in batches over speeds (one loop build each).
            assert case.family is not None
            nears = np.concatenate(
                [
                    [dominant_frequency(w, g) for g in case.family.frf_over(w, chunk)]
                    for chunk in np.array_split(grid, max(1, grid.size // _FRF_BATCH))
                ]
            )
            tasks = [
                SdmTask(case.at(float(s)).state_space(), np.array([i]), float(nears[i]))
                for i, s in enumerate(grid)
            ]
            plans.append((case, tasks))
        results = iter(
            run_sdm_task(
                [t for p in plans for t in p[1]],
                problem,
                self,
                progress=_stage(progress, "semi-discretization tasks"),
            )
        )
        out = []
        for case, tasks in plans:
            depth = np.full(grid.size, np.inf)
            kind = np.full(grid.size, "", dtype=f"<U{len(ABOVE_DEPTH_MAX)}")
            freq = np.full(grid.size, np.nan)
            mult = np.full(grid.size, complex(np.nan, np.nan))
            second_order = np.zeros(grid.size, dtype=bool)  # Richardson fell back there
            steps = np.full(grid.size, self.steps)
            for task in tasks:
                b = next(results)
                steps[task.index] = b.steps
                depth[task.index], kind[task.index] = b.depth_limit, b.kind
                mult[task.index] = b.multiplier
                second_order[task.index] = np.isfinite(b.depth_limit) & ~b.extrapolated
                unfolded = unfold_chatter_freq(b.chatter_freq, grid[task.index], passes, task.near)
                freq[task.index] = np.where(b.kind != "", unfolded, np.nan)
            lobe = np.full(grid.size, -1, dtype=int)
            above = ~np.isfinite(depth)  # the search finds a limit or certifies none below
            kind[above] = ABOVE_DEPTH_MAX
            boundary = Boundary(
                grid, depth, freq, lobe, kind=kind, multiplier=mult, depth_max=self.depth_max
            )
            warn: tuple[str, ...] = ()
            if second_order.any():
                warn = (f"{_title(case)}: {fallback_warning(grid[second_order], self.steps)}",)
            if above.any():
                warn += (_above_warning(case, "sdm", grid, above, self.depth_max),)
            if (raised := steps > self.steps).any():
                note = resolution_note(grid[raised], steps[raised], self.steps)
                warn += (f"{_title(case)}: {note}",)
            out.append(
                CaseResult(
                    case.controller, case.rotor_speed, case.rotor_speed_label, boundary,
                    warnings=warn,
                )
            )  # fmt: skip
        if problem.speed_variation is not None:
            return self._varied(problem, plans, out, progress)
        return out

    def _varied(
        self,
        problem: Problem,
        plans: list[tuple[Case, list[SdmTask]]],
        constant: list[CaseResult],
        progress: Progress | None,
    ) -> list[CaseResult]:
        """The boundaries under ``problem.speed_variation`` (:mod:`lobes.stability.ssv`),
        each bracketed from the constant-speed limit at its speed, which each result keeps
        as ``constant_speed``."""
        from lobes.stability.sdm import unfold_chatter_freq
        from lobes.stability.ssv import SsvJob, run_ssv_jobs

        assert problem.speed_variation is not None
        grid = problem.spindle_speed
        jobs = []
        for (_, tasks), res in zip(plans, constant, strict=True):
            for task in tasks:
                guess = res.boundary.depth_limit[task.index]
                finite = np.where(np.isfinite(guess), guess, np.nan)
                jobs.append(SsvJob(task.ss, grid[task.index], finite))
        done = run_ssv_jobs(
            jobs, problem.cutting, problem.speed_variation, self.depth_max, self.steps,
            _stage(progress, "speed-variation tasks"),
        )  # fmt: skip
        out, k = [], 0
        for (case, tasks), res in zip(plans, constant, strict=True):
            depth = np.full(grid.size, np.inf)
            kind = np.full(grid.size, "", dtype=f"<U{len(ABOVE_DEPTH_MAX)}")
            freq = np.full(grid.size, np.nan)
            mult = np.full(grid.size, complex(np.nan, np.nan))
            notes: tuple[str, ...] = ()
            for task in tasks:
                b, k = done[k], k + 1
                depth[task.index], kind[task.index], mult[task.index] = (
                    b.depth_limit,
                    b.kind,
                    b.multiplier,
                )
                notes = notes or b.notes
                # μ over Tm fixes the frequency only modulo ωm: the member nearest the mode.
                principal = np.abs(np.angle(b.multiplier)) * b.modulation_freq / (2 * np.pi)
                near = unfold_chatter_freq(principal, b.modulation_freq, 1, task.near)
                freq[task.index] = np.where(b.kind != "", near, np.nan)
            above = ~np.isfinite(depth)
            kind[above] = ABOVE_DEPTH_MAX
            boundary = Boundary(
                grid, depth, freq, np.full(grid.size, -1, dtype=int), kind=kind,
                multiplier=mult, depth_max=self.depth_max,
            )  # fmt: skip
            warn = res.warnings
            if above.any():
                what = "sdm with speed variation"
                warn += (_above_warning(case, what, grid, above, self.depth_max),)
            if (coarse := _ssv_resolution_warning(problem, case, freq, self.steps)) is not None:
                warn += (coarse,)
            out.append(
                CaseResult(
                    case.controller, case.rotor_speed, case.rotor_speed_label, boundary,
                    warnings=warn + notes, constant_speed=res.boundary,
                )
            )  # fmt: skip
        return out


SSV_STEPS_PER_CHATTER_PERIOD = 20
"""Steps per chatter period, at the lowest instantaneous speed, below which the map under a
speed variation is warned about. On the 1-DOF slotting benchmark under ±10% at 0.02, the
limit with 160 steps against 480: −2.1% at 11.6 steps per period (2000 rpm), +3.7% at 17
(3000 rpm, a flip limit), 0.08% at 20.8 (4000 rpm), 0.01% at 31 (6000 rpm)."""


def _ssv_resolution_warning(
    problem: Problem, case: Case, chatter_freq: NDArray[np.float64], steps: int
) -> str | None:
    """The warning for speeds whose varied limit puts fewer than
    :data:`SSV_STEPS_PER_CHATTER_PERIOD` steps in a chatter period (``chatter_freq`` [rad/s],
    physical; nan where no limit), or None."""
    from lobes.stability.sdm import steps_needed

    assert problem.speed_variation is not None
    slowest = problem.spindle_speed * (1.0 - problem.speed_variation.amplitude_ratio)
    known = np.isfinite(chatter_freq)
    if not known.any():
        return None
    wc = np.where(known, chatter_freq, np.nan)
    need = np.full(wc.size, steps)
    for i in np.flatnonzero(known):
        need[i] = steps_needed(
            problem.cutting, np.array([steps]), slowest[i : i + 1], wc[i : i + 1], float(wc[i]),
            SSV_STEPS_PER_CHATTER_PERIOD,
        )[0]  # fmt: skip
    coarse = need > steps
    if not coarse.any():
        return None
    rpm = problem.spindle_speed[coarse] / RPM
    return (
        f"{_title(case)}: sdm with speed variation: at {int(coarse.sum())} speed(s) from "
        f"{rpm.min():.0f} to {rpm.max():.0f} rpm a chatter period at the lowest instantaneous "
        f"speed spans fewer than {SSV_STEPS_PER_CHATTER_PERIOD} of the {steps} steps per tooth "
        f"period, so the varied limit there may be off by a few per cent (docs/theory.md §10); "
        f"sweep.sdm_steps: {int(need.max())} resolves them"
    )


def runout_note(cutting: Cutting, with_runout: CaseResult, without: CaseResult) -> str:
    """Which teeth cut with the runout, and the largest relative change of the boundary
    against the same cut without it (both on the same grid)."""
    from lobes.engagement import engagement

    share = engagement(cutting).cut_fraction(cutting.teeth)
    teeth = ", ".join(f"{j + 1}: {s:.0%}" for j, s in enumerate(share))
    a, b = with_runout.boundary.depth_limit, without.boundary.depth_limit
    both = np.isfinite(a) & np.isfinite(b)
    title = _title_of(with_runout)
    if not both.any():
        return f"{title}cutting.runout_um: share of the immersion arc each tooth cuts: {teeth}"
    change = np.abs(a[both] - b[both]) / b[both]
    k = int(np.argmax(change))
    rpm = with_runout.boundary.spindle_speed[both][k] / RPM
    return (
        f"{title}cutting.runout_um: share of the immersion arc each tooth cuts: {teeth}; "
        f"the boundary moves by at most {change[k]:.3%} (at {rpm:.0f} rpm) against the same "
        "cut without runout"
    )


def _title_of(result: CaseResult) -> str:
    parts = [result.controller] if result.controller else []
    if speed := case_speed_text(result.controller, result.rotor_speed_label):
        parts.append(speed)
    return ", ".join(parts) + ": " if parts else ""


@dataclass(frozen=True)
class MultiFrequency:
    """Multi-frequency solution (Budak & Altintas 1998; Merdol & Altintas 2004): harmonics
    ``−H .. H`` of the directional matrix, Hopf and flip limits per spindle speed
    (:mod:`lobes.stability.multi_frequency`). Works on any structure with an FRF.

    H starts at ``harmonics`` and is raised, up to ``max_harmonics``, where the depth limit
    with H is not within ``tolerance`` [-] of that with ≈ 1.5 H at the check speeds
    (:func:`~lobes.stability.multi_frequency.converged_boundary`); ``tolerance`` None keeps
    ``harmonics`` everywhere, unchecked.
    """

    harmonics: int = 10
    tolerance: float | None = HARMONICS_TOLERANCE
    max_harmonics: int = MAX_HARMONICS

    @property
    def name(self) -> MethodName:
        return "multi_frequency"

    def solve(self, problem: Problem, progress: Progress | None = None) -> list[CaseResult]:
        from lobes.stability.multi_frequency import (
            converged_boundary,
            helix_boundary,
            speed_consistent_multi_frequency,
        )

        w, cut, grid = problem.chatter_freq, problem.cutting, problem.spindle_speed
        span = (float(w[0]), float(w[-1]))

        def top(h: int) -> float:
            """Table reach [rad/s]: the harmonics ω + s·ωT go H tooth frequencies beyond the
            chatter grid."""
            return float(w[-1] + h * cut.teeth * grid.max()) * 1.01

        out = []
        for j, case in enumerate(problem.cases):
            helix_warn: tuple[str, ...] = ()
            stage = _stage(progress, f"multi-frequency case {j + 1} of {len(problem.cases)}")
            if case.family is None:
                assert case.structure is not None
                # One table per H: its reach grows with the harmonics.
                table_for = functools.cache(lambda h, s=case.structure: _table(s, w, top(h)))
                boundary, check = converged_boundary(
                    table_for, cut, grid, span, self.harmonics, self.tolerance,
                    self.max_harmonics, progress=stage,
                )  # fmt: skip
                if cut.helix_angle > 0.0:
                    # The harmonics chosen on the straight cutter; the helix's limit is the
                    # fixed point b = b_lim(b) from there.
                    boundary, stuck = helix_boundary(table_for, cut, boundary, span)
                    if stuck.any():
                        helix_warn = (
                            f"{_title(case)}: multi_frequency: the helix's depth iteration "
                            f"did not settle at {speed_ranges(stuck, grid / RPM)}; check "
                            "them with sweep.method: sdm",
                        )
            else:
                assert problem.consistent_nodes is not None
                boundary, check = speed_consistent_multi_frequency(
                    functools.partial(_tables, case, w, top),
                    problem.consistent_nodes,
                    cut,
                    grid,
                    span,
                    self.harmonics,
                    progress=stage,
                    refine=CONSISTENT_REFINE,
                    tolerance=self.tolerance,
                    cap=self.max_harmonics,
                )
            warn = self._cap_warning(case, boundary, check) + helix_warn
            out.append(
                CaseResult(
                    case.controller, case.rotor_speed, case.rotor_speed_label, boundary,
                    warnings=warn, harmonics=check,
                )
            )  # fmt: skip
        return out

    def _cap_warning(
        self, case: Case, boundary: Boundary, check: HarmonicsCheck
    ) -> tuple[str, ...]:
        """A warning where the harmonics check still failed at the cap. (Where it passes,
        the harmonics reach the mirror ``−ωc`` of the chatter frequency, which the Hopf limit
        at low immersion depends on, docs/theory.md §6: the check finds what that needs.)"""
        bad = check.unconverged
        if not bad.any():
            return ()
        rpm = boundary.spindle_speed / RPM
        return (
            f"{_title(case)}: multi_frequency: the limits at {speed_ranges(bad, rpm)} "
            f"({int(bad.sum())} of the speeds) have not converged at {check.cap} harmonics, "
            f"the most allowed: they still move by up to {check.worst:.1%} against fewer "
            f"harmonics (tolerance {check.tolerance or 0:.1%}); check them with "
            "sweep.method: sdm",
        )


def _tables(
    case: Case,
    chatter_freq: NDArray[np.float64],
    top: Callable[[int], float],
    speeds: NDArray[np.float64],
    harmonics: int,
) -> list[FrfTable]:
    """The FRF tables of ``case`` at rotor speeds ``speeds`` (n,) [rad/s], reaching
    ``top(harmonics)`` [rad/s]."""
    return [_table(case.at(float(v)), chatter_freq, top(harmonics)) for v in speeds]


def _table(structure: Structure, chatter_freq: NDArray[np.float64], top: float) -> FrfTable:
    """The FRF table of ``structure``: a measured FRF as measured (zero outside the
    measured range, where nothing is known to respond), else tabulated up to ``top``."""
    from lobes.stability.multi_frequency import FrfTable
    from lobes.structures import MeasuredFRF

    if isinstance(structure, MeasuredFRF):
        return FrfTable(structure.freq, structure.h)
    return FrfTable.of(structure.frf, chatter_freq, top)


def low_immersion_warning(problem: Problem) -> str:
    """The warning for a zero-order sweep below :data:`ZOA_MIN_IMMERSION` ('' above it)."""
    ae = problem.cutting.radial_immersion
    if ae >= ZOA_MIN_IMMERSION:
        return ""
    return (
        f"sweep.method: zoa at cutting.radial_immersion {ae:g} (below {ZOA_MIN_IMMERSION:g}): "
        "the zero-order method averages the intermittent cut and misses its flip lobes (on the "
        "1-DOF benchmark of Insperger & Stépán (2004) its lowest limit is 5% too high at 0.15 "
        "and 66% at 0.05, benchmarks/README.md); use sweep.method: sdm or multi_frequency "
        "(or auto)"
    )


def _all_have_state_space(problem: Problem) -> bool:
    from lobes.structures import NoStateSpaceError

    for case in problem.cases:
        at = 0.0 if problem.consistent_nodes is None else float(problem.consistent_nodes[0])
        try:
            case.at(at if case.consistent else 0.0).state_space()
        except NoStateSpaceError:
            return False
    return True


def choose_method(problem: Problem) -> tuple[MethodName, str]:
    """What ``sweep.method: auto`` runs on ``problem``, and why (one sentence).

    ZOA at a radial immersion of :data:`ZOA_MIN_IMMERSION` and above; below it SDM, the
    reference that resolves the flip lobes (Insperger & Stépán 2004), or, for a structure
    without a state space (a measured FRF without ``structure.fit``), the multi-frequency
    method, which works on the FRF itself (Merdol & Altintas 2004).
    """
    ae = problem.cutting.radial_immersion
    if ae >= ZOA_MIN_IMMERSION:
        return "zoa", (
            f"sweep.method: auto chose zoa: cutting.radial_immersion {ae:g} is at least "
            f"{ZOA_MIN_IMMERSION:g}, where the zero-order method is close to the "
            "semi-discretization (benchmarks/README.md)"
        )
    why = (
        f"sweep.method: auto chose {{}}: cutting.radial_immersion {ae:g} is below "
        f"{ZOA_MIN_IMMERSION:g}, where the zero-order method misses the flip lobes"
    )
    if _all_have_state_space(problem):
        return "sdm", why.format("sdm") + " (semi-discretization, Insperger & Stépán 2004)"
    return "multi_frequency", why.format("multi_frequency") + (
        " (a measured FRF without structure.fit has no state space to semi-discretize)"
    )


def method_named(
    name: str, settings: SweepSettings | None = None
) -> ZeroOrder | SemiDiscretization | MultiFrequency:
    """The method called ``name`` ('zoa' | 'sdm' | 'multi_frequency') with ``settings``
    (default settings if None)."""
    s = settings or SweepSettings()
    if name == "multi_frequency":
        return MultiFrequency(s.harmonics)
    if name == "zoa":
        return ZeroOrder(s.lobes, s.depth_max)
    if name == "sdm":
        return SemiDiscretization(s.sdm_steps, s.depth_max)
    raise ValueError(f"unknown method {name!r}: use one of {', '.join(METHOD_NAMES)}")
