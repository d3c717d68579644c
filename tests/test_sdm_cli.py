"""`sweep.method: sdm` and `auto`, the warning on ZOA at low immersion, SDM's speeds above
depth_max, the ZOA/SDM overlay and `lobes verify` through the CLI."""

from __future__ import annotations

import csv
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from conftest import BASE_CONFIG
from typer.testing import CliRunner

from lobes.cli import app

runner = CliRunner()
AE005 = (
    BASE_CONFIG.replace("radial_immersion: 1.0", "radial_immersion: 0.05")
    .replace("  spindle_speed_rpm: {min: 5000, max: 25000, points: 400}",
             "  spindle_speed_rpm: {min: 14000, max: 20000, points: 13}")
)  # fmt: skip


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def test_sdm_sweep_marks_flip_and_hopf_and_overlays_zoa(tmp_path: Path) -> None:
    # docs/theory.md §6: at a_e/D = 0.05 the 1-DOF benchmark has flip lobes (near 15–18 krpm,
    # Insperger & Stépán 2004) that ZOA cannot see.
    cfg = tmp_path / "c.yaml"
    cfg.write_text(AE005.replace("  lobes: 12", "  lobes: 12\n  method: sdm"))
    r = runner.invoke(app, ["sweep", str(cfg), "--out", str(tmp_path / "o"), "--overlay", "zoa"])
    assert r.exit_code == 0, r.output
    assert "ZOA overlay" in r.stdout
    rows = _rows(tmp_path / "o" / "boundary.csv")
    kinds = {row["lobe"] for row in rows}
    assert {"flip", "hopf"} <= kinds
    assert not (tmp_path / "o" / "lobes.csv").exists()
    flip = [row for row in rows if row["lobe"] == "flip"]
    rpm = np.array([float(row["spindle_speed_rpm"]) for row in flip])
    freq = np.array([float(row["chatter_freq_hz"]) for row in flip])
    # A flip chatters at an odd multiple of half the tooth-passing frequency.
    half_tooth = 2 * rpm / 60 / 2
    assert np.allclose((freq / half_tooth) % 2, 1, atol=1e-6)


