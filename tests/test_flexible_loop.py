"""The AMB loop closed on a flexible rotor (docs/theory.md §9).

Each test names its reference: the rigid spindle as the stiff limit, the closed loop's own
state space, an independent python-control interconnection of plant and controller, and
the gyroscopic split of a bending pair.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from typer.testing import CliRunner

from lobes.amb.bearings import Bearings
from lobes.amb.controllers import DecentralizedPID, ModalDecoupling
from lobes.amb.flexible import FlexibleRotor, reduce
from lobes.amb.shaft import Disk, Material, Section, build_shaft
from lobes.amb.spindle import AmbSpindle
from lobes.cli import app
from lobes.cutting import Cutting
from lobes.errors import UnstableLoopError
from lobes.stability.zoa import zoa_lobes

HZ = 2 * np.pi
RPM = 2 * np.pi / 60
FLEXIBLE = Path(__file__).resolve().parents[1] / "configs" / "qiao2020_flexible.yaml"
runner = CliRunner()

# configs/qiao2020_flexible.yaml's rotor: Qiao & Tang's (2020) rigid rotor as a tube shaft
# and one disk, centre of mass at the shaft's origin to 4e-5 m
SECTIONS = [
    Section(-0.16, -0.05, 0.050, 0.042),
    Section(-0.05, 0.05, 0.090, 0.040),
    Section(0.05, 0.30, 0.050, 0.042),
]
DISKS = [Disk(-0.0072, 20.159, 0.1712, 0.3331)]
BEARING_A, BEARING_B, TOOL = -0.15, 0.15, 0.30
KS, KI = 15.08e4, 37.7


def _rotor(stiffer: float = 1.0) -> FlexibleRotor:
    mat = Material(2.1e11 * stiffer, 7850.0, 0.3)
    stations = [BEARING_A, BEARING_B, TOOL]
    shaft = build_shaft(mat, SECTIONS, DISKS, stations)
    return reduce(shaft, HZ * 5000, 0.005, load_positions=stations)


def _spindles(
    stiffer: float = 1.0, delay: float = 50e-6, sensors: tuple[float, float] | None = None
) -> tuple[AmbSpindle, AmbSpindle]:
    """(flexible, rigid) spindles of the same mass properties, bearings, sensors and tool:
    the flexible one's positions along the shaft, the rigid one's from the centre of mass."""
    rotor = _rotor(stiffer)
    sa, sb = sensors or (BEARING_A, BEARING_B)

    def z(s: float) -> float:
        return float(rotor.rotor_frame(s))

    hw = (HZ * 3000, HZ * 10000, delay)
    flex = AmbSpindle(rotor, Bearings(BEARING_A, BEARING_B, KS, KI), sa, sb, TOOL, *hw)
    rigid_bearings = Bearings(z(BEARING_A), z(BEARING_B), KS, KI)
    rigid = AmbSpindle(rotor.rigid_rotor(), rigid_bearings, z(sa), z(sb), z(TOOL), *hw)
    return flex, rigid


def _pid(spindle: AmbSpindle, f_hz: float = 150.0, zeta: float = 0.1) -> DecentralizedPID:
    return DecentralizedPID.from_translation_target(
        spindle.rigid_rotor, spindle.rigid_bearings(), HZ * f_hz, zeta
    )


def _soft(spindle: AmbSpindle) -> DecentralizedPID:
    """configs/qiao2020_flexible.yaml's controller, stable on the flexible rotor."""
    return DecentralizedPID.from_translation_target(
        spindle.rigid_rotor, spindle.rigid_bearings(), HZ * 15, 0.1, 0.0, HZ * 300
    )


def _matched(a: np.ndarray, b: np.ndarray) -> float:
    """Largest relative distance between two sets of roots, paired one to one."""
    cost = np.abs(a[:, None] - b[None, :]) / np.maximum(np.abs(b[None, :]), 1.0)
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max())


# ---------------------------------------------------------------- the stiff limit


