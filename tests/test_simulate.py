"""Sampled-data AMB simulation: Li & Zeng (2023) §5 scenarios, Qiao & Tang (2020)
start-up, exactness, inputs."""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import control
import numpy as np
import pytest
from pydantic import ValidationError
from typer.testing import CliRunner

from lobes.amb.axial import AxialBearing
from lobes.amb.bearings import Bearings
from lobes.amb.controllers import DecentralizedPID, ModalDecoupling
from lobes.amb.decoupling import (
    FuzzyPDChannel,
    OutputFeedbackController,
    PDChannel,
    SlidingModeChannel,
)
from lobes.amb.rotor import Rotor
from lobes.amb.spindle import AmbSpindle
from lobes.cli import app
from lobes.config.build import build_spindle, settings_from_config
from lobes.config.load import parse_config
from lobes.config.simulation import SimulationConfig
from lobes.errors import InputError
from lobes.sim.amb_loop import (
    TABLE_HEADER,
    SimulationSettings,
    run_simulation,
    settling_time,
)
from lobes.units import RPM

ROTOR_001 = Rotor(2.8, 0.0214, 7.646e-4)
BEARINGS_001 = Bearings(-0.1217, 0.13383, 3.2368e5, 43.7931)
AXIAL_001 = AxialBearing(6.2359e6, 748.3099)
SPINDLE_001 = AmbSpindle.collocated(ROTOR_001, BEARINGS_001, 0.2)


def _ofd(channel) -> OutputFeedbackController:
    return OutputFeedbackController(ROTOR_001, channel)


@pytest.fixture(scope="module")
def step() -> object:
    ctrls = {
        "PD": _ofd(PDChannel()),
        "fuzzy PD": _ofd(FuzzyPDChannel()),
        "SMC": _ofd(SlidingModeChannel()),
    }
    return run_simulation(
        SPINDLE_001, ctrls, SimulationSettings("step", 1.0, axial_bearing=AXIAL_001)
    )


@pytest.mark.slow
def test_pd_step_matches_the_continuous_design_and_li_zeng_2023(step) -> None:
    m = step.metrics["PD"]
    # closed form: ẍ = 150 (w − x) − 20 ẋ, derivative on the measurement
    t = np.linspace(0, 1, 100_001)
    _, y = control.step_response(control.tf([150.0], [1.0, 20.0, 150.0]), t)
    y = np.squeeze(y)
    assert m["settling_time_s"] == pytest.approx(settling_time(t, y, 1.0, 0.02), abs=2e-3)
    assert m["overshoot_pct"] < 2.0
    # Li & Zeng's (2023) 0.497 s (Fig. 7) is this loop's 1% settling time; its 2% time is 0.318 s
    assert 0.4 < m["settling_time_1pct_s"] < 0.6
    assert m["steady_state_error_m"] < 1e-3 * 1.25e-4


@pytest.mark.slow
def test_sliding_mode_settles_within_a_tenth_of_a_second(step) -> None:
    assert step.metrics["SMC"]["settling_time_s"] < 0.1  # Li & Zeng (2023): 0.05 s
    assert step.metrics["SMC"]["overshoot_pct"] < 1.0


def test_fuzzy_pd_settles(step) -> None:
    # numbers are reported in docs/simulation.md beside Li & Zeng's (2023) 0.277 s, not tuned to it
    m = step.metrics["fuzzy PD"]
    assert m["settling_time_s"] < 1.0
    assert m["steady_state_error_m"] < 0.02 * 1.25e-4


def test_step_on_xa_leaves_other_axes_at_rest(step) -> None:
    for m in step.metrics.values():
        assert m["cross_axis_peak_ratio"] < 0.01
        assert m["axial_peak_m"] < 1e-9


def test_axial_channel_is_decoupled_like_the_radial_ones() -> None:
    # ksz/m = 2.2e6 1/s²: the thrust bearing's cancelled pole is the loop's fastest
    sim = SimulationSettings("step", 0.6, axial_bearing=AXIAL_001, axial_step=5e-5)
    res = run_simulation(SPINDLE_001, {"PD": _ofd(PDChannel())}, sim)
    m = res.metrics["PD"]
    assert m["axial_settling_time_s"] == pytest.approx(m["settling_time_s"], abs=2e-3)
    assert m["cross_axis_peak_ratio"] < 0.01
    # without the hold compensation the sampled loop loses it (−λT/2 ≈ −111 1/s vs kd = 20)
    naive = OutputFeedbackController(ROTOR_001, PDChannel(), hold_compensation=False)
    bad = run_simulation(SPINDLE_001, {"naive": naive}, sim)
    assert bad.metrics["naive"]["axial_settling_time_s"] == np.inf
    assert np.abs(bad.axial).max() > 10 * 5e-5


