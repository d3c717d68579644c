"""Controller filters (notch, low pass, lead–lag) and transfer-function controllers: their
responses against the closed forms, the filtered loop against an independent python-control
interconnection, what a filter does to the loop, and the config, CLI and simulation routes
(docs/theory.md §3)."""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np
import pytest
from conftest import rigid_rotor_plant
from scipy.optimize import brentq
from typer.testing import CliRunner

import lobes
from lobes.amb.bearings import Bearings
from lobes.amb.controllers import (
    DecentralizedPID,
    FilteredController,
    ModalDecoupling,
    TransferFunctionController,
)
from lobes.amb.decoupling import OutputFeedbackController, PDChannel
from lobes.amb.filters import (
    LeadLag,
    LowPass,
    Notch,
    RationalTransfer,
    SisoStateSpace,
    series_realization,
    series_transfer,
)
from lobes.amb.rotor import Rotor
from lobes.amb.spindle import AmbSpindle
from lobes.cli import app
from lobes.config.build import build_controller, build_spindle
from lobes.config.design_build import build_design
from lobes.cutting import Cutting
from lobes.design.evaluate import _law_terms
from lobes.errors import InputError
from lobes.sim.amb_loop import SimulationSettings, run_simulation
from lobes.stability.zoa import lobe_boundary, zoa_lobes
from lobes.units import RPM

TWO_PI = 2 * np.pi
ROOT = Path(__file__).resolve().parents[1]
# Qiao & Tang (2020) Table 1
ROTOR = Rotor(25.8, 0.2251, 0.3388)
KS, KI = 15.08e4, 37.7
SYMMETRIC = Bearings(-0.15, 0.15, KS, KI)
PID = DecentralizedPID.from_translation_target(ROTOR, SYMMETRIC, TWO_PI * 150, 0.3)
PID_FILTERED = DecentralizedPID(PID.kp, PID.kd, ki=2e6, derivative_filter=TWO_PI * 2500)
MODAL = ModalDecoupling.from_targets(ROTOR, (TWO_PI * 150, 0.1), (TWO_PI * 400, 0.1))
NOTCH = Notch(TWO_PI * 1250, TWO_PI * 250, 30.0)
LOW = LowPass(TWO_PI * 3000, 0.707)
LEAD = LeadLag(TWO_PI * 800, TWO_PI * 2400)
FILTERS = (NOTCH, LOW, LEAD)
W_CHECK = TWO_PI * np.array([3.0, 150.0, 1100.0, 1250.0, 2000.0, 9000.0])