def test_stiff_shaft_recovers_the_rigid_spindle_frf_zoa_limit_and_modes():
    # E × 1e4 puts the first bending mode at ~78 kHz, far above the loop: in the AMB band
    # (10 Hz–1 kHz) the flexible spindle must be the rigid one, for both controllers. What
    # is left is the shaft's static compliance, so the difference falls as 1/E.
    w = HZ * np.geomspace(10, 1000, 400)
    speeds = np.array([0.0, 15000 * RPM])
    cutting = Cutting(4, 2173e6, 0.3, 1.0, "down")
    worst = {}
    for stiffer in (1e4, 1e5):
        flex, rigid = _spindles(stiffer=stiffer)
        modal = ModalDecoupling.from_targets(rigid.rigid_rotor, (HZ * 150, 0.1), (HZ * 400, 0.1))
        for name, ctrl in (("pid", _pid(rigid)), ("modal", modal)):
            g_flex = flex.tool_frf(ctrl, w, speeds)
            g_rigid = rigid.tool_frf(ctrl, w, speeds)
            diff = np.linalg.norm(g_flex - g_rigid, axis=(2, 3))
            size = np.linalg.norm(g_rigid, axis=(2, 3))
            worst[stiffer, name] = float((diff / size).max())
            if stiffer > 1e4:
                continue
            # against the band's largest receptance: 2e-4 (PID), 6e-4 (modal)
            assert (diff / size.max(axis=1, keepdims=True)).max() < 1e-3
            for k in range(speeds.size):
                b_flex = np.nanmin(zoa_lobes(g_flex[k], w, cutting, 1).depth_limit)
                b_rigid = np.nanmin(zoa_lobes(g_rigid[k], w, cutting, 1).depth_limit)
                assert b_flex == pytest.approx(b_rigid, rel=1e-3)
                got = flex.closed_loop_modes(ctrl, float(speeds[k]))
                ref = rigid.closed_loop_modes(ctrl, float(speeds[k]))
                band, ref_band = (
                    got.natural_frequency < HZ * 1000,
                    ref.natural_frequency < HZ * 1000,
                )
                assert not got.bending[band].any()
                assert band.sum() == ref_band.sum()
                assert _matched(got.eigenvalue[band], ref.eigenvalue[ref_band]) < 1e-3
    for name in ("pid", "modal"):
        # point by point 1.1e-3 (PID, at 1 kHz) and 2.0e-3 (modal, at 188 Hz, beside a
        # zero of the receptance), converging as 1/E
        assert worst[1e4, name] < 3e-3
        assert worst[1e5, name] == pytest.approx(worst[1e4, name] / 10, rel=0.05)
    # the real shaft is not rigid in that band: the comparison can fail
    soft, rigid = _spindles()
    g_soft = soft.tool_frf(_soft(rigid), w, 0.0)
    g_ref = rigid.tool_frf(_soft(rigid), w, 0.0)
    err = np.linalg.norm(g_soft - g_ref, axis=(2, 3)) / np.linalg.norm(g_ref, axis=(2, 3))
    assert err.max() > 1e-2


# ---------------------------------------------------------------- three routes, one FRF


def test_solved_frf_equals_the_state_space_frf():
    # no delay: the state space is exact (no Padé), so C (iωI − A)⁻¹ B must be the n×n
    # solve of Z(iω), non-collocated sensors included
    flex, _ = _spindles(delay=0.0, sensors=(-0.16, 0.17))
    ctrl = _soft(flex)
    w = HZ * np.linspace(5.0, 5000.0, 300)
    for spin in (0.0, 12000 * RPM):
        ss = flex.state_space(ctrl, spin)
        n = ss.a.shape[0]
        x = np.linalg.solve(1j * w[:, None, None] * np.eye(n) - ss.a, ss.b.astype(complex))
        from_ss = ss.c @ x
        solved = flex.point_frf(ctrl, w, spin, TOOL, TOOL)[0]
        assert np.abs(from_ss - solved).max() < 1e-9 * np.abs(solved).max()
        fast = flex.tool_frf(ctrl, w, spin)[0]  # the closed loop's pole-residue form
        assert np.abs(fast - solved).max() < 1e-9 * np.abs(solved).max()


