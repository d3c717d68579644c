"""Stability under spindle speed variation (lobes.stability.ssv, lobes.spindle_speed) against
the constant-speed SDM, closed forms and the published trend.

1-DOF benchmark of docs/theory.md §6 (N = 2, Kt = 6e8 N/m², Kr = 1/3, fn = 922 Hz,
ζ = 0.011), slotting, down milling.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import KR, KT, STIFFNESS, WN, ZETA, run_cli, write_config
from scipy.integrate import quad

from lobes._discretize import hold_integrals
from lobes.cutting import Cutting, SpeedVariation
from lobes.errors import InputError
from lobes.problem import Problem
from lobes.spindle_speed import speed_profile
from lobes.stability.methods import SemiDiscretization
from lobes.stability.sdm import Discretization, critical_depth, spectral_radius
from lobes.stability.ssv import exponentials, ssv_boundary, ssv_radius
from lobes.structures import ModalStructure, Mode
from lobes.units import RPM

BENCH = ModalStructure(modes_x=(Mode(WN, ZETA, STIFFNESS),)).state_space()
SLOT = Cutting(2, KT, KR, 1.0, "down")


@pytest.mark.parametrize("waveform", ["sine", "triangle"])
def test_angle_is_the_integral_of_the_speed_and_time_its_inverse(waveform: str) -> None:
    p = speed_profile(SpeedVariation(0.3, 0.05, waveform), 1000.0, np.pi)
    tm = p.modulation_period
    kinks = (0.25 + 0.5 * np.arange(6)) * tm  # of the triangle, where quad needs a break
    for t in np.linspace(0.03, 2.7, 7) * tm:
        exact, _ = quad(
            lambda s: float(p.speed(s)), 0.0, t, limit=400, epsabs=1e-11,
            points=kinks[kinks < t],
        )  # fmt: skip
        assert float(p.angle(t)) == pytest.approx(exact, rel=1e-9)
    # w is a unit wave about the mean: the speed spans Ω0 (1 ± a), the angle k·span per Tm.
    t = np.linspace(0.0, tm, 4001)
    assert p.speed(t).max() == pytest.approx(1300.0, rel=1e-5)
    assert p.speed(t).min() == pytest.approx(700.0, rel=1e-5)
    assert float(p.angle(tm)) == pytest.approx(p.periods * np.pi, rel=1e-13)
    theta = np.linspace(-30.0, 500.0, 997)
    np.testing.assert_allclose(p.angle(p.time(theta)), theta, rtol=0, atol=1e-10)


def test_frequency_ratio_is_rounded_to_whole_tooth_periods() -> None:
    exact = speed_profile(SpeedVariation(0.1, 0.02), 1000.0, np.pi)
    assert exact.periods == 100
    assert not exact.rounded
    assert exact.note() == ""
    rounded = speed_profile(SpeedVariation(0.1, 0.021), 1000.0, np.pi)
    assert rounded.periods == 95  # 2/0.021 = 95.2 tooth periods
    assert rounded.frequency_ratio == pytest.approx(2 / 95, rel=1e-15)
    assert "0.021" in rounded.note()
    assert "95" in rounded.note()


def test_step_exponentials_in_the_eigenbasis_equal_the_augmented_expm() -> None:
    a, b = np.asarray(BENCH.a), np.asarray(BENCH.b)
    h = np.array([1e-9, 1e-6, 4e-5, 1e-3])
    phi, g0, g1 = exponentials(a, b, h)
    p_ref, gamma0, gamma1 = hold_integrals(a, b, h, first_order=True)
    np.testing.assert_allclose(phi, p_ref, rtol=0, atol=1e-12 * np.abs(p_ref).max())
    np.testing.assert_allclose(g1, gamma1, rtol=0, atol=1e-12 * np.abs(gamma1).max())
    ref0 = gamma0 - gamma1
    np.testing.assert_allclose(g0, ref0, rtol=0, atol=1e-12 * np.abs(ref0).max())


@pytest.mark.parametrize(("ratio", "passes"), [(0.5, 4), (0.1, 20), (0.021, 95)])
def test_zero_amplitude_map_is_the_tooth_period_map_to_the_power_k(
    ratio: float, passes: int
) -> None:
    # Truth: at constant speed the modulation-period map is the one-period map k times over,
    # so its multipliers are μ^k (k tooth passes per modulation period).
    omega, depth = 10000 * RPM, 3e-4
    method = Discretization(40, richardson=False, resolve=False)
    rho, mu = spectral_radius(BENCH, SLOT, omega, depth, method, route="dense")
    r_ssv, mu_ssv = ssv_radius(BENCH, SLOT, SpeedVariation(0.0, ratio), omega, depth, 40)
    assert r_ssv == pytest.approx(rho**passes, rel=1e-9)
    # μ and its conjugate are both multipliers
    assert min(abs(mu_ssv - mu**passes), abs(mu_ssv - np.conj(mu) ** passes)) < 1e-9


@pytest.mark.parametrize("richardson", [False, True])
def test_zero_amplitude_limit_equals_constant_speed_sdm(richardson: bool) -> None:
    omega = 10000 * RPM
    a0, _ = critical_depth(
        BENCH, SLOT, omega, 0.01, Discretization(40, richardson=richardson), rtol=1e-12
    )
    b = ssv_boundary(
        BENCH, SLOT, SpeedVariation(0.0, 0.1), [omega], 0.01, 40, [1.3 * a0], 1e-12, richardson
    )
    assert b.depth_limit[0] == pytest.approx(a0, rel=1e-9)


def test_tiny_amplitude_converges_to_constant_speed() -> None:
    omega = 6000 * RPM
    a0, _ = critical_depth(
        BENCH, SLOT, omega, 0.01, Discretization(40, richardson=False, resolve=False), 1e-12
    )
    gaps = []
    for amp in (1e-2, 1e-3, 1e-4):
        b = ssv_boundary(
            BENCH, SLOT, SpeedVariation(amp, 0.1), [omega], 0.01, 40, [a0], 1e-12, False
        )
        gaps.append(abs(b.depth_limit[0] / a0 - 1))
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 1e-5


@pytest.mark.slow
def test_limit_converges_at_second_order_in_the_step() -> None:
    # The same scheme as at constant speed: local error O(h³), so the depth error falls 4× per
    # halving of the step; Richardson's extrapolation removes that term.
    omega, v = 6000 * RPM, SpeedVariation(0.1, 0.1)

    def depth(steps: int, rich: bool) -> float:
        return float(ssv_boundary(BENCH, SLOT, v, [omega], 0.01, steps, [1e-3], 1e-10, rich)
                     .depth_limit[0])  # fmt: skip

    ref = depth(320, True)
    steps = np.array([40, 80, 160])
    err = np.array([abs(depth(s, False) - ref) for s in steps])
    order = np.polyfit(np.log(steps), np.log(err), 1)[0]
    assert order < -1.8
    assert abs(depth(160, True) - ref) < 0.1 * err[-1]


@pytest.mark.slow
def test_variation_raises_the_limit_at_low_speed() -> None:
    # Published trend: far below the main lobe, where the lobes crowd together, a speed
    # variation of ±10 % lifts the limit well above the constant-speed lobes' minima
    # (Insperger & Stépán 2004 for turning; Zatarain et al. 2008 and Seguy et al. 2010 for
    # milling). Compared qualitatively: the lowest limit over 2500–4000 rpm at least doubles.
    speeds = np.linspace(2500, 4000, 6) * RPM
    method = Discretization(80)
    const = np.array([critical_depth(BENCH, SLOT, s, 0.01, method)[0] for s in speeds])
    varied = ssv_boundary(BENCH, SLOT, SpeedVariation(0.1, 0.1), speeds, 0.01, 80, const)
    assert varied.depth_limit.min() > 2.0 * const.min()
    assert np.all(varied.kind != "")


def test_refuses_a_cutter_it_does_not_model() -> None:
    cut = Cutting(2, KT, KR, 1.0, "down", pitch_angles=(2.8, 2 * np.pi - 2.8))
    with pytest.raises(ValueError, match="uniform pitch"):
        ssv_radius(BENCH, cut, SpeedVariation(0.1, 0.1), 6000 * RPM, 1e-4)


SSV_CONFIG = """\
name: ssv
structure:
  modes:
    x: [{frequency_hz: 922, damping_ratio: 0.011, stiffness_n_per_m: 1.34005e6}]
    y: []
