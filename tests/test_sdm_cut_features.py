"""The SDM with a helix, variable pitch and runout (several delays over one period), checked
by exact equivalences with the straight, uniform cutter's map, by continuity, and against
the zero-order variable-pitch solution (Altintas, Engin & Budak 1999) at high immersion."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import KR, KT, STIFFNESS, WN, ZETA

from lobes.cutting import Cutting, time_varying_directional_matrix
from lobes.stability.sdm import Discretization, sdm_boundary, spectral_radius
from lobes.stability.sdm_delays import delay_maps, delay_schedule, period_angle
from lobes.stability.sdm_map import period_maps, radii, step_schedule
from lobes.stability.zoa_pitch import pitch_boundary
from lobes.structures import ModalStructure, Mode
from lobes.units import HZ, RPM

ONE_DOF = ModalStructure(modes_x=(Mode(WN, ZETA, STIFFNESS),))
TWO_DOF = ModalStructure(modes_x=(Mode(WN, ZETA, STIFFNESS),), modes_y=(Mode(WN, ZETA, STIFFNESS),))
D = 0.016
SPEEDS = np.array([5200.0, 9000.0, 13500.0, 21000.0]) * RPM
# Small maps (dense eigenvalues) and a tight root: the equivalences hold to round-off. The
# same steps on both sides: the resolution rule would raise each cutter's on its own.
EXACT = Discretization(steps=16, route="dense", resolve=False)


def cut(teeth: int = 2, ae: float = 0.5, **kw: object) -> Cutting:
    return Cutting(teeth, KT, KR, ae, "down", tool_diameter=D, **kw)  # type: ignore[arg-type]


def test_equal_pitches_given_explicitly_are_the_uniform_tool():
    ss = TWO_DOF.state_space()
    plain = sdm_boundary(ss, cut(4), SPEEDS, 10e-3)
    given = sdm_boundary(ss, cut(4, pitch_angles=(np.pi / 2,) * 4), SPEEDS, 10e-3)
    np.testing.assert_allclose(given.depth_limit, plain.depth_limit, rtol=1e-12)


def test_helix_zero_and_zero_runout_are_the_straight_boundary():
    ss = ONE_DOF.state_space()
    plain = sdm_boundary(ss, cut(), SPEEDS, 10e-3)
    neutral = cut(helix_angle=0.0, runout=(0.0, 0.0), feed_per_tooth=1e-4)
    np.testing.assert_allclose(
        sdm_boundary(ss, neutral, SPEEDS, 10e-3).depth_limit, plain.depth_limit, rtol=1e-9
    )


@pytest.mark.parametrize("ae", [1.0, 0.3])
def test_delay_map_of_a_straight_cutter_is_the_straight_map(ae):
    ss, c = ONE_DOF.state_space(), cut(ae=ae)
    omega, depth = 9000 * RPM, 1.2e-3
    straight = radii(period_maps(ss, step_schedule(c, 30), omega), np.array([depth]), "dense")
    sch = delay_schedule(c, 30, depth)
    mu = delay_maps(ss, sch, sch.dtheta / omega, depth).leading("dense")
    assert min(abs(mu - straight[1][0]), abs(mu - np.conj(straight[1][0]))) < 1e-12
    # Over a revolution: the tooth period's map squared (the history reaches half of it).
    assert period_angle(c) == np.pi
    sch = delay_schedule(c, 30, depth, period=2 * np.pi)
    mu2 = delay_maps(ss, sch, sch.dtheta / omega, depth).leading("dense")
    assert min(abs(mu2 - straight[1][0] ** 2), abs(mu2 - np.conj(straight[1][0] ** 2))) < 1e-12


def test_period_is_the_fewest_teeth_after_which_pitch_and_runout_repeat():
    assert period_angle(cut(4)) == pytest.approx(np.pi / 2)
    alternating = tuple(np.radians([70.0, 110.0, 70.0, 110.0]))
    assert period_angle(cut(4, pitch_angles=alternating)) == pytest.approx(np.pi)
    odd = tuple(np.radians([80.0, 100.0, 85.0, 95.0]))
    assert period_angle(cut(4, pitch_angles=odd)) == 2 * np.pi
    runout = {"runout": (5e-6, 0.0, 5e-6, 0.0), "feed_per_tooth": 1e-4}
    assert period_angle(cut(4, **runout)) == pytest.approx(np.pi)


def test_runout_with_every_tooth_cutting_everywhere_is_no_runout():
    # Equal offsets: every chip is the runout-free one, only the period is a revolution.
    ss = ONE_DOF.state_space()
    plain = sdm_boundary(ss, cut(), SPEEDS, 10e-3, EXACT, rtol=1e-11)
    same = cut(runout=(9e-6, 9e-6), feed_per_tooth=5e-5)
    got = sdm_boundary(ss, same, SPEEDS, 10e-3, EXACT, rtol=1e-11)
    np.testing.assert_allclose(got.depth_limit, plain.depth_limit, rtol=1e-9)


@pytest.mark.parametrize("ae", [1.0, 0.4])
def test_one_tooth_out_of_the_cut_is_a_one_tooth_cutter(ae):
    # N = 2 with r1 − r2 ≥ f_z: tooth 2 never cuts, tooth 1 cuts the surface it left one
    # revolution earlier; a 1-tooth cutter has that delay. Same nodes: 2·16 cutting steps
    # per revolution for the 2-tooth cutter, 32 for the 1-tooth one.
    ss = ONE_DOF.state_space()
    fz = 4e-5
    two = cut(ae=ae, runout=(fz * 1.01, 0.0), feed_per_tooth=fz)
    one = cut(teeth=1, ae=ae)
    got = sdm_boundary(ss, two, SPEEDS, 10e-3, EXACT, rtol=1e-11)
    ref = sdm_boundary(ss, one, SPEEDS, 10e-3, dataclasses.replace(EXACT, steps=32), rtol=1e-11)
    assert np.isfinite(ref.depth_limit).all()
    np.testing.assert_allclose(got.depth_limit, ref.depth_limit, rtol=1e-9)


def test_small_runout_moves_the_boundary_little():
    ss = ONE_DOF.state_space()
    plain = sdm_boundary(ss, cut(), SPEEDS, 10e-3).depth_limit
    small = sdm_boundary(ss, cut(runout=(1e-7, 0.0), feed_per_tooth=1e-4), SPEEDS, 10e-3)
    # Tooth 2 is out of the cut only where f_z sin φ < r1 − r2: 1e-3 rad of the arc.
    assert np.max(np.abs(small.depth_limit / plain - 1)) < 0.01


@pytest.mark.parametrize("beta", [1e-4, 1e-6, 1e-9])
def test_helix_boundary_tends_to_the_straight_one(beta):
    ss = ONE_DOF.state_space()
    plain = sdm_boundary(ss, cut(), SPEEDS, 10e-3, EXACT, rtol=1e-11).depth_limit
    got = sdm_boundary(ss, cut(helix_angle=beta), SPEEDS, 10e-3, EXACT, rtol=1e-11).depth_limit
    # O(ψ_b) with ψ_b = 2 b tan β / D ≈ 1e-3 β/m·b: the gap shrinks with β.
    assert np.max(np.abs(got / plain - 1)) < 20 * beta + 1e-9


def test_helix_schedule_matrices_are_the_depth_average_of_straight_teeth():
    # The SDM's own schedule, against straight-tooth schedules of slices of the depth.
    beta, depth = np.radians(40.0), 4e-3
    c = cut(ae=0.6, helix_angle=beta)
    sch = delay_schedule(c, 20, depth)
    psi = 2 * depth * np.tan(beta) / D
    theta = sch.node_angle[:-1][sch.cut]
    z = (np.arange(4000) + 0.5) / 4000

    phi = theta[:, None, None] - psi * z[None, :, None] + np.array([0.0, np.pi])[None, None]
    straight = time_varying_directional_matrix(phi, *c.angles, KR).sum(axis=2).mean(axis=1)
    np.testing.assert_allclose(
        sch.k_start[sch.cut].sum(axis=1), 0.5 * KT * straight, atol=3e-4 * KT
    )


def test_helix_map_at_zero_depth_is_the_free_structure():
    ss = ONE_DOF.state_space()
    omega = 9000 * RPM
    rho, _ = spectral_radius(ss, cut(helix_angle=np.radians(30)), omega, 0.0)
    lam = np.linalg.eigvals(ss.a)
    assert rho == pytest.approx(np.exp(lam.real.max() * 2 * np.pi / (2 * omega)), rel=1e-9)


def test_variable_pitch_sdm_agrees_with_the_zero_order_extension_in_slotting():
    ss = TWO_DOF.state_space()
    c = Cutting(4, KT, 0.3, 1.0, "down", pitch_angles=tuple(np.radians([70, 110, 70, 110])))
    speeds = np.array([9000.0, 13000.0, 17000.0, 23000.0]) * RPM
    w = np.linspace(500, 1600, 20000) * HZ
    zoa = pitch_boundary(TWO_DOF.frf(w), w, c, speeds).depth_limit
    sdm = sdm_boundary(ss, c, speeds, 10e-3, Discretization(80)).depth_limit
    np.testing.assert_allclose(sdm, zoa, rtol=0.05)


@pytest.mark.parametrize("helix", [0.0, 0.5])
def test_alternating_pitch_map_over_a_revolution_is_its_half_revolution_map_squared(helix):
    ss = TWO_DOF.state_space()
    c = cut(4, ae=0.7, helix_angle=helix, pitch_angles=tuple(np.radians([70, 110, 70, 110])))
    omega, depth = 11000 * RPM, 0.4e-3
    half = delay_schedule(c, 6, depth)
    whole = delay_schedule(c, 6, depth, period=2 * np.pi)
    mu = delay_maps(ss, half, half.dtheta / omega, depth).leading("dense")
    mu2 = delay_maps(ss, whole, whole.dtheta / omega, depth).leading("arnoldi")
    # μ and its conjugate are both multipliers: either may come first.
    assert min(abs(mu2 - mu**2), abs(mu2 - np.conj(mu**2))) < 1e-9 * abs(mu2)


@pytest.mark.parametrize(
    "kw",
    [
        {"teeth": 2, "ae": 1.0, "pitch_angles": (np.radians(160.0), np.radians(200.0))},
        {"teeth": 4, "ae": 0.5, "pitch_angles": tuple(np.radians([70.0, 110.0, 70.0, 110.0]))},
        {"teeth": 3, "ae": 0.3, "runout": (20e-6, 0.0, -10e-6), "feed_per_tooth": 1e-4},
    ],
)
@pytest.mark.slow
def test_delay_norm_bound_certifies_only_maps_inside_its_radius(kw):
    from lobes.stability.sdm_delays import _Maps
    from lobes.stability.sdm_map import CERT_RADIUS

    ss, c = TWO_DOF.state_space(), cut(**kw)
    for omega in np.array([6000.0, 14000.0]) * RPM:
        maps = _Maps(ss, c, 24, omega)
        assert maps.assembly is not None
        assert maps.assembly.bound is not None
        depths = 10e-3 * np.geomspace(1e-4, 1.0, 30)
        certified = maps.assembly.bound.certified(depths)
        rho = np.array([abs(maps.at(float(a)).leading("dense")) for a in depths])
        # A proof, never a guess: every certified depth has every multiplier inside R.
        assert np.all(rho[certified] < CERT_RADIUS)
        # Useful: the lowest depths (ρ at most a little above the free structure's) pass.
        assert certified[:3].all()
        assert not certified[rho >= 1.0].any()


@pytest.mark.parametrize("structure", [ONE_DOF, TWO_DOF])
def test_helix_certificate_in_closed_form_is_the_batched_one(structure):
    from lobes.stability.sdm_delays import HelixSearch, _certified, _Maps
    from lobes.stability.sdm_map import certified_stable

    ss = structure.state_space()
    for ae in (1.0, 0.3):
        c = cut(teeth=3, ae=ae, helix_angle=np.radians(35.0))
        search = HelixSearch(_Maps(ss, c, 24, 11000 * RPM), 10e-3, EXACT, 1e-4)
        depths = 10e-3 * np.geomspace(1e-4, 1.0, 25)
        closed = [_certified(search.per_at(float(a)), float(a)) for a in depths]
        batched = [certified_stable(search.per_at(float(a)), np.array([a]))[0] for a in depths]
        assert closed == batched
        assert any(closed)
        assert not all(closed)


@pytest.mark.slow
def test_helix_root_by_depth_secant_is_the_newton_root():
    from lobes.stability.sdm_delays import HelixSearch, _Maps

    ss = TWO_DOF.state_space()
    c = cut(teeth=4, ae=0.5, helix_angle=np.radians(30.0))
    method = Discretization(steps=40)
    agree = 0
    for omega in np.linspace(6000.0, 24000.0, 7) * RPM:
        roots = []
        for secant in (False, True):
            search = HelixSearch(_Maps(ss, c, 40, omega), 20e-3, method, 1e-4)
            search.secant = secant
            k = search.scan()
            assert k is not None
            assert k >= 0
            roots.append(search._root(float(search.fine[k]), float(search.fine[k + 1]), k))
        newton, secant_root = roots
        assert secant_root is not None
        if newton is not None:
            np.testing.assert_allclose(secant_root[0], newton[0], rtol=1e-9)
            assert abs(secant_root[1] - newton[1]) < 1e-7
            agree += 1
        # Either way, the multiplier crosses the unit circle there.
        a = secant_root[0]
        rho = [abs(search.maps.at(a * f).leading("dense")) for f in (1 - 1e-5, 1 + 1e-5)]
        assert rho[0] < 1.0 < rho[1]
    assert agree >= 3


@pytest.mark.slow
@pytest.mark.parametrize(
    "kw",
    [
        {"teeth": 2, "ae": 1.0, "pitch_angles": (np.radians(160.0), np.radians(200.0))},
        {"teeth": 4, "ae": 0.5, "pitch_angles": tuple(np.radians([70.0, 110.0, 70.0, 110.0]))},
    ],
)
def test_several_delay_root_by_interpolation_is_the_crossing_of_rho(kw):
    from scipy.optimize import brentq

    from lobes.stability.sdm_delays import DelaySearch, _Maps

    ss, c = TWO_DOF.state_space(), cut(**kw)
    method = Discretization(steps=24)
    found = 0
    for omega in np.linspace(6000.0, 24000.0, 5) * RPM:
        search = DelaySearch(_Maps(ss, c, 24, omega), 20e-3, method, 1e-4)
        k = search.scan()
        assert k is not None
        if k < 0:
            continue
        lo, hi = float(search.fine[k]), float(search.fine[k + 1])
        root = search._root(lo, hi, k)
        if root is None:
            continue
        found += 1
        # The crossing to 1e-12 by bisection-type brentq on the same map's ρ − 1.
        maps = search.maps

        def excess(a: float, maps: _Maps = maps) -> float:
            return abs(maps.at(a).leading("dense")) - 1.0

        exact = brentq(excess, lo, hi, xtol=1e-15, rtol=1e-12)
        np.testing.assert_allclose(root[0], exact, rtol=1e-6)
        assert abs(abs(root[1]) - 1.0) < 1e-3
    assert found >= 3
