"""What a new user hits first (issue 10): each test failed before its fix."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import BASE_CONFIG
from typer.testing import CliRunner

from lobes.cli import app
from lobes.stability.results import Boundary, interior_maxima

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


def _write(tmp_path: Path, text: str, name: str = "c.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _run(*args: str):  # type: ignore[no-untyped-def]
    return runner.invoke(app, list(args))


# --- item 1: the best pocket is the highest interior local maximum -------------------------


def test_interior_maxima_exclude_the_ends_and_non_finite_neighbours() -> None:
    v = np.array([5.0, 1.0, 3.0, 2.0, 4.0, 4.0, 4.0, 1.0, np.inf, 2.0, 1.0, 9.0])
    # 5 at the start and 9 at the end are not interior; the plateau 4,4,4 gives its middle;
    # 2.0 at index 9 has an infinite (no limit) neighbour, so it is not a maximum.
    assert interior_maxima(v).tolist() == [2, 5]
    assert interior_maxima(np.linspace(1, 2, 10)).size == 0


def _boundary(depth: np.ndarray) -> Boundary:
    n = depth.size
    return Boundary(np.linspace(100, 200, n), depth, np.full(n, 1.0), np.zeros(n, dtype=int))


def test_pocket_is_not_the_end_of_the_range() -> None:
    depth = np.array([1.0, 2.0, 1.5, 1.0, 3.0, 4.0])  # rises to the top end
    assert _boundary(depth).pocket() == 1
    assert _boundary(np.array([3.0, 2.0, 1.0])).pocket() is None


def test_summary_says_when_there_is_no_pocket() -> None:
    from lobes.stability.results import CaseResult, SweepResult

    case = CaseResult("", None, "", _boundary(np.array([3.0, 2.0, 1.0, 0.5]) * 1e-3))
    (line,) = SweepResult("t", "zoa", (case,)).summary()
    assert "no pocket inside the speed range" in line
    # The lowest limit lies on the top end of the range: said so, and not called absolute.
    assert "lowest limit in 955–1910 rpm 0.5 mm at 1910 rpm, the range's upper edge" in line
    assert "absolute limit 0.5" not in line


def test_sweep_prints_the_interior_pocket_of_the_qiao2020_spindle(tmp_path: Path) -> None:
    # The README table and docs/lobe_shift.py: decentralized PID at 6000 rpm has its dominant
    # pocket at 2523 rpm, 0.689 mm; before the fix the sweep printed the top of the range
    # (16000 rpm, 1.284 mm).
    out = tmp_path / "o"
    r = _run("sweep", str(CONFIGS / "qiao2020_amb_spindle.yaml"), "--out", str(out), "-q")
    assert r.exit_code == 0, r.output
    line = next(x for x in r.stdout.splitlines() if x.startswith("decentralized PID, 6000 rpm"))
    assert "best pocket 0.6888 mm at 2523 rpm" in line
    assert not re.search(r"best pocket [0-9.]+ mm at 16000 rpm", r.stdout)
    run = json.loads((out / "run.json").read_text())
    assert run["summary"] == [x for x in r.stdout.splitlines() if not x.startswith("wrote ")]


def test_lobe_shift_script_gives_the_readme_pocket(capsys: pytest.CaptureFixture[str]) -> None:
    import runpy

    runpy.run_path(str(ROOT / "docs" / "lobe_shift.py"), run_name="__main__")
    rows = [r.split(" | ") for r in capsys.readouterr().out.splitlines()[1:]]
    pockets = {(r[0], r[1]): r[3] for r in rows}
    assert pockets[("decentralized PID", "6000")] == "2523, 0.689"
    assert pockets[("modal decoupling", "15000")] == "3836, 1.909"


@pytest.mark.parametrize("n", [0, 1, 2])
def test_interior_maxima_of_short_arrays(n: int) -> None:
    assert interior_maxima(np.ones(n)).size == 0


def test_base_config_pocket_is_interior(tmp_path: Path) -> None:
    out = tmp_path / "o"
    r = _run("sweep", str(_write(tmp_path, BASE_CONFIG)), "--out", str(out), "-q")
    assert r.exit_code == 0, r.output
    data = np.genfromtxt(out / "boundary.csv", delimiter=",", skip_header=1)
    rpm, depth = data[:, 2], data[:, 3]
    peaks = interior_maxima(depth)
    top = peaks[np.argmax(depth[peaks])]
    assert f"best pocket {depth[top]:.4g} mm at {rpm[top]:.0f} rpm" in r.stdout


# --- item 4: every --out is checked before computing; OSError at write time is exit 2 --------

OUT_COMMANDS = {
    "sweep": ["sweep", str(CONFIGS / "benchmark_1dof_slot.yaml")],
    "frf": ["frf", str(CONFIGS / "benchmark_1dof_slot.yaml")],
    "campbell": ["campbell", str(CONFIGS / "qiao2020_amb_spindle.yaml")],
    "verify": [
        "verify",
        str(CONFIGS / "benchmark_1dof_slot.yaml"),
        "--spindle-speed-rpm",
        "10000",
        "--depth-mm",
        "0.1",
    ],
    "simulate": ["simulate", str(CONFIGS / "qiao2020_startup.yaml")],
}


@pytest.mark.parametrize("command", sorted(OUT_COMMANDS))
def test_unwritable_out_is_refused_before_computing(command: str) -> None:
    # /proc is a folder that even root cannot make a folder in; os.access says it can.
    r = _run(*OUT_COMMANDS[command], "--out", "/proc/lobes_out")
    assert r.exit_code == 2, r.output
    assert r.stdout == ""  # nothing computed, nothing printed
    assert r.stderr.startswith("error: --out: cannot write to /proc/lobes_out")
    assert len(r.stderr.splitlines()) == 1


@pytest.mark.skipif(not Path("/sys/kernel").is_dir(), reason="needs a Linux /sys")
def test_sys_is_refused_before_computing() -> None:
    r = _run("sweep", str(CONFIGS / "benchmark_1dof_slot.yaml"), "--out", "/sys/lobes_out")
    assert r.exit_code == 2, r.output
    assert r.stderr.startswith("error: --out: cannot write to /sys/lobes_out")
    assert len(r.stderr.splitlines()) == 1


def test_oserror_at_write_time_is_one_line_naming_the_file(tmp_path: Path) -> None:
    out = tmp_path / "o"
    (out / "boundary.csv").mkdir(parents=True)  # a folder where a file must go
    r = _run("sweep", str(_write(tmp_path, BASE_CONFIG)), "--out", str(out), "-q")
    assert r.exit_code == 2, r.output
    assert r.exception is None or isinstance(r.exception, SystemExit)
    assert r.stderr.splitlines() == [f"error: {out / 'boundary.csv'}: cannot write: Is a directory"]


def test_disk_full_while_writing_is_exit_2(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import errno

    import lobes.io.files as files

    def full(*_args: object, **_kw: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(files, "write_json", full)
    out = tmp_path / "o"
    r = _run("sweep", str(_write(tmp_path, BASE_CONFIG)), "--out", str(out), "-q")
    assert r.exit_code == 2, r.output
    assert r.stderr.splitlines() == [
        f"error: {out / 'run.json'}: cannot write: No space left on device"
    ]
    assert not (out / "boundary.csv").exists()


# --- item 2: `lobes verify` judges whether the run has settled -------------------------------


def test_verify_li2023_step_is_not_settled_and_implausible(tmp_path: Path) -> None:
    # Before the fix: `verdict: stable` while the tool deflection in verify.csv reached 9.1 mm
    # and was still rising (the PD loop of Li & Zeng (2023) has a bandwidth of about 2 Hz).
    import lobes
    from lobes.sim.verify import verify_point
    from lobes.units import MM, RPM

    cfg = CONFIGS / "li2023_step.yaml"
    out = tmp_path / "v"
    r = _run("verify", str(cfg), "--spindle-speed-rpm", "10000", "--depth-mm", "0.05",
             "--out", str(out))  # fmt: skip
    assert r.exit_code == 0, r.output
    lines = r.stdout.splitlines()
    assert lines[0].startswith("verdict: not settled")
    assert "rotor speed 10000 rpm" in lines[1]
    c, base = lobes.load_config(cfg)
    res = verify_point(lobes.build_problem(c, base), 10000 * RPM, 0.05 * MM)
    assert res.simulation.verdict == "not settled"
    assert lines[2] == (
        f"predicted boundary (zero-order) at 10000 rpm: {res.predicted_depth / MM:.4g} mm; "
        f"asked depth is {0.05 * MM / res.predicted_depth:.3g}× that"
    )
    # The deflection in the file is implausible, and the warnings say so.
    data = np.genfromtxt(out / "verify.csv", delimiter=",", skip_header=1)
    assert np.abs(data[:, 2]).max() > 5  # mm
    assert "tool deflection reaches" in r.stderr
    assert "bearing axis" in r.stderr
    assert "touch down" in r.stderr


def _slow_structure_state_space(fn_hz: float):  # type: ignore[no-untyped-def]
    from lobes.structures import ModalStructure, Mode

    wn = 2 * np.pi * fn_hz
    return ModalStructure(
        modes_x=(Mode(wn, 0.7, 1e6),), modes_y=(Mode(wn, 0.7, 1e6),)
    ).state_space()


def test_a_slow_drift_is_not_settled_until_the_run_is_long_enough() -> None:
    # A 1 Hz, ζ = 0.7 structure creeps to its static deflection with a time constant
    # 1/(ζωn) = 0.23 s: a 60-revolution run at 10000 rpm (0.36 s) is still drifting; ten
    # times as long has settled. The cut itself is far from any boundary.
    from lobes.cutting import Cutting
    from lobes.sim.milling import simulate_milling

    ss = _slow_structure_state_space(1.0)
    cut = Cutting(2, 6e8, 0.3, 0.5, "down")
    omega = 10000 * 2 * np.pi / 60
    short = simulate_milling(ss, cut, omega, 1e-4, revolutions=60)
    long = simulate_milling(ss, cut, omega, 1e-4, revolutions=600)
    assert short.verdict == "not settled"
    assert short.unsettled > 0.05
    assert long.verdict == "stable"
    assert long.unsettled < 0.05


def test_bearing_beyond_the_air_gap_is_a_warning() -> None:
    # configs/qiao2020_startup.yaml gives the magnet design (air gap 0.4 mm).
    import dataclasses

    import lobes
    from lobes.sim.verify import _plausibility, verify_point
    from lobes.units import MM, RPM

    c, base = lobes.load_config(CONFIGS / "qiao2020_startup.yaml")
    problem = lobes.build_problem(c, base)
    res = verify_point(problem, 10000 * RPM, 0.5 * MM, revolutions=8)
    assert res.warnings == ()
    probe = res.simulation.probe
    assert probe is not None
    assert probe.shape == (res.simulation.time.size, 4)
    # The probe is the rotor at the bearings: the rigid rotor's line through them passes
    # through the tool, in the rotor frame (y_milling = −y_rotor).
    sp = problem.spindle
    assert sp is not None
    f = (sp.tool_position - sp.bearings.a_position) / (
        sp.bearings.b_position - sp.bearings.a_position
    )
    x_tool = probe[:, 0] + f * (probe[:, 1] - probe[:, 0])
    y_tool = probe[:, 2] + f * (probe[:, 3] - probe[:, 2])
    u = res.simulation.displacement
    np.testing.assert_allclose(x_tool, u[:, 0], rtol=1e-9, atol=1e-12 * np.abs(u).max())
    np.testing.assert_allclose(-y_tool, u[:, 1], rtol=1e-9, atol=1e-12 * np.abs(u).max())
    scaled = dataclasses.replace(res.simulation, probe=probe * (0.5 * MM / np.abs(probe).max()))
    (warning,) = _plausibility(problem, scaled)
    assert "beyond the air gap of 0.4 mm" in warning


# --- item 3 and item 18 (last bullet): `lobes check` on loops without modes or margin -------


def test_check_lists_the_real_poles_of_loops_without_modes() -> None:
    # Li & Zeng's (2023) fuzzy PD and sliding mode linearize to loops with only real poles:
    # before the fix the mode tables had a header and no rows.
    r = _run("check", str(CONFIGS / "li2023_step.yaml"))
    assert r.exit_code == 0, r.output
    blocks = r.stdout.split("\n\n")
    fuzzy = next(b for b in blocks if b.startswith("fuzzy PD at 0 rpm"))
    smc = next(b for b in blocks if b.startswith("SMC at 0 rpm"))
    for block in (fuzzy, smc):
        assert "mode  frequency_hz" not in block
        assert "only real poles" in block
    # The sliding surface (slope 100 1/s) and the reaching law (200 1/s, plus 1 1/s from
    # the switching gain over the boundary layer) set the poles of the linearized SMC.
    assert "s = -100 1/s (×4), -201 1/s (×4)" in smc


def test_zone_d_of_li2023_pd_is_physical_and_warned() -> None:
    # A decoupled PD loop of bandwidth ωc = sqrt(kp) = sqrt(150) rad/s ≈ 1.95 Hz far below
    # the open-loop unstable poles p = sqrt(ks_eff/m) of the negative stiffness must have a
    # static sensitivity of about (p/ωc)²; check the numbers independently of the report.
    import lobes
    from lobes.reports import check_report, loop_bandwidth

    c, base = lobes.load_config(CONFIGS / "li2023_step.yaml")
    problem = lobes.build_problem(c, base)
    rep = next(x for x in check_report(problem) if x.controller == "PD")
    sp = problem.spindle
    assert sp is not None
    # Per plane, rotor (m, J) on the negative stiffness ks at z = a, b: K = ks [[2, a + b],
    # [a + b, a² + b²]] (the bearings are not symmetric, so translation and tilt mix).
    m, j, ks = sp.rotor.mass, sp.rotor.transverse_inertia, sp.bearings.ks
    a, b = sp.bearings.a_position, sp.bearings.b_position
    k = ks * np.array([[2, a + b], [a + b, a**2 + b**2]])
    p = np.sort(np.sqrt(np.linalg.eigvals(np.diag([1 / m, 1 / j]) @ k).real))
    np.testing.assert_allclose(rep.open_loop_poles, np.repeat(p, 2), rtol=1e-9)
    assert p[0] == pytest.approx(np.sqrt(2 * ks / m), rel=0.01)  # about sqrt(ks_eff/m)
    assert loop_bandwidth(rep) == pytest.approx(np.sqrt(150.0), rel=1e-6)
    lo = (rep.open_loop_poles[0] / np.sqrt(150.0)) ** 2
    hi = (rep.open_loop_poles[-1] / np.sqrt(150.0)) ** 2
    assert lo < rep.sensitivity_peak.min() <= rep.sensitivity_peak.max() < hi
    # The peak is the static one: |S| at 0.01 Hz, which the old 1 Hz grid missed (2029).
    s0 = np.abs(
        np.diagonal(
            sp.output_sensitivity(
                dict(problem.controllers)["PD"], np.array([2 * np.pi * 1e-3]), 0.0
            )[0, 0]
        )
    )
    np.testing.assert_allclose(rep.sensitivity_peak, s0, rtol=1e-3)
    r = _run("check", str(CONFIGS / "li2023_step.yaml"))
    warning = next(x for x in r.stderr.splitlines() if x.startswith("warning: PD:"))
    assert "zone D" in warning
    assert "no robustness margin" in warning
    assert "this is physical" in warning


def _barely_stable(tmp_path: Path) -> Path:
    text = (CONFIGS / "qiao2020_amb_spindle.yaml").read_text()
    text = text.replace(
        "    tool_position_m: 0.30", "    tool_position_m: 0.30\n    loop_delay_s: 7.6538e-5"
    )
    text = text.replace("points: 2000", "points: 200").replace("points: 20000", "points: 4000")
    return _write(tmp_path, text)


def test_barely_stable_loop_is_warned_in_check_and_sweep(tmp_path: Path) -> None:
    cfg = _barely_stable(tmp_path)
    r = _run("check", str(cfg))
    assert r.exit_code == 0, r.output
    assert "warning: modal decoupling: barely stable, damping ratio below 0.02" in r.stderr
    assert "warning: modal decoupling: peak sensitivity" in r.stderr
    assert "zone D" in r.stderr
    out = tmp_path / "o"
    r = _run("sweep", str(cfg), "--out", str(out), "-q")
    assert r.exit_code == 0, r.output
    assert "barely stable" in r.stderr
    warnings = json.loads((out / "run.json").read_text())["warnings"]
    assert any("barely stable" in w for w in warnings)
    assert any("zone D" in w for w in warnings)
    # The bundled config, without the delay, passes without either warning.
    r = _run("check", str(CONFIGS / "qiao2020_amb_spindle.yaml"))
    assert "barely stable" not in r.stderr
    assert "zone D" not in r.stderr


# --- item 10: CLI polish -------------------------------------------------------------------


def test_version() -> None:
    from lobes import __version__

    r = _run("--version")
    assert r.exit_code == 0
    assert r.stdout.strip() == f"lobes {__version__}"


@pytest.mark.parametrize("command", ["sweep", "check", "frf", "campbell", "verify", "simulate"])
def test_help_shows_no_bool_metavars_and_whole_sentences(command: str) -> None:
    r = runner.invoke(app, [command, "--help"], terminal_width=100)
    assert r.exit_code == 0
    assert "<bool>" not in r.stdout
    assert "╭" not in r.stdout  # plain click help: paragraphs are rewrapped, never cut
    # The first paragraph of the docstring comes out as one rewrapped paragraph.
    para = r.stdout.split("\n\n")[1]
    assert all(line.startswith("  ") for line in para.splitlines())


def test_top_level_help_lists_every_command_without_truncation() -> None:
    r = runner.invoke(app, ["--help"], terminal_width=100)
    assert "..." not in r.stdout.split("Commands:")[1]
    for c in ("sweep", "check", "frf", "campbell", "verify", "simulate"):
        assert f"  {c} " in r.stdout


def test_simulate_prints_metrics_in_readme_units(tmp_path: Path) -> None:
    # README: "Under the disturbance sliding mode deviates 2 µm against PD's 129 µm".
    r = _run("simulate", str(CONFIGS / "li2023_disturbance.yaml"), "--out", str(tmp_path / "s"))
    assert r.exit_code == 0, r.output
    rows = {line.split(" [")[0]: line for line in r.stdout.splitlines() if " [" in line}
    run = json.loads((tmp_path / "s" / "run.json").read_text())
    pd = run["metrics"]["PD"]["peak_deviation_m"]
    assert rows["peak_deviation"].startswith("peak_deviation [µm]")
    assert f"{pd * 1e6:.4g}" in rows["peak_deviation"]
    assert f"{pd * 1e6:.4g}" == "129"
    assert rows["recovery_time"].startswith("recovery_time [s]")


# --- item 7: the "wrote" line lists every file written ---------------------------------------


@pytest.mark.parametrize("command", sorted(OUT_COMMANDS))
def test_wrote_line_lists_every_file(tmp_path: Path, command: str) -> None:
    out = tmp_path / "o"
    r = _run(*OUT_COMMANDS[command], "--out", str(out))
    assert r.exit_code == 0, r.output
    wrote = next(x for x in r.stdout.splitlines() if x.startswith("wrote "))
    assert wrote.startswith(f"wrote {out}/: ")
    listed = wrote.split(": ", 1)[1].split(", ")
    written = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    assert sorted(listed) == written
    if command == "sweep":
        assert "lobes.csv" in listed


# --- item 18 (first two bullets): light damping and empty boundaries -----------------------

SLOT = (CONFIGS / "benchmark_1dof_slot.yaml").read_text()


@pytest.mark.parametrize("zeta", [1e-6, 1e-9])
def test_light_damping_matches_the_closed_form(tmp_path: Path, zeta: float) -> None:
    # 1-DOF slotting: b_lim = 8kζ(1+ζ)/(N·Kt·Kr) (docs/theory.md §5). Before the fix the
    # 20000-point chatter grid missed the peak: 25× (ζ = 1e-6) to 88700× (1e-9) too deep.
    text = SLOT.replace("damping_ratio: 0.011", f"damping_ratio: {zeta:.1e}")
    out = tmp_path / "o"
    r = _run("sweep", str(_write(tmp_path, text)), "--out", str(out), "-q")
    assert r.exit_code == 0, r.output
    data = np.genfromtxt(out / "boundary.csv", delimiter=",", skip_header=1)
    k, n, kt, kr = 1.34005e6, 2, 6e8, 0.333333333333
    closed_mm = 8 * k * zeta * (1 + zeta) / (n * kt * kr) * 1e3
    assert np.nanmin(data[:, 3]) == pytest.approx(closed_mm, rel=1e-3)


def test_refinement_leaves_a_resolved_grid_alone() -> None:
    from lobes.chatter_grid import refine_near_modes
    from lobes.structures import ModalStructure, Mode

    w = np.linspace(600, 1600, 4000) * 2 * np.pi
    damped = ModalStructure(modes_x=(Mode(2 * np.pi * 922, 0.011, 1e6),))
    assert refine_near_modes(w, [damped]) is w
    light = ModalStructure(modes_x=(Mode(2 * np.pi * 922, 1e-7, 1e6),))
    fine = refine_near_modes(w, [light])
    assert np.all(np.diff(fine) > 0)
    assert fine[0] == w[0]
    assert fine[-1] == w[-1]
    # Points inside the half-power band 2ζωn around the mode.
    wn = 2 * np.pi * 922
    assert np.sum(np.abs(fine - wn) < 1e-7 * wn) >= 10


def test_check_says_how_many_points_the_refinement_added(tmp_path: Path) -> None:
    light = SLOT.replace("damping_ratio: 0.011", "damping_ratio: 1.0e-6")
    r = _run("check", str(_write(tmp_path, light)))
    assert r.exit_code == 0, r.output
    line = next(x for x in r.stdout.splitlines() if x.startswith("chatter frequencies"))
    found = re.findall(r"\((\d+) points: the (\d+) asked and (\d+)", line)
    total, asked, added = (int(v) for v in found[0])
    assert asked == 20000
    assert total == asked + added
    assert added > 0
    r = _run("check", str(_write(tmp_path, SLOT)))
    assert "(20000 points); spindle" in r.stdout


def test_empty_boundary_is_warned_naming_speeds_and_grid(tmp_path: Path) -> None:
    # 20 teeth with the default chatter grid: above about 2·ωc_max/N no lobe reaches.
    text = SLOT.replace("teeth: 2", "teeth: 20").replace(
        "  chatter_freq_hz: {min: 600, max: 1600, points: 20000}\n", ""
    )
    out = tmp_path / "o"
    r = _run("sweep", str(_write(tmp_path, text)), "--out", str(out), "-q")
    assert r.exit_code == 0, r.output
    data = np.genfromtxt(out / "boundary.csv", delimiter=",", skip_header=1)
    empty = np.isnan(data[:, 3])
    assert empty.sum() == 1404
    first = data[empty, 2].min()
    (warning,) = [x for x in r.stderr.splitlines() if "no lobe reaches" in x]
    assert f"no lobe reaches 1404 of 2000 spindle speeds ({first:.0f}–25000 rpm)" in warning
    assert "chatter grid 461–1844 Hz" in warning
    assert "sweep.chatter_freq_hz.max" in warning
    run = json.loads((out / "run.json").read_text())
    assert any("no lobe reaches 1404" in w for w in run["warnings"])


def test_speed_range_out_of_reach_is_warned(tmp_path: Path) -> None:
    text = SLOT.replace("min: 5000, max: 25000", "min: 5.0e5, max: 1.0e6")
    r = _run("sweep", str(_write(tmp_path, text)), "--out", str(tmp_path / "o"), "-q")
    assert r.exit_code == 0, r.output
    assert "no lobe reaches 2000 of 2000 spindle speeds (500000–1000000 rpm)" in r.stderr


def test_bundled_configs_have_no_empty_boundary_warning(tmp_path: Path) -> None:
    r = _run("sweep", str(CONFIGS / "benchmark_1dof_slot.yaml"), "--out", str(tmp_path), "-q")
    assert r.exit_code == 0
    assert "no lobe reaches" not in r.stderr


# --- item 6: progress -----------------------------------------------------------------------


class _Recorder:
    def __init__(self) -> None:
        self.calls: list[tuple[int, int, str]] = []

    def __call__(self, done: int, total: int, label: str) -> None:
        self.calls.append((done, total, label))

    def check_monotone(self) -> set[str]:
        """Per label: done never decreases, never exceeds total, ends at total."""
        labels = list(dict.fromkeys(label for _, _, label in self.calls))
        for label in labels:
            seq = [(d, t) for d, t, lab in self.calls if lab == label]
            done = [d for d, _ in seq]
            assert done == sorted(done), label
            assert all(0 <= d <= t for d, t in seq), label
            assert seq[-1][0] == seq[-1][1], label
        return set(labels)


def test_progress_receives_monotone_counts_for_the_consistent_boundary() -> None:
    import lobes

    c, base = lobes.load_config(CONFIGS / "qiao2020_amb_spindle.yaml")
    problem = lobes.build_problem(c, base)
    rec = _Recorder()
    lobes.run_sweep(problem, progress=rec)
    labels = rec.check_monotone()
    assert "zero-order cases" in labels
    assert "zero-order nodes" in labels
    # The two controllers' consistent boundaries are one stage, whose
    # total counts the nodes of both solved so far and still to solve (it changes while
    # refinement adds nodes), never more than every node of both.
    nodes = [t for _, t, lab in rec.calls if lab == "zero-order nodes"]
    assert max(nodes) <= 2 * c.sweep.speed_consistent_nodes
    assert nodes[-1] < 2 * c.sweep.speed_consistent_nodes  # refinement solved fewer
    assert len(nodes) > 2  # updated per batch, not once per case
    done = [d for d, _, lab in rec.calls if lab == "zero-order nodes"]
    assert done[-1] == nodes[-1]


def test_progress_of_sdm_verify_frf_and_simulate() -> None:
    import lobes
    from lobes.config.build import settings_from_config
    from lobes.reports import frf_data
    from lobes.sim.amb_loop import run_simulation
    from lobes.sim.verify import verify_point
    from lobes.units import MM, RPM

    text = SLOT.replace("method: zoa", "method: sdm").replace("points: 2000}", "points: 6}")
    problem = lobes.build_problem(lobes.parse_config(text), CONFIGS)
    rec = _Recorder()
    lobes.run_sweep(problem, progress=rec)
    assert rec.check_monotone() == {"semi-discretization tasks"}

    rec = _Recorder()
    verify_point(problem, 10000 * RPM, 0.1 * MM, revolutions=8, progress=rec)
    assert rec.check_monotone() == {"milling simulation: steps"}
    assert len(rec.calls) >= 8  # once per revolution

    c, base = lobes.load_config(CONFIGS / "li2023_step.yaml")
    amb = lobes.build_problem(c, base)
    rec = _Recorder()
    frf_data(amb, progress=rec)
    assert rec.check_monotone() == {"tool FRF: controllers"}
    rec = _Recorder()
    assert c.simulation is not None
    assert amb.spindle is not None
    run_simulation(amb.spindle, dict(amb.controllers), settings_from_config(c.simulation), rec)
    assert rec.check_monotone() == {"AMB simulation: controllers"}
    assert [d for d, _, _ in rec.calls] == [1, 2, 3]


def test_no_progress_on_a_non_terminal(tmp_path: Path) -> None:
    # CliRunner's streams are not terminals: stderr stays empty (no warnings either).
    r = _run("sweep", str(_write(tmp_path, BASE_CONFIG)), "--out", str(tmp_path / "o"))
    assert r.exit_code == 0
    assert r.stderr == ""


@pytest.mark.parametrize("quiet", [False, True])
def test_progress_bar_on_a_fake_terminal(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, quiet: bool
) -> None:
    import lobes.cli.progress as cli_progress

    monkeypatch.setattr(cli_progress, "_is_terminal", lambda: True)
    args = ["sweep", str(_write(tmp_path, BASE_CONFIG)), "--out", str(tmp_path / "o")]
    r = _run(*args, *(["--quiet"] if quiet else []))
    assert r.exit_code == 0
    if quiet:
        assert r.stderr == ""
    else:
        assert "zero-order cases" in r.stderr
        assert "1/1" in r.stderr


def test_progress_of_sdm_on_the_process_pool() -> None:
    import lobes
    from lobes.stability.pool import _PARALLEL_MIN_SPEEDS, _workers

    if _workers() < 2:
        pytest.skip("the pool needs two cores")
    text = SLOT.replace("method: zoa", "method: sdm\n  sdm_steps: 20").replace(
        "points: 2000}", f"points: {_PARALLEL_MIN_SPEEDS}}}"
    )
    problem = lobes.build_problem(lobes.parse_config(text), CONFIGS)
    rec = _Recorder()
    lobes.run_sweep(problem, progress=rec)
    assert rec.check_monotone() == {"semi-discretization tasks"}
    assert len(rec.calls) == rec.calls[-1][1] > 1  # one call per completed task


# --- item 17: a failed or killed run leaves the previous files; sets of several commands ----


def _bytes(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(out.iterdir())}


def test_failed_run_leaves_previous_outputs_byte_identical(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import lobes.io.files as files

    cfg = _write(tmp_path, BASE_CONFIG)
    out = tmp_path / "o"
    assert _run("sweep", str(cfg), "--out", str(out), "-q").exit_code == 0
    before = _bytes(out)
    other = _write(tmp_path, BASE_CONFIG.replace("teeth: 2", "teeth: 3"), "b.yaml")

    def broken(path: Path, data: object) -> None:  # run.json is written last
        raise RuntimeError("killed")

    monkeypatch.setattr(files, "write_json", broken)
    r = _run("sweep", str(other), "--out", str(out), "-q")
    assert isinstance(r.exception, RuntimeError)
    assert _bytes(out) == before  # every file as it was, and no temporary left


def test_a_kill_during_the_renames_shows_in_the_record(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # A hard kill between two renames (simulated: the second rename fails) can leave files
    # of two runs side by side; the previous run.json's hashes then do not match them.
    import hashlib

    import lobes.io.output_set as output_set

    out = tmp_path / "o"
    assert _run("sweep", str(_write(tmp_path, BASE_CONFIG)), "--out", str(out), "-q").exit_code == 0
    real_replace = os.replace
    done = []

    def killed(src: Path, dst: Path) -> None:
        if done:
            raise OSError(5, "Input/output error")
        done.append(dst)
        real_replace(src, dst)

    monkeypatch.setattr(output_set.os, "replace", killed)
    other = _write(tmp_path, BASE_CONFIG.replace("teeth: 2", "teeth: 3"), "b.yaml")
    r = _run("sweep", str(other), "--out", str(out), "-q")
    monkeypatch.undo()
    assert r.exit_code == 2
    assert done == [out / "boundary.csv"]
    listed = json.loads((out / "run.json").read_text())["files"]
    digest = {n: hashlib.sha256((out / n).read_bytes()).hexdigest() for n in listed}
    assert digest["boundary.csv"] != listed["boundary.csv"]["sha256"]  # the new one
    assert digest["lobes.csv"] == listed["lobes.csv"]["sha256"]  # still the old one
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


def test_outputs_of_other_commands_and_methods_in_one_folder(tmp_path: Path) -> None:
    out = tmp_path / "o"
    slot = CONFIGS / "benchmark_1dof_slot.yaml"
    assert _run("sweep", str(slot), "--out", str(out), "-q").exit_code == 0
    assert _run("frf", str(slot), "--out", str(out), "-q").exit_code == 0
    names = set(_bytes(out))
    assert names == {"boundary.csv", "lobes.csv", "lobes.png", "run.json", "frf.csv", "frf.png"}
    # An SDM sweep has no lobes.csv: the ZOA sweep's one goes (unchanged since, it is that
    # sweep's output); the frf set stays.
    sdm = SLOT.replace("method: zoa", "method: sdm").replace("points: 2000}", "points: 4}")
    assert _run("sweep", str(_write(tmp_path, sdm)), "--out", str(out), "-q").exit_code == 0
    assert not os.path.lexists(out / "lobes.csv")
    assert (out / "frf.csv").exists()
    assert set(json.loads((out / "run.json").read_text())["files"]) == {
        "boundary.csv",
        "lobes.png",
    }


# --- item 17 (last bullet): Ctrl-C anywhere, even during the imports -----------------------

_CHILD = """
import builtins, os, signal, sys
from _lobes_entry import main
real = builtins.__import__
def interrupting(name, *args, **kwargs):
    if name.split(".")[0] == {module!r}:
        builtins.__import__ = real
        os.kill(os.getpid(), signal.SIGINT)
    return real(name, *args, **kwargs)
