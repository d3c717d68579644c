"""The command line through typer's CliRunner: outputs, round trips and bad input, each bad
input ending in exit code 2, one line on stderr, and no output file."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np
import pytest
from conftest import BASE_CONFIG, KR, KT, STIFFNESS, ZETA
from typer.testing import CliRunner

import lobes
from lobes.cli import app

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()
MODES_BLOCK = BASE_CONFIG.split("structure:\n")[1].split("\ncutting:")[0]


def _write(tmp_path: Path, text: str, name: str = "c.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _run(*args: str):  # type: ignore[no-untyped-def]
    return runner.invoke(app, list(args))


def test_sweep_writes_contract_files(tmp_path: Path) -> None:
    cfg = _write(tmp_path, BASE_CONFIG)
    out = tmp_path / "res"
    r = _run("sweep", str(cfg), "--out", str(out))
    assert r.exit_code == 0, r.output
    # Plain files under their names, nothing else (no temporaries left).
    assert {p.name for p in out.iterdir()} == {"boundary.csv", "lobes.csv", "lobes.png", "run.json"}
    assert not any((out / n).is_symlink() for n in ("boundary.csv", "lobes.csv", "run.json"))
    with (out / "boundary.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == [
        "controller",
        "rotor_speed_rpm",
        "spindle_speed_rpm",
        "b_lim_mm",
        "chatter_freq_hz",
        "lobe",
    ]
    assert len(rows) == 400
    depth = np.array([float(r["b_lim_mm"]) for r in rows])
    # The 1-DOF closed form, 8kζ(1+ζ)/(N Kt Kr) (docs/theory.md §5), on this coarse grid to 1%.
    expected_mm = 8 * STIFFNESS * ZETA * (1 + ZETA) / (2 * KT * KR) * 1e3
    assert depth.min() == pytest.approx(expected_mm, rel=1e-2)
    # The absolute limit is the minimum over chatter frequency, so it meets the closed form
    # more closely than the speed grid's lowest point does, and lies below that point; the
    # summary line and run.json's limits give the same figures.
    (limits,) = json.loads((out / "run.json").read_text())["limits"]
    absolute = limits["absolute_limit_mm"]
    assert absolute == pytest.approx(expected_mm, rel=1e-3)
    assert absolute <= depth.min()
    assert f"absolute limit {absolute:.4g} mm (stable at any spindle speed" in r.stdout
    assert limits["lowest_limit_mm"] == pytest.approx(depth.min(), rel=1e-9)
    assert f"lowest limit in 5000–25000 rpm {depth.min():.4g} mm" in r.stdout
    with (out / "lobes.csv").open() as fh:
        header = next(csv.reader(fh))
    assert header == [
        "controller",
        "rotor_speed_rpm",
        "lobe",
        "branch",
        "chatter_freq_hz",
        "spindle_speed_rpm",
        "b_lim_mm",
    ]
    run = json.loads((out / "run.json").read_text())
    assert run["version"]
    assert run["config"]["cutting"]["teeth"] == 2
    assert "wall_time_s" in run
    assert (out / "lobes.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert run["command"] == "sweep"
    assert set(run["files"]) == {"boundary.csv", "lobes.csv", "lobes.png"}


def test_csv_round_trip_matches_api(tmp_path: Path) -> None:
    from lobes import load_config, run_sweep
    from lobes.config.build import build_problem

    cfg_path = _write(tmp_path, BASE_CONFIG)
    out = tmp_path / "res"
    assert _run("sweep", str(cfg_path), "--out", str(out), "--quiet").exit_code == 0
    cfg, base = load_config(cfg_path)
    result = run_sweep(build_problem(cfg, base))
    b = result.cases[0].boundary
    data = np.genfromtxt(out / "boundary.csv", delimiter=",", skip_header=1)
    assert np.allclose(data[:, 2], b.spindle_speed * 60 / (2 * np.pi), rtol=1e-9)
    assert np.allclose(data[:, 3], b.depth_limit * 1e3, rtol=1e-9)
    assert np.allclose(data[:, 4], b.chatter_freq / (2 * np.pi), rtol=1e-9)
    assert np.array_equal(data[:, 5].astype(int), b.lobe)


def test_output_dir_from_config_is_relative_to_cwd(tmp_path: Path, monkeypatch) -> None:
    cfg = _write(tmp_path, BASE_CONFIG.replace("dir: out", "dir: here/there"))
    monkeypatch.chdir(tmp_path)
    assert _run("sweep", str(cfg), "-q").exit_code == 0
    assert (tmp_path / "here/there/boundary.csv").exists()


def test_check_reports_valid(tmp_path: Path) -> None:
    r = _run("check", str(_write(tmp_path, BASE_CONFIG)))
    assert r.exit_code == 0
    assert "config is valid" in r.stdout


FRF_HEADER = "frequency_hz,xx_re,xx_im,yy_re,yy_im\n"
FRF_OK = (
    FRF_HEADER
    + "500,1e-7,-1e-8,1e-7,-1e-8\n900,1e-7,-2e-7,1e-7,-2e-7\n1500,-1e-8,-1e-8,-1e-8,-1e-8\n"
)


def _frf_config(name: str = "tap.csv") -> str:
    return BASE_CONFIG.replace(
        MODES_BLOCK,
        f"  frf_file: {name}",
    ).replace("  chatter_freq_hz: {min: 600, max: 1600, points: 4000}\n", "")


BAD_CONFIGS = {
    "yaml syntax": (BASE_CONFIG.replace("teeth: 2", "teeth: [2"), "c.yaml:"),
    "unknown key": (BASE_CONFIG.replace("teeth: 2", "teeth: 2\n  flutes: 3"), "cutting.flutes"),
    "wrong type": (BASE_CONFIG.replace("teeth: 2", "teeth: two"), "cutting.teeth"),
    "no structure": (
        BASE_CONFIG.replace(
            MODES_BLOCK,
            "  {}",
        ),
        "structure",
    ),
    "two structures": (
        BASE_CONFIG.replace("structure:\n", "structure:\n  frf_file: a.csv\n"),
        "structure",
    ),
    "teeth < 1": (BASE_CONFIG.replace("teeth: 2", "teeth: 0"), "cutting.teeth"),
    "immersion 0": (
        BASE_CONFIG.replace("radial_immersion: 1.0", "radial_immersion: 0"),
        "cutting.radial_immersion",
    ),
    "immersion > 1": (
        BASE_CONFIG.replace("radial_immersion: 1.0", "radial_immersion: 1.2"),
        "cutting.radial_immersion",
    ),
    "frequency <= 0": (
        BASE_CONFIG.replace("frequency_hz: 922", "frequency_hz: -922"),
        "structure.modes.x[0].frequency_hz",
    ),
    "stiffness <= 0": (
        BASE_CONFIG.replace("stiffness_n_per_m: 1.34005e6", "stiffness_n_per_m: 0"),
        "structure.modes.x[0].stiffness_n_per_m",
    ),
    "damping >= 1": (
        BASE_CONFIG.replace("damping_ratio: 0.011", "damping_ratio: 1.0"),
        "structure.modes.x[0].damping_ratio",
    ),
    "damping <= 0": (
        BASE_CONFIG.replace("damping_ratio: 0.011", "damping_ratio: 0"),
        "structure.modes.x[0].damping_ratio",
    ),
    "min >= max": (BASE_CONFIG.replace("min: 5000", "min: 25000"), "sweep.spindle_speed_rpm"),
    "points < 2": (
        BASE_CONFIG.replace("points: 400", "points: 1"),
        "sweep.spindle_speed_rpm.points",
    ),
    "lobes < 1": (BASE_CONFIG.replace("lobes: 12", "lobes: 0"), "sweep.lobes"),
    "process damping < 0": (
        BASE_CONFIG.replace(
            "milling: down", "milling: down\n  tool_diameter_mm: 20\n  process_damping_n_per_m: -1"
        ),
        "cutting.process_damping_n_per_m",
    ),
    "process damping without diameter": (
        BASE_CONFIG.replace("milling: down", "milling: down\n  process_damping_n_per_m: 1e5"),
        "cutting.tool_diameter_mm",
    ),
    "process damping with multi_frequency": (
        BASE_CONFIG.replace(
            "milling: down", "milling: down\n  tool_diameter_mm: 20\n  process_damping_n_per_m: 1e5"
        ).replace("sweep:\n", "sweep:\n  method: multi_frequency\n"),
        "cutting.process_damping_n_per_m",
    ),
    "not a mapping": ("- 1\n- 2\n", "c.yaml"),
    "controllers on modes": (
        BASE_CONFIG + "controllers: [{name: a, decentralized: {kp_a_per_m: 1, kd_as_per_m: 1}}]\n",
        "controllers",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_CONFIGS))
def test_bad_config_is_one_line_exit_2(tmp_path: Path, case: str) -> None:
    text, where = BAD_CONFIGS[case]
    cfg = _write(tmp_path, text)
    out = tmp_path / "res"
    r = _run("sweep", str(cfg), "--out", str(out))
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("error: ")
    assert where in lines[0]
    assert "Traceback" not in r.output
    assert not out.exists()


def test_missing_config(tmp_path: Path) -> None:
    r = _run("sweep", str(tmp_path / "nope.yaml"))
    assert r.exit_code == 2
    assert r.stderr.strip() == f"error: {tmp_path / 'nope.yaml'}: config file not found"


def test_error_names_the_yaml_line(tmp_path: Path) -> None:
    r = _run(
        "check",
        str(
            _write(tmp_path, BASE_CONFIG.replace("radial_immersion: 1.0", "radial_immersion: 1.5"))
        ),
    )
    line = BASE_CONFIG.splitlines().index("  radial_immersion: 1.0") + 1
    assert f"c.yaml:{line}: cutting.radial_immersion" in r.stderr


def test_numbers_in_every_yaml_spelling(tmp_path: Path) -> None:
    text = BASE_CONFIG.replace("kt_n_per_mm2: 600", "kt_n_per_mm2: 6e2").replace(
        "stiffness_n_per_m: 1.34005e6", "stiffness_n_per_m: 1340050"
    )
    assert _run("check", str(_write(tmp_path, text))).exit_code == 0


BAD_FRFS = {
    "missing file": (None, "", ": structure.frf_file: FRF file 'tap.csv' not found"),
    "missing column": ("frequency_hz,xx_re,xx_im,yy_re\n500,1,1,1\n", "tap.csv:1", "yy_im"),
    "non-numeric": (FRF_HEADER + "500,1e-7,abc,1e-7,1e-8\n900,1,1,1,1\n", "tap.csv:2", "xx_im"),
    "nan": (FRF_HEADER + "500,1e-7,1e-8,1e-7,1e-8\n900,nan,1,1,1\n", "tap.csv:3", "xx_re"),
    "non-increasing": (FRF_HEADER + "500,1,1,1,1\n500,1,1,1,1\n", "tap.csv:3", "increasing"),
    "partial cross": ("frequency_hz,xx_re,xx_im,yy_re,yy_im,xy_re\n", "tap.csv:1", "xy_im"),
}


@pytest.mark.parametrize("case", sorted(BAD_FRFS))
def test_bad_frf_file(tmp_path: Path, case: str) -> None:
    content, where, what = BAD_FRFS[case]
    if content is not None:
        (tmp_path / "tap.csv").write_text(content)
    out = tmp_path / "res"
    r = _run("sweep", str(_write(tmp_path, _frf_config())), "--out", str(out))
    assert r.exit_code == 2, r.output
    assert len(r.stderr.strip().splitlines()) == 1
    assert f"error: {where}" in r.stderr
    assert what in r.stderr
    assert not out.exists()


def test_frf_file_relative_to_config_and_range_checked(tmp_path: Path, monkeypatch) -> None:
    sub = tmp_path / "cfgs"
    sub.mkdir()
    (sub / "tap.csv").write_text(FRF_OK)
    cfg = _write(sub, _frf_config())
    monkeypatch.chdir(tmp_path)
    assert _run("sweep", str(cfg), "--out", "o", "-q").exit_code == 0
    outside = _write(
        sub,
        _frf_config().replace(
            "  lobes: 12", "  chatter_freq_hz: {min: 100, max: 1000, points: 100}\n  lobes: 12"
        ),
        "outside.yaml",
    )
    r = _run("sweep", str(outside), "--out", "o2")
    assert r.exit_code == 2
    assert "sweep.chatter_freq_hz" in r.stderr
    assert "measured range" in r.stderr
    assert not (tmp_path / "o2").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
def test_unwritable_output_dir(tmp_path: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    r = _run("sweep", str(_write(tmp_path, BASE_CONFIG)), "--out", str(locked / "x"))
    assert r.exit_code == 2
    assert "--out" in r.stderr


def test_output_path_that_is_a_file(tmp_path: Path) -> None:
    # Works as root too: a regular file where the folder should be.
    blocker = tmp_path / "file"
    blocker.write_text("")
    r = _run("sweep", str(_write(tmp_path, BASE_CONFIG)), "--out", str(blocker / "x"))
    assert r.exit_code == 2
    assert r.stderr.startswith("error: --out: cannot write")


def test_import_stays_light() -> None:
    import subprocess
    import sys

    code = "import sys, lobes; print('typer' in sys.modules, 'matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_sweep_names_the_range_edge_and_the_absolute_limit_agrees_everywhere(
    tmp_path: Path,
) -> None:
    # qiao2020_startup, PID at 15000 rpm: the boundary falls to the range's lower end, while
    # the lowest limit of any lobe lies at 3092 rpm, outside the range.
    from lobes.plot import lobes_figure
    from lobes.stability.sweep import run_sweep

    out = tmp_path / "o"
    config = ROOT / "configs" / "qiao2020_startup.yaml"
    r = _run("sweep", str(config), "--out", str(out), "-q")
    assert r.exit_code == 0, r.output
    line = next(x for x in r.stdout.splitlines() if x.startswith("decentralized PID"))
    run = json.loads((out / "run.json").read_text())
    lim = run["limits"][0]
    assert lim["lowest_limit_spindle_speed_rpm"] == 5000
    assert lim["lowest_limit_at_range_edge"] == "lower"
    assert "at 5000 rpm, the range's lower edge: the lobes may dip lower outside it" in line
    assert lim["absolute_limit_mm"] < lim["lowest_limit_mm"]
    assert line.startswith(
        f"decentralized PID, 15000 rpm: absolute limit {lim['absolute_limit_mm']:.4g} mm"
    )
    assert run["summary"][0] == line
    # The plot's note gives the same figure, from the same result.
    cfg, folder = lobes.load_config(config)
    result = run_sweep(lobes.build_problem(cfg, folder))
    assert result.cases[0].absolute is not None
    assert result.cases[0].absolute.depth * 1e3 == pytest.approx(
        lim["absolute_limit_mm"], rel=1e-12
    )
    ax = lobes_figure(result).axes[0]
    note = " ".join(" ".join(t.get_text() for t in ax.texts).split())  # unwrapped
    assert f"{lim['absolute_limit_mm']:.4g} mm" in note
    assert "outside the range" in note


@pytest.mark.slow
def test_method_option_overrides_the_config(tmp_path: Path) -> None:
    config = ROOT / "configs" / "benchmark_1dof_slot.yaml"
    text = config.read_text().replace("points: 2000}", "points: 60}")
    path = tmp_path / "c.yaml"
    path.write_text(text)
    for method in ("sdm", "multi_frequency"):
        out = tmp_path / method
        r = _run("sweep", str(path), "--method", method, "--out", str(out), "-q")
        assert r.exit_code == 0, r.output
        assert json.loads((out / "run.json").read_text())["method"] == method
    r = _run("sweep", str(path), "--method", "fdm", "--out", str(tmp_path / "x"))
    assert r.exit_code == 2
    assert r.stderr.startswith("error: --method: must be one of auto, zoa, sdm")
    assert not (tmp_path / "x").exists()


DESIGN = Path(__file__).resolve().parents[1] / "configs" / "qiao2020_design.yaml"


def _design_config(tmp_path: Path) -> Path:
    text = DESIGN.read_text(encoding="utf-8")
    text = text.replace("points: 1000}", "points: 80}").replace("points: 10000}", "points: 2000}")
    return _write(tmp_path, text)


def _one_error(r, tmp_path: Path, *expected: str) -> None:  # type: ignore[no-untyped-def]
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    for text in ("error: ", *expected):
        assert text in lines[0], lines[0]
    assert not (tmp_path / "out").exists()


def test_design_negative_seed_is_one_line(tmp_path: Path) -> None:
    # numpy's generator refused it with a traceback, after the config was read.
    r = _run("design", str(_design_config(tmp_path)), "--out", str(tmp_path / "out"),
             "--seed", "-1")  # fmt: skip
    _one_error(r, tmp_path, "--seed: must be a non-negative integer, got -1")


def test_design_on_a_scheduler_without_workers_times_out(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A Dask scheduler with no worker takes the tasks and waits forever: the search waits
    WORKER_WAIT_S for a first worker and then stops naming --scheduler. dask is an optional
    extra, so a stand-in Client plays a scheduler that no worker joins."""
    import sys
    import types

    import lobes.design.optimize as optimize

    calls: list[tuple[str, object]] = []

    class Client:
        def __init__(self, address: str, timeout: float) -> None:
            calls.append(("connect", address))

        def wait_for_workers(self, n_workers: int, timeout: float) -> None:
            calls.append(("wait", (n_workers, timeout)))
            raise TimeoutError(f"only 0 of {n_workers} workers up after {timeout} s")

        def close(self) -> None:
            calls.append(("close", None))

    fake = types.ModuleType("distributed")
    fake.Client = Client  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "distributed", fake)
    monkeypatch.setattr(optimize, "WORKER_WAIT_S", 0.5)
    r = _run("design", str(_design_config(tmp_path)), "--out", str(tmp_path / "out"),
             "--scheduler", "tcp://127.0.0.1:8786", "--quiet")  # fmt: skip
    _one_error(r, tmp_path, "--scheduler: no Dask worker joined tcp://127.0.0.1:8786 within 0.5 s")
    assert calls == [("connect", "tcp://127.0.0.1:8786"), ("wait", (1, 0.5)), ("close", None)]