def rel_err(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def _realization_frf(a, b, c, d, omega, e=None):
    s = 1j * omega[:, None, None]
    n = a.shape[0]
    x = np.linalg.solve(s * np.eye(n) - a, np.broadcast_to(b, (omega.size, n, b.shape[1])))
    out = c @ x + d
    return out if e is None else out + s * e


# ---------------------------------------------------------------- each filter's response


def test_each_filter_response_is_its_formula() -> None:
    s = 1j * W_CHECK
    w, zp = NOTCH.frequency, NOTCH.width / (2 * NOTCH.frequency)
    zz = zp * 10 ** (-30 / 20)
    notch = (s**2 + 2 * zz * w * s + w**2) / (s**2 + 2 * zp * w * s + w**2)
    low = LOW.frequency**2 / (s**2 + 2 * 0.707 * LOW.frequency * s + LOW.frequency**2)
    lead = (1 + s / LEAD.zero) / (1 + s / LEAD.pole)
    for f, expected in ((NOTCH, notch), (LOW, low), (LEAD, lead)):
        assert rel_err(f.transfer(W_CHECK), expected) < 1e-12
        # and the realization is the same F(s)
        a, b, c, d = f.realization()
        assert rel_err(_realization_frf(a, b, c, d, W_CHECK)[:, 0, 0], expected) < 1e-12


def test_notch_depth_at_centre_and_its_minus_3db_width() -> None:
    for depth in (6.0, 20.0, 30.0, 60.0):
        f = Notch(TWO_PI * 1250, TWO_PI * 250, depth)
        gain = np.abs(f.transfer(np.array([f.frequency])))[0]
        assert 20 * np.log10(gain) == pytest.approx(-depth, abs=1e-12)

        # half-power points: |F|² = 1/2 on either side of the centre
        def half(x: float, f: Notch = f) -> float:
            return float(np.abs(f.transfer(np.array([x])))[0] ** 2 - 0.5)

        lo = brentq(half, 1e-3 * f.frequency, f.frequency, xtol=1e-14, rtol=1e-15)
        hi = brentq(half, f.frequency, 1e3 * f.frequency, xtol=1e-14, rtol=1e-15)
        # closed form 2ω√(ζp² − 2ζz²) = width·√(1 − 2·10^(−depth/10)): width_hz in the limit
        zp, zz = f.pole_damping, f.zero_damping
        assert hi - lo == pytest.approx(2 * f.frequency * np.sqrt(zp**2 - 2 * zz**2), rel=1e-12)
        ratio = np.sqrt(1 - 2 * 10 ** (-depth / 10))
        assert (hi - lo) / f.width == pytest.approx(ratio, rel=1e-12)
    assert (hi - lo) / f.width == pytest.approx(1.0, abs=2e-6)  # 60 dB: the width itself


def test_series_realization_is_the_product_of_the_transfers() -> None:
    a, b, c, d = series_realization(FILTERS)
    product = NOTCH.transfer(W_CHECK) * LOW.transfer(W_CHECK) * LEAD.transfer(W_CHECK)
    assert rel_err(series_transfer(FILTERS, W_CHECK), product) < 1e-12
    assert rel_err(_realization_frf(a, b, c, d, W_CHECK)[:, 0, 0], product) < 1e-9


@pytest.mark.parametrize(
    "base",
    [PID, PID_FILTERED, MODAL],
    ids=["pure derivative", "filtered PID", "modal"],
)
def test_law_realization_with_filters_equals_its_transfer(base) -> None:
    sp = AmbSpindle(ROTOR, Bearings(-0.12, 0.18, KS, KI), -0.16, 0.23, 0.30)
    law = sp.law(FilteredController(base, FILTERS))
    r = law.realization()
    k = law.transfer(W_CHECK)
    assert rel_err(_realization_frf(r.a, r.b, r.c, r.d, W_CHECK, r.e), k) < 1e-9
    # the filters multiply each axis's output: K_c(F) = F·K_c
    plain = sp.law(base).transfer(W_CHECK)
    f = series_transfer(FILTERS, W_CHECK)[:, None, None]
    assert rel_err(k, f * plain) < 1e-12
    # a low pass removes the pure derivative: the filtered law is proper
    assert not np.any(r.e)


def test_bad_filter_numbers_are_refused() -> None:
    w = TWO_PI * 1000
    for make, what in (
        (lambda: Notch(0.0, w / 4, 20), "notch frequency"),
        (lambda: Notch(w, 0.0, 20), "notch width"),
        (lambda: Notch(w, 2 * w, 20), "below twice"),
        (lambda: Notch(w, w / 4, 0.0), "notch depth"),
        (lambda: LowPass(w, 0.0), "damping ratio"),
        (lambda: LowPass(-w, 0.7), "low-pass frequency"),
        (lambda: LeadLag(0.0, w), "lead-lag zero"),
        (lambda: LeadLag(w, -1.0), "lead-lag pole"),
        (lambda: RationalTransfer(np.array([1.0, 0.0, 0.0]), np.array([1.0, 1.0])), "improper"),
        (lambda: RationalTransfer(np.array([1.0]), np.array([0.0, 1.0])), "leading"),
    ):
        with pytest.raises(ValueError, match=what):
            make()


# ---------------------------------------------------------------- the filtered loop


def test_filtered_loop_matches_independent_python_control_interconnect() -> None:
    # The rotor by hand (conftest.rigid_rotor_plant, from docs/theory.md §1), each axis's sensor,
    # PID, filters and amplifier as python-control blocks in series, wired by
    # control.interconnect; shares no code with lobes.amb.
    za, zb, sa, sb, zt = -0.12, 0.18, -0.16, 0.23, 0.30
    m, j, jz = ROTOR.mass, ROTOR.transverse_inertia, ROTOR.polar_inertia
    spin, wa, ws = 1300.0, TWO_PI * 3000, TWO_PI * 10000
    kp, kd, kint, wd = PID_FILTERED.kp, PID_FILTERED.kd, PID_FILTERED.ki, TWO_PI * 2500

    rotor = rigid_rotor_plant(m, j, jz * spin, KS, KI, (za, zb), (sa, sb), zt)
    s = control.tf("s")
    wn, zp = TWO_PI * 1250, 250 / 2500
    zz = zp * 10 ** (-30 / 20)
    wl, wz, wp = TWO_PI * 3000, TWO_PI * 800, TWO_PI * 2400
    filters = [
        (s**2 + 2 * zz * wn * s + wn**2) / (s**2 + 2 * zp * wn * s + wn**2),
        wl**2 / (s**2 + 2 * 0.707 * wl * s + wl**2),
        (1 + s / wz) / (1 + s / wp),
    ]
    blocks = [rotor]
    for k in range(4):
        sig = [f"m{k}", f"c{k}", *(f"f{k}_{n}" for n in range(3))]
        blocks.append(control.tf2ss(ws / (s + ws), inputs=f"s{k}", outputs=sig[0], name=f"sens{k}"))
        pid = -(kp + kint / s + kd * s / (1 + s / wd))
        blocks.append(control.tf2ss(pid, inputs=sig[0], outputs=sig[1], name=f"pid{k}"))
        for n, f in enumerate(filters):
            blocks.append(
                control.tf2ss(f, inputs=sig[1 + n], outputs=sig[2 + n], name=f"flt{k}_{n}")
            )
        amp = control.tf2ss(wa / (s + wa), inputs=sig[-1], outputs=f"i{k}", name=f"amp{k}")
        blocks.append(amp)
    loop = control.interconnect(blocks, inplist=["fx", "fy"], outlist=["ux", "uy"])
    w = TWO_PI * np.linspace(5, 3000, 300)
    resp = control.frequency_response(loop, w)
    g_mill = np.moveaxis(np.asarray(resp.complex), -1, 0) * np.array([[1, -1], [-1, 1]])

    sp = AmbSpindle(ROTOR, Bearings(za, zb, KS, KI), sa, sb, zt, wa, ws)
    ctrl = FilteredController(PID_FILTERED, FILTERS)
    # pole–residue route (the closed-loop state space) and 4×4 solves (the law's transfer)
    assert rel_err(sp.tool_frf(ctrl, w, spin)[0], g_mill) < 1e-9
    assert rel_err(sp.point_frf(ctrl, w, spin, zt, zt)[0], g_mill) < 1e-9
    # and the closed loop's poles are the interconnection's
    lam = np.sort_complex(sp.poles(ctrl, spin)[0])
    ref = np.sort_complex(np.linalg.eigvals(loop.A))
    assert lam.size == ref.size
    assert np.abs(lam - ref).max() < 1e-8 * np.abs(ref).max()


def test_unit_gain_filter_leaves_frf_and_lobes_unchanged() -> None:
    sp = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30, TWO_PI * 3000)
    unit = FilteredController(PID, (LeadLag(TWO_PI * 900, TWO_PI * 900),))
    w = np.linspace(TWO_PI * 20, TWO_PI * 1500, 3000)
    speeds = np.array([0.0, 6000 * RPM])
    g0, g1 = sp.tool_frf(PID, w, speeds), sp.tool_frf(unit, w, speeds)
    assert rel_err(g1, g0) < 1e-12
    cut = Cutting(teeth=4, kt=2173e6, kr=0.3, radial_immersion=1.0, milling="down")
    grid = np.linspace(1500, 16000, 300) * RPM
    for k in range(speeds.size):
        b0 = lobe_boundary(zoa_lobes(g0[k], w, cut, 30), grid)
        b1 = lobe_boundary(zoa_lobes(g1[k], w, cut, 30), grid)
        np.testing.assert_allclose(b1.depth_limit, b0.depth_limit, rtol=1e-12, atol=0)
    # its pole −ωp is cancelled by its zero: the rotor modes stay where they were
    m0, m1 = sp.closed_loop_modes(PID, 0.0), sp.closed_loop_modes(unit, 0.0)
    np.testing.assert_allclose(m1.eigenvalue, m0.eigenvalue, rtol=1e-12)