builtins.__import__ = interrupting
sys.argv = ["lobes", *{argv!r}]
main()
"""


@pytest.mark.parametrize("module", ["numpy", "pydantic", "typer"])
def test_sigint_during_import_is_one_line_and_exit_130(tmp_path: Path, module: str) -> None:
    import os
    import subprocess
    import sys

    argv = ["sweep", str(CONFIGS / "benchmark_1dof_slot.yaml"), "--out", str(tmp_path / "o")]
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    r = subprocess.run(
        [sys.executable, "-c", _CHILD.format(module=module, argv=argv)],
        capture_output=True, text=True, env=env, timeout=120,
    )  # fmt: skip
    assert r.returncode == 130, r.stderr
    assert r.stderr == "interrupted\n"
    assert not (tmp_path / "o").exists()


def test_ctrl_c_during_the_computation_is_exit_130(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import lobes.stability.sweep as sweep_module

    cfg = _write(tmp_path, BASE_CONFIG)
    out = tmp_path / "o"
    assert _run("sweep", str(cfg), "--out", str(out), "-q").exit_code == 0
    before = _bytes(out)

    def interrupted(*_args: object, **_kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep_module, "run_sweep", interrupted)
    r = _run("sweep", str(cfg), "--out", str(out), "-q")
    assert r.exit_code == 130
    assert r.stderr == "interrupted\n"
    assert _bytes(out) == before


# --- item 11: the Python API and the notebook example -------------------------------------


def test_run_sweep_takes_the_method_by_name() -> None:
    import lobes

    text = SLOT.replace("points: 2000}", "points: 5}")
    problem = lobes.build_problem(lobes.parse_config(text), CONFIGS)
    sdm = lobes.run_sweep(problem, method="sdm")
    zoa = lobes.run_sweep(problem, method="zoa")
    assert sdm.method == "sdm"
    assert zoa.method == "zoa"
    b = sdm.cases[0].boundary
    assert b.kind is not None
    assert set(b.kind.tolist()) <= {"hopf", "flip", ""}
    # SDM and ZOA agree roughly on the slotting benchmark (SDM is the reference).
    finite = np.isfinite(b.depth_limit)
    ratio = zoa.cases[0].boundary.depth_limit[finite] / b.depth_limit[finite]
    assert np.all((ratio > 0.5) & (ratio < 2.0))
    with pytest.raises(ValueError, match="unknown method"):
        lobes.run_sweep(problem, method="fdm")


def test_notebook_example_runs(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import re

    text = (ROOT / "docs" / "notebook.md").read_text()
    code, design_code = re.findall(r"```python\n(.*?)```", text, re.S)
    monkeypatch.chdir(ROOT)
    namespace: dict[str, object] = {}
    exec(compile(code, "docs/notebook.md", "exec"), namespace)
    out = capsys.readouterr().out
    # The zero-order limit scales exactly as 1/Kt (docs/theory.md §5).
    assert "(ratio 0.8333)" in out
    assert "the same from the config: True" in out
    assert namespace["sdm"].method == "sdm"  # type: ignore[attr-defined]
    assert out.count("zeta 0.") == 2
    # The design block: the plain sweep of design.yaml reproduces the designed limit.
    designed: dict[str, object] = {}
    exec(compile(design_code, "docs/notebook.md", "exec"), designed)
    limit = designed["result"].designed.limit  # type: ignore[attr-defined]
    boundary = designed["designed"].boundary  # type: ignore[attr-defined]
    assert boundary.depth_limit.min() == pytest.approx(limit, rel=1e-12)
    assert "designed limit" in capsys.readouterr().out


def test_progress_of_writing_the_files(tmp_path: Path) -> None:
    import lobes
    from lobes.io.files import write_frf
    from lobes.reports import frf_data

    problem = lobes.build_problem(lobes.parse_config(BASE_CONFIG), tmp_path)
    rec = _Recorder()
    lobes.write_sweep(lobes.run_sweep(problem), tmp_path / "s", progress=rec)
    assert rec.check_monotone() == {"writing files"}
    assert [d for d, _, _ in rec.calls] == [0, 1, 2, 3, 4]  # boundary, lobes.csv, png, json
    rec = _Recorder()
    write_frf(frf_data(problem), tmp_path / "f", rec)
    assert [(d, t) for d, t, _ in rec.calls] == [(0, 2), (1, 2), (2, 2)]
