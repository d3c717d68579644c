"""AMB spindle lobes: frames cross-checked in the rotor frame, the speed-consistent boundary
against exact per-speed solutions, the gyroscopic shift of the lobes (Qiao & Tang's (2020) Fig. 6
claims, checked), and the CLI on AMB configs including their bad inputs."""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import find_peaks
from typer.testing import CliRunner

import lobes
from lobes.amb.bearings import Bearings
from lobes.amb.controllers import DecentralizedPID, ModalDecoupling
from lobes.amb.rotor import Rotor
from lobes.amb.spindle import AmbSpindle
from lobes.cli import app
from lobes.cutting import Cutting
from lobes.stability.consistent import speed_consistent_boundary
from lobes.stability.methods import CONSISTENT_REFINE
from lobes.stability.zoa import lobe_boundary, zoa_lobes
from lobes.units import RPM

TWO_PI = 2 * np.pi
ROOT = Path(__file__).resolve().parents[1]
QIAO = ROOT / "configs" / "qiao2020_amb_spindle.yaml"
# Qiao & Tang (2020) Table 1
ROTOR = Rotor(25.8, 0.2251, 0.3388)
BEARINGS = Bearings(-0.15, 0.15, 15.08e4, 37.7)
SPINDLE = AmbSpindle.collocated(ROTOR, BEARINGS, tool_position=0.30)
PID = DecentralizedPID.from_translation_target(ROTOR, BEARINGS, TWO_PI * 150, 0.1)
MODAL = ModalDecoupling.from_targets(ROTOR, (TWO_PI * 150, 0.1), (TWO_PI * 400, 0.1))
CUT = Cutting(teeth=4, kt=2173e6, kr=0.3, radial_immersion=0.6, milling="down")
W = np.linspace(TWO_PI * 20, TWO_PI * 1500, 6000)
GRID = np.linspace(1500, 16000, 400) * RPM


def _rotor_frame_alpha(cutting: Cutting) -> np.ndarray:
    """[α] built in the rotor frame, needing no frame mapping: teeth at θ from +x_r towards
    +y_r turn with the spin; chip h = Δ·r̂ with r̂ = (cos θ, sin θ); force on the tool
    F = −a Kt h (t̂ + Kr r̂), t̂ = (−sin θ, cos θ), so tangential (sin θ, −cos θ)·Ft
    (docs/theory.md §5); engaged where the milling angle φ = θ + π/2 is in [φst, φex]."""
    st, ex = cutting.angles

    def a(theta: float, i: int, j: int) -> float:
        r = np.array([np.cos(theta), np.sin(theta)])
        t = np.array([-np.sin(theta), np.cos(theta)])
        # F = ½ a Kt A Δ  ⇒  A = −2 (t̂ + Kr r̂) r̂ᵀ
        return float(-2 * (t + cutting.kr * r)[i] * r[j])

    return np.array(
        [
            [quad(a, st - np.pi / 2, ex - np.pi / 2, args=(i, j), epsabs=1e-14)[0] for j in (0, 1)]
            for i in (0, 1)
        ]
    )


@dataclass(frozen=True)
class _RotorFrameCutting(Cutting):
    @cached_property
    def alpha(self) -> np.ndarray:  # type: ignore[override]
        return _rotor_frame_alpha(self)


@pytest.mark.parametrize("ctrl", [PID, MODAL], ids=["pid", "modal"])
def test_rotor_frame_route_gives_the_milling_frame_boundary(ctrl) -> None:
    # No reflection anywhere on this route: rotor-frame FRF, rotor-frame directional matrix.
    speed = 15000 * RPM
    g_m = SPINDLE.tool_frf(ctrl, W, speed)[0]
    g_r = SPINDLE.point_frf(ctrl, W, speed, 0.30, 0.30, frame="rotor")[0]
    rotor_cut = _RotorFrameCutting(4, 2173e6, 0.3, 0.6, "down")
    assert not np.allclose(rotor_cut.alpha, CUT.alpha)  # the frames do differ
    b_m = lobe_boundary(zoa_lobes(g_m, W, CUT, 30), GRID)
    b_r = lobe_boundary(zoa_lobes(g_r, W, rotor_cut, 30), GRID)
    assert np.allclose(b_r.depth_limit, b_m.depth_limit, rtol=1e-9)
    # And without the reflection the milling-frame route would be wrong at speed:
    b_wrong = lobe_boundary(zoa_lobes(g_r, W, CUT, 30), GRID)
    assert np.abs(b_wrong.depth_limit / b_m.depth_limit - 1).max() > 1e-2