def test_low_pass_lag_moves_the_translation_root_as_its_characteristic_equation_says() -> None:
    # Symmetric spindle, collocated sensors, ideal loop: pure translation obeys
    # m s² − 2 ks + 2 ki (kp + kd s) F(s) = 0 (docs/theory.md §3), with the low pass
    # F = ω²/(s² + 2ζωs + ω²) a quartic. The low pass's phase lag at the mode takes damping
    # from the derivative action: the lower its corner, the less damped the root.
    sp = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30)
    m, kp, kd = ROTOR.mass, PID.kp, PID.kd
    zeta = [PID_TRANSLATION_DAMPING]
    for f_hz in (4000.0, 2000.0, 1000.0):
        wl, zl = TWO_PI * f_hz, 0.707
        quartic = np.polyadd(
            np.polymul([m, 0.0, -2 * KS], [1.0, 2 * zl * wl, wl**2]),
            2 * KI * wl**2 * np.array([kd, kp]),
        )
        roots = np.roots(quartic)
        root = roots[np.argmin(np.abs(roots - sp.oscillatory_roots(PID, 0.0)[0]))]
        lam = sp.oscillatory_roots(FilteredController(PID, (LowPass(wl, zl),)), 0.0)
        closest = lam[np.argmin(np.abs(lam - root))]
        assert abs(closest - root) < 1e-9 * abs(root)
        zeta.append(-root.real / abs(root))
    assert np.all(np.diff(zeta) < 0)
    assert zeta[0] == pytest.approx(0.3, rel=1e-9)