def test_gyroscopic_coupling_returns_at_speed() -> None:
    ctrls = {"PD": _ofd(PDChannel())}
    slow = run_simulation(SPINDLE_001, ctrls, SimulationSettings("step", 0.5))
    fast = run_simulation(
        SPINDLE_001, ctrls, SimulationSettings("step", 0.5, rotor_speed=6e4 * RPM)
    )
    ratio0 = slow.metrics["PD"]["cross_axis_peak_ratio"]
    ratio = fast.metrics["PD"]["cross_axis_peak_ratio"]
    assert ratio > 0.1  # docs/simulation.md: ~50% of the step at 60000 rpm
    assert ratio > 1e3 * ratio0


@pytest.mark.slow
def test_sliding_mode_rejects_the_disturbance_better_than_pd() -> None:
    ctrls = {"PD": _ofd(PDChannel()), "SMC": _ofd(SlidingModeChannel())}
    res = run_simulation(SPINDLE_001, ctrls, SimulationSettings("disturbance", 1.6))
    pd, smc = res.metrics["PD"], res.metrics["SMC"]
    assert smc["peak_deviation_m"] < 0.1 * pd["peak_deviation_m"]
    assert pd["peak_deviation_m"] > 0
    # the rotor starts at rest on its references: nothing moves before the pulse
    before = res.time < 1.0
    assert np.abs(res.displacement[:, before] - 1.25e-4).max() < 1e-12
    assert res.disturbance_force.max() > 0


@pytest.mark.slow
def test_tracking_follows_the_square_wave() -> None:
    ctrls = {"PD": _ofd(PDChannel()), "SMC": _ofd(SlidingModeChannel())}
    res = run_simulation(SPINDLE_001, ctrls, SimulationSettings("tracking", 1.3))
    assert res.metrics["SMC"]["tracking_rms_error_m"] < res.metrics["PD"]["tracking_rms_error_m"]
    assert res.metrics["SMC"]["cross_axis_peak_m"] < 1e-7
    levels = np.unique(np.round(res.reference[:, 1] * 1e6, 6))
    np.testing.assert_allclose(levels, [110.0, 170.0])


def _exact_pd_step(spin: float, t: np.ndarray) -> np.ndarray:
    """Continuous loop via python-control: q-space rotor, i = −F y + P(kp (w − y) − kd ẏ)."""
    kp, kd = 150.0, 20.0
    ctrl = _ofd(PDChannel(kp, kd))
    ts, tb = SPINDLE_001.sensor_map(), BEARINGS_001.station_map()
    dec = ctrl.decoupling(BEARINGS_001, ts)
    m_inv = np.linalg.inv(ROTOR_001.mass_matrix())
    drive = BEARINGS_001.ki * m_inv @ tb.T
    a = np.zeros((8, 8))
    a[:4, 4:] = np.eye(4)
    a[4:, :4] = (
        BEARINGS_001.ks * m_inv @ tb.T @ tb - drive @ (dec.feedback + kp * dec.compensation) @ ts
    )
    a[4:, 4:] = -m_inv @ ROTOR_001.gyroscopic(spin) - drive @ (kd * dec.compensation) @ ts
    b = np.zeros((8, 1))
    b[4:, 0] = drive @ dec.compensation @ np.array([kp, 0, 0, 0])
    c = np.hstack([ts, np.zeros((4, 4))])
    sys = control.ss(a, b, c, np.zeros((4, 1)))
    resp = control.forced_response(sys, t, 1.25e-4 * np.ones_like(t))
    return np.asarray(resp.outputs).T  # (n, 4)


@pytest.mark.slow
def test_sampled_loop_converges_to_the_exact_continuous_loop() -> None:
    spin = 2e4 * RPM  # gyroscopics on: all four axes move
    errors = []
    for fs in (20_000.0, 80_000.0):
        sim = SimulationSettings("step", 0.3, sample_rate=fs, rotor_speed=spin)
        res = run_simulation(SPINDLE_001, {"PD": _ofd(PDChannel())}, sim)
        exact = _exact_pd_step(spin, res.time)
        errors.append(np.abs(res.displacement[0] - exact).max())
    assert errors[1] < 2e-3 * 1.25e-4
    assert errors[0] / errors[1] > 3.0  # first order in T (the hold and the difference)