def test_sdm_on_measured_frf_is_an_input_error(tmp_path: Path) -> None:
    (tmp_path / "tap.csv").write_text(
        "frequency_hz,xx_re,xx_im,yy_re,yy_im\n500,1e-7,-1e-8,1e-7,-1e-8\n1500,1e-8,-1e-8,1e-8,-1e-8\n"
    )
    modes = BASE_CONFIG.split("structure:\n")[1].split("\ncutting:")[0]
    text = BASE_CONFIG.replace(modes, "  frf_file: tap.csv").replace(
        "  chatter_freq_hz: {min: 600, max: 1600, points: 4000}\n", "  method: sdm\n"
    )
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    r = runner.invoke(app, ["sweep", str(cfg), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2
    assert r.stderr.startswith("error: structure.frf_file: a measured FRF")
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
@pytest.mark.parametrize(("depth_mm", "verdict"), [(1.0, "stable"), (8.0, "chatter")])
def test_verify_gives_verdict_and_files(tmp_path: Path, depth_mm: float, verdict: str) -> None:
    # At 16 krpm, a_e/D = 0.05, the SDM limit is a flip near 5.5 mm (test_sdm.py).
    cfg = tmp_path / "c.yaml"
    cfg.write_text(AE005)
    out = tmp_path / "v"
    r = runner.invoke(
        app,
        ["verify", str(cfg), "--spindle-speed-rpm", "16000", "--depth-mm", str(depth_mm),
         "--out", str(out)],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    line = r.stdout.splitlines()[0]
    assert line.startswith(f"verdict: {verdict}")
    if verdict == "chatter":
        f = float(line.split(" at ")[1].split()[0])
        # flip: odd multiple of half the 533 Hz tooth-passing frequency, near fn = 922 Hz
        assert f == pytest.approx(800.0, rel=0.02)
    header = (out / "verify.csv").read_text().splitlines()[0]
    assert header == "time_s,x_mm,y_mm,fx_n,fy_n,tooth_pass"
    assert (out / "verify.png").stat().st_size > 0


@pytest.mark.parametrize(
    ("args", "where"),
    [
        (["--spindle-speed-rpm", "0", "--depth-mm", "1"], "--spindle-speed-rpm"),
        (["--spindle-speed-rpm", "9000", "--depth-mm", "-1"], "--depth-mm"),
        (["--spindle-speed-rpm", "9000", "--depth-mm", "1", "--controller", "x"], "--controller"),
    ],
)
def test_verify_bad_options(tmp_path: Path, args: list[str], where: str) -> None:
    cfg = tmp_path / "c.yaml"
    cfg.write_text(BASE_CONFIG)
    r = runner.invoke(app, ["verify", str(cfg), *args, "--out", str(tmp_path / "v")])
    assert r.exit_code == 2
    assert r.stderr.startswith(f"error: {where}")
    assert not (tmp_path / "v").exists()


@pytest.mark.slow
def test_parallel_sdm_equals_serial(monkeypatch) -> None:
    # The process pool only distributes independent speeds: the result must be identical.
    import lobes
    from lobes.stability import pool as sweep

    cfg = lobes.parse_config(AE005.replace("points: 13}", "points: 8}"))
    model = lobes.build_problem(cfg, Path("."))
    method = lobes.SemiDiscretization(steps=20)
    monkeypatch.setattr(sweep, "_PARALLEL_MIN_SPEEDS", 10**9)
    serial = lobes.run_sweep(model, method=method).cases[0]
    monkeypatch.setattr(sweep, "_PARALLEL_MIN_SPEEDS", 2)
    monkeypatch.setattr(sweep, "_workers", lambda: 2)
    parallel = lobes.run_sweep(model, method=method).cases[0]
    assert np.array_equal(serial.boundary.depth_limit, parallel.boundary.depth_limit)
    assert np.array_equal(serial.boundary.kind, parallel.boundary.kind)
    assert np.array_equal(
        serial.boundary.chatter_freq, parallel.boundary.chatter_freq, equal_nan=True
    )


@pytest.mark.parametrize(("n", "cores"), [(48, 2), (200, 2), (201, 3), (4097, 8)])
def test_chunks_are_contiguous_and_cover_every_speed_once(
    monkeypatch: pytest.MonkeyPatch, n: int, cores: int
) -> None:
    from lobes.stability import pool

    monkeypatch.setattr(pool, "_workers", lambda: cores)
    chunks = [t.index for t in pool.split_speeds(None, n, 0.0)]  # type: ignore[arg-type]
    assert np.array_equal(np.concatenate(chunks), np.arange(n))
    assert all(np.array_equal(c, np.arange(c[0], c[-1] + 1)) for c in chunks)
    assert len(chunks) > cores  # more chunks than workers, to even out their cost


# The Python API of README.md as a new user runs it: a plain script, no __main__ guard.
PLAIN_SCRIPT = """\
import multiprocessing
import sys

import numpy as np

import lobes

cfg, folder = lobes.load_config(sys.argv[1])
problem = lobes.build_problem(cfg, folder)
result = lobes.run_sweep(problem, method=lobes.SemiDiscretization(steps=20))
np.save(sys.argv[2], result.cases[0].boundary.depth_limit)
print(len(multiprocessing.active_children()))
"""


@pytest.mark.slow
def test_plain_script_sweeps_on_the_pool_as_serial(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import os
    import subprocess
    import sys

    import lobes
    from lobes.stability import pool

    if pool._workers() < 2:
        pytest.skip("the pool needs two cores")
    n = pool._PARALLEL_MIN_SPEEDS + 12
    cfg = tmp_path / "c.yaml"
    cfg.write_text(AE005.replace("points: 13}", f"points: {n}}}"))
    script = tmp_path / "sweep.py"
    script.write_text(PLAIN_SCRIPT)
    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=str(root / "src"))
    r = subprocess.run(
        [sys.executable, str(script), str(cfg), str(tmp_path / "d.npy")],
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert int(r.stdout) >= 1  # the sweep ran on a worker too, which waits for the next one
    monkeypatch.setattr(pool, "_PARALLEL_MIN_SPEEDS", 10**9)
    model = lobes.build_problem(*lobes.load_config(cfg))
    serial = lobes.run_sweep(model, method=lobes.SemiDiscretization(steps=20)).cases[0]
    np.testing.assert_allclose(np.load(tmp_path / "d.npy"), serial.boundary.depth_limit, rtol=1e-9)


def test_input_error_survives_a_process_boundary() -> None:
    import pickle

    from lobes.errors import InputError

    err = pickle.loads(pickle.dumps(InputError("structure", "unstable")))
    assert (err.where, err.what, str(err)) == ("structure", "unstable", "structure: unstable")


def _children(pid: int) -> list[int]:
    kids: list[int] = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        kids += [int(k) for k in (task / "children").read_text().split()]
    return kids


def _alive(pid: int) -> bool:
    status = Path(f"/proc/{pid}/status")
    try:
        state = next(x for x in status.read_text().splitlines() if x.startswith("State:"))
    except (FileNotFoundError, ProcessLookupError):
        return False
    return "Z" not in state.split()[1]  # a zombie has ended; only its entry waits for reaping


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux /proc")
def test_ctrl_c_ends_the_sdm_sweep_and_its_workers(tmp_path: Path) -> None:
    import os
    import pty
    import select
    import signal
    import subprocess
    import sys
    import time

    from lobes.stability import pool

    if pool._workers() < 2:
        pytest.skip("the pool needs two cores")
    root = Path(__file__).resolve().parents[1]
    text = (root / "configs" / "benchmark_1dof_slot.yaml").read_text()
    cfg = tmp_path / "c.yaml"  # 300 speeds at 320 steps: a minute of work on two cores
    cfg.write_text(
        text.replace("method: zoa", "method: sdm\n  sdm_steps: 320").replace(
            "points: 2000}", "points: 300}"
        )
    )
    env = dict(os.environ, PYTHONPATH=str(root / "src"))
    cmd = [sys.executable, "-c", "from lobes.cli import app; app()", "sweep", str(cfg)]
    # stderr on a terminal, so that the progress bar is drawn: its SDM line appears when the
    # first chunk is done, and the workers have the others then.
    terminal, stderr = pty.openpty()
    proc = subprocess.Popen(
        [*cmd, "--out", str(tmp_path / "o")],
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=stderr,
    )
    os.close(stderr)
    shown = b""

    def read_until(done: Callable[[], bool], seconds: float) -> None:
        nonlocal shown
        deadline = time.monotonic() + seconds
        while not done() and time.monotonic() < deadline:
            if select.select([terminal], [], [], 0.05)[0]:
                try:
                    shown += os.read(terminal, 65536)
                except OSError:  # the process has closed its end
                    return

    try:
        read_until(lambda: b"semi-discretization" in shown or proc.poll() is not None, 600)
        assert proc.poll() is None, shown.decode(errors="replace")
        assert b"semi-discretization" in shown, "no progress within 10 minutes"
        workers = _children(proc.pid)
        assert workers, "no worker process"
        proc.send_signal(signal.SIGINT)
        read_until(lambda: proc.poll() is not None, 30)
        read_until(lambda: False, 0.2)  # the last line
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        os.close(terminal)
    assert proc.returncode == 130, shown.decode(errors="replace")
    assert b"Traceback" not in shown
    assert not (tmp_path / "o" / "boundary.csv").exists()
    deadline = time.monotonic() + 30
    while [k for k in workers if _alive(k)] and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [k for k in workers if _alive(k)]


def _sweep(tmp_path: Path, text: str) -> tuple[object, dict, list[dict[str, str]]]:
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    out = tmp_path / "o"
    r = runner.invoke(app, ["sweep", str(cfg), "--out", str(out), "-q"])
    assert r.exit_code == 0, r.output
    return r, json.loads((out / "run.json").read_text()), _rows(out / "boundary.csv")


@pytest.mark.parametrize(("immersion", "warned"), [(0.05, True), (0.1, True), (1.0, False)])
def test_zoa_at_low_immersion_warns_and_names_the_methods(
    tmp_path: Path, immersion: float, warned: bool
) -> None:
    text = BASE_CONFIG.replace("radial_immersion: 1.0", f"radial_immersion: {immersion}")
    r, run, _ = _sweep(tmp_path, text.replace("  lobes: 12", "  lobes: 12\n  method: zoa"))
    hits = [w for w in run["warnings"] if "misses its flip lobes" in w]
    assert len(hits) == int(warned)
    assert ("misses its flip lobes" in r.stderr) == warned  # type: ignore[attr-defined]
    if warned:
        assert "sweep.method: sdm or multi_frequency" in hits[0]
        assert f"radial_immersion {immersion:g}" in hits[0]


def test_auto_semi_discretizes_at_low_immersion_and_says_why(tmp_path: Path) -> None:
    # No sweep.method: the default is auto.
    r, run, rows = _sweep(tmp_path, AE005.replace("  lobes: 12", "  lobes: 12\n  sdm_steps: 40"))
    assert run["method"] == "sdm"
    assert "auto chose sdm" in run["method_note"]
    assert "note: sweep.method: auto chose sdm" in r.stderr  # type: ignore[attr-defined]
    assert not any("misses its flip lobes" in w for w in run["warnings"])
    assert {row["lobe"] for row in rows} <= {"hopf", "flip", "above_depth_max"}
    assert not (tmp_path / "o" / "lobes.csv").exists()


def test_auto_keeps_zoa_at_full_immersion_quietly(tmp_path: Path) -> None:
    r, run, _ = _sweep(tmp_path, BASE_CONFIG)
    assert run["method"] == "zoa"
    assert "auto chose zoa" in run["method_note"]
    assert r.stderr == ""  # type: ignore[attr-defined]
    assert (tmp_path / "o" / "lobes.csv").exists()


def test_auto_uses_multi_frequency_on_a_measured_frf_without_a_model(tmp_path: Path) -> None:
    import lobes
    from lobes.stability.methods import choose_method

    w = np.linspace(500, 1500, 201)
    g = 1e-7 / (1 - (w / 922) ** 2 + 0.022j * w / 922)
    rows = "\n".join(f"{f},{z.real},{z.imag},{z.real},{z.imag}" for f, z in zip(w, g, strict=True))
    (tmp_path / "tap.csv").write_text("frequency_hz,xx_re,xx_im,yy_re,yy_im\n" + rows + "\n")
    modes = BASE_CONFIG.split("structure:\n")[1].split("\ncutting:")[0]
    text = BASE_CONFIG.replace(modes, "  frf_file: tap.csv").replace(
        "  chatter_freq_hz: {min: 600, max: 1600, points: 4000}\n", ""
    )
    for immersion, expected in ((0.05, "multi_frequency"), (0.5, "zoa")):
        cfg = tmp_path / "c.yaml"
        cfg.write_text(text.replace("radial_immersion: 1.0", f"radial_immersion: {immersion}"))
        problem = lobes.build_problem(*lobes.load_config(cfg))
        assert problem.settings.method == expected
        assert choose_method(problem)[0] == expected
        assert f"auto chose {expected}" in problem.settings.method_note


def test_sdm_marks_speeds_above_depth_max(tmp_path: Path) -> None:
    # Slotting, 1-DOF benchmark: the SDM limits over 5000–25000 rpm run from 0.32 mm to
    # several mm, so a 1 mm search range leaves some speeds without a limit below it.
    text = BASE_CONFIG.replace(
        "  spindle_speed_rpm: {min: 5000, max: 25000, points: 400}",
        "  spindle_speed_rpm: {min: 5000, max: 25000, points: 9}\n  method: sdm\n"
        "  sdm_steps: 40\n  depth_max_mm: 1",
    )
    r, run, rows = _sweep(tmp_path, text)
    above = [row for row in rows if row["lobe"] == "above_depth_max"]
    assert 0 < len(above) < len(rows)
    assert all(row["b_lim_mm"] == "" for row in above)
    assert all(float(row["b_lim_mm"]) <= 1.0 for row in rows if row["lobe"] in ("hopf", "flip"))
    (warning,) = [w for w in run["warnings"] if "stable up to sweep.depth_max_mm" in w]
    assert f"{len(above)} of {len(rows)} spindle speeds" in warning
    assert warning in r.stderr  # type: ignore[attr-defined]
    (lim,) = run["limits"]
    assert lim["above_depth_max_speeds"] == len(above)
    assert lim["absolute_limit_mm"] is None
    assert f"deeper still: {len(above)} speeds" in run["summary"][0]


def test_plot_draws_the_speeds_above_depth_max() -> None:
    from matplotlib.collections import PolyCollection

    import lobes
    from lobes.plot import lobes_figure
    from lobes.stability.methods import SemiDiscretization

    cfg = lobes.parse_config(AE005.replace("points: 13}", "points: 5}"))
    problem = lobes.build_problem(cfg, Path("."))
    result = lobes.run_sweep(problem, method=SemiDiscretization(steps=20, depth_max=1e-3))
    b = result.cases[0].boundary
    assert b.above_depth_max().any()
    ax = lobes_figure(result).axes[0]
    bands = [c for c in ax.collections if isinstance(c, PolyCollection)]
    labels = [c.get_label() for c in bands]
    assert "SDM: > depth_max 1 mm" in labels
