"""The verdict of `lobes verify` (lobes.sim.milling_verdict) against the SDM boundary, from far
below it to far above it, on the 1-DOF benchmarks (Insperger & Stépán 2004;
configs/benchmark_1dof_slot.yaml and configs/benchmark_1dof_ae005.yaml)."""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import lobes
from lobes.cli import app
from lobes.cutting import Cutting
from lobes.problem import Problem, SweepSettings
from lobes.sim.milling import MillingSimulation
from lobes.sim.milling_verdict import DIVERGED_DEFLECTION
from lobes.sim.verify import verify_point
from lobes.stability.sdm import Discretization, sdm_boundary, spectral_radius
from lobes.structures import ModalStructure, Mode
from lobes.units import HZ, MM, RPM

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
runner = CliRunner()

# Order of the verdicts along the depth: a deeper cut is never judged better.
RANK = {"stable": 0, "chatter": 1, "diverged": 2}
FACTORS = (0.1, 0.5, 0.85, 1.15, 1.5, 3.0, 10.0, 30.0, 100.0)


def _problem(name: str) -> Problem:
    cfg, base = lobes.load_config(CONFIGS / name)
    return lobes.build_problem(cfg, base)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("config", "speed_rpm", "kind"),
    [
        ("benchmark_1dof_slot.yaml", 5000.0, "hopf"),
        ("benchmark_1dof_slot.yaml", 10000.0, "hopf"),
        ("benchmark_1dof_slot.yaml", 16000.0, "hopf"),
        ("benchmark_1dof_slot.yaml", 21000.0, "flip"),
        # ZOA misses the flip lobe here: it puts the limit at 11 mm, SDM at 5.5 mm
        ("benchmark_1dof_ae005.yaml", 16000.0, "flip"),
        ("benchmark_1dof_ae005.yaml", 21000.0, "hopf"),
    ],
)
def test_verdict_is_monotone_in_depth_about_the_sdm_limit(
    config: str, speed_rpm: float, kind: str
) -> None:
    # Truth: the SDM limit (an independent, linear route). At 0.85× it a transient shrinks by
    # as little as 1.3 % per tooth period (ρ = 0.987), so the run is long enough to settle it
    # within 5 % of the forced response; far above it the teeth leave the cut and bound the
    # vibration, which must still be chatter, until the model itself runs away ('diverged').
    problem = _problem(config)
    omega = speed_rpm * RPM
    ss = problem.cases[0].at(0.0).state_space()
    b = sdm_boundary(ss, problem.cutting, np.array([omega]), 0.05, Discretization(60))
    assert b.kind[0] == kind
    limit = float(b.depth_limit[0])
    verdicts = []
    for factor in FACTORS:
        sim = verify_point(problem, omega, factor * limit, revolutions=150).simulation
        verdicts.append(sim.verdict)
        if factor <= 0.85:
            assert sim.verdict == "stable", (factor, sim.verdict, sim.unsettled)
        else:
            assert sim.verdict in ("chatter", "diverged"), (factor, sim.verdict)
    ranks = [RANK[v] for v in verdicts]
    assert ranks == sorted(ranks), verdicts
    assert verdicts[-1] == "diverged"


def test_far_beyond_the_boundary_the_run_stops_as_diverged_without_overflow() -> None:
    # 50 mm at 10000 rpm is 160× the slotting limit: inside the first tooth pass the cutting
    # force pulls the tool into the cut faster than the structure can hold it.
    problem = _problem("benchmark_1dof_slot.yaml")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning from an overflow
        res = verify_point(problem, 10000 * RPM, 50 * MM, revolutions=8)
    sim = res.simulation
    assert sim.verdict == "diverged"
    assert sim.verdict_label == "diverged"
    assert np.isnan(sim.chatter_freq)
    assert np.isfinite(sim.displacement).all()
    assert np.isfinite(sim.force).all()
    # stopped at the first sample beyond the bound, well before the 8 revolutions asked
    peak = np.abs(sim.displacement).max(axis=1)
    assert peak[-1] > DIVERGED_DEFLECTION
    assert np.all(peak[:-1] <= DIVERGED_DEFLECTION)
    assert sim.time[-1] < 8 * 60 / 10000
    assert sim.time.shape == (sim.displacement.shape[0],) == (sim.force.shape[0],)
    assert any("tool deflection reaches" in w for w in res.warnings)