def test_linear_controller_startup_matches_python_control() -> None:
    # Qiao & Tang (2020) spindle; PID with a pure derivative has no states: closed loop is [q, q̇]
    rotor = Rotor(25.8, 0.2251, 0.3388)
    bearings = Bearings(-0.15, 0.15, 1.508e5, 37.7)
    spindle = AmbSpindle.collocated(rotor, bearings, 0.30)
    pid = DecentralizedPID.from_translation_target(rotor, bearings, 2 * np.pi * 150, 0.1)
    spin = 15_000 * RPM
    sim = SimulationSettings(
        "startup", 0.05, sample_rate=200_000.0, rotor_speed=spin, switch_on_time=0.0
    )
    res = run_simulation(spindle, {"PID": pid}, sim)
    ss = spindle.state_space(pid, spin)
    x0 = np.concatenate([np.linalg.solve(spindle.sensor_map(), sim.startup_offset), np.zeros(4)])
    resp = control.initial_response(control.ss(ss.a, ss.b, ss.c, 0), res.time, x0)
    exact = np.asarray(resp.outputs).T
    assert np.abs(res.tool[0] - exact).max() < 0.02 * np.abs(exact).max()


def test_startup_both_controllers_catch_the_rotor() -> None:
    rotor = Rotor(25.8, 0.2251, 0.3388)
    bearings = Bearings(-0.15, 0.15, 1.508e5, 37.7)
    spindle = AmbSpindle.collocated(rotor, bearings, 0.30)
    w = 2 * np.pi
    ctrls = {
        "PID": DecentralizedPID.from_translation_target(rotor, bearings, w * 150, 0.1),
        "modal": ModalDecoupling.from_targets(rotor, (w * 150, 0.1), (w * 400, 0.1)),
    }
    res = run_simulation(spindle, ctrls, SimulationSettings("startup", 0.3, rotor_speed=15e3 * RPM))
    before = res.time < 0.02
    for c, m in enumerate(res.metrics.values()):
        assert np.all(res.current[c, before] == 0.0)  # switched off until 0.02 s
        assert m["tool_residual_m"] < 0.01 * m["tool_peak_m"]
    # the free rotor drifts during the first 20 ms (negative stiffness)
    assert res.metrics["PID"]["tool_at_switch_on_m"] > np.hypot(*res.tool[0, 0])


def test_nonlinear_bearing_and_current_limit() -> None:
    rotor = Rotor(25.8, 0.2251, 0.3388)
    bearings = Bearings.from_physical(-0.15, 0.15, 4e-4, 1.6, 57, 1.0e-3)
    spindle = AmbSpindle.collocated(rotor, bearings, 0.30)
    w = 2 * np.pi
    ctrls = {"modal": ModalDecoupling.from_targets(rotor, (w * 150, 0.7), (w * 150, 0.7))}

    def run(offset: float, **kw) -> np.ndarray:
        sim = SimulationSettings(
            "startup",
            0.1,
            startup_offset=(2 * offset, 3 * offset, offset, 0.0),
            switch_on_time=0.005,
            **kw,
        )
        return run_simulation(spindle, ctrls, sim)

    # small motion: the exact force is the linearized one to O((u/g0)², (i/i0)²)
    small_lin, small_nl = run(1e-7), run(1e-7, nonlinear_bearing=True)
    peak = np.abs(small_lin.displacement).max()
    assert np.abs(small_nl.displacement - small_lin.displacement).max() < 1e-3 * peak
    # 20 µm offsets drive currents past the bias: the exact force differs visibly
    lin, nl = run(1e-5), run(1e-5, nonlinear_bearing=True)
    assert np.abs(nl.displacement - lin.displacement).max() > 0.02 * np.abs(lin.displacement).max()
    lim = run(1e-5, nonlinear_bearing=True, current_limit=1.6)
    assert np.abs(lim.current).max() <= 1.6 + 1e-12
    assert np.abs(lin.current).max() > 1.6
    assert lim.metrics["modal"]["tool_residual_m"] < 0.05 * lim.metrics["modal"]["tool_peak_m"]
    with pytest.raises(InputError, match="nonlinear_bearing"):
        run_simulation(
            SPINDLE_001, {"PD": _ofd(PDChannel())}, SimulationSettings(nonlinear_bearing=True)
        )