def test_station_closure_with_delay_equals_the_full_solve():
    # with a loop delay the tool FRF closes the structure's pole-residue receptances at
    # the stations; the n×n solve of Z(iω) with e^{−iωτ} is the reference
    flex, _ = _spindles(sensors=(-0.16, 0.17))
    ctrl = _soft(flex)
    w = HZ * np.concatenate([[0.0], np.linspace(5.0, 5000.0, 400)])
    speeds = np.array([0.0, 8000 * RPM, 16000 * RPM])
    fast = flex.tool_frf(ctrl, w, speeds)
    solved = flex.point_frf(ctrl, w, speeds, TOOL, TOOL)
    assert np.abs(fast - solved).max() < 1e-9 * np.abs(solved).max()


# ---------------------------------------------------------------- an independent loop


def test_python_control_interconnection_reproduces_the_closed_loop_poles():
    # Build the plant from the reduced rotor's matrices alone, the hardware and the PID as
    # transfer functions, and close them with python-control: its poles are the spindle's.
    control = pytest.importorskip("control")
    flex, _ = _spindles(sensors=(-0.16, 0.17))
    rotor = flex.rotor
    pid = DecentralizedPID(2.0e4, 10.0, 5.0e3, HZ * 300)
    order = 2
    spin = 9000 * RPM
    n = rotor.n_coordinates
    m_inv = np.linalg.inv(rotor.mass_matrix())
    pb = np.vstack([rotor.point_map(BEARING_A)[0], rotor.point_map(BEARING_B)[0]])
    pb = np.vstack([pb, rotor.point_map(BEARING_A)[1], rotor.point_map(BEARING_B)[1]])
    ps = np.vstack([rotor.point_map(-0.16)[0], rotor.point_map(0.17)[0]])
    ps = np.vstack([ps, rotor.point_map(-0.16)[1], rotor.point_map(0.17)[1]])
    a = np.block(
        [
            [np.zeros((n, n)), np.eye(n)],
            [
                -m_inv @ (rotor.modal_stiffness - KS * pb.T @ pb),
                -m_inv @ (rotor.modal_damping + spin * rotor.modal_gyroscopic),
            ],
        ]
    )
    b = np.vstack([np.zeros((n, 4)), m_inv @ pb.T * KI])
    plant = control.ss(a, b, np.hstack([ps, np.zeros((4, n))]), np.zeros((4, 4)))
    s = control.tf("s")
    wa, ws, wd = HZ * 3000, HZ * 10000, HZ * 300
    num, den = control.pade(50e-6, order)
    # in series as state spaces (polynomial products would lose the poles' accuracy)
    per_axis = (
        control.ss(pid.kp + pid.ki / s + pid.kd * s / (1 + s / wd))
        * control.ss(wa / (s + wa))
        * control.ss(ws / (s + ws))
        * control.ss(control.tf(num, den))
    )
    ctrl = control.append(*[per_axis] * 4)
    loop = control.feedback(plant, ctrl, sign=-1)
    ref = np.asarray(loop.poles())
    got = flex.poles(pid, spin, pade_order=order)[0]
    assert got.size == ref.size
    assert _matched(got, ref) < 1e-6


# ---------------------------------------------------------------- classes and whirl


def test_campbell_forward_whirl_of_the_first_bending_mode_rises_with_speed():
    # a spinning shaft splits each bending pair: forward whirl stiffens with Ω, backward
    # softens (the gyroscopic moment of the disk and the sections, docs/theory.md §9)
    flex, _ = _spindles()
    ctrl = _soft(flex)
    speeds = np.linspace(0, 16000, 9) * RPM
    cb = flex.campbell(ctrl, speeds)
    assert cb.bending is not None
    first = (cb.natural_frequency > HZ * 600) & (cb.natural_frequency < HZ * 1000) & cb.bending
    assert np.all(first.sum(axis=1) == 2)  # one forward, one backward at every speed
    fwd = np.array([cb.frequency[k][first[k] & (cb.whirl[k] == "forward")][0] for k in range(9)])
    bwd = np.array([cb.frequency[k][first[k] & (cb.whirl[k] == "backward")][0] for k in range(9)])
    assert np.all(np.diff(fwd[1:]) > 0)
    assert fwd[-1] > fwd[0] + HZ * 50
    assert np.all(np.diff(bwd[1:]) < 0)
    assert bwd[-1] < bwd[0] - HZ * 10
    # the rigid-body modes are the main class, and nothing above the model's band is kept
    assert not cb.bending[cb.natural_frequency < HZ * 100].any()
    assert np.nanmax(cb.natural_frequency) <= flex.rotor.max_frequency