def test_speed_consistent_boundary_matches_exact_per_speed_solution() -> None:
    nodes = np.linspace(GRID[0], GRID[-1], 41)
    consistent = speed_consistent_boundary(
        lambda s: SPINDLE.tool_frf(PID, W, s), nodes, W, CUT, 30, GRID
    )
    for n in GRID[[3, 77, 150, 211, 333, 398]]:
        exact = lobe_boundary(zoa_lobes(SPINDLE.tool_frf(PID, W, n)[0], W, CUT, 30), np.array([n]))
        i = int(np.argmin(np.abs(GRID - n)))
        # 41 nodes over 1500–16000 rpm: interpolation between them costs well under 1%.
        assert consistent.depth_limit[i] == pytest.approx(exact.depth_limit[0], rel=5e-3)


@pytest.mark.slow
def test_refined_nodes_match_every_node_where_it_matters() -> None:
    """The refined boundary: with tolerance 0 every interval with a grid speed is halved
    down to the given nodes, so it is the all-node boundary exactly; with the sweep's
    tolerance it solves fewer nodes and stays within 1% of the exact per-speed limit at
    every grid speed checked (docs/theory.md §5)."""
    nodes = np.linspace(GRID[0], GRID[-1], 81)
    solved: list[int] = []

    def frf_over(s: np.ndarray) -> np.ndarray:
        solved.append(s.size)
        return SPINDLE.tool_frf(PID, W, s)

    every = speed_consistent_boundary(frf_over, nodes, W, CUT, 30, GRID)
    assert sum(solved) == 81
    solved.clear()
    zero = speed_consistent_boundary(frf_over, nodes, W, CUT, 30, GRID, refine=0.0)
    np.testing.assert_array_equal(zero.depth_limit, every.depth_limit)
    np.testing.assert_array_equal(zero.lobe, every.lobe)
    solved.clear()
    refined = speed_consistent_boundary(frf_over, nodes, W, CUT, 30, GRID, refine=CONSISTENT_REFINE)
    assert sum(solved) < 81
    for i in (3, 77, 150, 211, 333, 398):
        exact = lobe_boundary(
            zoa_lobes(SPINDLE.tool_frf(PID, W, GRID[i])[0], W, CUT, 30), GRID[i : i + 1]
        )
        assert refined.depth_limit[i] == pytest.approx(exact.depth_limit[0], rel=1e-2)


def _fixed_speed_sweep() -> lobes.SweepResult:
    text = QIAO.read_text().replace(
        "rotor_speeds_rpm: [0, 6000, 15000, spindle]", "rotor_speeds_rpm: [0, 6000, 15000]"
    )
    text = text.replace("points: 20000", "points: 8000")
    return lobes.run_sweep(lobes.build_problem(lobes.parse_config(text), QIAO.parent))


def _features(case: lobes.CaseResult) -> tuple[float, float]:
    """(absolute limit [m], speed of the highest interior pocket [rad/s])."""
    b = case.boundary
    peaks, _ = find_peaks(b.depth_limit)
    return float(b.depth_limit.min()), float(
        b.spindle_speed[peaks[np.argmax(b.depth_limit[peaks])]]
    )


def test_gyroscopics_move_lobes_down_and_left_less_under_modal_decoupling() -> None:
    # docs/theory.md §5 "which whirl chatters": the cut excites the backward tilt whirl, whose
    # frequency falls with speed, so lobes move to lower speed and lower depth; Qiao & Tang's (2020)
    # Fig. 6 reports the opposite. Modal decoupling with a stiffer, independent tilt mode
    # (400 Hz vs 238 Hz under PID) should shrink the move: that part of the paper we check.
    result = _fixed_speed_sweep()
    shifts = {}
    for controller in ("decentralized PID", "modal decoupling"):
        cases = {c.rotor_speed_label: c for c in result.cases if c.controller == controller}
        limit0, pocket0 = _features(cases["0"])
        limit6, pocket6 = _features(cases["6000"])
        limit15, pocket15 = _features(cases["15000"])
        assert limit15 < limit6 < limit0
        assert pocket15 < pocket6 < pocket0
        shifts[controller] = (limit15 / limit0 - 1, pocket15 / pocket0 - 1)
    pid, modal = shifts["decentralized PID"], shifts["modal decoupling"]
    assert abs(modal[0]) < abs(pid[0])
    assert abs(modal[1]) < abs(pid[1])


runner = CliRunner()


def _amb_config(tmp_path: Path, old: str = "", new: str = "") -> Path:
    text = QIAO.read_text()
    if old:
        assert old in text
        text = text.replace(old, new)
    text = text.replace("points: 20000", "points: 3000").replace("points: 2000}", "points: 300}")
    p = tmp_path / "amb.yaml"
    p.write_text(text)
    return p