PID_TRANSLATION_DAMPING = 0.3  # the target PID was built for (exact here: symmetric, ideal)


def test_transfer_function_controller_equal_to_a_pid_gives_its_frf() -> None:
    sp = AmbSpindle(ROTOR, Bearings(-0.12, 0.18, KS, KI), -0.16, 0.23, 0.30, TWO_PI * 3000)
    kp, kd, kint, wd = PID_FILTERED.kp, PID_FILTERED.kd, PID_FILTERED.ki, TWO_PI * 2500
    # kp + ki/s + kd s/(1 + s/ωd) = [(kp/ωd + kd) s² + (kp + ki/ωd) s + ki]/(s²/ωd + s)
    tf = TransferFunctionController(
        RationalTransfer(
            np.array([kp / wd + kd, kp + kint / wd, kint]), np.array([1 / wd, 1.0, 0.0])
        )
    )
    w = TWO_PI * np.linspace(5, 3000, 400)
    speeds = np.array([0.0, 1300.0])
    assert rel_err(sp.tool_frf(tf, w, speeds), sp.tool_frf(PID_FILTERED, w, speeds)) < 1e-10
    assert rel_err(sp.law(tf).transfer(w), sp.law(PID_FILTERED).transfer(w)) < 1e-12
    np.testing.assert_allclose(
        np.sort_complex(sp.poles(tf, 1300.0)[0]),
        np.sort_complex(sp.poles(PID_FILTERED, 1300.0)[0]),
        rtol=1e-9,
    )


def _config(tmp_path: Path, controllers: str, extra: str = "") -> Path:
    text = f"""\
name: filters
structure:
  amb_spindle:
    rotor: {{mass_kg: 25.8, transverse_inertia_kgm2: 0.2251, polar_inertia_kgm2: 0.3388}}
    bearings:
      a_position_m: -0.15
      b_position_m: 0.15
      displacement_stiffness_n_per_m: 15.08e4
      current_stiffness_n_per_a: 37.7
    tool_position_m: 0.30
    amplifier_bandwidth_hz: 3000
controllers:
{controllers}cutting: {{teeth: 4, kt_n_per_mm2: 2173, kr: 0.3, radial_immersion: 1.0}}
sweep:
  method: zoa
  spindle_speed_rpm: {{min: 1500, max: 16000, points: 200}}
  chatter_freq_hz: {{min: 20, max: 3000, points: 3000}}
  lobes: 30
  rotor_speeds_rpm: [0, spindle]
{extra}output:
  dir: out
"""
    path = tmp_path / "filters.yaml"
    path.write_text(text)
    return path


