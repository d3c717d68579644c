"""Discretized one-period map (lobes.stability.sdm) against invariants and independent routes.

Benchmark (docs/theory.md §6; Insperger & Stépán 2004, Gradišek et al. 2005): N = 2,
Kt = 6e8 N/m², Kr = 1/3, fn = 922 Hz, ζ = 0.011, m = 0.03993 kg, one mode in x, down milling.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import KR, KT, STIFFNESS, WN, ZETA
from scipy.optimize import brentq

from lobes.cutting import Cutting, time_varying_directional_matrix
from lobes.errors import UnstableStructureError
from lobes.stability.sdm import (
    Discretization,
    critical_depth,
    sdm_boundary,
    spectral_radius,
    steps_needed,
    unfold_chatter_freq,
)
from lobes.structures import ModalStructure, Mode, StateSpace
from lobes.units import RPM

K = STIFFNESS
BENCH = ModalStructure(modes_x=(Mode(WN, ZETA, K),)).state_space()


def rpm(n: float) -> float:
    return 2 * np.pi * n / 60


def bench_cut(ae: float, teeth: int = 2) -> Cutting:
    return Cutting(teeth, KT, KR, ae, "down")


def hill_flip_depth(ss: StateSpace, cut: Cutting, omega: float, harmonics: int = 30) -> float:
    """Depth [m] of the flip boundary (μ = −1) by the multi-frequency (Hill) method.

    Independent of the time stepping: with ``u = e^{iωT t/2} Σ u_k e^{ikωT t}`` the delay
    term is ``1 − e^{−iπ} = 2`` for every harmonic, so ``u = a·Kt·H u`` with
    ``H_kl = G(i(ωT/2 + kωT))·A_{k−l}`` (A_r Fourier coefficients of the directional matrix):
    a flip boundary is ``a = 1/(Kt ν)`` for a real positive eigenvalue ``ν`` of ``H``.
    """
    n_teeth = cut.teeth
    wt = n_teeth * omega
    n_samp = 4096
    theta = np.arange(n_samp) / n_samp * 2 * np.pi / n_teeth
    phi = theta[:, None] + 2 * np.pi * np.arange(n_teeth) / n_teeth
    a_t = time_varying_directional_matrix(phi, *cut.angles, cut.kr).sum(axis=1)
    a_r = np.fft.fft(a_t, axis=0) / n_samp
    ks = np.arange(-harmonics, harmonics + 1)
    g = ss.frf(wt / 2 + ks * wt)
    h = np.einsum("kij,kljm->kilm", g, a_r[(ks[:, None] - ks[None, :]) % n_samp])
    nu = np.linalg.eigvals(h.reshape(2 * ks.size, 2 * ks.size))
    real = nu[(np.abs(nu.imag) < 1e-6 * np.abs(nu)) & (nu.real > 0)].real
    return 1.0 / (cut.kt * real.max()) if real.size else np.inf


def random_stable_state_space(n: int, seed: int) -> StateSpace:
    """Three modes in mixed coordinates: a general (A, B, C), not block-diagonal.

    The velocities are first scaled by 1/ωn (a physically scaled state), then mixed by a
    random rotation and scaled by factors in [0.1, 10]: mixing raw positions with raw
    velocities (ratio ωn ≈ 6e3) would make e^{Ah} itself ill-conditioned for any method.
    """
    rng = np.random.default_rng(seed)
    modes = ModalStructure(
        modes_x=(Mode(WN, ZETA, K), Mode(2.3 * WN, 0.03, 3 * K)),
        modes_y=(Mode(1.4 * WN, 0.02, 2 * K),),
    ).state_space()
    assert modes.a.shape == (n, n)
    wn = np.repeat([WN, 2.3 * WN, 1.4 * WN], 2)
    phys = np.diag(np.where(np.arange(n) % 2 == 0, 1.0, 1.0 / wn))
    rot, _ = np.linalg.qr(rng.normal(size=(n, n)))
    t = np.diag(10.0 ** rng.uniform(-1, 1, n)) @ rot @ phys
    ti = np.linalg.inv(t)
    return StateSpace(t @ modes.a @ ti, t @ modes.b, modes.c @ ti)


@pytest.mark.parametrize("ae", [1.0, 0.05])
def test_zero_depth_radius_is_free_structure_decay(ae: float) -> None:
    # Without cutting the one-period map is e^{AT} (history rows add only zero multipliers).
    ss = random_stable_state_space(6, seed=1)
    omega = rpm(9000)
    period = 2 * np.pi / (2 * omega)
    rho, _ = spectral_radius(ss, bench_cut(ae), omega, 0.0)
    sigma = np.linalg.eigvals(ss.a).real.max()
    assert rho == pytest.approx(np.exp(sigma * period), rel=1e-9)


def test_state_coordinates_do_not_change_the_boundary() -> None:
    # Invariant: a similarity transform of a general (A, B, C) leaves the multipliers alone.
    modal = ModalStructure(
        modes_x=(Mode(WN, ZETA, K), Mode(2.3 * WN, 0.03, 3 * K)),
        modes_y=(Mode(1.4 * WN, 0.02, 2 * K),),
    ).state_space()
    mixed = random_stable_state_space(6, seed=2)
    cut = bench_cut(0.5)
    speeds = np.array([rpm(8000), rpm(17000)])
    a = sdm_boundary(modal, cut, speeds, 0.02).depth_limit
    b = sdm_boundary(mixed, cut, speeds, 0.02).depth_limit
    np.testing.assert_allclose(b, a, rtol=1e-6)


@pytest.mark.slow
def test_constant_directional_matrix_matches_delay_equation() -> None:
    # Four-flute slotting: the teeth in cut sum sin2φ, cos2φ to zero, so A(t) is constant
    # and the delay equation ẋ = Ax + (aKt/2)BĀC(x − x(t−T)) is autonomous. Truth: its
    # D-curve. One direction flexible (two modes in x) → a single branch
    # λ(ω) = g_xx(iω)·Ā_xx, boundary a(ω) = 2/(Kt λ (1 − e^{−iωT})) where Im a = 0.
    cut = bench_cut(1.0, teeth=4)
    phi = np.linspace(0.1, 1.4, 7)[:, None] + np.pi / 2 * np.arange(4)  # off the jumps
    a_t = time_varying_directional_matrix(phi, *cut.angles, KR).sum(axis=1)
    np.testing.assert_allclose(a_t, np.broadcast_to(a_t[0], a_t.shape), atol=1e-12)
    a_bar = a_t[0, 0, 0]
    st = ModalStructure(modes_x=(Mode(WN, ZETA, K), Mode(2.1 * WN, 0.02, 4 * K)))
    ss = st.state_space()
    for n in (7000.0, 13000.0):
        omega = rpm(n)
        period = 2 * np.pi / (4 * omega)

        def depth(w: float, period: float = period) -> complex:
            g = st.frf(np.array([w]))[0, 0, 0]
            return complex(2 / (KT * g * a_bar * (1 - np.exp(-1j * w * period))))

        w = np.linspace(1.0, 4 * WN, 40001)
        im = np.array([depth(x).imag for x in w])
        roots = [
            brentq(lambda x: depth(x).imag, w[i], w[i + 1])
            for i in np.flatnonzero(np.sign(im[:-1]) != np.sign(im[1:]))
        ]
        cand = [(depth(r).real, r) for r in roots if depth(r).real > 0]
        a_true, w_true = min(cand)
        a_sdm, mu = critical_depth(ss, cut, omega, 0.05, Discretization(40))
        assert a_sdm == pytest.approx(a_true, rel=1e-3)
        # The multiplier is e^{±iωc T} (μ and μ̄ are both multipliers).
        assert abs(np.angle(mu)) == pytest.approx(
            abs(np.angle(np.exp(1j * w_true * period))), abs=1e-3
        )


def _slope(steps: list[int], values: list[float], reference: float) -> float:
    err = np.abs(np.asarray(values) - reference)
    return float(np.polyfit(np.log(steps), np.log(err), 1)[0])


@pytest.mark.parametrize(
    ("ae", "n"),
    [(1.0, 10000.0), (0.05, 16000.0), (0.3, 11000.0)],
    ids=["slot-hopf", "low-immersion-flip", "entry-inside-period"],
)
def test_convergence_order(ae: float, n: float) -> None:
    # Expected: second order for the plain map (linear force interpolation, steps on
    # entry/exit, so the jumps of A(t) do not cap it); about fourth after Richardson.
    cut, omega = bench_cut(ae), rpm(n)
    ref, _ = critical_depth(BENCH, cut, omega, 0.02, Discretization(320), rtol=1e-9)
    steps = [10, 20, 40, 80]
    plain = [
        critical_depth(
            BENCH, cut, omega, 0.02, Discretization(m, richardson=False, resolve=False), 1e-9
        )[0]
        for m in steps
    ]
    assert -2.3 < _slope(steps, plain, ref) < -1.8
    rich = [
        critical_depth(BENCH, cut, omega, 0.02, Discretization(m, resolve=False), 1e-10)[0]
        for m in steps
    ]
    assert _slope(steps[:3], rich[:3], ref) < -3.0


def test_flip_lobes_at_low_immersion_match_hill_method() -> None:
    # a_e/D = 0.05: flip lobes between Hopf lobes (Insperger & Stépán 2004, Fig. 9) that
    # ZOA cannot see. Truth for the depth: the multi-frequency flip condition.
    cut = bench_cut(0.05)
    speeds = rpm(1.0) * np.array([15000.0, 16000.0, 17000.0, 18000.0, 21000.0, 22000.0])
    b = sdm_boundary(BENCH, cut, speeds, 0.02)
    assert list(b.kind) == ["flip"] * 4 + ["hopf"] * 2
    np.testing.assert_allclose(b.multiplier[:4], -1.0, atol=1e-3)  # at root·(1 + rtol)
    np.testing.assert_allclose(b.chatter_freq[:4], speeds[:4], rtol=1e-12)  # ωT/2 = NΩ/2
    for i, omega in enumerate(speeds):
        hill = hill_flip_depth(BENCH, cut, omega)
        if b.kind[i] == "flip":
            assert b.depth_limit[i] == pytest.approx(hill, rel=2e-3)
        else:  # a Hopf limit lies below any flip boundary
            assert b.depth_limit[i] < hill


def test_slotting_flip_lobes_are_real() -> None:
    # The issue expected no flip lobes in slotting (a_e/D = 1). The SDM finds them for this
    # two-flute benchmark (for 2 flutes the oscillating part of A(t) is as large as its
    # mean), and an independent route, the multi-frequency flip condition, confirms them at
    # the same depth. So this test pins the physics, not the expectation: flips at high
    # speed, Hopf at the low-speed lobe minimum.
    cut = bench_cut(1.0)
    speeds = rpm(1.0) * np.array([10000.0, 15900.0, 20000.0, 21000.0])
    b = sdm_boundary(BENCH, cut, speeds, 0.02)
    assert list(b.kind) == ["hopf", "hopf", "flip", "flip"]
    for i in (2, 3):
        assert b.depth_limit[i] == pytest.approx(hill_flip_depth(BENCH, cut, speeds[i]), rel=2e-3)
    for i in (0, 1):
        assert b.depth_limit[i] < hill_flip_depth(BENCH, cut, speeds[i])


@pytest.mark.slow
def test_slotting_minimum_near_zoa_closed_form() -> None:
    # ZOA (Altintas & Budak 1995) closed form for one x mode in slotting:
    # min b_lim = 8kζ(1+ζ)/(N Kt Kr) = 0.298 mm. ZOA keeps only the mean of A(t); for two
    # flutes the dropped harmonics are as large as the mean, so the exact boundary differs
    # by a few per cent (measured: SDM minimum 6 % above ZOA). Tolerance: within 0–10 %.
    zoa = 8 * K * ZETA * (1 + ZETA) / (2 * KT * KR)
    speeds = rpm(1.0) * np.linspace(5000, 25000, 81)
    b = sdm_boundary(BENCH, bench_cut(1.0), speeds, 0.01)
    ratio = np.nanmin(b.depth_limit) / zoa
    assert 1.0 < ratio < 1.10


def test_chatter_freq_is_principal_and_unfolds_near_mode() -> None:
    omega = rpm(10000)
    b = sdm_boundary(BENCH, bench_cut(1.0), np.array([omega]), 0.01)
    wt = 2 * omega
    assert 0 <= b.chatter_freq[0] <= wt / 2
    phys = unfold_chatter_freq(b.chatter_freq, omega, 2, WN)[0]
    # Chatter just above the natural frequency (Altintas 2000): fn < fc < fn + ωT/2.
    assert WN < phys < WN + wt / 2
    assert np.isclose(np.mod(phys, wt), b.chatter_freq[0]) or np.isclose(
        np.mod(-phys, wt), b.chatter_freq[0]
    )


def test_stable_everywhere_reports_inf() -> None:
    b = sdm_boundary(BENCH, bench_cut(1.0), np.array([rpm(10000)]), 1e-4)
    assert b.depth_limit[0] == np.inf
    assert b.kind[0] == ""
    assert np.isnan(b.chatter_freq[0])


def test_bad_input_raises() -> None:
    cut = bench_cut(1.0)
    with pytest.raises(ValueError, match="steps"):
        Discretization(1)
    with pytest.raises(ValueError, match="island_steps"):
        Discretization(40, island_steps=1)
    with pytest.raises(ValueError, match="start"):
        Discretization(40, start="middle")
    with pytest.raises(ValueError, match="route"):
        Discretization(40, route="qr")
    with pytest.raises(ValueError, match="spindle_speed"):
        sdm_boundary(BENCH, cut, np.array([100.0, 0.0]), 0.01)
    with pytest.raises(ValueError, match="spindle_speed"):
        spectral_radius(BENCH, cut, -1.0, 1e-3)
    with pytest.raises(ValueError, match="depth_max"):
        sdm_boundary(BENCH, cut, np.array([100.0]), 0.0)
    with pytest.raises(ValueError, match="depth"):
        spectral_radius(BENCH, cut, 100.0, -1e-3)


def test_unstable_structure_is_refused() -> None:
    # The core raises a domain error; the CLI maps it to `error: structure: ...` (exit 2).
    unstable = ModalStructure(modes_x=(Mode(WN, -0.01, K),)).state_space()
    with pytest.raises(UnstableStructureError, match="unstable or marginal"):
        sdm_boundary(unstable, bench_cut(1.0), np.array([rpm(10000)]), 0.01)


def _amb_state_space() -> StateSpace:
    # Qiao & Tang (2020) Table 1 spindle, decentralized PID (as configs/qiao2020_amb_spindle.yaml)
    from lobes.amb.bearings import Bearings
    from lobes.amb.controllers import DecentralizedPID
    from lobes.amb.rotor import Rotor
    from lobes.amb.spindle import AmbSpindle

    rotor, bearings = Rotor(25.8, 0.2251, 0.3388), Bearings(-0.15, 0.15, 15.08e4, 37.7)
    spindle = AmbSpindle.collocated(rotor, bearings, tool_position=0.30)
    pid = DecentralizedPID.from_translation_target(rotor, bearings, 2 * np.pi * 150, 0.1)
    return spindle.state_space(pid, rpm(6000))


AMB_CUT = Cutting(teeth=4, kt=2173e6, kr=0.3, radial_immersion=0.6, milling="down")


@pytest.mark.parametrize(
    ("name", "cut", "speed_rpm", "depths_mm"),
    [
        ("modal-1dof", bench_cut(1.0), 9000.0, [0.1, 0.48, 2.0]),
        ("modal-mixed", bench_cut(0.5), 17000.0, [0.2, 1.0, 4.0]),
        ("modal-flip", bench_cut(0.05), 16000.0, [1.0, 5.5, 8.0]),
        ("amb-pid", AMB_CUT, 5000.0, [0.2, 1.0, 3.0]),
    ],
)
@pytest.mark.parametrize("steps", [40, 160])
def test_arnoldi_and_dense_routes_give_the_same_leading_multiplier(
    name: str, cut: Cutting, speed_rpm: float, depths_mm: list[float], steps: int
) -> None:
    # Independent routes to one number: dense eigvals of the formed one-period map, and
    # ARPACK on the matrix-free product of sparse step maps (a different construction).
    ss = {
        "modal-1dof": BENCH,
        "modal-mixed": random_stable_state_space(6, seed=3),
        "modal-flip": BENCH,
        "amb-pid": _amb_state_space(),
    }[name]
    method = Discretization(steps)
    for depth in np.array(depths_mm) * 1e-3:
        rho_d, mu_d = spectral_radius(ss, cut, rpm(speed_rpm), depth, method, route="dense")
        rho_a, mu_a = spectral_radius(ss, cut, rpm(speed_rpm), depth, method, route="arnoldi")
        assert rho_a == pytest.approx(rho_d, rel=1e-9)
        # μ and μ̄ are both multipliers: compare the pair.
        assert min(abs(mu_a - mu_d), abs(mu_a - np.conj(mu_d))) <= 1e-8 * rho_d


def test_characteristic_function_vanishes_at_the_multipliers() -> None:
    # The n×n reduction det(μI − Ψ(a(1 − 1/μ))) that refines the roots must vanish at every
    # nonzero multiplier of the full (n + rM)-sized map, and nowhere near them otherwise.
    from lobes.stability import sdm_map

    ss = random_stable_state_space(6, seed=4)
    per = sdm_map.period_maps(ss, sdm_map.step_schedule(bench_cut(0.5), 40), rpm(11000))
    depth = 1.5e-3
    mu = np.linalg.eigvals(sdm_map.monodromy_maps(per, np.array([depth]))[0])
    lead = mu[np.argsort(-np.abs(mu))[:6]]
    theta = -1j * np.log(lead)  # μ = e^{iθ}, θ complex off the unit circle
    at_mu = np.abs(sdm_map.characteristic_function(per, np.full(6, depth), theta))
    off = np.abs(sdm_map.characteristic_function(per, np.full(6, depth), theta + 0.05))
    assert np.all(at_mu <= 1e-8 * off)


@pytest.mark.parametrize("seed", [1, 4, 7])
def test_stability_certificate_never_certifies_an_unstable_map(seed: int) -> None:
    # The norm bound that spares the island check its deepest solves must be a proof: every
    # depth it certifies has ρ < CERT_RADIUS on the formed map, and it certifies some.
    from lobes.stability import sdm_map

    ss = random_stable_state_space(6, seed=seed)
    for speed in (6000.0, 15000.0):
        per = sdm_map.period_maps(ss, sdm_map.step_schedule(bench_cut(0.5), 30), rpm(speed))
        depth = np.geomspace(1e-7, 1e-1, 40)
        ok = sdm_map.certified_stable(per, depth)
        rho = sdm_map.radii(per, depth, "dense")[0]
        assert ok[0]
        assert not ok[-1]
        assert np.all(rho[ok] < sdm_map.CERT_RADIUS)
        assert not ok[np.argmin(ok) :].any()  # a prefix: the bound grows with the depth


@pytest.mark.parametrize(
    ("ae", "speeds_rpm"),
    [(1.0, [5400.0, 6600.0, 9000.0, 12000.0, 21000.0]), (0.05, [15000.0, 16000.0, 21000.0])],
)
def test_zoa_started_search_gives_the_scan_depth(ae: float, speeds_rpm: list[float]) -> None:
    # The ZOA/neighbour start only changes where the search begins: every search ends in the
    # same fixed depth cell, so the depth must be the full scan's (hopf and flip lobes).
    cut, speeds = bench_cut(ae), rpm(1.0) * np.array(speeds_rpm)
    scan = sdm_boundary(BENCH, cut, speeds, 0.02, Discretization(40, start="scan"))
    zoa = sdm_boundary(BENCH, cut, speeds, 0.02, Discretization(40, start="zoa"))
    np.testing.assert_allclose(zoa.depth_limit, scan.depth_limit, rtol=1e-12)
    assert list(zoa.kind) == list(scan.kind)
    ss = _amb_state_space()
    amb = rpm(1.0) * np.array([2500.0, 7000.0, 12000.0])
    scan = sdm_boundary(ss, AMB_CUT, amb, 0.01, Discretization(40, start="scan"))
    zoa = sdm_boundary(ss, AMB_CUT, amb, 0.01, Discretization(40, start="zoa"))
    np.testing.assert_allclose(zoa.depth_limit, scan.depth_limit, rtol=1e-12)


def test_a_guess_above_an_unstable_island_does_not_skip_it() -> None:
    # a_e/D = 0.1 at 18000 rpm: unstable from 0.81 mm (flip) to 3.11 mm, stable again up to
    # 3.78 mm (measured on a 300-depth grid). A guess in that stable window would bracket the
    # 3.78 mm crossing; the island check evaluates the scan depths below and finds 0.81 mm.
    cut, speed = bench_cut(0.1), np.array([rpm(18000)])
    guess = np.array([3.45e-3])
    scan = sdm_boundary(BENCH, cut, speed, 0.02, Discretization(40, start="scan"))
    kept = sdm_boundary(BENCH, cut, speed, 0.02, Discretization(40), zoa_depth=guess)
    skipped = sdm_boundary(
        BENCH, cut, speed, 0.02, Discretization(40, islands=False), zoa_depth=guess
    )
    assert scan.depth_limit[0] == pytest.approx(0.81e-3, rel=0.02)
    assert scan.kind[0] == "flip"
    assert kept.depth_limit[0] == pytest.approx(scan.depth_limit[0], rel=1e-12)
    assert skipped.depth_limit[0] > 3.5e-3  # what the check is for
    # The check on a coarser map finds the island too; the depth is still this map's.
    coarse = Discretization(40, island_steps=10)
    on_coarse = sdm_boundary(BENCH, cut, speed, 0.02, coarse, zoa_depth=guess)
    assert on_coarse.depth_limit[0] == pytest.approx(scan.depth_limit[0], rel=1e-12)


def test_richardson_fallback_names_the_speeds() -> None:
    # Slotting below 7000 rpm at 10 steps: the 10- and 5-step maps land on different lobes
    # at some lobe crossings; those speeds must be named, and only those.
    speeds = rpm(1.0) * np.linspace(5000, 7000, 21)
    b = sdm_boundary(BENCH, bench_cut(1.0), speeds, 0.01, Discretization(10, resolve=False))
    fell_back = np.isfinite(b.depth_limit) & ~b.extrapolated
    assert fell_back.any()
    assert len(b.warnings) == 1
    for s in speeds[fell_back][:8]:
        assert f"{s / rpm(1.0):.0f}" in b.warnings[0]
    assert f"{fell_back.sum()} speed(s)" in b.warnings[0]


SLOT2 = Cutting(teeth=2, kt=KT, kr=KR, radial_immersion=1.0, milling="down")


@pytest.mark.slow
def test_low_speed_steps_are_raised_until_a_chatter_period_is_resolved():
    # At 500 rpm a 2-tooth period spans about 55 vibrations of the 922 Hz mode: 160 steps
    # per tooth period alone put 2.9 in a chatter period, and the limit came out 63% high.
    # The floor of steps per chatter period must make the default map agree with a map
    # four times finer, which resolves it by itself.
    speed = 500 * RPM
    coarse = sdm_boundary(BENCH, SLOT2, np.array([speed]), 10e-3, Discretization(steps=40))
    fine = sdm_boundary(BENCH, SLOT2, np.array([speed]), 10e-3, Discretization(steps=2800))
    assert coarse.steps[0] > 40
    assert fine.steps[0] == 2800
    assert coarse.depth_limit[0] == pytest.approx(fine.depth_limit[0], rel=5e-3)
    assert any("chatter period" in w for w in coarse.warnings)


def test_steps_needed_keeps_the_floor_where_the_chatter_period_is_resolved():
    # At 20000 rpm the tooth period holds 1.4 vibrations: 160 steps are plenty.
    speed = np.array([20000 * RPM, 500 * RPM])
    wc = np.array([WN, WN])
    need = steps_needed(SLOT2, np.array([160, 160]), speed, wc, WN)
    assert need[0] == 160
    # 55.3 vibrations per tooth period × 12 steps each, rounded up to even.
    periods = WN / (2 * np.pi) * (2 * np.pi / (2 * speed[1]))
    assert need[1] == pytest.approx(12 * periods, abs=2)


@pytest.mark.slow
def test_time_domain_agrees_with_sdm_in_slotting_at_low_speed():
    # 2-tooth slotting at 2500 rpm: the coarse default map once gave 1.45 mm here while the
    # simulation chattered at 0.9× of it; resolved, both agree at 0.9× and 1.1×.
    from lobes.sim.milling import simulate_milling

    speed = 2500 * RPM
    b, _ = critical_depth(BENCH, SLOT2, speed, 10e-3)
    assert simulate_milling(BENCH, SLOT2, speed, 0.9 * b).verdict == "stable"
    assert simulate_milling(BENCH, SLOT2, speed, 1.1 * b).verdict == "chatter"
