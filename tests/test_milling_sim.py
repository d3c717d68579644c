"""Time-domain milling (lobes.sim.milling) against the SDM boundary and closed forms.

1-DOF benchmark of docs/theory.md §6 (N = 2, Kt = 6e8 N/m², Kr = 1/3, fn = 922 Hz, ζ = 0.011).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import KR, KT, STIFFNESS, WN, ZETA

from lobes.cutting import Cutting, SpeedVariation
from lobes.sim.milling import simulate_milling
from lobes.stability.sdm import Discretization, sdm_boundary, spectral_radius
from lobes.stability.ssv import ssv_boundary
from lobes.structures import ModalStructure, Mode

K = STIFFNESS
BENCH = ModalStructure(modes_x=(Mode(WN, ZETA, K),)).state_space()


def rpm(n: float) -> float:
    return 2 * np.pi * n / 60


@pytest.mark.parametrize(
    ("ae", "n", "kind"),
    [
        (1.0, 5000.0, "hopf"),
        (1.0, 10000.0, "hopf"),
        (0.05, 16000.0, "flip"),
        (0.05, 21000.0, "hopf"),
    ],
)
def test_verdict_brackets_sdm_boundary(ae: float, n: float, kind: str) -> None:
    # Truth: the SDM boundary (an independent, linear route). The nonlinear simulation must
    # settle at 0.85× and chatter at 1.15× it, at the multiplier's frequency. At 0.85× the
    # transient shrinks by only 1.3–6 % per tooth period (SDM: ρ = 0.935–0.987), so settling
    # within 5 % of the forced response takes up to 110 revolutions.
    cut = Cutting(2, KT, KR, ae, "down")
    omega = rpm(n)
    b = sdm_boundary(BENCH, cut, np.array([omega]), 0.02, Discretization(60))
    assert b.kind[0] == kind
    limit = b.depth_limit[0]
    stable = simulate_milling(BENCH, cut, omega, 0.85 * limit, revolutions=150)
    chatter = simulate_milling(BENCH, cut, omega, 1.15 * limit)
    assert stable.verdict == "stable"
    assert np.isnan(stable.chatter_freq)
    assert chatter.verdict == "chatter"
    # Fold the simulated frequency into [0, ωT/2], as SDM reports it; the saturated
    # (nonlinear) chatter drifts a little from the linear one: 3 % of ωT.
    wt = 2 * omega
    folded = abs((chatter.chatter_freq + wt / 2) % wt - wt / 2)
    assert folded == pytest.approx(b.chatter_freq[0], abs=0.03 * wt)
    # Physically near the mode, not at an alias (Altintas 2000: fc a little above fn).
    assert 0.8 * WN < chatter.chatter_freq < 1.2 * WN


@pytest.mark.parametrize("factor", [0.5, 0.85])
def test_once_per_tooth_decay_is_the_sdm_spectral_radius(factor: float) -> None:
    # Truth: SDM's spectral radius of the one-period map (an independent route). In the
    # linear regime (no tooth leaves the cut) the once-per-tooth samples converge at that
    # rate, so the fitted decay is it, up to the two discretizations.
    cut = Cutting(2, KT, KR, 1.0, "down")
    omega = rpm(10000)
    limit = sdm_boundary(BENCH, cut, np.array([omega]), 0.02, Discretization(60)).depth_limit[0]
    rho, _ = spectral_radius(BENCH, cut, omega, factor * limit, Discretization(60))
    sim = simulate_milling(BENCH, cut, omega, factor * limit)
    assert sim.out_of_cut == 0.0
    assert sim.decay == pytest.approx(rho, abs=3e-3)


def test_stable_slot_mean_force_is_the_static_closed_form() -> None:
    # In a settled tooth-periodic cut u(t) = u(t − T): the chip is f_t sin φ exactly, and
    # for slotting the mean force is (Altintas 2000, §3.2) F̄x = −N a Kt f_t Kr / 4,
    # F̄y = N a Kt f_t / 4, whatever the structure.
    omega, depth, ft = rpm(10000), 1e-4, 1e-4
    cut = Cutting(2, KT, KR, 1.0, "down")
    sim = simulate_milling(BENCH, cut, omega, depth, steps_per_tooth=128, feed_per_tooth=ft)
    assert sim.verdict == "stable"
    last = sim.force[sim.tooth_pass_index[-2] : sim.tooth_pass_index[-1]]
    mean = last.mean(axis=0)
    expected = np.array([-2 * depth * KT * ft * KR / 4, 2 * depth * KT * ft / 4])
    np.testing.assert_allclose(mean, expected, rtol=1e-3)


def test_zero_depth_does_nothing() -> None:
    sim = simulate_milling(BENCH, Cutting(2, KT, KR, 1.0), rpm(10000), 0.0, revolutions=4)
    assert not sim.force.any()
    assert not sim.displacement.any()
    assert sim.verdict == "stable"
    assert sim.time.shape == (sim.displacement.shape[0],)
    np.testing.assert_allclose(np.diff(sim.time[sim.tooth_pass_index]), np.pi / rpm(10000))


def test_bad_input_raises() -> None:
    cut = Cutting(2, KT, KR, 1.0)
    with pytest.raises(ValueError, match="spindle_speed"):
        simulate_milling(BENCH, cut, 0.0, 1e-4)
    with pytest.raises(ValueError, match="depth"):
        simulate_milling(BENCH, cut, 100.0, -1e-4)
    with pytest.raises(ValueError, match="steps_per_tooth"):
        simulate_milling(BENCH, cut, 100.0, 1e-4, steps_per_tooth=1)
    with pytest.raises(ValueError, match="feed_per_tooth"):
        simulate_milling(BENCH, cut, 100.0, 1e-4, feed_per_tooth=0.0)


# Two directions, unequal, so that both force components matter.
TWO = ModalStructure(
    modes_x=(Mode(WN, ZETA, K),), modes_y=(Mode(1.1 * WN, ZETA, 1.3 * K),)
).state_space()


def _same_run(a, b, n: int | None = None) -> None:
    n = n or min(a.displacement.shape[0], b.displacement.shape[0])
    for x, y in ((a.displacement[:n], b.displacement[:n]), (a.force[:n], b.force[:n])):
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * np.abs(y).max())


@pytest.mark.parametrize(
    "neutral",
    [
        {},
        {"tool_diameter": 0.016, "helix_angle": 0.0},
        {"pitch_angles": (np.pi / 2,) * 4},
        {"tool_diameter": 0.016, "runout": (0.0,) * 4, "feed_per_tooth": 1e-4},
        {"tool_diameter": 0.016, "process_damping": 2e5},
    ],
)
@pytest.mark.parametrize("factor", [0.5, 1.3])
def test_cut_features_at_neutral_values_reproduce_the_straight_tooth_run(neutral, factor) -> None:
    # Two implementations: the slot surface of straight teeth, and the general march (the
    # surface from the recorded earlier passes, per tooth and slice). At 1.3× the limit teeth
    # leave the cut, so the multiple regeneration is compared too; process damping, not a
    # neutral value, is in both.
    omega = rpm(12000)
    plain = Cutting(4, KT, KR, 0.5, "down")
    limit = sdm_boundary(TWO, plain, np.array([omega]), 0.02, Discretization(40)).depth_limit[0]
    depth = factor * limit
    damped = {k: v for k, v in neutral.items() if k in ("tool_diameter", "process_damping")}
    ref_cut = Cutting(4, KT, KR, 0.5, "down", **damped) if "process_damping" in damped else plain
    ref = simulate_milling(TWO, ref_cut, omega, depth, revolutions=20, route="straight")
    run = simulate_milling(
        TWO, Cutting(4, KT, KR, 0.5, "down", **neutral), omega, depth, revolutions=20,
        route="general",
    )  # fmt: skip
    _same_run(run, ref)
    assert run.verdict == ref.verdict


def test_equal_pitches_equal_the_uniform_cutter() -> None:
    omega, depth = rpm(12000), 2e-4
    uniform = Cutting(3, KT, KR, 0.3, "up")
    given = Cutting(3, KT, KR, 0.3, "up", pitch_angles=(2 * np.pi / 3,) * 3)
    a = simulate_milling(TWO, uniform, omega, depth, revolutions=10, route="general")
    b = simulate_milling(TWO, given, omega, depth, revolutions=10, route="general")
    _same_run(b, a)


@pytest.mark.parametrize("depth", [2e-4, 1.5e-3])
def test_a_tooth_out_of_the_cut_by_runout_is_a_tooth_removed(depth: float) -> None:
    # Tooth 1 sits 10 mm inside the others, beyond the reach of even the chatter's vibration
    # (0.9 mm here): it never touches the surface, and the two-tooth cutter at f_z is the
    # one-tooth cutter at 2 f_z (the same table feed per revolution), stable at 0.2 mm and
    # chattering (teeth leaving the cut) at 1.5 mm.
    omega, fz = rpm(9000), 1e-4
    two = Cutting(2, KT, KR, 1.0, "down", tool_diameter=0.016, runout=(0.0, -1e-2),
                  feed_per_tooth=fz)  # fmt: skip
    one = Cutting(1, KT, KR, 1.0, "down")
    a = simulate_milling(TWO, two, omega, depth, revolutions=30, feed_per_tooth=fz)
    b = simulate_milling(
        TWO, one, omega, depth, revolutions=30, steps_per_tooth=128, feed_per_tooth=2 * fz
    )
    _same_run(a, b)
    assert a.verdict == b.verdict
    assert a.period_name == "revolution"


def _helical_force(phi0: float, cut: Cutting, depth: float, fz: float) -> np.ndarray:
    """Force [N] on a rigid tool from every tooth of a helical cutter at angle ``phi0``:
    ``dF = Kt·h·(−(cos φ + Kr sin φ), sin φ − Kr cos φ) dz`` along the edge
    ``φ = φ0 + α_j − c z``, ``c = 2 tan β / D``, integrated in closed form in φ. Tooth j cuts
    the surface tooth j+1 left ``pitch_j/Ω`` earlier: ``h = N f_z (pitch_j/2π) sin φ``."""
    c = 2 * np.tan(cut.helix_angle) / cut.tool_diameter
    st, ex = cut.angles

    def prim(p: float) -> np.ndarray:  # ∫ sinφ cosφ, ∫ sin²φ
        return np.array([np.sin(p) ** 2 / 2, p / 2 - np.sin(2 * p) / 4])

    total = np.zeros(2)
    alphas = np.concatenate([[0.0], np.cumsum(cut.pitches)[:-1]])
    for alpha, pitch in zip(alphas, cut.pitches, strict=True):
        feed = cut.teeth * fz * pitch / (2 * np.pi)
        top = phi0 + alpha
        for turn in (-2, -1, 0, 1):
            lo = max(top - c * depth, st + 2 * np.pi * turn)
            hi = min(top, ex + 2 * np.pi * turn)
            if hi > lo:
                sc, ss = prim(hi) - prim(lo)
                total += cut.kt * feed / c * np.array([-(sc + cut.kr * ss), ss - cut.kr * sc])
    return total


@pytest.mark.slow
def test_helical_force_on_a_rigid_tool_is_the_integral_along_the_edge() -> None:
    # Independent route: the closed-form integral of the elemental forces along a helical
    # edge (Altintas 2000, §2.5) on a tool 1e8 times stiffer than the benchmark (its
    # deflection, 1e-13 m, leaves the chip f_z sin φ). The slices converge at first order
    # (an edge entering mid-slice), so 2000 slices agree to 1e-3 and the default to a few %.
    stiff = ModalStructure(modes_x=(Mode(WN, 0.05, 1e8 * K),), modes_y=(Mode(WN, 0.05, 1e8 * K),))
    cut = Cutting(3, KT, KR, 0.5, "down", tool_diameter=0.012, helix_angle=np.radians(30),
                  pitch_angles=tuple(np.radians([110.0, 120.0, 130.0])))  # fmt: skip
    omega, depth, fz, m = rpm(6000), 4e-3, 1e-4, 64
    per_rev = 3 * m
    theta = 2 * np.pi * (np.arange(per_rev) + 0.5) / per_rev
    exact = np.array([_helical_force(t, cut, depth, fz) for t in theta])
    scale = np.abs(exact).max()
    for slices, tol in ((2000, 1e-3), (None, 3e-2)):
        sim = simulate_milling(stiff.state_space(), cut, omega, depth, revolutions=4,
                               steps_per_tooth=m, feed_per_tooth=fz, slices=slices)  # fmt: skip
        last = sim.force[-per_rev - 1 : -1]  # the last revolution, from slot 0
        assert np.abs(last - exact).max() < tol * scale


def test_zero_speed_variation_is_constant_speed() -> None:
    omega = rpm(10000)
    cut = Cutting(2, KT, KR, 0.5, "down")
    still = simulate_milling(TWO, cut, omega, 3e-4, revolutions=60, route="straight")
    varied = simulate_milling(
        TWO, cut, omega, 3e-4, revolutions=60, speed_variation=SpeedVariation(0.0, 0.25)
    )
    _same_run(varied, still, still.displacement.shape[0])
    np.testing.assert_allclose(varied.time[: still.time.size], still.time, rtol=1e-12)
    assert varied.period_name == "modulation period"


@pytest.mark.slow
@pytest.mark.parametrize(("factor", "verdict"), [(0.9, "stable"), (1.1, "chatter")])
def test_verdict_under_speed_variation_brackets_the_ssv_limit(factor: float, verdict: str) -> None:
    # Truth: the SDM with a time-varying delay (lobes.stability.ssv), an independent, linear
    # route. With the variation the forced response repeats each modulation period, which is
    # what the verdict samples; ±10 % at 0.1 × the speed lifts the limit 3.3× here.
    omega, v = rpm(6000), SpeedVariation(0.1, 0.1)
    limit = ssv_boundary(BENCH, Cutting(2, KT, KR, 1.0), v, [omega], 0.02, 80, [1e-3])
    depth = factor * float(limit.depth_limit[0])
    sim = simulate_milling(BENCH, Cutting(2, KT, KR, 1.0), omega, depth, speed_variation=v)
    assert sim.verdict == verdict