def test_table_has_the_contract_columns(step) -> None:
    header, cols = step.table()
    assert header[:11] == [
        "controller",
        "time_s",
        "x_a_mm",
        "x_b_mm",
        "y_a_mm",
        "y_b_mm",
        "z_mm",
        "i_xa_a",
        "i_xb_a",
        "i_ya_a",
        "i_yb_a",
    ]
    assert header == TABLE_HEADER
    n = 3 * step.time.size
    assert all(c.shape == (n,) for c in cols)
    assert cols[0][0] == "PD"
    assert cols[0][-1] == "SMC"
    assert cols[2][-1] == pytest.approx(0.125, rel=1e-3)  # x_a in mm after the SMC step


def test_plot_draws_every_axis_that_moves(step) -> None:
    from lobes.plot.simulation import plot_simulation

    fig = plot_simulation(step)
    # x_A, x_B and the current move; y_A, y_B and z share one note, the fourth panel.
    assert len(fig.axes) == 4
    assert len(fig.axes[0].lines) == 4  # three controllers and the reference
    assert "y_A does not move" in fig.axes[3].texts[0].get_text()
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_config_converts_to_si() -> None:
    cfg = SimulationConfig(
        scenario="tracking",
        duration_s=2.0,
        rotor_speed_rpm=6000,
        axial_bearing={
            "displacement_stiffness_n_per_m": 6.2359e6,
            "current_stiffness_n_per_a": 748.3,
        },
    )
    sim = settings_from_config(cfg)
    assert sim.rotor_speed == pytest.approx(200 * np.pi)
    assert sim.tracking_amplitude == pytest.approx(3e-5)
    assert sim.level == pytest.approx(1.25e-4)
    assert sim.axial_bearing is not None


@pytest.mark.parametrize(
    ("kwargs", "what"),
    [
        ({"scenario": "spin-up"}, "unknown scenario"),
        ({"duration": 0.0}, "duration must be positive"),
        ({"duration": -1.0}, "duration must be positive"),
        ({"sample_rate": 0.0}, "sample rate must be positive"),
        ({"rotor_speed": -1.0}, "rotor speed must be finite and non-negative"),
        (
            {"scenario": "startup", "duration": 0.01, "switch_on_time": 0.02},
            "switches on at 0.02 s, not before the end",
        ),
    ],
)
def test_bad_settings_are_refused_by_the_core(kwargs, what) -> None:
    # The core speaks SI and raises ValueError; the config layer names the field.
    with pytest.raises(ValueError, match=what):
        SimulationSettings(**kwargs)


def test_bad_config_is_rejected() -> None:
    with pytest.raises(ValidationError):
        SimulationConfig(scenario="spin-up", duration_s=1.0)  # type: ignore[arg-type]
    with pytest.raises(ValidationError):
        SimulationConfig(scenario="step", duration_s=0.0)
    with pytest.raises(ValidationError):
        SimulationConfig(scenario="step", duration_s=1.0, sample_rate=1e4)  # type: ignore[call-arg]


def test_sample_rate_too_low_for_the_loop_is_an_error() -> None:
    # Li & Zeng (2023) tilt: open-loop pole at 112 Hz must be cancelled between samples
    with pytest.raises(InputError, match="too low") as info:
        run_simulation(
            SPINDLE_001, {"SMC": _ofd(SlidingModeChannel())}, SimulationSettings(sample_rate=500.0)
        )
    assert info.value.where == "simulation.sample_rate_hz"


