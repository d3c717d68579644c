"""Accuracy benchmark: SDM convergence, ZOA against SDM, time-domain verdicts, 200-speed cost.

    python benchmarks/accuracy.py [--quick] [--update-reference] [--out PATH]

Writes ``benchmarks/results/accuracy.md`` and exits 1 when a converged SDM critical depth has
moved by more than 0.5 % from ``benchmarks/results/accuracy_reference.json``, when a
time-domain verdict disagrees with SDM, or when no step count brings the 200-speed boundary
within 0.5 % of the fine reference. ``--update-reference`` writes the values of this run into
the JSON instead of checking them (keys this run did not compute are kept). ``--quick`` is
the subset CI runs. See ``benchmarks/ACCURACY.md``.
"""

from __future__ import annotations

import os

# The one-period maps are a few hundred states wide: OpenBLAS threads cost more in start-up
# and contention than they gain at that size (measured: see ACCURACY.md). Set before numpy.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import platform
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy
from numpy.typing import NDArray

import lobes
from lobes.cutting import Cutting
from lobes.problem import Problem
from lobes.sim.milling import simulate_milling
from lobes.stability.sdm import Discretization, sdm_boundary
from lobes.structures import StateSpace

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
REFERENCE = RESULTS / "accuracy_reference.json"
RPM = 2 * np.pi / 60  # rad/s per rpm
REL_TOL = 0.005  # allowed drift of a converged value, and the 200-speed accuracy target
# The converged value: Richardson on 320/160 steps. At the worst speeds of the 1-DOF slotting
# boundary (lobe crossings below 7000 rpm) 640/320 moves it by < 2e-4 relative, far below
# REL_TOL; 160/80 was off by 0.3 % there, too close to the tolerance to judge others by.
CONVERGED = Discretization(320, richardson=True)
ROOT_RTOL = 1e-7  # brentq tolerance, so the root finder adds nothing to the step error
USER_RTOL = 1e-4  # sdm_boundary's default: what the timed 200-speed run uses
TIME_TARGET_S = 20.0
# At 0.85× SDM a transient shrinks by as little as 1.3 % per tooth period: 150 revolutions
# settle it within the 5 % a 'stable' verdict needs (60 leave up to a quarter of it).
VERDICT_REVOLUTIONS = 150
WORKERS = min(2, os.cpu_count() or 1)  # processes for the 200-speed runs


@dataclass(frozen=True)
class Case:
    """One structure under one cutting condition, with the speeds studied [rpm]."""

    key: str
    label: str
    model: Problem
    ss: StateSpace
    depth_max_m: float
    frf: NDArray[np.complex128]  # tool FRF on model.chatter_freq, for ZOA
    lobes: int


@dataclass
class Report:
    """Everything the run produced: markdown sections, converged values, failures."""

    sections: list[str] = field(default_factory=list)
    values: dict[str, float] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)
    timings_s: dict[str, float] = field(default_factory=dict)


def one_dof_cases() -> list[Case]:
    cases = []
    for key, path in (
        ("1dof_slot", "configs/benchmark_1dof_slot.yaml"),
        ("1dof_ae005", "configs/benchmark_1dof_ae005.yaml"),
    ):
        cfg, folder = lobes.load_config(ROOT / path)
        model = lobes.build_problem(cfg, folder)
        tool = model.cases[0].at(0.0)
        frf = tool.frf(model.chatter_freq)
        cases.append(Case(key, cfg.name, model, tool.state_space(), 10e-3, frf, cfg.sweep.lobes))
    return cases


def amb_cases() -> list[Case]:
    """Qiao (2020) spindle at rest (rotor speed 0), one case per controller."""
    cfg, folder = lobes.load_config(ROOT / "configs/qiao2020_amb_spindle.yaml")
    model = lobes.build_problem(cfg, folder)
    spindle = model.spindle
    assert spindle is not None
    cases = []
    for name, ctrl in model.controllers:
        frf = spindle.tool_frf(ctrl, model.chatter_freq, 0.0)[0]
        ss = spindle.state_space(ctrl, 0.0)
        key = "amb_" + name.replace(" ", "_")
        cases.append(Case(key, f"AMB, {name}, rotor 0 rpm", model, ss, 20e-3, frf, cfg.sweep.lobes))
    return cases