FILTERED_YAML = """\
  - name: PID with notch
    decentralized:
      translation: {frequency_hz: 150, damping_ratio: 0.3}
    filters:
      - notch: {frequency_hz: 1250, width_hz: 250, depth_db: 30}
      - low_pass: {frequency_hz: 3000, damping_ratio: 0.707}
      - lead_lag: {zero_hz: 800, pole_hz: 2400}
  - name: TF
    transfer_function: {numerator: [94.4, 3.08e5], denominator: [5.3e-5, 1]}
"""


def test_config_filters_and_transfer_function_equal_the_python_api(tmp_path: Path) -> None:
    cfg, _ = lobes.load_config(_config(tmp_path, FILTERED_YAML))
    assert cfg.structure.amb_spindle is not None
    assert cfg.controllers is not None
    sp = build_spindle(cfg.structure.amb_spindle)
    filtered = build_controller(cfg.controllers[0], sp, 0)
    api = FilteredController(
        DecentralizedPID.from_translation_target(ROTOR, SYMMETRIC, TWO_PI * 150, 0.3), FILTERS
    )
    w = TWO_PI * np.linspace(5, 3000, 200)
    assert rel_err(sp.tool_frf(filtered, w, 900.0), sp.tool_frf(api, w, 900.0)) < 1e-12
    tf = build_controller(cfg.controllers[1], sp, 1)
    s = control.tf("s")
    sys = (94.4 * s + 3.08e5) / (5.3e-5 * s + 1)
    g = sp.tool_frf(tf, w, 900.0)
    for lti in (sys, control.ss(sys)):
        ctrl = TransferFunctionController.from_lti(lti)
        assert rel_err(sp.tool_frf(ctrl, w, 900.0), g) < 1e-10
    assert isinstance(TransferFunctionController.from_lti(control.ss(sys)).dynamics, SisoStateSpace)
    with pytest.raises(ValueError, match="SISO"):
        TransferFunctionController.from_lti(control.ss(np.eye(2) * -1, np.eye(2), np.eye(2), 0))
    with pytest.raises(ValueError, match="continuous"):
        TransferFunctionController.from_lti(control.sample_system(sys, 1e-4))


@pytest.mark.slow
def test_cli_commands_see_the_filters(tmp_path: Path) -> None:
    path = _config(tmp_path, FILTERED_YAML)
    runner = CliRunner()
    for cmd in (["check"], ["frf"], ["campbell"], ["sweep"]):
        r = runner.invoke(
            app,
            [*cmd, str(path), "--quiet", "--out", str(tmp_path / cmd[0])][
                : None if cmd[0] != "check" else 2
            ],
        )
        assert r.exit_code == 0, r.output
    frf = np.genfromtxt(tmp_path / "frf" / "frf.csv", delimiter=",", names=True, dtype=None)
    names = [str(n) for n in frf["controller"]]
    assert {"PID with notch", "TF"} <= set(names)
    r = runner.invoke(
        app,
        [
            "verify",
            str(path),
            "--spindle-speed-rpm",
            "8000",
            "--depth-mm",
            "0.3",
            "--controller",
            "PID with notch",
            "--quiet",
            "--out",
            str(tmp_path / "v"),
        ],
    )
    assert r.exit_code == 0, r.output
    assert "verdict: stable" in r.output