def test_bending_class_is_the_bending_share_of_the_mass_normalised_displacements():
    flex, _ = _spindles()
    ctrl = _soft(flex)
    md = flex.closed_loop_modes(ctrl, 0.0)
    scale = flex.rotor.mass_normalising_scale()
    for k in range(md.eigenvalue.size):
        u = np.abs(scale * md.shape[k]) ** 2
        assert md.bending_share[k] == pytest.approx(u[4:].sum() / u.sum(), abs=1e-9)
    # the suspension modes near 15 Hz are main class, the 777 Hz pair bending
    assert not md.bending[md.natural_frequency < HZ * 100].any()
    assert md.bending[(md.natural_frequency > HZ * 700) & (md.natural_frequency < HZ * 900)].all()


def test_rigid_controller_is_unstable_on_the_flexible_rotor_at_its_bending_modes():
    # the rigid model's PID (150 Hz, ζ = 0.1, pure derivative) with 3 kHz amplifier, 10 kHz
    # sensors and 50 µs delay: ~115° of lag at 3 kHz turns its derivative into a negative
    # damper of the bending modes there (docs/theory.md §9)
    flex, rigid = _spindles()
    ctrl = _pid(rigid)
    rigid.check_stable(ctrl, [0.0, 16000 * RPM], "PID")  # fine on the rigid rotor
    with pytest.raises(UnstableLoopError, match=r"bending mode at 3[0-9]{3}\.\d Hz"):
        flex.check_stable(ctrl, [0.0, 16000 * RPM], "PID")


# ---------------------------------------------------------------- the command line


def _config(tmp_path: Path, old: str, new: str) -> Path:
    text = FLEXIBLE.read_text()
    assert old in text
    path = tmp_path / "c.yaml"
    path.write_text(text.replace(old, new, 1))
    return path


def test_sweep_refuses_a_controller_unstable_on_the_flexible_rotor(tmp_path):
    cfg = _config(
        tmp_path,
        "  - name: soft PID\n    decentralized:\n      translation: {frequency_hz: 15, "
        "damping_ratio: 0.1}\n      derivative_filter_hz: 300",
        "  - name: stiff PID\n    decentralized:\n      translation: {frequency_hz: 150, "
        "damping_ratio: 0.1}",
    )
    out = tmp_path / "o"
    r = runner.invoke(app, ["sweep", str(cfg), "--out", str(out), "--quiet"])
    assert r.exit_code == 2
    assert r.output.count("\n") == 1
    assert r.output.startswith("error: controllers.stiff PID: closed loop unstable at ")
    assert " rpm: bending mode at 3" in r.output
    assert "Hz has damping ratio -" in r.output
    assert not out.exists()


@pytest.mark.slow
def test_check_reports_closed_loop_modes_with_their_class(tmp_path):
    r = runner.invoke(app, ["check", str(FLEXIBLE)])
    assert r.exit_code == 0, r.output
    out = r.output
    assert "free-free bending modes at rest" in out
    assert "AMB loop stable for every controller" in out
    assert "  mode  frequency_hz  damping_ratio  whirl     class" in out
    least = [line for line in out.splitlines() if line.startswith("  least damping: ")]
    assert least
    assert all("main class ζ" in s and "bending class ζ" in s for s in least)
    assert "bending modes barely stable" in out  # the soft PID takes their damping


@pytest.mark.slow
def test_frf_campbell_and_verify_run_on_the_flexible_rotor(tmp_path):
    for args, table in (
        (["frf", "--rotor-speed-rpm", "8000"], "frf.csv"),
        (["campbell"], "campbell.csv"),
        (
            ["verify", "--spindle-speed-rpm", "10775", "--depth-mm", "0.1", "--revolutions", "8"],
            "verify.csv",
        ),
    ):
        out = tmp_path / args[0]
        r = runner.invoke(app, [args[0], str(FLEXIBLE), *args[1:], "--out", str(out), "--quiet"])
        assert r.exit_code == 0, r.output
        assert (out / table).exists()