# ---------------------------------------------------------------- SDM helpers


class Converged:
    """Converged SDM boundary per (case, speed), computed once and shared by the sections."""

    def __init__(self, report: Report) -> None:
        self.report = report
        self._cache: dict[tuple[str, float], tuple[float, str]] = {}

    def get(self, case: Case, rpm: list[float]) -> tuple[NDArray[np.float64], list[str]]:
        todo = [r for r in rpm if (case.key, r) not in self._cache]
        if todo:
            b = solve(case, todo, CONVERGED)
            for r, depth, kind in zip(todo, b.depth_limit, b.kind, strict=True):
                self._cache[(case.key, r)] = (float(depth), str(kind))
                self.report.values[f"{case.key}@{r:g}rpm"] = float(depth)
        depth = np.array([self._cache[(case.key, r)][0] for r in rpm])
        return depth, [self._cache[(case.key, r)][1] for r in rpm]


def solve(case: Case, rpm: list[float] | NDArray[np.float64], method: Discretization):
    speeds = np.asarray(rpm, dtype=float) * RPM
    return sdm_boundary(case.ss, case.model.cutting, speeds, case.depth_max_m, method, ROOT_RTOL)


def plain(steps: int) -> Discretization:
    return Discretization(steps, richardson=False)


def rel(a: float | NDArray[np.float64], ref: float | NDArray[np.float64]):
    return np.abs(np.asarray(a) - ref) / np.abs(ref)


def mm(depth_m: float) -> str:
    return f"{depth_m * 1e3:.4f}" if np.isfinite(depth_m) else "∞"


def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


# ---------------------------------------------------------------- 1. convergence


def observed_orders(depth: NDArray[np.float64], steps: list[int], ref: float):
    """Three-point order of the finest triple, and the log-log slope of |error| vs steps."""
    d = np.diff(depth)
    three_point = float(np.log2(abs(d[-2] / d[-1]))) if d[-1] != 0 else np.nan
    err = np.abs(depth - ref)
    use = err > 0
    slope = -np.polyfit(np.log(np.asarray(steps)[use]), np.log(err[use]), 1)[0]
    return three_point, float(slope)


def convergence(cases: list[Case], conv: Converged, quick: bool, report: Report) -> None:
    steps = [10, 20, 40, 80, 160] if quick else [10, 20, 40, 80, 160, 320, 640]
    speeds = {"1dof_slot": [6000.0, 12000.0, 15000.0, 21000.0]}
    speeds["1dof_ae005"] = [9000.0, 15000.0, 18000.0, 21000.0]
    if quick:
        speeds = {k: v[1:3] for k, v in speeds.items()}
    header = ["case", "rpm", "type", *[f"n={n}" for n in steps]]
    header += ["order (3-pt)", "slope", "Richardson", "converged", "Rich. err %"]
    rows = []
    for case in cases:
        ref, kinds = conv.get(case, speeds[case.key])
        plains = np.array([solve(case, speeds[case.key], plain(n)).depth_limit for n in steps])
        for j, rpm in enumerate(speeds[case.key]):
            depth = plains[:, j]
            p3, slope = observed_orders(depth, steps, ref[j])
            # Richardson with the scheme's nominal order 2 on the two finest plain values.
            rich = depth[-1] + (depth[-1] - depth[-2]) / 3.0
            rows.append(
                [
                    case.key,
                    f"{rpm:g}",
                    kinds[j],
                    *[mm(a) for a in depth],
                    f"{p3:.2f}",
                    f"{slope:.2f}",
                    mm(rich),
                    mm(ref[j]),
                    f"{100 * rel(rich, ref[j]):.3f}",
                ]
            )
    report.sections.append(
        "## 1. SDM convergence (1-DOF benchmark)\n\n"
        "Critical depth [mm] of the plain scheme (`richardson=False`) against the steps n per "
        "tooth period. *order (3-pt)*: log2 of the ratio of the last two differences; *slope*: "
        "least-squares slope of log|a_n − a_conv| against log n (all n); *Richardson*: "
        "a_n + (a_n − a_n/2)/3 from the two finest; *converged*: "
        f"`Discretization({CONVERGED.steps}, richardson=True)`, the value checked "
        "against the reference.\n\n" + table(header, rows)
    )