@pytest.mark.slow
def test_amb_sweep_cli_writes_every_case(tmp_path: Path) -> None:
    out = tmp_path / "o"
    r = runner.invoke(app, ["sweep", str(_amb_config(tmp_path)), "--out", str(out), "-q"])
    assert r.exit_code == 0, r.output
    rows = (out / "boundary.csv").read_text().splitlines()
    assert rows[0] == "controller,rotor_speed_rpm,spindle_speed_rpm,b_lim_mm,chatter_freq_hz,lobe"
    labels = {tuple(line.split(",")[:2]) for line in rows[1:]}
    assert labels == {
        (c, s)
        for c in ("decentralized PID", "modal decoupling")
        for s in ("0", "6000", "15000", "spindle")
    }
    lobes_rows = (out / "lobes.csv").read_text().splitlines()[1:]
    assert {line.split(",")[1] for line in lobes_rows} == {"0", "6000", "15000"}


@pytest.mark.slow
def test_check_frf_campbell_commands(tmp_path: Path) -> None:
    cfg = _amb_config(tmp_path)
    r = runner.invoke(app, ["check", str(cfg)])
    assert r.exit_code == 0, r.output
    assert "modal decoupling at 15000 rpm" in r.stdout
    assert "ISO 14839-3" in r.stdout
    r = runner.invoke(app, ["frf", str(cfg), "--rotor-speed-rpm", "9000", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    header, *rows = (tmp_path / "frf.csv").read_text().splitlines()
    assert header.split(",")[:3] == ["controller", "rotor_speed_rpm", "frequency_hz"]
    assert {row.split(",")[1] for row in rows} == {"9000"}
    r = runner.invoke(app, ["campbell", str(cfg), "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    header, *rows = (tmp_path / "campbell.csv").read_text().splitlines()
    assert header == "controller,rotor_speed_rpm,mode,frequency_hz,damping_ratio,whirl"
    assert {row.split(",")[-1] for row in rows} == {"forward", "backward"}


AMB_BAD = {
    "bearings at one position": ("b_position_m: 0.15", "b_position_m: -0.15", "bearings"),
    "sensors coincide": (
        "    tool_position_m: 0.30",
        "    sensors: {a_position_m: 0.1, b_position_m: 0.1}\n    tool_position_m: 0.30",
        "structure.amb_spindle.sensors",
    ),
    "mass <= 0": ("mass_kg: 25.8", "mass_kg: 0", "structure.amb_spindle.rotor.mass_kg"),
    "inertia <= 0": (
        "polar_inertia_kgm2: 0.3388",
        "polar_inertia_kgm2: -1",
        "structure.amb_spindle.rotor.polar_inertia_kgm2",
    ),
    "ks <= 0": (
        "displacement_stiffness_n_per_m: 15.08e4",
        "displacement_stiffness_n_per_m: 0",
        "displacement_stiffness_n_per_m",
    ),
    "no controllers": ("controllers:\n", "old_controllers:\n", "old_controllers"),
    "duplicate names": ("name: modal decoupling", "name: decentralized PID", "controllers"),
    "unstable loop": (  # ki·kp = 37.7 × 3000 < ks: the magnets win
        "translation: {frequency_hz: 150, damping_ratio: 0.1}\n  - name",
        "{kp_a_per_m: 3000, kd_as_per_m: 60}\n  - name",
        "controllers.decentralized PID",
    ),
}


@pytest.mark.parametrize("case", sorted(AMB_BAD))
def test_bad_amb_config(tmp_path: Path, case: str) -> None:
    old, new, where = AMB_BAD[case]
    out = tmp_path / "o"
    r = runner.invoke(app, ["sweep", str(_amb_config(tmp_path, old, new)), "--out", str(out)])
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1
    assert where in lines[0]
    assert not out.exists()


def test_unstable_loop_names_speed_and_mode(tmp_path: Path) -> None:
    old, new, _ = AMB_BAD["unstable loop"]
    r = runner.invoke(app, ["check", str(_amb_config(tmp_path, old, new))])
    assert r.exit_code == 2
    assert "rpm: mode at" in r.stderr
    assert "Hz has damping ratio" in r.stderr


def test_sdm_on_the_amb_closed_loop_agrees_with_zoa_for_constant_directional_matrix() -> None:
    # Four teeth in slotting make A(t) constant (two teeth always in cut, docs/theory.md §5), so
    # the delay equation is time-invariant and ZOA is exact: SDM on the AMB closed loop
    # (controller states included) must agree with it up to its own discretization error
    # (fourth order with Richardson at 40 steps).
    from lobes.stability.sdm import Discretization, sdm_boundary

    slot = Cutting(teeth=4, kt=2173e6, kr=0.3, radial_immersion=1.0, milling="down")
    speeds = np.array([2500.0, 6000.0, 11000.0]) * RPM
    for ctrl in (PID, MODAL):
        ss = SPINDLE.state_space(ctrl, 6000 * RPM)
        sdm = sdm_boundary(ss, slot, speeds, 10e-3, Discretization(40))
        zoa = lobe_boundary(
            zoa_lobes(SPINDLE.tool_frf(ctrl, W, 6000 * RPM)[0], W, slot, 30), speeds
        )
        assert set(sdm.kind) == {"hopf"}
        assert np.allclose(sdm.depth_limit, zoa.depth_limit, rtol=1e-3)  # measured ≤ 1.2e-4


@pytest.mark.slow
def test_controller_option_selects_one_controller(tmp_path: Path) -> None:
    import csv

    config = str(Path(__file__).resolve().parents[1] / "configs" / "qiao2020_amb_spindle.yaml")
    cli = CliRunner()
    for command, table in (("frf", "frf.csv"), ("campbell", "campbell.csv")):
        out = tmp_path / command
        r = cli.invoke(
            app, [command, config, "--controller", "modal decoupling", "--out", str(out)]
        )
        assert r.exit_code == 0, r.output
        with (out / table).open() as f:
            assert {row["controller"] for row in csv.DictReader(f)} == {"modal decoupling"}
        r = cli.invoke(app, [command, config, "--controller", "PD", "--out", str(out)])
        assert r.exit_code == 2
        assert r.output.startswith("error: --controller: no controller named 'PD'")
    slot = str(Path(config).with_name("benchmark_1dof_slot.yaml"))
    r = cli.invoke(app, ["frf", slot, "--controller", "x", "--out", str(tmp_path / "s")])
    assert r.exit_code == 2
    assert "only an amb_spindle structure has controllers" in r.output
    assert not (tmp_path / "s").exists()


def test_check_lists_rotor_modes_apart_from_loop_roots() -> None:
    config = str(ROOT / "configs" / "qiao2020_design.yaml")
    r = CliRunner().invoke(app, ["check", config])
    assert r.exit_code == 0, r.output
    block = r.stdout.split("\ndecentralized PID at 1500 rpm\n")[1].split("\n\n")[0]
    lines = block.splitlines()
    assert lines[0] == "  rotor modes:"
    freqs = [float(x.split()[1]) for x in lines[2:] if x.split()[0].isdigit()]
    assert len(freqs) == 4
    assert freqs == sorted(freqs)
    assert max(freqs) < 1000
    loop = next(x for x in lines if "delay-approximation roots" in x)
    assert all(float(f) > 3000 for f in re.findall(r"(\d+) Hz", loop))


@pytest.mark.slow
def test_check_draws_the_loop_only_when_asked(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    cfg = _amb_config(tmp_path)
    run = tmp_path / "run"
    run.mkdir()
    monkeypatch.chdir(run)
    r = runner.invoke(app, ["check", str(cfg)])
    assert r.exit_code == 0, r.output
    assert not list(run.iterdir())  # without --out, nothing is written
    assert not (tmp_path / "out").exists()
    r = runner.invoke(app, ["check", str(cfg), "--out", str(tmp_path / "d")])
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in (tmp_path / "d").iterdir()) == ["check.png"]
    assert (tmp_path / "d" / "check.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "check.png" in r.stdout


def test_check_curves_peak_where_the_check_report_says() -> None:
    # Two routes to the peak |S|: check_report's 6001-point sensitivity_peaks, and the
    # curves check.png draws (1201 points over the same band, every fifth of the 6001).
    from lobes.reports import check_curves, check_report

    text = QIAO.read_text().replace("points: 20000", "points: 500")
    model = lobes.build_problem(lobes.parse_config(text), QIAO.parent)
    curves = check_curves(model)
    reports = check_report(model, whirl=False)
    assert curves.sensitivity.shape == (2, len(reports) // 2, 1201, 4)
    for rep in reports:
        c = curves.controllers.index(rep.controller)
        k = int(np.flatnonzero(curves.rotor_speed == rep.rotor_speed)[0])
        peak = curves.sensitivity[c, k].max(axis=0)
        np.testing.assert_allclose(peak, rep.sensitivity_peak, rtol=0.02)
        assert np.all(peak <= rep.sensitivity_peak * (1 + 1e-9))  # the finer grid finds more