BAD = {
    "notch frequency zero": (
        "notch: {frequency_hz: 1250,",
        "notch: {frequency_hz: 0,",
        "controllers[0].filters[0].notch.frequency_hz",
    ),
    "notch width zero": (
        "width_hz: 250",
        "width_hz: 0",
        "controllers[0].filters[0].notch.width_hz",
    ),
    "notch width twice frequency": (
        "width_hz: 250",
        "width_hz: 2500",
        "controllers[0].filters[0].notch.width_hz",
    ),
    "notch depth zero": ("depth_db: 30", "depth_db: 0", "controllers[0].filters[0].notch.depth_db"),
    "low pass damping zero": (
        "damping_ratio: 0.707",
        "damping_ratio: 0",
        "controllers[0].filters[1].low_pass.damping_ratio",
    ),
    "lead lag zero": ("zero_hz: 800", "zero_hz: 0", "controllers[0].filters[2].lead_lag.zero_hz"),
    "lead lag pole": (
        "pole_hz: 2400",
        "pole_hz: -1",
        "controllers[0].filters[2].lead_lag.pole_hz",
    ),
    "unknown kind": ("- lead_lag:", "- band_pass:", "controllers[0].filters[2]"),
    "two kinds in one": (
        "- lead_lag: {zero_hz: 800, pole_hz: 2400}",
        "- {lead_lag: {zero_hz: 800, pole_hz: 2400}, low_pass: {frequency_hz: 1, "
        "damping_ratio: 1}}",
        "controllers[0].filters[2]",
    ),
    "improper transfer function": (
        "numerator: [94.4, 3.08e5]",
        "numerator: [1, 94.4, 3.08e5]",
        "controllers[1].transfer_function.numerator",
    ),
    "leading zero in denominator": (
        "denominator: [5.3e-5, 1]",
        "denominator: [0, 5.3e-5, 1]",
        "controllers[1].transfer_function.denominator",
    ),
    "two controller kinds": (
        "    transfer_function:",
        "    modal: {translation: {stiffness: 1, damping: 1}, tilt: {stiffness: 1, damping: 1}}\n"
        "    transfer_function:",
        "controllers[1]",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_filter_or_transfer_function_config(tmp_path: Path, case: str) -> None:
    old, new, where = BAD[case]
    assert old in FILTERED_YAML
    path = _config(tmp_path, FILTERED_YAML.replace(old, new))
    out = tmp_path / "o"
    r = CliRunner().invoke(app, ["sweep", str(path), "--out", str(out)])
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    line = lines[0]
    assert line.startswith(f"error: {path}:"), line
    assert where in line, line
    assert int(line.split(":")[2]) > 10  # a line inside the controllers list
    assert not out.exists()


# ---------------------------------------------------------------- time domain


SPINDLE_SIM = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30, TWO_PI * 3000)


def test_simulation_unit_filter_changes_nothing_and_a_notch_changes_something() -> None:
    sim = SimulationSettings("step", 0.03, sample_rate=40_000.0)
    ctrls = {
        "PID": PID,
        "unit": FilteredController(PID, (LeadLag(TWO_PI * 900, TWO_PI * 900),)),
        "notch": FilteredController(PID, (NOTCH,)),
    }
    res = run_simulation(SPINDLE_SIM, ctrls, sim)
    d = res.displacement
    assert rel_err(d[1], d[0]) < 1e-12
    assert rel_err(d[2], d[0]) > 1e-4


def test_simulated_startup_with_filters_follows_python_control_interconnect() -> None:
    # Qiao & Tang (2020) spindle at 15000 rpm, switched on at t = 0 off-centre. The
    # continuous loop by hand: the rotor of docs/theory.md §1 with sensed y and ẏ as
    # outputs, the PID a static gain on them, the low pass and lead-lag in series after it
    # on each axis (control.interconnect), from the same initial offset at rest.
    spin = 15_000 * RPM
    sp = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30)
    ctrl = FilteredController(PID, (LOW, LEAD))
    sim = SimulationSettings(
        "startup", 0.03, sample_rate=200_000.0, rotor_speed=spin, switch_on_time=0.0
    )
    res = run_simulation(sp, {"filtered": ctrl}, sim)

    m_inv = np.linalg.inv(ROTOR.mass_matrix())
    tb, ts = SYMMETRIC.station_map(), sp.sensor_map()
    a = np.zeros((8, 8))
    a[:4, 4:] = np.eye(4)
    a[4:, :4] = KS * m_inv @ tb.T @ tb
    a[4:, 4:] = -m_inv @ ROTOR.gyroscopic(spin)
    b = np.vstack([np.zeros((4, 4)), KI * m_inv @ tb.T])
    c = np.block([[ts, np.zeros((4, 4))], [np.zeros((4, 4)), ts]])
    rotor = control.ss(
        a,
        b,
        c,
        0,
        inputs=[f"i{k}" for k in range(4)],
        outputs=[*(f"y{k}" for k in range(4)), *(f"v{k}" for k in range(4))],
        name="rotor",
    )
    s = control.tf("s")
    wl, wz, wp = LOW.frequency, LEAD.zero, LEAD.pole
    chain = wl**2 / (s**2 + 2 * 0.707 * wl * s + wl**2) * (1 + s / wz) / (1 + s / wp)
    blocks = [rotor]
    for k in range(4):
        blocks.append(
            control.ss(
                [],
                [],
                [],
                [[-PID.kp, -PID.kd]],
                inputs=[f"y{k}", f"v{k}"],
                outputs=f"u{k}",
                name=f"pid{k}",
            )
        )
        blocks.append(control.tf2ss(chain, inputs=f"u{k}", outputs=f"i{k}", name=f"flt{k}"))
    loop = control.interconnect(
        blocks, inplist=[], outlist=[f"y{k}" for k in range(4)], check_unused=False
    )
    x0 = np.zeros(loop.nstates)
    x0[:4] = np.linalg.solve(ts, sim.startup_offset)  # the rotor's states come first
    resp = control.initial_response(loop, res.time, x0)
    exact = np.asarray(resp.outputs).T
    err = np.abs(res.displacement[0] - exact).max()
    assert err < 5e-3 * np.abs(exact).max()  # the hold and the backward difference, O(T)
    # the check can fail: the unfiltered PID's run is much further off the filtered loop
    plain = run_simulation(sp, {"PID": PID}, sim)
    assert np.abs(plain.displacement[0] - exact).max() > 5 * err