# ---------------------------------------------------------------- 2. ZOA vs SDM


def zoa_depth(case: Case, rpm: list[float]) -> tuple[NDArray[np.float64], NDArray[np.int_]]:
    w, cut = case.model.chatter_freq, case.model.cutting
    b = lobes.lobe_boundary(lobes.zoa_lobes(case.frf, w, cut, case.lobes), np.array(rpm) * RPM)
    return b.depth_limit, b.lobe


def zoa_vs_sdm(cases: list[Case], conv: Converged, quick: bool, report: Report) -> None:
    rpm_1dof = [6000.0, 9000.0, 12000.0, 15000.0, 18000.0, 21000.0, 24000.0]
    rpm_amb = [2000.0, 4000.0, 6000.0, 9000.0, 12000.0, 15000.0]
    if quick:
        rpm_1dof, rpm_amb = rpm_1dof[::2], rpm_amb[::2]
    rows = []
    for case in cases:
        rpm = rpm_amb if case.key.startswith("amb") else rpm_1dof
        zoa, lobe = zoa_depth(case, rpm)
        sdm, kinds = conv.get(case, rpm)
        for j, r in enumerate(rpm):
            diff = 100 * (zoa[j] - sdm[j]) / sdm[j]
            rows.append(
                [case.key, f"{r:g}", mm(zoa[j]), mm(sdm[j]), f"{diff:+.2f}", kinds[j], str(lobe[j])]
            )
    report.sections.append(
        "## 2. ZOA against SDM\n\n"
        "Critical depth [mm]; *diff* = (ZOA − SDM)/SDM; *type* is the SDM critical multiplier "
        "(flip: real negative, a period-doubling lobe ZOA cannot represent); *k* the ZOA lobe. "
        "ZOA on each config's chatter-frequency grid and lobe count; AMB spindle at rotor "
        "speed 0.\n\n" + table(["case", "rpm", "ZOA", "SDM", "diff %", "type", "k"], rows)
    )


def multi_frequency_vs_sdm(cases: list[Case], conv: Converged, quick: bool, report: Report) -> None:
    """The multi-frequency method (issue 12) against the converged SDM: within 3 % at every
    Hopf and flip point of the 1-DOF benchmark at a_e/D = 0.05, within 1 % on the AMB spindle
    at rest."""
    from lobes.stability.methods import MultiFrequency

    rows = []
    for case in cases:
        amb = case.key.startswith("amb")
        if not amb and case.key != "1dof_ae005":
            continue
        rpm = (
            [4000.0, 9000.0]
            if amb
            else [6000.0, 9000.0, 12000.0, 15000.0, 18000.0, 21000.0, 24000.0]
        )
        if amb and not quick:
            rpm = [2000.0, 4000.0, 6000.0, 9000.0, 12000.0, 15000.0]
        if amb:
            name = case.label.split(", ")[1]
            tool = next(
                c.structure
                for c in case.model.cases
                if c.controller == name and c.rotor_speed == 0.0
            )
        else:
            tool = case.model.cases[0].structure
        assert tool is not None
        speeds = np.array(rpm) * RPM
        problem = lobes.Problem.single(tool, case.model.cutting, speeds, case.model.chatter_freq)
        b = MultiFrequency().solve(problem)[0].boundary
        sdm, kinds = conv.get(case, rpm)
        tol = 1.0 if amb else 3.0
        for j, r in enumerate(rpm):
            diff = 100 * (b.depth_limit[j] - sdm[j]) / sdm[j]
            kind = "" if b.kind is None else str(b.kind[j])
            ok = abs(diff) <= tol and kind == kinds[j]
            if not ok:
                report.failures.append(
                    f"multi-frequency {case.key} at {r:g} rpm: {diff:+.2f}% ({kind}) against "
                    f"SDM ({kinds[j]}), tolerance {tol:g}%"
                )
            rows.append(
                [case.key, f"{r:g}", mm(b.depth_limit[j]), mm(sdm[j]), f"{diff:+.2f}",
                 kind, kinds[j], "yes" if ok else "no"]
            )  # fmt: skip
    report.sections.append(
        "## 2b. Multi-frequency against SDM\n\n"
        "Critical depth [mm] of `method: multi_frequency` (10 harmonics) against the converged "
        "SDM; it must agree within 3 % on the 1-DOF benchmark at a_e/D = 0.05 (where ZOA is "
        "off by up to 283 %) and within 1 % on the AMB spindle at rotor speed 0, with the same "
        "Hopf/flip type.\n\n"
        + table(["case", "rpm", "MF", "SDM", "diff %", "MF type", "SDM type", "ok"], rows)
    )