@pytest.mark.slow
def test_bursts_bounded_by_leaving_the_cut_are_chatter(tmp_path: Path) -> None:
    # 6 mm at 10000 rpm, 20× the limit: the vibration grows to ±7 mm, throws the tool out of
    # the cut, decays, and starts again when the feed brings the tool back. Bounded, never
    # settled: chatter, near the mode (922 Hz), and the figure says so.
    out = tmp_path / "v"
    r = runner.invoke(app, ["verify", str(CONFIGS / "benchmark_1dof_slot.yaml"),
                            "--spindle-speed-rpm", "10000", "--depth-mm", "6",
                            "--out", str(out), "--quiet"])  # fmt: skip
    assert r.exit_code == 0, r.output
    line = r.stdout.splitlines()[0]
    assert line.startswith("verdict: chatter at ")
    assert 850 < float(line.split(" at ")[1].split()[0]) < 1000
    res = verify_point(_problem("benchmark_1dof_slot.yaml"), 10000 * RPM, 6 * MM)
    sim = res.simulation
    assert sim.verdict == "chatter"
    assert sim.non_harmonic > 2
    from lobes.plot import verify_figure

    fig = verify_figure(sim, 2, 10000 * RPM, "t")
    time_ax, spec_ax = fig.axes[:2]
    assert time_ax.get_title() == f"t: {sim.verdict_label}"
    assert "[µm]" in spec_ax.get_ylabel()
    assert "tool displacement" in spec_ax.get_title()
    # dense samples: the range over each tooth period as a band, no line through 7681 points
    assert time_ax.collections
    assert all(line.get_xdata().size < sim.time.size for line in time_ax.get_lines())


def test_a_converging_cut_is_not_settled_and_the_suggested_run_settles_it() -> None:
    # 0.85× the SDM limit at 16000 rpm: ρ = 0.985 per tooth period, so 40 revolutions leave
    # the samples about a fifth of the forced response away from the fixed point; the run
    # length the verdict suggests, from its own decay rate, settles them.
    problem = _problem("benchmark_1dof_slot.yaml")
    omega = 16000 * RPM
    ss = problem.cases[0].at(0.0).state_space()
    limit = sdm_boundary(ss, problem.cutting, np.array([omega]), 0.05).depth_limit[0]
    short = verify_point(problem, omega, 0.85 * limit, revolutions=40).simulation
    assert short.verdict == "not settled"
    assert short.unsettled > 0.05
    assert short.out_of_cut == 0.0
    assert 0.97 < short.decay < 1
    suggested = int(np.ceil(short.settle_revolutions))
    assert 40 < suggested < 200
    long = verify_point(problem, omega, 0.85 * limit, revolutions=suggested).simulation
    assert long.verdict == "stable"
    assert long.unsettled <= 0.05