cutting:
  teeth: 2
  kt_n_per_mm2: 600
  kr: 0.333333333333
  radial_immersion: 1.0
  milling: down
sweep:
  method: sdm
  spindle_speed_rpm: {min: 3000, max: 3400, points: 3}
  sdm_steps: 40
  spindle_speed_variation: {amplitude_ratio: 0.1, frequency_ratio: 0.21}
output:
  dir: out
"""


def test_sweep_writes_the_varied_boundary_and_says_how_the_ratio_was_rounded(tmp_path) -> None:
    out = tmp_path / "out"
    res = run_cli("sweep", str(write_config(tmp_path, SSV_CONFIG)), "--out", str(out), "-q")
    assert res.exit_code == 0, res.output
    assert "frequency_ratio 0.21 is taken as 0.2" in res.stderr
    rows = (out / "boundary.csv").read_text().splitlines()
    assert len(rows) == 4
    assert rows[0].endswith(",lobe,b_lim_constant_speed_mm")
    varied, constant = (np.array([float(r.split(",")[i]) for r in rows[1:]]) for i in (3, 6))
    # Far below the main lobe the variation lifts the lowest limit (it may lower a pocket).
    assert varied.min() > constant.min() > 0
    assert (out / "lobes.png").stat().st_size > 0


def test_sweep_refuses_zoa_naming_the_field(tmp_path) -> None:
    out = tmp_path / "out"
    text = SSV_CONFIG.replace("method: sdm", "method: zoa")
    res = run_cli("sweep", str(write_config(tmp_path, text)), "--out", str(out), "-q")
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert "sweep.spindle_speed_variation" in lines[0], res.stderr
    assert not out.exists()


def test_an_overlay_method_that_does_not_model_it_is_refused_first(tmp_path) -> None:
    out = tmp_path / "out"
    path = str(write_config(tmp_path, SSV_CONFIG))
    res = run_cli("sweep", path, "--overlay", "zoa", "--out", str(out), "-q")
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert "sweep.spindle_speed_variation: sweep.method zoa does not model it" in lines[0]
    assert not out.exists()


def test_sdm_refuses_speed_variation_with_a_helix_naming_the_field() -> None:
    cut = Cutting(2, KT, KR, 1.0, "down", tool_diameter=0.016, helix_angle=0.5)
    problem = Problem.single(
        ModalStructure(modes_x=(Mode(WN, ZETA, STIFFNESS),)), cut, np.array([3000 * RPM]),
        np.linspace(600, 1600, 500) * 2 * np.pi,
    ).with_(speed_variation=SpeedVariation(0.1, 0.1))  # fmt: skip
    with pytest.raises(InputError, match=r"sweep\.spindle_speed_variation"):
        SemiDiscretization(40).solve(problem)


@pytest.mark.slow
def test_sweep_warns_where_a_chatter_period_gets_too_few_steps(tmp_path) -> None:
    # At 3000 rpm and 160 steps a chatter period at the lowest speed spans 17 steps (the
    # varied limit 3.7% off the converged one); at 9000 rpm, 52: no warning.
    def warned(low: int, high: int, name: str) -> bool:
        text = SSV_CONFIG.replace(
            "{min: 3000, max: 3400, points: 3}", f"{{min: {low}, max: {high}, points: 2}}"
        )
        text = text.replace("sdm_steps: 40", "sdm_steps: 160")
        res = run_cli("sweep", str(write_config(tmp_path, text, f"{name}.yaml")), "--out",
                      str(tmp_path / name), "-q")  # fmt: skip
        assert res.exit_code == 0, res.output
        return "spans fewer than 20 of the 160 steps" in res.stderr

    assert warned(3000, 3100, "low")
    assert not warned(9000, 9100, "high")