# ---------------------------------------------------------------- 3. time domain


def verdicts(cases: list[Case], conv: Converged, quick: bool, report: Report) -> None:
    # Slotting flip lobes (12000, 21000 rpm) are left out: there the forced vibration at
    # 0.85× the boundary already throws the teeth out of the cut (see ACCURACY.md), so the
    # simulation tests the nonlinearity, not the linear boundary.
    # 18000 and 24000 rpm in slotting: ZOA is 20 % below and 30 % above SDM there, so the
    # simulation also says which of the two is right.
    speeds = {"1dof_slot": [6000.0, 15000.0, 18000.0, 9000.0, 24000.0]}
    speeds["1dof_ae005"] = [9000.0, 12000.0, 18000.0, 21000.0]
    if quick:
        speeds = {k: v[:3] for k, v in speeds.items()}
    rows = []
    for case in cases:
        sdm, kinds = conv.get(case, speeds[case.key])
        for j, rpm in enumerate(speeds[case.key]):
            for factor, expect in ((0.85, "stable"), (1.15, "chatter")):
                sim = simulate_milling(
                    case.ss,
                    case.model.cutting,
                    rpm * RPM,
                    factor * sdm[j],
                    revolutions=VERDICT_REVOLUTIONS,
                )
                ok = sim.verdict == expect
                if not ok:
                    report.failures.append(
                        f"verdict {case.key} {rpm:g} rpm {factor}× SDM: {sim.verdict}, SDM {expect}"
                    )
                rows.append(
                    [
                        case.key,
                        f"{rpm:g}",
                        kinds[j],
                        f"{factor:.2f}",
                        mm(factor * sdm[j]),
                        expect,
                        sim.verdict,
                        f"{sim.decay:.4f}",
                        f"{sim.unsettled:.3g}",
                        f"{100 * sim.out_of_cut:.1f}",
                        "yes" if ok else "**NO**",
                    ]
                )
    report.sections.append(
        "## 3. Time-domain verdicts\n\n"
        f"`simulate_milling` ({VERDICT_REVOLUTIONS} revolutions, 64 steps per tooth, feed "
        "0.1 mm/tooth) at 0.85× and 1.15× the converged SDM depth. *decay*: per-tooth-period "
        "ratio of the once-per-tooth samples' increments over the last half (chatter at 1 or "
        "above); *unsettled*: distance still to go to the forced response, over it (stable "
        "up to 0.05); *out of cut %*: share of the engaged nominal chip whose tooth is out of "
        "the cut, last quarter (docs/theory.md §7).\n\n"
        + table(
            [
                "case",
                "rpm",
                "type",
                "× SDM",
                "depth",
                "SDM",
                "simulation",
                "decay",
                "unsettled",
                "out of cut %",
                "agree",
            ],
            rows,
        )
    )


# ---------------------------------------------------------------- 4. 200-speed boundary


def timed(fn: Callable[[], object]) -> tuple[object, float]:
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


Chunk = tuple[StateSpace, Cutting, NDArray[np.float64], float, Discretization, float]


def _solve_chunk(args: Chunk) -> NDArray[np.float64]:
    ss, cutting, speeds, depth_max_m, method, rtol = args
    return sdm_boundary(ss, cutting, speeds, depth_max_m, method, rtol).depth_limit