@pytest.mark.slow
def test_below_the_lobes_the_absolute_limit_is_reported(tmp_path: Path) -> None:
    # At 100 rpm the 30 lobes of the config end far above the speed; the absolute limit is
    # the 1-DOF closed form min b = 8kζ(1+ζ)/(N·Kt·Kr) (Altintas 2000), 0.298 mm.
    problem = _problem("benchmark_1dof_slot.yaml")
    k, zeta, teeth, kt, kr = 1.34005e6, 0.011, 2, 6e8, 0.333333333333
    closed = 8 * k * zeta * (1 + zeta) / (teeth * kt * kr)
    res = verify_point(problem, 100 * RPM, 0.1 * MM, revolutions=4)
    assert res.predicted_depth == float("inf")
    assert res.absolute_depth == pytest.approx(closed, rel=1e-3)
    r = runner.invoke(app, ["verify", str(CONFIGS / "benchmark_1dof_slot.yaml"),
                            "--spindle-speed-rpm", "100", "--depth-mm", "0.1",
                            "--revolutions", "4", "--out", str(tmp_path), "--quiet"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "no limit in the searched range" not in r.stdout
    assert (
        "the 30 lobes computed (sweep.lobes) do not reach 100 rpm; the absolute limit, "
        f"stable at any speed, is {closed / MM:.4g} mm; asked depth is "
        f"{0.1 * MM / res.absolute_depth:.3g}× that"
    ) in r.stdout


def _with(tmp_path: Path, name: str, cutting: str = "", sweep: str = "") -> Path:
    text = (CONFIGS / name).read_text()
    text = text.replace("  milling: down\n", "  milling: down\n" + cutting, 1)
    text = text.replace("sweep:\n", "sweep:\n" + sweep, 1)
    path = tmp_path / "c.yaml"
    path.write_text(text)
    return path


FEATURES = [
    "  helix_angle_deg: 30\n  tool_diameter_mm: 16\n",
    "  pitch_angles_deg: [170, 190]\n",
    "  runout_um: [0, 5]\n  tool_diameter_mm: 16\n  feed_per_tooth_mm: 0.1\n",
]


@pytest.mark.parametrize("cutting", FEATURES)
@pytest.mark.slow
def test_verify_predicts_a_cut_feature_by_the_sdm_of_the_sweep(tmp_path, cutting) -> None:
    # The zero-order average cannot see a helix, variable pitch or runout; `lobes verify`
    # predicts by the SDM that models them, the limit that `lobes sweep` with sweep.method
    # sdm finds at that speed (same steps, depth range and dominant frequency).
    path = _with(tmp_path, "benchmark_1dof_slot.yaml", cutting)
    r = runner.invoke(app, ["verify", str(path), "--spindle-speed-rpm", "10000",
                            "--depth-mm", "0.1", "--revolutions", "8", "--out",
                            str(tmp_path / "out"), "--quiet"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert r.stdout.startswith("verdict: ")
    assert "note: the predicted boundary is" not in r.stdout
    problem = lobes.build_problem(*lobes.load_config(path), command="verify")
    one = problem.with_(spindle_speed=np.array([10000 * RPM]))
    sdm = lobes.run_sweep(one, method="sdm").cases[0].boundary.depth_limit[0]
    assert f"predicted boundary (semi-discretization) at 10000 rpm: {sdm / MM:.4g} mm" in r.stdout
    res = verify_point(problem, 10000 * RPM, 0.1 * MM, revolutions=4)
    assert res.predicted_by == "semi-discretization"
    assert res.predicted_depth == pytest.approx(sdm, rel=1e-12)


def test_straight_teeth_stay_predicted_by_the_zero_order_lobes() -> None:
    problem = _problem("benchmark_1dof_slot.yaml")
    res = verify_point(problem, 10000 * RPM, 0.1 * MM, revolutions=4)
    zoa = lobes.run_sweep(problem.with_(spindle_speed=np.array([10000 * RPM])), method="zoa")
    assert res.predicted_by == "zero-order"
    assert res.predicted_depth == zoa.cases[0].boundary.depth_limit[0]
    assert res.notes == ()


def test_a_helix_with_process_damping_keeps_the_zero_order_prediction_and_says_so(
    tmp_path,
) -> None:
    # The several-delay SDM has no process damping: the prediction is the zero-order one with
    # it, whose average a helix leaves unchanged, and the note says what it leaves out.
    cutting = FEATURES[0] + "  process_damping_n_per_m: 1.0e5\n"
    path = _with(tmp_path, "benchmark_1dof_slot.yaml", cutting)
    problem = lobes.build_problem(*lobes.load_config(path), command="verify")
    res = verify_point(problem, 10000 * RPM, 0.1 * MM, revolutions=4)
    assert res.predicted_by == "zero-order"
    assert res.notes == (
        "the predicted boundary is zero-order's for straight teeth at uniform pitch: it "
        "leaves out the helix, which the simulation has",
    )


@pytest.mark.slow
def test_a_cut_feature_under_speed_variation_is_predicted_at_constant_speed(tmp_path) -> None:
    # The speed-variation map takes straight teeth only: with a helix the prediction is the
    # SDM at the mean speed, and the note names the variation it leaves out.
    sweep = "  spindle_speed_variation: {amplitude_ratio: 0.1, frequency_ratio: 0.1}\n"
    path = _with(tmp_path, "benchmark_1dof_slot.yaml", FEATURES[0], sweep)
    problem = lobes.build_problem(*lobes.load_config(path), command="verify")
    res = verify_point(problem, 10000 * RPM, 0.1 * MM, revolutions=4)
    constant = verify_point(
        problem.with_(speed_variation=None), 10000 * RPM, 0.1 * MM, revolutions=4
    )
    assert res.predicted_by == "semi-discretization"
    assert res.predicted_depth == constant.predicted_depth
    assert (
        "the predicted boundary is semi-discretization's at constant speed: it leaves out the "
        "speed variation, which the simulation has"
    ) in res.notes


def test_no_sdm_limit_in_the_searched_range_is_said_so(tmp_path) -> None:
    # A search range far below the limit: the SDM certifies the cut stable up to it.
    path = _with(tmp_path, "benchmark_1dof_slot.yaml", FEATURES[0], "  depth_max_mm: 0.05\n")
    r = runner.invoke(app, ["verify", str(path), "--spindle-speed-rpm", "10000",
                            "--depth-mm", "0.01", "--revolutions", "4", "--out",
                            str(tmp_path / "out"), "--quiet"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert (
        "predicted boundary (semi-discretization) at 10000 rpm: no limit up to 0.05 mm "
        "(sweep.depth_max_mm)"
    ) in r.stdout


@pytest.mark.slow
def test_verify_under_speed_variation_predicts_by_the_ssv_map(tmp_path) -> None:
    # Truth: the SSV semi-discretization at the speed (lobes.stability.ssv), which the
    # verdict brackets at 0.9x (stable) and 1.1x (chatter) of it.
    sweep = "  spindle_speed_variation: {amplitude_ratio: 0.1, frequency_ratio: 0.1}\n"
    path = _with(tmp_path, "benchmark_1dof_slot.yaml", sweep=sweep)
    path.write_text(path.read_text().replace("method: zoa", "method: sdm"))
    problem = lobes.build_problem(*lobes.load_config(path), command="verify")
    predicted = verify_point(problem, 6000 * RPM, 0.5 * MM, revolutions=4).predicted_depth
    for factor, verdict in ((0.9, "stable"), (1.1, "chatter")):
        r = runner.invoke(app, ["verify", str(path), "--spindle-speed-rpm", "6000",
                                "--depth-mm", f"{factor * predicted / MM:.6f}", "--out",
                                str(tmp_path / "out"), "--quiet"])  # fmt: skip
        assert r.exit_code == 0, r.output
        assert r.stdout.startswith(f"verdict: {verdict}")
        assert "predicted boundary (semi-discretization with speed variation)" in r.stdout
        assert "note: the run was lengthened to 160 revolutions" in r.stdout


# Each cut feature on one mode in x (the 1-DOF benchmark's, 5× stiffer for the helix so
# that its limit, about 13 mm, spans a lag of 0.96 rad along the edge), at a speed where the
# feature moves the SDM limit by more than the ±10 % band checked: the straight, uniform,
# runout-free cutter's limit lies below 0.9× the feature's (asserted), so a verdict that
# ignored the feature would chatter there.
_MODE = Mode(2 * np.pi * 922.0, 0.011, 1.34005e6)
_D = 0.016
FEATURE_CASES = {
    # 30° helix, 16 mm tool, a_e/D 0.5 at 16000 rpm: a flip lobe, 13.36 mm against 10.36 mm
    "helix": (
        ModalStructure(modes_x=(dataclasses.replace(_MODE, stiffness=5 * _MODE.stiffness),)),
        Cutting(2, 6e8, 1 / 3, 0.5, "down", tool_diameter=_D, helix_angle=np.radians(30.0)),
        16000.0,
        60,
    ),
    # pitch 160/200° in slotting at 16000 rpm: 0.93 mm against 0.32 mm
    "pitch": (
        ModalStructure(modes_x=(_MODE,)),
        Cutting(2, 6e8, 1 / 3, 1.0, "down", pitch_angles=tuple(np.radians([160.0, 200.0]))),
        16000.0,
        200,
    ),
    # runout 0/10 µm at f_z 0.05 mm, a_e/D 0.5 at 20000 rpm: the first tooth leaves the last
    # 13 % of the arc (its chip 50 sin φ − 10 µm against the second's surface), 0.805 mm
    # against 0.720 mm
    "runout": (
        ModalStructure(modes_x=(_MODE,)),
        Cutting(
            2, 6e8, 1 / 3, 0.5, "down", tool_diameter=_D, runout=(0.0, 10e-6), feed_per_tooth=5e-5
        ),
        20000.0,
        300,
    ),
}


@pytest.mark.slow
@pytest.mark.parametrize("feature", list(FEATURE_CASES))
def test_verdict_brackets_the_sdm_limit_of_each_cut_feature(feature: str) -> None:
    # Two independent routes: the time-domain march (axial slices, each tooth at its own
    # angle and radius against the surface actually left, teeth leaving the cut) and the
    # several-delay SDM (docs/theory.md §6, §7). Stable at 0.9×, chatter at 1.1× the SDM
    # limit, and below it the samples decay at the SDM's leading multiplier per period.
    structure, cutting, rpm, revolutions = FEATURE_CASES[feature]
    omega = rpm * RPM
    problem = Problem.single(
        structure, cutting, np.array([omega]), np.linspace(600, 1600, 4000) * HZ,
        settings=SweepSettings(depth_max=0.05),
    )  # fmt: skip
    ss, sdm = structure.state_space(), Discretization(160)  # the steps `verify` uses
    limit = float(sdm_boundary(ss, cutting, np.array([omega]), 0.05, sdm).depth_limit[0])
    plain = dataclasses.replace(cutting, helix_angle=0.0, pitch_angles=None, runout=None)
    straight = float(sdm_boundary(ss, plain, np.array([omega]), 0.05, sdm).depth_limit[0])
    assert straight < 0.9 * limit
    rho, _ = spectral_radius(ss, cutting, omega, 0.9 * limit, sdm)
    for factor, verdict in ((0.9, "stable"), (1.1, "chatter")):
        res = verify_point(problem, omega, factor * limit, revolutions=revolutions)
        assert res.predicted_by == "semi-discretization"
        assert res.predicted_depth == pytest.approx(limit, rel=1e-4)
        sim = res.simulation
        assert sim.verdict == verdict, (factor, sim.verdict, sim.decay, sim.unsettled)
        if verdict == "stable":
            assert sim.decay == pytest.approx(rho, abs=0.01)


def _tooth_to_tooth(sim: MillingSimulation) -> float:
    """Largest |x(t) − x(t − T)| [m] over the last four revolutions of a 2-tooth run."""
    m, x = sim.steps_per_tooth, sim.displacement[:, 0]
    last = x[x.size - 1 - 8 * m : x.size - 1]
    return float(np.abs(last[m:] - last[:-m]).max())


@pytest.mark.slow
def test_runout_boundary_departs_where_a_spindle_harmonic_meets_the_mode() -> None:
    # The linear boundary with runout takes the engagement of a rigid tool (docs/theory.md
    # §10). Runout forces the tool once per revolution; at 18000 rpm its third harmonic,
    # 900 Hz, sits on the 922 Hz mode, and regeneration doubles it (1.5 vibrations per tooth
    # period): at half the linear limit the forced tooth-to-tooth difference is many times
    # the 10 µm runout, so the forced response alone lifts teeth out of the cut and the run
    # chatters below the linear limit. At 20000 rpm (the case above) it stays near the runout.
    structure, cutting, _, revolutions = FEATURE_CASES["runout"]
    ss = structure.state_space()
    runout = 10e-6
    diffs = {}
    for rpm, factor in ((18000.0, 0.5), (20000.0, 0.9)):
        omega = rpm * RPM
        limit = float(
            sdm_boundary(ss, cutting, np.array([omega]), 0.05, Discretization(160)).depth_limit[0]
        )
        problem = Problem.single(
            structure, cutting, np.array([omega]), np.linspace(600, 1600, 4000) * HZ
        )
        sim = verify_point(problem, omega, factor * limit, revolutions=revolutions).simulation
        assert sim.verdict == "stable", (rpm, sim.verdict)
        diffs[rpm] = _tooth_to_tooth(sim)
        if rpm == 18000.0:
            deeper = verify_point(problem, omega, 0.9 * limit, revolutions=revolutions)
            assert deeper.simulation.verdict == "chatter"
    assert diffs[18000.0] > 5 * runout
    assert diffs[20000.0] < 1.5 * runout
