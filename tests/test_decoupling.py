"""Output-feedback decoupling (Li & Zeng (2023) §3) and the channel laws (§4), frequency domain."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from pydantic import ValidationError

from lobes.amb.bearings import Bearings
from lobes.amb.controllers import ModalDecoupling
from lobes.amb.decoupling import (
    FuzzyPDChannel,
    OutputFeedbackController,
    PDChannel,
    SlidingModeChannel,
    decouple,
    decoupling_indices,
)
from lobes.amb.rotor import Rotor, station_map
from lobes.amb.spindle import AmbSpindle
from lobes.config.simulation import (
    OutputFeedbackConfig,
    SimulationConfig,
    build_output_feedback_controller,
)

# Li & Zeng (2023) Table 1 (magnitudes of the negative stiffnesses)
ROTOR = Rotor(2.8, 0.0214, 7.646e-4)
BEARINGS = Bearings(-0.1217, 0.13383, 3.2368e5, 43.7931)
CONFIGS = Path(__file__).resolve().parents[1] / "configs"
S_POINTS = np.array([0.5j, 3.0 + 40.0j, 700.0j, -2.0 + 1e4j])


def _random_case(seed: int) -> tuple[Rotor, Bearings, np.ndarray]:
    rng = np.random.default_rng(seed)
    rotor = Rotor(rng.uniform(1, 40), rng.uniform(0.01, 0.5), rng.uniform(1e-3, 0.4))
    za, zb = -rng.uniform(0.05, 0.3), rng.uniform(0.05, 0.4)
    bearings = Bearings(za, zb, rng.uniform(1e4, 1e6), rng.uniform(10, 300))
    ts = station_map(za + rng.uniform(-0.03, 0.03), zb + rng.uniform(-0.03, 0.03))
    return rotor, bearings, ts


def _assert_diagonal_double_integrator(h: np.ndarray, s: np.ndarray) -> None:
    h2 = h * (s**2)[:, None, None]
    off = h2 - np.diagonal(h2, axis1=1, axis2=2)[..., None] * np.eye(4)
    assert np.abs(off).max() <= 1e-9 * np.abs(np.diagonal(h2, axis1=1, axis2=2)).min()
    np.testing.assert_allclose(np.diagonal(h2, axis1=1, axis2=2), 1.0, rtol=1e-9)


def test_li_zeng_2023_decoupling_gives_double_integrators() -> None:
    dec = decouple(ROTOR, BEARINGS, BEARINGS.station_map())
    np.testing.assert_array_equal(dec.indices, [1, 1, 1, 1])
    _assert_diagonal_double_integrator(dec.transfer(S_POINTS), S_POINTS)
    # B* = B21 from Table 1 (docs/theory.md §3: 45.95, not the paper's printed 48.92); F = ks/ki
    assert dec.b_star[0, 0] == pytest.approx(45.95, abs=0.01)
    assert dec.b_star[1, 1] == pytest.approx(52.29, abs=0.01)
    np.testing.assert_allclose(np.diag(dec.feedback), 3.2368e5 / 43.7931, rtol=1e-12)
    assert np.abs(dec.feedback - np.diag(np.diag(dec.feedback))).max() < 1e-9


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_asymmetric_rotor_non_collocated_sensors_decouples(seed: int) -> None:
    rotor, bearings, ts = _random_case(seed)
    dec = decouple(rotor, bearings, ts)
    np.testing.assert_array_equal(dec.indices, [1, 1, 1, 1])
    _assert_diagonal_double_integrator(dec.transfer(S_POINTS), S_POINTS)


def test_decoupled_transfer_at_speed_matches_rotor_model() -> None:
    # independent route: the rotor in q with the decoupler closed around it
    rotor, bearings, ts = _random_case(7)
    dec = decouple(rotor, bearings, ts)
    spin = 2000.0
    tb = bearings.station_map()
    s = S_POINTS[:, None, None]
    z = (
        rotor.mass_matrix() * s**2
        + rotor.gyroscopic(spin) * s
        - bearings.ks * tb.T @ tb
        + bearings.ki * tb.T @ dec.feedback @ ts
    )
    h_ref = ts @ np.linalg.solve(z, np.broadcast_to(bearings.ki * tb.T @ dec.compensation, z.shape))
    np.testing.assert_allclose(dec.transfer(S_POINTS, spin), h_ref, rtol=1e-7)
    off = h_ref[:, 0, 2:]  # x plane ← y plane: the gyroscopic coupling returns
    assert (np.abs(off).max(axis=1) / np.abs(h_ref[:, 0, 0])).max() > 1e-3


def test_coupling_rate_is_gyroscopic_and_linear_in_speed() -> None:
    dec = decouple(ROTOR, BEARINGS, BEARINGS.station_map())
    assert dec.coupling_rate(0.0) == 0.0
    w = 2 * np.pi * 1000  # 60000 rpm, Li & Zeng's (2023) upper speed
    assert dec.coupling_rate(2 * w) == pytest.approx(2 * dec.coupling_rate(w))
    # collocated: ‖A22‖ is Jz Ω / J times a geometry factor of order one
    ratio = dec.coupling_rate(w) / (ROTOR.polar_inertia * w / ROTOR.transverse_inertia)
    assert 0.5 < ratio < 2.0


def test_decoupling_indices_of_a_chain() -> None:
    # ẍ = u, y = x: index 1; y = ẋ... a triple integrator with y = x gives index 2
    a = np.diag([1.0, 1.0], k=1)
    b = np.array([[0.0], [0.0], [1.0]])
    c = np.array([[1.0, 0.0, 0.0]])
    d, b_star = decoupling_indices(a, b, c)
    assert d.tolist() == [2]
    assert b_star.tolist() == [[1.0]]


def test_pd_decoupling_is_modal_decoupling_with_m_kp() -> None:
    # F + P (kp + kd s) = (ks/ki) T_b T_s⁻¹ + (T_bᵀ)⁻¹ M (kp + kd s) T_s⁻¹ / ki
    rotor, bearings, ts = _random_case(11)
    kp, kd = 150.0, 20.0
    law = OutputFeedbackController(rotor, PDChannel(kp, kd)).law(bearings, ts)
    m, j = rotor.mass, rotor.transverse_inertia
    modal = ModalDecoupling(m * kp, m * kd, j * kp, j * kd).law(bearings, ts)
    np.testing.assert_allclose(law.proportional, modal.proportional, rtol=1e-10)
    np.testing.assert_allclose(law.derivative, modal.derivative, rtol=1e-10)


@pytest.mark.parametrize(
    ("channel", "gains"),
    [
        (PDChannel(), (150.0, 20.0)),
        (FuzzyPDChannel(), (150.0, 40.0)),  # Table 2 at e = ė = 0: ZO / PB
        (SlidingModeChannel(), (100.0 * 201.0, 301.0)),  # K = k + ε/φ = 201
    ],
)
def test_amb_spindle_accepts_output_feedback_controllers(channel, gains) -> None:
    spindle = AmbSpindle.collocated(ROTOR, BEARINGS, 0.2)
    ctrl = OutputFeedbackController(ROTOR, channel)
    assert channel.linear_gains() == pytest.approx(gains)
    spindle.check_stable(ctrl, [0.0, 1000.0, 6000.0], "ofd")
    frf = spindle.tool_frf(ctrl, np.linspace(1.0, 2000.0, 50), [0.0, 3000.0])
    assert frf.shape == (2, 50, 2, 2)
    assert np.all(np.isfinite(frf))
    # at Ω = 0 the closed loop's roots are the channel's, s² + kd s + kp, four times
    lam = np.linalg.eigvals(spindle.state_space(ctrl, 0.0).a)
    expected = np.roots([1.0, gains[1], gains[0]])
    for root in expected:
        assert np.sum(np.abs(lam - root) < 1e-6 * abs(root)) == 4


def test_fuzzy_rules_follow_table_2() -> None:
    f = FuzzyPDChannel()
    dkp, dkd = f.deltas(np.array([0.0, 1e-3, -1e-3, 0.0]), np.array([0.0, 0.0, 0.0, 1e-3]))
    np.testing.assert_allclose(dkp, [0.0, 30.0, 30.0, 0.0])  # ZO, PB, PB, ZO
    np.testing.assert_allclose(dkd, [20.0, -20 / 3, -20 / 3, 20.0])  # PB, NS, NS, PB
    # e = NS, ė = PS → kd PS (Table 2 row NS, column PS)
    dkp, dkd = f.deltas(np.array([-0.833e-5]), np.array([1.6667e-5]))
    assert dkp[0] == pytest.approx(10.0, abs=1e-2)
    assert dkd[0] == pytest.approx(20 / 3, abs=1e-2)
    # Table 2 is point-symmetric: (e, ė) and (−e, −ė) tune alike
    rng = np.random.default_rng(0)
    e, ed = rng.uniform(-4e-5, 4e-5, 200), rng.uniform(-8e-5, 8e-5, 200)
    for a, b in zip(f.deltas(e, ed), f.deltas(-e, -ed), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)
    with pytest.raises(ValueError, match="kd"):
        FuzzyPDChannel(kd=5.0)


def test_sliding_mode_reaches_and_is_linear_in_the_layer() -> None:
    smc = SlidingModeChannel()
    rng = np.random.default_rng(1)
    e, ed = rng.uniform(-1e-3, 1e-3, 500), rng.uniform(-0.1, 0.1, 500)
    s = smc.surface(e, ed)
    # channel ÿ = r with constant reference: ë = −r, ṡ = v ė − r
    s_dot = smc.surface_slope * ed - smc.acceleration(e, ed)
    assert np.all(s * s_dot <= 0)  # V = s²/2 decreases (Li & Zeng (2023) Eq. (27))
    inside = np.abs(s) < smc.boundary_layer
    kp, kd = smc.linear_gains()
    np.testing.assert_allclose(smc.acceleration(e, ed)[inside], (kp * e + kd * ed)[inside])


def test_output_feedback_config_builds_each_law() -> None:
    for law, cls in (("pd", PDChannel), ("fuzzy_pd", FuzzyPDChannel)):
        ctrl = build_output_feedback_controller(OutputFeedbackConfig(law=law), ROTOR)
        assert isinstance(ctrl.channel, cls)
    cfg = OutputFeedbackConfig(law="sliding_mode", reaching_gain_per_s=50.0)
    ctrl = build_output_feedback_controller(cfg, ROTOR)
    assert isinstance(ctrl.channel, SlidingModeChannel)
    assert ctrl.channel.reaching_gain == 50.0
    with pytest.raises(ValidationError, match="not a parameter of law 'pd'"):
        OutputFeedbackConfig(law="pd", reaching_gain_per_s=50.0)
    with pytest.raises(ValidationError):
        OutputFeedbackConfig(law="lqr")  # type: ignore[arg-type]
    with pytest.raises(ValidationError):
        OutputFeedbackConfig(law="pd", kp=150.0)  # type: ignore[call-arg]


@pytest.mark.parametrize(
    "name",
    ["li2023_step", "li2023_disturbance", "li2023_tracking", "qiao2020_startup"],
)
def test_shipped_configs_parse(name: str) -> None:
    data = yaml.safe_load((CONFIGS / f"{name}.yaml").read_text())
    assert set(data) >= {"name", "structure", "controllers", "cutting", "sweep", "simulation"}
    SimulationConfig.model_validate(data["simulation"])
    for entry in data["controllers"]:
        if "output_feedback_decoupling" in entry:
            OutputFeedbackConfig.model_validate(entry["output_feedback_decoupling"])