def solve_parallel(
    case: Case,
    rpm: NDArray[np.float64],
    method: Discretization,
    workers: int,
    rtol: float = ROOT_RTOL,
) -> NDArray[np.float64]:
    """Critical depths [m] at ``rpm``, the speeds dealt round-robin to ``workers`` processes
    (round-robin because the cost per speed falls with speed: contiguous chunks would not
    balance)."""
    parts = [np.asarray(rpm[i::workers]) * RPM for i in range(workers)]
    args = [(case.ss, case.model.cutting, p, case.depth_max_m, method, rtol) for p in parts]
    if workers == 1:
        return _solve_chunk(args[0])
    with ProcessPoolExecutor(workers) as pool:
        results = list(pool.map(_solve_chunk, args))
    depth = np.empty(len(rpm))
    for i, r in enumerate(results):
        depth[i::workers] = r
    return depth


def choose_steps(
    case: Case, check: NDArray[np.float64], ref: NDArray[np.float64]
) -> tuple[Discretization | None, list[list[str]]]:
    """Smallest Richardson step count within REL_TOL of ``ref`` at every ``check`` speed."""
    rows = []
    for steps in (80, 120, 160, 200, 240):
        method = Discretization(steps, richardson=True)
        err = rel(solve_parallel(case, check, method, WORKERS, USER_RTOL), ref)
        worst = int(np.argmax(err))
        rows.append([str(steps), f"{100 * err.max():.3f}", f"{check[worst]:.0f}"])
        if err.max() <= REL_TOL:
            return method, rows
    return None, rows


def boundary_200(case: Case, quick: bool, report: Report) -> None:
    grid = np.linspace(5000.0, 25000.0, 200)
    # The largest errors sit where two lobes cross (a kink with steep flanks: a small shift
    # of a lobe in speed is a large change of depth), a few per 1000 rpm at low speed. Full
    # mode checks every grid speed; quick mode every 5th, which can miss the worst kink.
    check = grid if not quick else grid[::5]
    ref, t_ref = timed(lambda: solve_parallel(case, check, CONVERGED, WORKERS))
    chosen, rows = choose_steps(case, check, ref)
    intro = (
        "## 4. 200-speed SDM boundary (1-DOF slotting, 5000–25000 rpm)\n\n"
        f"Largest error of `Discretization(n, richardson=True)` against the converged value "
        f"at {check.size} of the 200 grid speeds (reference: {t_ref:.1f} s on {WORKERS} "
        "processes); the smallest n within 0.5 % is used.\n\n"
        + table(["n", "max error %", "at rpm"], rows)
    )
    if chosen is None:
        report.failures.append("200-speed boundary: no step count reached 0.5 %")
        report.sections.append(intro)
        return
    depth, wall_1 = timed(lambda: solve_parallel(case, grid, chosen, 1, USER_RTOL))
    _, wall_n = timed(lambda: solve_parallel(case, grid, chosen, WORKERS, USER_RTOL))
    report.timings_s["boundary_200"] = wall_1
    report.values[f"{case.key}@200speeds_min"] = float(np.min(depth))
    verdict = "within" if min(wall_1, wall_n) <= TIME_TARGET_S else "**over**"
    threads = os.environ["OPENBLAS_NUM_THREADS"]
    report.sections.append(
        intro + f"\n\n**n = {chosen.steps}: 200 speeds in {wall_1:.1f} s in one process, "
        f"{wall_n:.1f} s on {WORKERS} processes** ({verdict} the {TIME_TARGET_S:g} s target), "
        f"OPENBLAS_NUM_THREADS={threads}; minimum depth {mm(float(np.min(depth)))} mm "
        f"(ZOA closed form {mm(closed_form(case))} mm)."
    )


def closed_form(case: Case) -> float:
    """8kζ(1+ζ)/(N Kt Kr): the ZOA absolute limit of one x-mode in slotting."""
    mode = case.model.cases[0].structure.modes_x[0]  # type: ignore[union-attr]
    cut = case.model.cutting
    z = mode.damping_ratio
    return 8 * mode.stiffness * z * (1 + z) / (cut.teeth * cut.kt * cut.kr)


# ---------------------------------------------------------------- reference and output