@pytest.mark.slow
def test_verify_depth_in_the_wrong_unit_is_warned(tmp_path: Path) -> None:
    # 0.0003 (metres typed as mm) ran silently.
    cfg = _write(tmp_path, BASE_CONFIG)
    args = ["verify", str(cfg), "--spindle-speed-rpm", "10000", "--revolutions", "4", "--quiet"]
    r = _run(*args, "--depth-mm", "0.0003", "--out", str(tmp_path / "a"))
    assert r.exit_code == 0, r.output
    assert (
        "warning: --depth-mm: 0.0003 mm is far below any axial depth of cut (0.001–100 mm); "
        "a depth in metres typed as mm?"
    ) in r.stderr.splitlines()
    r = _run(*args, "--depth-mm", "0.3", "--out", str(tmp_path / "b"))
    assert r.exit_code == 0, r.output
    assert "--depth-mm" not in r.stderr


@pytest.mark.slow
def test_sweep_and_verify_with_process_damping(tmp_path: Path) -> None:
    # Four-tooth slotting at 2500 rpm: the sweep's limit there is the one verify predicts,
    # and the simulation with the process-damping force agrees at 0.9× and 1.1× of it.
    plain = (
        BASE_CONFIG.replace("teeth: 2", "teeth: 4")
        .replace("{min: 5000, max: 25000, points: 400}", "{min: 2500, max: 3000, points: 3}")
        .replace("lobes: 12", "lobes: 30")
    )
    damped = plain.replace(
        "milling: down", "milling: down\n  tool_diameter_mm: 20\n  process_damping_n_per_m: 3e4"
    )

    def first_limit(text: str, name: str) -> float:
        out = tmp_path / name
        r = _run("sweep", str(_write(tmp_path, text, f"{name}.yaml")), "--out", str(out), "-q")
        assert r.exit_code == 0, r.output
        with (out / "boundary.csv").open() as fh:
            return float(next(csv.DictReader(fh))["b_lim_mm"])

    b_mm = first_limit(damped, "damped")
    assert b_mm > 1.3 * first_limit(plain, "plain")
    cfg = tmp_path / "damped.yaml"
    for ratio, verdict in ((0.9, "verdict: stable"), (1.1, "verdict: chatter")):
        args = ["verify", str(cfg), "--spindle-speed-rpm", "2500", "--quiet"]
        r = _run(*args, "--depth-mm", f"{ratio * b_mm:.6g}", "--out", str(tmp_path / f"v{ratio}"))
        assert r.exit_code == 0, r.output
        assert r.stdout.startswith(verdict)
        assert f"at 2500 rpm: {b_mm:.4g} mm" in r.stdout