def test_currents_past_the_bias_are_warned_with_what_the_linear_model_assumes() -> None:
    """Qiao & Tang's (2020) start-up from 20–30 µm (i0 = 1.6 A from Eqs. (1)–(4)): the
    linear loop asks for tens of amperes, where one coil's current i0 − |i| would be
    negative; limited to the bias with the exact force, it is not, but it saturates."""
    from lobes.sim.metrics import LINEAR_BEARING

    rotor = Rotor(25.8, 0.2251, 0.3388)
    physical = Bearings.from_physical(-0.15, 0.15, 4e-4, 1.6, 57, 1.0e-3)
    w = 2 * np.pi
    ctrls = {"modal": ModalDecoupling.from_targets(rotor, (w * 150, 0.7), (w * 150, 0.7))}

    def run(bearings: Bearings, **kw) -> object:
        sim = SimulationSettings(
            "startup", 0.05, startup_offset=(2e-5, 3e-5, 0.0, 0.0), switch_on_time=0.005, **kw
        )
        return run_simulation(AmbSpindle.collocated(rotor, bearings, 0.30), ctrls, sim)

    lin = run(physical)
    peak = np.abs(lin.current).max()
    assert peak > 1.6
    (warning,) = lin.warnings
    assert f"reaches {peak:.3g} A" in warning
    assert "bias current i0 = 1.6 A" in warning
    assert LINEAR_BEARING in warning
    assert "current_limit_a: 1.6" in warning
    limited = run(physical, nonlinear_bearing=True, current_limit=1.6)
    assert limited.warnings == ()
    (note,) = limited.notes
    assert "current limit 1.6 A holds a coil current" in note
    # ks and ki alone (Qiao & Tang's Table 1): i0 is not known, and the run says so
    bare = run(Bearings(-0.15, 0.15, physical.displacement_stiffness, physical.current_stiffness))
    assert bare.warnings == ()
    (note,) = bare.notes
    assert "bias current i0 is not known" in note
    assert f"peaks at {peak:.3g} A" in note


# ------------------------------------------------------------------ flexible rotor
# configs/qiao2020_flexible.yaml: Qiao & Tang's (2020) rotor as a tube shaft and a disk, with
# a 3 kHz amplifier, 10 kHz sensors and a 50 µs delay. References: the rigid rotor of the
# same mass properties (stiff limit) and the continuous closed loop's roots.

FLEXIBLE = Path(__file__).resolve().parents[1] / "configs" / "qiao2020_flexible.yaml"


def _flexible(stiffer: float = 1.0) -> tuple[AmbSpindle, AmbSpindle]:
    """(flexible, rigid) spindles of configs/qiao2020_flexible.yaml, the shaft's Young's
    modulus × ``stiffer``; the rigid one's positions from the centre of mass."""
    amb = parse_config(FLEXIBLE.read_text()).structure.amb_spindle
    assert amb is not None
    assert amb.rotor.shaft is not None
    # past the schema's bound on E, so the model is edited, not the text
    mat = amb.rotor.shaft.material
    mat = mat.model_copy(update={"youngs_modulus_pa": mat.youngs_modulus_pa * stiffer})
    shaft = amb.rotor.shaft.model_copy(update={"material": mat})
    amb = amb.model_copy(update={"rotor": amb.rotor.model_copy(update={"shaft": shaft})})
    flex = build_spindle(amb)
    assert flex.flexible

    def z(s: float) -> float:
        return float(flex.rotor.rotor_frame(s))

    rigid = dataclasses.replace(
        flex,
        rotor=flex.rigid_rotor,
        bearings=flex.rigid_bearings(),
        sensor_a_position=z(flex.sensor_a_position),
        sensor_b_position=z(flex.sensor_b_position),
        tool_position=z(flex.tool_position),
    )
    return flex, rigid


def _pid_on(spindle: AmbSpindle, f_hz: float, zeta: float, filt_hz: float | None = None):
    return DecentralizedPID.from_translation_target(
        spindle.rigid_rotor,
        spindle.rigid_bearings(),
        2 * np.pi * f_hz,
        zeta,
        0.0,
        None if filt_hz is None else 2 * np.pi * filt_hz,
    )


def _envelope_rate(t: np.ndarray, x: np.ndarray, t0: float, period: float) -> float:
    """Slope [1/s] of the log of the per-period peaks of |x| from ``t0`` to the end."""
    edges = np.arange(t0, t[-1], period)
    tm, am = [], []
    for a, b in itertools.pairwise(edges):
        sel = (t >= a) & (t < b)
        k = int(np.argmax(np.abs(x[sel])))
        tm.append(t[sel][k])
        am.append(abs(x[sel][k]))
    return float(np.polyfit(tm, np.log(am), 1)[0])


