"""Whole-process speed: `lobes sweep` against the per-point way, both as fresh processes.

    python benchmarks/whole_process.py             # prints the two wall times and the ratio

The AMB workload (issue 9): the Qiao & Tang (2020) spindle of the bundled config, 2
controllers × rotor speeds 0 and 15000 rpm = 4 cases, 20,001 chatter frequencies, 661 spindle
speeds, 30 lobes. `lobes` runs `lobes sweep` on it (interpreter, imports, solve, CSVs, PNG,
run.json). The baseline is a process that does the same job the way the public scripts do:
the tool FRF from python-control's `frequency_response` of the closed loop, the zero-order
boundary by `baselines.zoa_per_point` (a 2×2 eigenproblem per frequency, a loop over lobes),
boundary.csv through the csv module and a pyplot figure of the boundaries. Both load the same
config through `lobes.load_config`, so the inputs are identical; `run.py` imports
:func:`bench_whole_process` for its table.
"""

from __future__ import annotations

import csv
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
QIAO = ROOT / "configs" / "qiao2020_amb_spindle.yaml"


def workload_config(folder: Path) -> Path:
    """The 4-case AMB config, written into ``folder``."""
    text = QIAO.read_text()
    text = text.replace(
        "rotor_speeds_rpm: [0, 6000, 15000, spindle]", "rotor_speeds_rpm: [0, 15000]"
    )
    text = text.replace("points: 2000}", "points: 661}").replace("points: 20000}", "points: 20001}")
    assert "points: 661}" in text
    assert "points: 20001}" in text
    assert "[0, 15000]" in text
    path = folder / "amb_workload.yaml"
    path.write_text(text)
    return path


def baseline(config: Path, out: Path) -> None:
    """The per-point job: FRF by python-control, ZOA per frequency, csv, pyplot."""
    import control
    import matplotlib

    matplotlib.use("Agg")  # a separate benchmark process: its backend is its own
    import matplotlib.pyplot as plt
    import numpy as np

    sys.path.insert(0, str(HERE))
    from baselines import zoa_per_point

    import lobes

    cfg, folder = lobes.load_config(config)
    problem = lobes.build_problem(cfg, folder)
    w, grid = problem.chatter_freq, problem.spindle_speed
    rows = []
    fig, ax = plt.subplots()
    for case in problem.cases:
        ss = case.at(0.0).state_space()
        sys_ = control.ss(ss.a, ss.b, ss.c, np.zeros((2, 2)))
        frf = np.moveaxis(np.asarray(control.frequency_response(sys_, w).complex), -1, 0)
        depth = zoa_per_point(frf, w, problem.cutting, problem.settings.lobes, grid)
        rows += [
            (
                case.controller,
                case.rotor_speed_label,
                f"{s * 60 / (2 * np.pi):.10g}",
                f"{d * 1e3:.10g}",
            )
            for s, d in zip(grid, depth, strict=True)
        ]
        ax.plot(
            grid * 60 / (2 * np.pi),
            depth * 1e3,
            label=f"{case.controller} {case.rotor_speed_label}",
        )
    out.mkdir(parents=True, exist_ok=True)
    with (out / "boundary.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["controller", "rotor_speed_rpm", "spindle_speed_rpm", "b_lim_mm"])
        writer.writerows(rows)
    ax.legend()
    fig.savefig(out / "lobes.png", dpi=130)


def _wall(cmd: list[str]) -> float:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS", "1")}
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def bench_whole_process(repeats: int = 3) -> dict[str, Any]:
    """Median wall time of each process [s] and their ratio, after one warm-up each."""
    exe = str(Path(sys.executable).with_name("lobes"))
    with tempfile.TemporaryDirectory(prefix="lobes_wp_") as tmp:
        folder = Path(tmp)
        config = workload_config(folder)
        ours_cmd = [exe, "sweep", str(config), "--out", str(folder / "ours"), "--quiet"]
        base_cmd = [sys.executable, __file__, "--baseline", str(config), str(folder / "base")]
        _wall(ours_cmd), _wall(base_cmd)  # warm-up: file cache, .pyc
        ours = statistics.median(_wall(ours_cmd) for _ in range(repeats))
        base = statistics.median(_wall(base_cmd) for _ in range(repeats))
        # Same answer: the boundaries of the two processes agree.
        import numpy as np

        def read(path: Path) -> np.ndarray:
            with path.open() as f:
                return np.array([float(r["b_lim_mm"] or "inf") for r in csv.DictReader(f)])

        a, b = read(folder / "ours" / "boundary.csv"), read(folder / "base" / "boundary.csv")
        fin = np.isfinite(b)
        agree = float(np.max(np.abs(a[fin] / b[fin] - 1))) if fin.any() else float("nan")
    return {"ours": ours, "baseline": base, "ratio": base / ours, "agreement": agree}


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--baseline":
        baseline(Path(sys.argv[2]), Path(sys.argv[3]))
    else:
        r = bench_whole_process()
        print(
            f"whole process, AMB workload (4 cases, 20,001 freq, 661 speeds): lobes "
            f"{r['ours']:.2f} s, per-point baseline {r['baseline']:.2f} s, ratio "
            f"{r['ratio']:.1f}× (target ≥ 10×); boundaries agree to {r['agreement']:.1e}"
        )
