"""Time-domain milling (lobes.sim.milling) against the SDM boundary and closed forms.

1-DOF benchmark of docs/theory.md §6 (N = 2, Kt = 6e8 N/m², Kr = 1/3, fn = 922 Hz, ζ = 0.011).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import KR, KT, STIFFNESS, WN, ZETA

from lobes.cutting import Cutting
from lobes.sim.milling import simulate_milling
from lobes.stability.sdm import Discretization, sdm_boundary, spectral_radius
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