@pytest.mark.parametrize("speed_rpm", [0.0, 15000.0])
def test_stiff_flexible_rotor_simulates_like_the_rigid_one(speed_rpm) -> None:
    # E × 10⁴ puts the first bending mode near 78 kHz, far above the loop: the bending
    # coordinates must not change the sampled step response (rigid modes, gyroscopics)
    flex, rigid = _flexible(1e4)
    ctrls = {
        "PID": _pid_on(rigid, 150.0, 0.1),
        "modal": ModalDecoupling.from_targets(
            rigid.rigid_rotor, (2 * np.pi * 150, 0.3), (2 * np.pi * 200, 0.3)
        ),
        # output-feedback decoupling with a PD channel at 100 Hz, ζ = 0.7
        "decoupled PD": OutputFeedbackController(
            rigid.rigid_rotor, PDChannel((2 * np.pi * 100) ** 2, 2 * 0.7 * 2 * np.pi * 100)
        ),
    }
    sim = SimulationSettings(
        "step", 0.02, sample_rate=200e3, rotor_speed=speed_rpm * RPM, step_size=1e-5
    )
    a = run_simulation(flex, ctrls, sim)
    b = run_simulation(rigid, ctrls, sim)
    for got, want in ((a.displacement, b.displacement), (a.tool, b.tool), (a.current, b.current)):
        for c in range(len(ctrls)):  # each controller against its own response
            assert np.abs(got[c] - want[c]).max() <= 1e-3 * np.abs(want[c]).max()
    # every controller follows the step: x_A reaches at least half of it
    assert np.all(np.abs(b.displacement[:, :, 0]).max(axis=1) > 0.5 * 1e-5)
    if speed_rpm:  # the run at speed couples the planes: y moves
        assert np.abs(b.displacement[..., 2]).max() > 1e-3 * np.abs(b.displacement[..., 0]).max()


def test_unstable_bending_mode_grows_at_the_rate_of_its_closed_loop_root() -> None:
    # The rigid model's 150 Hz PID (pure derivative): `lobes check` finds a bending root near
    # 3.4 kHz with ζ ≈ −0.11. The sampled loop adds about one sample of lag (hold and
    # backward difference), so its growth rate tends to the root's as the rate rises.
    flex, _ = _flexible()
    pid = _pid_on(flex, 150.0, 0.1)
    lam = flex.poles(pid, 0.0)[0]
    root = lam[np.argmax(lam.real)]
    assert root.real > 0
    errors = []
    for fs in (200e3, 400e3):
        sim = SimulationSettings("step", 0.01, sample_rate=fs, step_size=1e-6)
        res = run_simulation(flex, {"PID": pid}, sim)
        rate = _envelope_rate(res.time, res.displacement[0, :, 0], 0.004, 2 * np.pi / root.imag)
        errors.append(abs(rate / root.real - 1.0))
    assert errors[1] < 0.05
    assert errors[1] < 0.6 * errors[0]  # first order in the sample period


@pytest.mark.slow
def test_stable_controller_settles_at_the_rate_of_its_slowest_root() -> None:
    # configs/qiao2020_flexible.yaml's soft PID: stable with the bending modes; after the
    # catch its slowest closed-loop root (the 15 Hz suspension) sets the decay.
    flex, _ = _flexible()
    soft = _pid_on(flex, 15.0, 0.1, 300.0)
    lam = flex.poles(soft, 0.0)[0]
    root = lam[np.argmax(lam.real)]
    assert root.real < 0
    sim = SimulationSettings("startup", 0.4, sample_rate=200e3, switch_on_time=0.0)
    res = run_simulation(flex, {"soft": soft}, sim)
    x = res.displacement[0]
    for axis in (0, 1):
        rate = _envelope_rate(res.time, x[:, axis], 0.1, 2 * np.pi / root.imag)
        assert rate == pytest.approx(root.real, rel=0.05)
    assert np.abs(x[-1000:]).max() < 0.1 * np.abs(x[:1000]).max()


@pytest.mark.slow
def test_simulate_runs_on_a_flexible_rotor(tmp_path) -> None:
    text = FLEXIBLE.read_text() + (
        "simulation:\n  scenario: startup\n  duration_s: 0.02\n  sample_rate_hz: 200000\n"
        "  startup: {offset_mm: [0.02, 0.03, 0.0, 0.0], switch_on_s: 0.0}\n"
    )
    cfg = tmp_path / "flex.yaml"
    cfg.write_text(text)
    r = CliRunner().invoke(app, ["simulate", str(cfg), "--out", str(tmp_path / "o"), "--quiet"])
    assert r.exit_code == 0, r.output
    rows = (tmp_path / "o" / "simulation.csv").read_text().splitlines()
    assert rows[0].split(",") == TABLE_HEADER
    assert len(rows) == 1 + round(0.02 * 200000) + 1