def test_filter_above_nyquist_is_refused_naming_the_controller() -> None:
    # a lag whose prewarp frequency √(ωz ωp) = 31.6 kHz lies above the 20 kHz Nyquist
    # frequency, while every loop pole is slow enough for the sample rate
    ctrl = FilteredController(PID, (LeadLag(TWO_PI * 2e6, TWO_PI * 500),))
    with pytest.raises(InputError, match=r"controllers\.lag.*Nyquist"):
        run_simulation(
            SPINDLE_SIM, {"lag": ctrl}, SimulationSettings("step", 0.01, sample_rate=40_000.0)
        )


def test_filtered_decoupler_starts_in_equilibrium() -> None:
    # Li & Zeng (2023) rotor held off-centre at level_mm: the decoupler's current −F y0 is
    # nonzero from the first sample, and a low pass after it must not start from zero.
    rotor = Rotor(2.8, 0.0214, 7.646e-4)
    sp = AmbSpindle.collocated(rotor, Bearings(-0.1217, 0.13383, 3.2368e5, 43.7931), 0.2)
    ofd = OutputFeedbackController(rotor, PDChannel())
    sim = SimulationSettings("disturbance", 0.02, disturbance_time=0.01)
    res = run_simulation(
        sp, {"plain": ofd, "low pass": FilteredController(ofd, (LowPass(TWO_PI * 800, 0.7),))}, sim
    )
    before = res.time < 0.01
    cur = res.current[:, before]
    assert np.abs(cur[0]).min() > 0  # the held current is not zero
    np.testing.assert_allclose(cur[1], cur[0], rtol=1e-9)


# ---------------------------------------------------------------- design


def test_design_keeps_a_starting_controllers_filters() -> None:
    text = (ROOT / "configs" / "qiao2020_design.yaml").read_text()
    old = "      translation: {frequency_hz: 150, damping_ratio: 0.1}\n  - name: modal"
    assert old in text
    new = old.replace(
        "\n  - name: modal",
        "\n    filters:\n      - low_pass: {frequency_hz: 4000, damping_ratio: 0.7}\n"
        "  - name: modal",
    )
    spec = build_design(lobes.parse_config(text.replace(old, new)), ROOT / "configs")
    _, ctrl = spec.controllers[0]
    assert isinstance(ctrl, FilteredController)
    assert spec.config["controllers"][0]["filters"] == [
        {"low_pass": {"frequency_hz": 4000, "damping_ratio": 0.7}}
    ]
    # the batch kernel would drop the series dynamics: it refuses them
    law = spec.spindle.law(ctrl)
    with pytest.raises(ValueError, match="series dynamics"):
        _law_terms([law], np.array([1.0]))
