"""Speed benchmark of lobes against the way others compute lobes (issue 6).

    python benchmarks/run.py            # full run: table, benchmarks/results/speed.{json,md}
    python benchmarks/run.py --quick    # CI: smaller workloads; exit 1 on a large regression

Every stage is timed as the median of several repeats after one warm-up. Only the ratios
(package against baseline on the same machine, in the same run) are checked in quick mode:
absolute times vary between machines, ratios much less. Quick mode fails when a ratio falls
below half its target.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

# One BLAS thread unless told otherwise, set before numpy loads OpenBLAS: on 2 busy cores a
# threaded dgemm/zgemm of small matrices stalls for milliseconds per call, which made the
# baselines (python-control, the classic SDM port) 10–100× slower from run to run and the
# ratios meaningless. `lobes` itself avoids BLAS in its small kernels; the end-to-end row
# is measured both ways (`OPENBLAS_NUM_THREADS` unset and 1) in child processes.
_THREADS_GIVEN = "OPENBLAS_NUM_THREADS" in os.environ
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from baselines import classic_sdm_critical_depth, zoa_per_point  # noqa: E402
from timing import median_time  # noqa: E402
from whole_process import bench_whole_process  # noqa: E402

import lobes  # noqa: E402
from lobes.config.build import build_problem  # noqa: E402
from lobes.stability import sdm_map as sdm_module  # noqa: E402
from lobes.stability.consistent import speed_consistent_boundary  # noqa: E402
from lobes.stability.methods import CONSISTENT_REFINE  # noqa: E402
from lobes.stability.sdm import Discretization, sdm_boundary  # noqa: E402
from lobes.stability.zoa import lobe_boundary, zoa_lobes  # noqa: E402

QIAO = ROOT / "configs" / "qiao2020_amb_spindle.yaml"
QIAO_DESIGN = ROOT / "configs" / "qiao2020_design.yaml"
ONE_DOF = ROOT / "configs" / "benchmark_1dof_slot.yaml"
RPM = 2 * np.pi / 60

# name → (target, kind): 'ratio' ≥ target (checked in quick mode), 'max' ≤ target [s or MB]
TARGETS: dict[str, tuple[float, str]] = {
    "frf": (10.0, "ratio"),
    "zoa": (50.0, "ratio"),
    "sdm": (20.0, "ratio"),
    "consistent_2000": (1.0, "max"),
    "sdm_1dof_200": (2.0, "max"),
    "sdm_amb_200": (20.0, "max"),
    "sdm_consistent_200": (60.0, "max"),
    "end_to_end": (2.0, "max"),
    "memory_1e8": (1024.0, "max"),
    "design": (10.0, "ratio"),
    "design_wall": (120.0, "max"),
    "shaft_50": (0.050, "max"),
}

# Quick mode fails when a ratio drops below its floor: about half of what this code measured
# in quick mode (ZOA: 40×, on a busy machine as low as 30×) or of its target, whichever is
# lower (benchmarks/README.md), so that only a large regression fails CI, never
# machine-to-machine noise.
FLOORS: dict[str, float] = {"frf": 5.0, "zoa": 20.0, "sdm": 1.0}


def qiao_model() -> Any:
    cfg, folder = lobes.load_config(QIAO)
    return build_problem(cfg, folder)


# ---------------------------------------------------------------- stages


def bench_frf(repeats: int) -> dict[str, Any]:
    """Tool FRF, both controllers × 0/6000/15000 rpm × 20,000 frequencies."""
    import control

    model = qiao_model()
    sp, w = model.spindle, model.chatter_freq
    assert sp is not None
    speeds = np.array([0.0, 6000.0, 15000.0]) * RPM

    def ours() -> list[np.ndarray]:
        return [sp.tool_frf(ctrl, w, speeds) for _, ctrl in model.controllers]

    systems = [
        control.ss(ss.a, ss.b, ss.c, np.zeros((2, 2)))
        for _, ctrl in model.controllers
        for ss in (sp.state_space(ctrl, s) for s in speeds)
    ]

    def theirs() -> list[np.ndarray]:
        return [np.asarray(control.frequency_response(s, w).complex) for s in systems]

    a = np.concatenate(ours()).reshape(-1, w.size, 2, 2)
    b = np.moveaxis(np.stack(theirs()), -1, 1)
    err = float(np.abs(a - b).max() / np.abs(b).max())
    t_ours, t_base = median_time(ours, repeats), median_time(theirs, repeats)
    return {"ours": t_ours, "baseline": t_base, "ratio": t_base / t_ours, "agreement": err}


def bench_zoa(repeats: int, cases: int) -> dict[str, Any]:
    """ZOA, lobes 0–49, boundary on 2,000 speeds, from the FRF-stage FRFs."""
    model = qiao_model()
    sp, w, cut = model.spindle, model.chatter_freq, model.cutting
    assert sp is not None
    grid = np.linspace(1500, 16000, 2000) * RPM
    frfs = [
        g
        for _, ctrl in model.controllers
        for g in sp.tool_frf(ctrl, w, np.array([0.0, 6000.0, 15000.0]) * RPM)
    ][:cases]

    def ours() -> list[np.ndarray]:
        return [lobe_boundary(zoa_lobes(g, w, cut, 50), grid).depth_limit for g in frfs]

    def theirs() -> list[np.ndarray]:
        return [zoa_per_point(g, w, cut, 50, grid) for g in frfs]

    a, b = np.array(ours()), np.array(theirs())
    fin = np.isfinite(b)
    assert np.array_equal(fin, np.isfinite(a)), "baseline and package reach different speeds"
    err = float(np.max(np.abs(a[fin] - b[fin]) / b[fin]))
    t_ours = median_time(ours, repeats)
    t_base = median_time(theirs, max(1, repeats // 3))
    return {"ours": t_ours, "baseline": t_base, "ratio": t_base / t_ours, "agreement": err}


def bench_consistent(repeats: int, sizes: list[int]) -> dict[str, Any]:
    """Speed-consistent boundary, both controllers, config nodes and lobes, per grid size,
    refined as `lobes sweep` refines it (``CONSISTENT_REFINE``), one after the other."""
    model = qiao_model()
    sp, w, cut, nodes = model.spindle, model.chatter_freq, model.cutting, model.consistent_nodes
    assert sp is not None
    assert nodes is not None
    n_lobes = model.settings.lobes
    out: dict[str, Any] = {"nodes": int(nodes.size)}
    for n in sizes:
        grid = np.linspace(nodes[0], nodes[-1], n)

        def run(grid: np.ndarray = grid) -> None:
            for _, ctrl in model.controllers:

                def frf_over(s: np.ndarray, ctrl: Any = ctrl) -> np.ndarray:
                    return sp.tool_frf(ctrl, w, s)

                speed_consistent_boundary(
                    frf_over, nodes, w, cut, n_lobes, grid, refine=CONSISTENT_REFINE
                )

        out[str(n)] = median_time(run, repeats)
    return out


_MEASURE = """
import resource, subprocess, sys, time
t0 = time.perf_counter()
rc = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL).returncode
dt = time.perf_counter() - t0
print(dt, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024, rc)
"""


def bench_shaft(repeats: int) -> dict[str, Any]:
    """FE build and modal reduction of a 50-element stepped hollow shaft with a disk
    (`configs/qiao2020_flexible.yaml`'s geometry, meshed at length/50), cut-off 30 kHz,
    residual pairs at bearings and tool."""
    from lobes.amb.flexible import reduce
    from lobes.amb.shaft import Disk, Material, Section, build_shaft

    sections = [
        Section(-0.16, -0.05, 0.050, 0.042),
        Section(-0.05, 0.05, 0.090, 0.040),
        Section(0.05, 0.30, 0.050, 0.042),
    ]
    disks = [Disk(-0.0072, 20.159, 0.1712, 0.3331)]
    steel = Material(2.1e11, 7850.0, 0.3)
    stations = [-0.15, 0.15, 0.30]

    def run() -> Any:
        model = build_shaft(steel, sections, disks, stations, max_element_length=0.46 / 50)
        return reduce(model, 2 * np.pi * 5000, load_positions=stations)

    rotor = run()
    return {
        "seconds": median_time(run, repeats),
        "elements": int(rotor.shaft.nodes.size - 1),
        "modal": rotor.n_modal,
    }


def run_process(cmd: list[str], threads: str | None = "1") -> tuple[float, float]:
    """Wall time [s] and peak RSS [MB] of ``cmd`` as a whole process (interpreter included).

    threads : OPENBLAS_NUM_THREADS for the child; None = the environment run.py was given.
    """
    env = dict(os.environ)
    if threads is not None:
        env["OPENBLAS_NUM_THREADS"] = threads
    elif not _THREADS_GIVEN:
        del env["OPENBLAS_NUM_THREADS"]
    res = subprocess.run(
        [sys.executable, "-c", _MEASURE, *cmd], capture_output=True, text=True, check=True, env=env
    )
    wall, rss, rc = res.stdout.split()
    if int(rc) != 0:
        raise RuntimeError(f"{cmd} exited with {rc}")
    return float(wall), float(rss)


def bench_end_to_end(repeats: int) -> dict[str, Any]:
    """``lobes sweep`` on the Qiao config, a whole process, PNG included."""
    exe = str(Path(sys.executable).with_name("lobes"))
    with tempfile.TemporaryDirectory(prefix="h5_e2e_") as out:
        cmd = [exe, "sweep", str(QIAO), "--out", out, "--quiet"]
        out_d: dict[str, Any] = {}
        for label, threads in (("", None), ("_1thread", "1")):
            run_process(cmd, threads)  # warm-up (file cache, .pyc)
            runs = [run_process(cmd, threads) for _ in range(repeats)]
            out_d["wall" + label] = statistics.median(r[0] for r in runs)
            out_d["rss_mb" + label] = max(r[1] for r in runs)
    return out_d


_MEMORY = """
import sys, numpy as np, lobes
from lobes.config.build import build_problem
from lobes.stability.sweep import run_sweep
cfg, folder = lobes.load_config(sys.argv[1])
n_freq, n_lobes = int(sys.argv[2]), int(sys.argv[3])
sweep = cfg.sweep.model_copy(update={
    "chatter_freq_hz": cfg.sweep.chatter_freq_hz.model_copy(update={"points": n_freq}),
    "lobes": n_lobes})
res = run_sweep(build_problem(cfg.model_copy(update={"sweep": sweep}), folder))
assert np.isfinite(res.cases[0].boundary.depth_limit).any()
"""


def bench_memory(points: float) -> dict[str, Any]:
    """Peak RSS of a sweep (no output files) with ``points`` frequency × lobe points."""
    n_lobes = 50
    n_freq = int(points // n_lobes)
    wall, rss = run_process([sys.executable, "-c", _MEMORY, str(ONE_DOF), str(n_freq), "50"])
    _, base_rss = run_process([sys.executable, "-c", _MEMORY, str(ONE_DOF), "1000", str(n_lobes)])
    return {
        "freq": n_freq,
        "lobes": n_lobes,
        "wall": wall,
        "rss_mb": rss,
        "rss_mb_small": base_rss,
    }


def bench_sdm(repeats: int, speeds_rpm: list[float], equal_accuracy: bool) -> dict[str, Any]:
    """1-DOF benchmark: critical depth per speed, 40 steps, against the classic port."""
    cfg, folder = lobes.load_config(ONE_DOF)
    model = build_problem(cfg, folder)
    tool = model.cases[0].structure
    mode = tool.modes_x[0]  # type: ignore[union-attr]
    ss, cut = tool.state_space(), model.cutting  # type: ignore[union-attr]
    speeds = np.array(speeds_rpm) * RPM
    steps = 40

    def ours(method: Discretization | None = None) -> np.ndarray:
        # Exactly the classic port's steps: the resolution rule would add steps at low speed.
        method = method or Discretization(steps, resolve=False)
        return sdm_boundary(ss, cut, speeds, 10e-3, method).depth_limit

    def theirs() -> np.ndarray:
        args = (mode.natural_freq, mode.damping_ratio, mode.stiffness)
        return np.array([classic_sdm_critical_depth(cut, s, *args, steps=steps) for s in speeds])

    ref = ours(Discretization(400))
    a, b = ours(), theirs()
    t_ours = median_time(ours, repeats) / speeds.size
    t_base = median_time(theirs, max(1, repeats // 3)) / speeds.size
    out = {
        "ours": t_ours,
        "baseline": t_base,
        "ratio": t_base / t_ours,
        "err_ours": float(np.max(np.abs(a / ref - 1))),
        "err_baseline": float(np.max(np.abs(b / ref - 1))),
        "speeds": len(speeds_rpm),
    }
    if equal_accuracy:
        # The classic zeroth-order scheme converges more slowly: double its steps until its
        # worst error over the speeds is no larger than ours at 40 steps, and time that.
        for classic_steps in (80, 160, 320):
            steps_c = classic_steps

            def classic(steps_c: int = steps_c) -> np.ndarray:
                args = (mode.natural_freq, mode.damping_ratio, mode.stiffness)
                return np.array(
                    [classic_sdm_critical_depth(cut, s, *args, steps=steps_c) for s in speeds]
                )

            t0 = time.perf_counter()
            err = float(np.max(np.abs(classic() / ref - 1)))
            t_eq = (time.perf_counter() - t0) / speeds.size
            if err <= out["err_ours"]:
                out.update(
                    eq_steps=classic_steps, eq_err=err, eq_baseline=t_eq, eq_ratio=t_eq / t_ours
                )
                break
    return out


def bench_design(repeats: int, n_candidates: int) -> dict[str, Any]:
    """`lobes design` kernel on qiao2020_design.yaml's search grids: candidates per second,
    the batch (lobes.design.evaluate.evaluate) against the one-at-a-time AmbSpindle route
    (evaluate_serial), on the same random candidates inside the default modal bounds."""
    from lobes.config.design_build import build_design
    from lobes.design.candidates import DEFAULT_BOUNDS, PARAMETERS
    from lobes.design.evaluate import evaluate, evaluate_serial
    from lobes.design.run import design_problem

    problem = design_problem(build_design(*lobes.load_config(QIAO_DESIGN)))
    bounds = np.array([DEFAULT_BOUNDS["modal"][p] for p in PARAMETERS["modal"]])
    rng = np.random.default_rng(0)
    x = bounds[:, 0] + (bounds[:, 1] - bounds[:, 0]) * rng.random((n_candidates, len(bounds)))
    a, b = evaluate(problem, x), evaluate_serial(problem, x)
    f = b.feasible
    assert np.array_equal(a.feasible, f), "batch and one-at-a-time disagree on feasibility"
    err = float(np.max(np.abs(a.objective[f] / b.objective[f] - 1))) if f.any() else 0.0
    t_ours = median_time(lambda: evaluate(problem, x), repeats)
    t_base = median_time(lambda: evaluate_serial(problem, x), max(1, repeats // 3))
    return {
        "ours": t_ours / n_candidates,
        "baseline": t_base / n_candidates,
        "ratio": t_base / t_ours,
        "agreement": err,
        "candidates": n_candidates,
        "feasible": int(f.sum()),
        "stable": int(np.sum(b.min_damping_ratio > 0)),
        "per_s": n_candidates / t_ours,
        "per_s_baseline": n_candidates / t_base,
    }


def bench_design_wall() -> dict[str, Any]:
    """``lobes design configs/qiao2020_design.yaml`` as a whole process, once."""
    exe = str(Path(sys.executable).with_name("lobes"))
    with tempfile.TemporaryDirectory(prefix="h5_design_") as out:
        wall, rss = run_process([exe, "design", str(QIAO_DESIGN), "--out", out, "--quiet"], None)
    return {"wall": wall, "rss_mb": rss}


# SOSD.jl (bachrathyd/SOSD.jl, benchmark/results/classic_sd_vs_mfsd.csv), delayed Mathieu
# equation, one BLAS thread: one spectral radius at p = 100 steps [s], as given in issue 12.
SOSD_MFSD_P100 = 1.1e-3
SOSD_CLASSIC_P100 = 7.4e-3

# The SDM before its issue-12 rewrite (src/lobes/stability/sdm.py at commit a493888), on
# every 20th of the 1-DOF sweep's 200 speeds, one process: per speed [s], and its largest
# relative difference from the current boundary (benchmarks/README.md, "Fast SDM"). To re-run
# it, check that commit out in a temporary worktree.
SDM_BEFORE_PER_SPEED = 125e-3
SDM_BEFORE_AGREEMENT = 3e-5


def _sdm_model(path: Path, points: int, rotor: list[Any] | None = None) -> Any:
    """``path`` with ``method: sdm`` on ``points`` speeds (and ``rotor_speeds_rpm``)."""
    cfg, folder = lobes.load_config(path)
    grid = cfg.sweep.spindle_speed_rpm.model_copy(update={"points": points})
    update: dict[str, Any] = {"method": "sdm", "spindle_speed_rpm": grid}
    if rotor is not None:
        update["rotor_speeds_rpm"] = rotor
    return build_problem(
        cfg.model_copy(update={"sweep": cfg.sweep.model_copy(update=update)}), folder
    )


def bench_sdm_sweeps(repeats: int) -> dict[str, Any]:
    """Issue 12 targets: whole SDM sweeps at the default steps (160, Richardson), pool on.

    - 1-DOF slotting, 200 speeds; Qiao AMB, 200 speeds, both controllers, rotor at rest;
      the speed-consistent boundary on the same grid (wall time of ``run_sweep``);
    - the same 1-DOF speeds in one process, every 20th speed, per speed (against the
      recorded figure of the SDM before issue 12, ``SDM_BEFORE_PER_SPEED``);
    - the same without the island check (``islands=False``), to show what it costs.
    """
    from lobes.stability.sweep import run_sweep

    out: dict[str, Any] = {}
    one_dof = _sdm_model(ONE_DOF, 200)
    amb = _sdm_model(QIAO, 200, [0.0])
    consistent = _sdm_model(QIAO, 200, ["spindle"])
    for key, model in (("1dof", one_dof), ("amb", amb), ("consistent", consistent)):
        runs = [time.perf_counter()]
        result = None
        for _ in range(1 if key == "consistent" else repeats):
            result = run_sweep(model)
            runs.append(time.perf_counter())
        assert result is not None
        out[key] = statistics.median(np.diff(runs))
        out[key + "_speeds"] = sum(c.boundary.depth_limit.size for c in result.cases)
    # Per speed, serial, on every 20th speed (where the SDM before issue 12 was timed).
    ss, cut = one_dof.cases[0].at(0.0).state_space(), one_dof.cutting
    speeds = one_dof.spindle_speed[::20]

    def now(grid: np.ndarray, islands: bool = True) -> Any:
        return sdm_boundary(ss, cut, grid, 10e-3, Discretization(160, islands=islands))

    n_all = one_dof.spindle_speed.size
    out.update(
        per_speed_same=median_time(lambda: now(speeds), max(1, repeats // 3)) / speeds.size,
        per_speed=median_time(lambda: now(one_dof.spindle_speed), 1) / n_all,
        per_speed_no_islands=median_time(lambda: now(one_dof.spindle_speed, False), 1) / n_all,
    )
    out["ratio_before"] = SDM_BEFORE_PER_SPEED / out["per_speed_same"]
    return out


def bench_sdm_routes(repeats: int) -> dict[str, Any]:
    """One spectral radius, dense ``eigvals`` of the formed map against Arnoldi on the step
    maps, per map size: the crossover behind ``sdm_map.DENSE_MAX_DIM``; and p = 100 beside
    SOSD.jl."""
    cfg, folder = lobes.load_config(ONE_DOF)
    one = build_problem(cfg, folder)
    amb = qiao_model()
    assert amb.spindle is not None

    cases = [
        ("1dof", one.cases[0].at(0.0).state_space(), one.cutting, 9000 * RPM, 4.8e-4),
        ("amb", amb.spindle.state_space(amb.controllers[0][1], 0.0), amb.cutting, 5000 * RPM, 1e-3),
    ]
    rows = []
    for name, ss, cut, speed, depth in cases:
        for steps in (20, 40, 60, 100, 160, 320):
            per = sdm_module.period_maps(ss, sdm_module.step_schedule(cut, steps), speed)
            dim = per.c.shape[1] + per.c.shape[0] * per.schedule.cut.size
            d = np.array([depth])
            dense = median_time(lambda per=per, d=d: sdm_module.radii(per, d, "dense"), repeats)
            batch = np.full(8, depth)
            dense8 = median_time(
                lambda per=per, b=batch: sdm_module.radii(per, b, "dense"), repeats
            )
            arnoldi = median_time(lambda per=per, d=d: sdm_module.radii(per, d, "arnoldi"), repeats)
            rows.append(
                {"case": name, "steps": steps, "dim": dim, "dense": dense,
                 "dense_batched8": dense8 / 8, "arnoldi": arnoldi}
            )  # fmt: skip
    return {"rows": rows, "dense_max_dim": sdm_module.DENSE_MAX_DIM}


# ---------------------------------------------------------------- report


def machine() -> str:
    import numpy

    env = {k: v for k, v in os.environ.items() if k.startswith("OPENBLAS")}
    return (
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, numpy {numpy.__version__}, env {env or '{}'}"
    )


def table(r: dict[str, Any]) -> list[str]:
    def ms(x: float) -> str:
        return f"{x * 1e3:.1f} ms"

    rows = [
        "| stage | lobes | baseline | ratio | target | met |",
        "|---|---|---|---|---|---|",
    ]

    def ratio_row(key: str, label: str) -> None:
        d, target = r[key], TARGETS[key][0]
        met = "yes" if d["ratio"] >= target else "no"
        rows.append(
            f"| {label} | {ms(d['ours'])} | {ms(d['baseline'])} | {d['ratio']:.1f}× "
            f"| ≥ {target:g}× | {met} |"
        )

    ratio_row("frf", "FRF: 2 controllers × 3 speeds × 20k freq")
    ratio_row("zoa", f"ZOA: {r['zoa_cases']} FRF × 50 lobes → 2,000 speeds")
    ratio_row("sdm", "SDM: 1-DOF critical depth, per speed, both 40 steps")
    sdm = r["sdm"]
    if "eq_ratio" in sdm:
        rows.append(
            f"| SDM at equal accuracy (classic {sdm['eq_steps']} steps, max err "
            f"{sdm['eq_err']:.1e} ≤ {sdm['err_ours']:.1e}) | {ms(sdm['ours'])} "
            f"| {ms(sdm['eq_baseline'])} | {sdm['eq_ratio']:.1f}× | ≥ 20× "
            f"| {'yes' if sdm['eq_ratio'] >= 20 else 'no'} |"
        )
    c = r["consistent"]
    sizes = [k for k in c if k != "nodes"]
    for n in sizes:
        tgt = "< 1 s" if n == "2000" else ""
        met = ("yes" if c[n] < 1.0 else "no") if n == "2000" else ""
        rows.append(
            f"| consistent boundary, {n} speeds (up to {c['nodes']} nodes × 2, refined) "
            f"| {ms(c[n])} | | | {tgt} | {met} |"
        )
    if len(sizes) > 1:
        growth = c[sizes[-1]] / c[sizes[0]]
        rows.append(
            f"| consistent: time × for speeds × "
            f"{int(sizes[-1]) // int(sizes[0])} | {growth:.2f}× | | | ≈ linear or less | |"
        )
    sh = r["shaft"]
    rows.append(
        f"| flexible rotor: FE build + reduction, {sh['elements']} elements → {sh['modal']} "
        f"modal coordinates | {ms(sh['seconds'])} | | | < 50 ms "
        f"| {'yes' if sh['seconds'] < 0.050 else 'no'} |"
    )
    d = r["design"]
    rows.append(
        f"| design: {d['candidates']} random modal candidates ({d['stable']} stable, "
        f"{d['feasible']} feasible), per candidate; {d['per_s']:.0f} against "
        f"{d['per_s_baseline']:.0f} candidates/s | {ms(d['ours'])} | {ms(d['baseline'])} "
        f"| {d['ratio']:.1f}× | ≥ 10× | {'yes' if d['ratio'] >= 10 else 'no'} |"
    )
    if "design_wall" in r:
        e = r["design_wall"]
        rows.append(
            f"| `lobes design` qiao2020_design (wall, RSS) | {e['wall']:.1f} s, "
            f"{e['rss_mb']:.0f} MB | | | < 120 s | {'yes' if e['wall'] < 120 else 'no'} |"
        )
    if "end_to_end" in r:
        e = r["end_to_end"]
        rows.append(
            f"| end to end `lobes sweep` qiao, BLAS threads default (wall, RSS) "
            f"| {e['wall']:.2f} s, "
            f"{e['rss_mb']:.0f} MB | | | < 2 s | {'yes' if e['wall'] < 2 else 'no'} |"
        )
        rows.append(
            f"| … with OPENBLAS_NUM_THREADS=1 | {e['wall_1thread']:.2f} s, "
            f"{e['rss_mb_1thread']:.0f} MB | | | | |"
        )
    if "whole_process" in r:
        e = r["whole_process"]
        rows.append(
            f"| whole process, AMB workload (4 cases, 20,001 freq, 661 speeds): `lobes sweep` "
            f"against the per-point job (`whole_process.py`) | {e['ours']:.2f} s "
            f"| {e['baseline']:.2f} s | {e['ratio']:.1f}× | ≥ 10× "
            f"| {'yes' if e['ratio'] >= 10 else 'no'} |"
        )
    if "sdm_sweeps" in r:
        q = r["sdm_sweeps"]
        for key, label in (
            ("1dof", "SDM sweep (`run_sweep`, pool): 1-DOF slotting, 200 speeds, 160 steps"),
            ("amb", "SDM sweep: Qiao AMB, 200 speeds × 2 controllers, rotor at rest"),
            ("consistent", "SDM sweep: Qiao speed-consistent, 200 speeds × 2 controllers"),
        ):
            target = TARGETS[f"sdm_{key}_200"][0]
            rows.append(
                f"| {label} | {q[key]:.2f} s | | | < {target:g} s "
                f"| {'yes' if q[key] < target else 'no'} |"
            )
        rows.append(
            f"| SDM per speed, 1-DOF, 160 steps, every 20th speed, one process: now vs "
            f"before issue 12 (recorded; agreed to {SDM_BEFORE_AGREEMENT:.0e}) "
            f"| {ms(q['per_speed_same'])} | {ms(SDM_BEFORE_PER_SPEED)} "
            f"| {q['ratio_before']:.1f}× | | |"
        )
        rows.append(
            f"| … all 200 speeds (neighbour-continued), per speed; without the island check "
            f"| {ms(q['per_speed'])}; {ms(q['per_speed_no_islands'])} | | | | |"
        )
    if "sdm_routes" in r:
        p100 = [x for x in r["sdm_routes"]["rows"] if x["case"] == "1dof" and x["steps"] == 100]
        if p100:
            x = p100[0]
            best = min(x["dense"], x["arnoldi"])
            rows.append(
                f"| one spectral radius, 1-DOF map at p = 100 ({x['dim']} unknowns; dense "
                f"{ms(x['dense'])}, Arnoldi {ms(x['arnoldi'])}) | {ms(best)} "
                f"| SOSD.jl: MFSD {ms(SOSD_MFSD_P100)}, classic {ms(SOSD_CLASSIC_P100)} "
                f"| {SOSD_MFSD_P100 / best:.2f}× / {SOSD_CLASSIC_P100 / best:.1f}× | | |"
            )
    if "memory" in r:
        m = r["memory"]
        rows.append(
            f"| memory: {m['freq']:,} freq × {m['lobes']} lobes (peak RSS) "
            f"| {m['rss_mb']:.0f} MB ({m['wall']:.1f} s) | "
            f"{m['rss_mb_small']:.0f} MB at 1k freq | | < 1024 MB "
            f"| {'yes' if m['rss_mb'] < 1024 else 'no'} |"
        )
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small workloads, for CI")
    args = parser.parse_args()
    quick = args.quick
    rep = 3 if quick else 7
    t0 = time.perf_counter()
    r: dict[str, Any] = {"machine": machine(), "quick": quick}
    r["frf"] = bench_frf(rep)
    r["zoa_cases"] = 1 if quick else 6
    r["zoa"] = bench_zoa(rep, r["zoa_cases"])
    r["sdm"] = (
        bench_sdm(rep, [9000.0, 18000.0], False)
        if quick
        else bench_sdm(rep, [6000.0, 9000.0, 12000.0, 18000.0, 24000.0], True)
    )
    r["consistent"] = bench_consistent(rep if quick else 5, [2000] if quick else [200, 2000, 20000])
    r["design"] = bench_design(rep, 16 if quick else 64)
    r["shaft"] = bench_shaft(rep if quick else 21)
    if not quick:
        r["design_wall"] = bench_design_wall()
        r["sdm_sweeps"] = bench_sdm_sweeps(3)
        r["sdm_routes"] = bench_sdm_routes(5)
        r["end_to_end"] = bench_end_to_end(5)
        r["whole_process"] = bench_whole_process(3)
        r["memory"] = bench_memory(1e8)
    r["total_wall"] = time.perf_counter() - t0

    rows = table(r)
    if "sdm_routes" in r:
        rows += ["", "SDM, one spectral radius: dense eigvals against Arnoldi (ms)", ""]
        rows += ["| case | steps | unknowns | dense | dense, 8 depths batched (each) | Arnoldi |"]
        rows += ["|---|---|---|---|---|---|"]
        rows += [
            f"| {x['case']} | {x['steps']} | {x['dim']} | {x['dense'] * 1e3:.2f} "
            f"| {x['dense_batched8'] * 1e3:.2f} | {x['arnoldi'] * 1e3:.2f} |"
            for x in r["sdm_routes"]["rows"]
        ]
    print(f"machine: {r['machine']}")
    print("\n".join(rows))
    print(
        f"agreement: FRF {r['frf']['agreement']:.1e} (rel. to python-control), "
        f"ZOA boundary {r['zoa']['agreement']:.1e} (rel. to the per-point baseline), "
        f"SDM error vs 400 steps: lobes {r['sdm']['err_ours']:.1e}, "
        f"classic {r['sdm']['err_baseline']:.1e}, design objective "
        f"{r['design']['agreement']:.1e} (batch vs one at a time); total {r['total_wall']:.0f} s"
    )
    if not quick:
        results = HERE / "results"
        results.mkdir(exist_ok=True)
        tag = "" if not _THREADS_GIVEN else f"_threads{os.environ['OPENBLAS_NUM_THREADS']}"
        (results / f"speed{tag}.json").write_text(json.dumps(r, indent=2) + "\n")
        (results / f"speed{tag}.md").write_text(
            f"`python benchmarks/run.py` on {r['machine']}\n\n" + "\n".join(rows) + "\n"
        )
    failed = [key for key, floor in FLOORS.items() if r[key]["ratio"] < floor]
    agree = r["frf"]["agreement"] < 1e-8 and r["zoa"]["agreement"] < 1e-6
    if failed or not agree:
        print(f"REGRESSION: ratio below its floor {FLOORS}: {failed}; agreement ok: {agree}")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