def check_reference(report: Report, update: bool) -> str:
    if update:
        old = json.loads(REFERENCE.read_text())["depth_m"] if REFERENCE.exists() else {}
        data = {
            "note": "converged SDM values [m] written by benchmarks/accuracy.py --update-reference",
            "method": {"steps": CONVERGED.steps, "richardson": CONVERGED.richardson},
            "rel_tol": REL_TOL,
            "depth_m": dict(sorted({**old, **report.values}.items())),
        }
        REFERENCE.parent.mkdir(parents=True, exist_ok=True)
        REFERENCE.write_text(json.dumps(data, indent=1) + "\n")
        return f"reference updated: {len(report.values)} values written to {REFERENCE.name}"
    if not REFERENCE.exists():
        report.failures.append(f"{REFERENCE.name} missing: run with --update-reference")
        return "no reference"
    ref = json.loads(REFERENCE.read_text())["depth_m"]
    worst = 0.0
    for key, value in report.values.items():
        if key not in ref:
            report.failures.append(f"{key}: not in {REFERENCE.name}")
            continue
        drift = float(rel(value, ref[key])) if np.isfinite(ref[key]) else 0.0
        worst = max(worst, drift)
        if drift > REL_TOL or np.isfinite(value) != np.isfinite(ref[key]):
            report.failures.append(f"{key}: {value:.6g} m, reference {ref[key]:.6g} m")
    return (
        f"{len(report.values)} converged values checked against {REFERENCE.name}: "
        f"largest drift {100 * worst:.4f} % (limit {100 * REL_TOL:g} %)"
    )


def machine() -> str:
    try:
        commit = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    return (
        f"- machine: {platform.machine()}, {os.cpu_count()} CPUs, {platform.platform()}\n"
        f"- Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}"
        f", lobes {lobes.__version__} (commit {commit})\n"
        f"- OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}"
    )


def write(report: Report, out: Path, command: str, ref_line: str) -> None:
    status = "FAILED:\n" + "\n".join(f"- {f}" for f in report.failures) if report.failures else "OK"
    times = ", ".join(f"{k} {v:.1f} s" for k, v in report.timings_s.items())
    text = (
        "# Accuracy benchmark\n\n"
        f"Written by `{command}` ({times}). Explained in `benchmarks/ACCURACY.md`.\n\n"
        f"{machine()}\n\n{ref_line}\n\nStatus: {status}\n\n" + "\n\n".join(report.sections) + "\n"
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the CI subset (well under 3 min)")
    parser.add_argument("--update-reference", action="store_true", help="rewrite the JSON")
    parser.add_argument("--out", type=Path, default=RESULTS / "accuracy.md")
    args = parser.parse_args(argv)
    report = Report()
    conv = Converged(report)
    t0 = time.perf_counter()
    one_dof, amb = one_dof_cases(), amb_cases()
    steps: list[tuple[str, Callable[[], None]]] = [
        ("convergence", lambda: convergence(one_dof, conv, args.quick, report)),
        ("zoa_vs_sdm", lambda: zoa_vs_sdm(one_dof + amb, conv, args.quick, report)),
        (
            "multi_frequency",
            lambda: multi_frequency_vs_sdm(one_dof + amb, conv, args.quick, report),
        ),
        ("verdicts", lambda: verdicts(one_dof, conv, args.quick, report)),
        ("boundary_200_total", lambda: boundary_200(one_dof[0], args.quick, report)),
    ]
    for name, step in steps:
        _, report.timings_s[name] = timed(step)
        print(f"{name}: {report.timings_s[name]:.1f} s", file=sys.stderr)
    report.timings_s["total"] = time.perf_counter() - t0
    ref_line = check_reference(report, args.update_reference)
    command = "python benchmarks/accuracy.py" + " --quick" * args.quick
    command += " --update-reference" * args.update_reference
    write(report, args.out, command, ref_line)
    print("\n\n".join(report.sections))
    print(f"\n{ref_line}\ntotal {report.timings_s['total']:.1f} s")
    for f in report.failures:
        print(f"FAIL: {f}", file=sys.stderr)
    return 1 if report.failures else 0


if __name__ == "__main__":
    sys.exit(main())
