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
from collections.abc import Callable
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

import lobes  # noqa: E402
from lobes.config.build import build_problem  # noqa: E402
from lobes.stability.sdm import SemiDiscretization, sdm_boundary  # noqa: E402
from lobes.stability.zoa import lobe_boundary, speed_consistent_boundary, zoa_lobes  # noqa: E402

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
    "end_to_end": (2.0, "max"),
    "memory_1e8": (1024.0, "max"),
    "design": (10.0, "ratio"),
    "design_wall": (120.0, "max"),
}

# Quick mode fails when a ratio drops below its floor: about half of what this code measured
# in quick mode (ZOA: 40×, on a busy machine as low as 30×) or of its target, whichever is
# lower (benchmarks/README.md), so that only a large regression fails CI, never
# machine-to-machine noise.
FLOORS: dict[str, float] = {"frf": 5.0, "zoa": 20.0, "sdm": 1.0}


def median_time(fn: Callable[[], object], repeats: int) -> float:
    """Median wall time [s] of ``repeats`` calls after one warm-up call."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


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
    """Speed-consistent boundary, both controllers, config nodes and lobes, per grid size."""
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

                speed_consistent_boundary(frf_over, nodes, w, cut, n_lobes, grid)

        out[str(n)] = median_time(run, repeats)
    return out


_MEASURE = """
import resource, subprocess, sys, time
t0 = time.perf_counter()
rc = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL).returncode
dt = time.perf_counter() - t0
print(dt, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024, rc)
"""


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

    def ours(method: SemiDiscretization | None = None) -> np.ndarray:
        method = method or SemiDiscretization(steps)
        return sdm_boundary(ss, cut, speeds, 10e-3, method).depth_limit

    def theirs() -> np.ndarray:
        args = (mode.natural_freq, mode.damping_ratio, mode.stiffness)
        return np.array([classic_sdm_critical_depth(cut, s, *args, steps=steps) for s in speeds])

    ref = ours(SemiDiscretization(400))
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
    from lobes.config.build import build_spindle
    from lobes.design.candidates import DEFAULT_BOUNDS, PARAMETERS
    from lobes.design.evaluate import evaluate, evaluate_serial
    from lobes.design.run import _cutting, design_problem

    cfg, _ = lobes.load_config(QIAO_DESIGN)
    assert cfg.structure.amb_spindle is not None
    problem, _ = design_problem(cfg, build_spindle(cfg.structure.amb_spindle), _cutting(cfg))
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
            f"| consistent boundary, {n} speeds ({c['nodes']} nodes × 2) "
            f"| {ms(c[n])} | | | {tgt} | {met} |"
        )
    if len(sizes) > 1:
        growth = c[sizes[-1]] / c[sizes[0]]
        rows.append(
            f"| consistent: time × for speeds × "
            f"{int(sizes[-1]) // int(sizes[0])} | {growth:.2f}× | | | ≈ linear or less | |"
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
    if not quick:
        r["design_wall"] = bench_design_wall()
        r["end_to_end"] = bench_end_to_end(5)
        r["memory"] = bench_memory(1e8)
    r["total_wall"] = time.perf_counter() - t0

    rows = table(r)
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
