"""Process damping in the zero-order solution: the neutral value, the trend with the
coefficient and the speed, the exact fixed point on a 1-DOF structure, and the lobe bottom's
closed form (docs/theory.md §5)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.optimize
from conftest import KR, KT, STIFFNESS, ZETA

import lobes
from lobes.cutting import process_damping_matrix
from lobes.sim.milling import simulate_milling
from lobes.stability.results import ABOVE_DEPTH_MAX
from lobes.stability.sdm import critical_depth
from lobes.stability.sdm_map import period_maps, radii, step_schedule
from lobes.stability.zoa import lobe_boundary, zoa_lobes
from lobes.stability.zoa_damped import damped_frf, process_damped_boundary
from lobes.units import HZ, RPM

FN = 922 * HZ
TEETH = 2
DIAMETER = 0.02  # [m]
LOBES = 30
W = np.linspace(600, 1600, 4000) * HZ


def _tool(zeta: float = ZETA) -> lobes.ModalStructure:
    return lobes.ModalStructure(modes_x=(lobes.Mode(FN, zeta, STIFFNESS),))


def _cut(c: float) -> lobes.Cutting:
    return lobes.Cutting(TEETH, KT, KR, 1.0, "down", process_damping=c, tool_diameter=DIAMETER)


def _zeta_added(depth: float, speed: float, c: float) -> float:
    """Slotting, x only: ΔC = b·C·N/(2πV)·∫₀^π sin²φ dφ = b·C·N/(4V), V = D·Ω/2, as a
    damping ratio of the mode: ΔC/(2√(km)) = ΔC·ωn/(2k)."""
    added = depth * c * TEETH / (4 * DIAMETER * speed / 2)
    return added * FN / (2 * STIFFNESS)


def test_zero_coefficient_is_the_plain_zero_order_boundary() -> None:
    grid = np.linspace(5000, 25000, 40) * RPM
    frf = _tool().frf(W)
    plain = lobe_boundary(zoa_lobes(frf, W, _cut(0.0), LOBES), grid)
    damped = process_damped_boundary(frf, W, _cut(0.0), LOBES, grid, 10e-3)
    np.testing.assert_allclose(damped.depth_limit, plain.depth_limit, rtol=1e-12)
    np.testing.assert_array_equal(damped.lobe, plain.lobe)
    calls: list[tuple[int, int]] = []
    process_damped_boundary(frf, W, _cut(0.0), LOBES, grid[:3], 10e-3, lambda *a: calls.append(a))
    assert calls == [(1, 3), (2, 3), (3, 3)]
    assert damped_frf(frf, W, _cut(0.0), 1e-3, 1000.0) is frf


def test_mean_matrix_matches_quadrature() -> None:
    # Half immersion, up milling: the closed-form antiderivatives against a plain quadrature.
    cut = lobes.Cutting(3, KT, KR, 0.5, "up", process_damping=2e5, tool_diameter=DIAMETER)
    depth, speed = 1e-3, 600.0
    lo, hi = cut.angles
    phi = np.linspace(lo, hi, 20001)
    un = np.stack([np.sin(phi), np.cos(phi)])
    integrand = un[:, None, :] * un[None, :, :]
    arc = scipy.integrate.trapezoid(integrand, phi, axis=-1)
    expected = depth * 2e5 / (np.pi * DIAMETER * speed / (2 * np.pi)) * 3 / (2 * np.pi) * arc
    np.testing.assert_allclose(process_damping_matrix(cut, depth, speed), expected, rtol=1e-8)


@pytest.mark.slow
def test_limit_rises_with_the_coefficient_most_at_low_speed() -> None:
    grid = np.linspace(3000, 25000, 45) * RPM
    frf = _tool().frf(W)
    b = [
        process_damped_boundary(frf, W, _cut(c), LOBES, grid, 50e-3).depth_limit
        for c in (0, 5e3, 1.5e4)
    ]
    assert np.all(np.isfinite(b[2]))
    assert np.all(b[1] >= b[0])
    assert np.all(b[2] >= b[1])
    assert np.all(b[2] > b[1])
    # Process damping scales with 1/V: the gain is larger at the low end of the range.
    gain = b[2] / b[0]
    low, high = grid < 8000 * RPM, grid > 15000 * RPM
    assert gain[low].min() > gain[high].max()


@pytest.mark.parametrize("rpm", [3500.0, 6100.0, 9000.0])
def test_fixed_point_is_the_limit_of_the_structure_with_the_added_damping(rpm: float) -> None:
    # Independent route to the same equation: the damping added to the mode's own ratio.
    c = 1.2e4
    grid = np.array([rpm * RPM])
    b = float(
        process_damped_boundary(_tool().frf(W), W, _cut(c), LOBES, grid, 50e-3).depth_limit[0]
    )
    plain = lobe_boundary(zoa_lobes(_tool().frf(W), W, _cut(0.0), LOBES), grid).depth_limit[0]
    assert b > 1.01 * plain
    stiffer = _tool(ZETA + _zeta_added(b, grid[0], c))
    again = lobe_boundary(zoa_lobes(stiffer.frf(W), W, _cut(0.0), LOBES), grid).depth_limit[0]
    assert b == pytest.approx(float(again), rel=1e-6)


@pytest.mark.parametrize("lobe", [2, 4])
def test_lobe_bottom_closed_form(lobe: int) -> None:
    """1-DOF slotting, α_xx = −Kr·π: the limit at ωc is −2/(N·Kt·Kr·Re G), lowest at
    r = ωc/ωn = √(1 + 2ζ), where it is b = 8kζ(1+ζ)/(N·Kt·Kr), with κ = −r, so lobe k reaches
    it at Ω = 2π·ωc/(N·(π + 2·atan r + 2kπ)). With process damping ζ = ζ₀ + Δζ(b, Ω): one
    equation in ζ, solved here, gives the speed and the depth the solver must return."""
    c = 4e4

    def depth(z: float) -> float:
        return 8 * STIFFNESS * z * (1 + z) / (TEETH * KT * KR)

    def speed(z: float) -> float:
        r = np.sqrt(1 + 2 * z)
        return float(2 * np.pi * FN * r / (TEETH * (np.pi + 2 * np.arctan(r) + 2 * np.pi * lobe)))

    def residual(z: float) -> float:
        return z - ZETA - _zeta_added(depth(z), speed(z), c)

    z = scipy.optimize.brentq(residual, ZETA, 1.0, xtol=1e-16, rtol=1e-15)
    assert z > 1.1 * ZETA  # the damping added is not negligible
    w = np.sort(np.append(W, FN * np.sqrt(1 + 2 * z)))
    grid = np.array([speed(z)])
    got = process_damped_boundary(_tool().frf(w), w, _cut(c), LOBES, grid, 50e-3)
    assert got.lobe[0] == lobe
    assert got.depth_limit[0] == pytest.approx(depth(z), rel=1e-6)


def test_two_flexible_directions_satisfy_the_fixed_point() -> None:
    tool = lobes.ModalStructure(
        modes_x=(lobes.Mode(FN, ZETA, STIFFNESS),),
        modes_y=(lobes.Mode(1.1 * FN, 0.02, 2 * STIFFNESS),),
    )
    cut = dataclasses.replace(_cut(8e3), radial_immersion=0.5)
    grid = np.linspace(4000, 12000, 9) * RPM
    got = process_damped_boundary(tool.frf(W), W, cut, LOBES, grid, 50e-3)
    plain = lobe_boundary(zoa_lobes(tool.frf(W), W, cut, LOBES), grid).depth_limit
    assert np.all(got.depth_limit > plain)
    for speed, b in zip(grid, got.depth_limit, strict=True):
        g = damped_frf(tool.frf(W), W, cut, float(b), float(speed))
        again = lobe_boundary(zoa_lobes(g, W, cut, LOBES), np.array([speed])).depth_limit[0]
        assert float(again) == pytest.approx(float(b), rel=1e-9)


def test_stable_up_to_the_search_top_is_marked() -> None:
    grid = np.array([2000.0]) * RPM
    found = process_damped_boundary(_tool().frf(W), W, _cut(5e4), LOBES, grid, 10e-3)
    assert found.kind is not None
    assert found.kind[0] == ""
    assert found.label()[0] == str(found.lobe[0])
    top = 0.5 * float(found.depth_limit[0])
    capped = process_damped_boundary(_tool().frf(W), W, _cut(5e4), LOBES, grid, top)
    assert capped.kind is not None
    assert capped.kind[0] == ABOVE_DEPTH_MAX
    assert not np.isfinite(capped.depth_limit[0])
    assert capped.lobe[0] == -1


def test_bad_coefficient_and_missing_diameter() -> None:
    with pytest.raises(ValueError, match="process_damping"):
        lobes.Cutting(2, KT, KR, 1.0, process_damping=-1.0, tool_diameter=DIAMETER)
    with pytest.raises(ValueError, match="tool_diameter"):
        lobes.Cutting(2, KT, KR, 1.0, process_damping=1.0)


@pytest.mark.slow
def test_time_domain_agrees_at_low_speed() -> None:
    # Four teeth in slotting, where the zero-order averaging is close to the periodic
    # system; at 2500 rpm the process damping lifts the limit by ~40 %, so 0.9·b* chatters
    # without it and must not with it.
    cut = dataclasses.replace(_cut(3e4), teeth=4)
    grid = np.array([2500.0 * RPM])
    tool = _tool()
    b = float(process_damped_boundary(tool.frf(W), W, cut, LOBES, grid, 20e-3).depth_limit[0])
    plain = float(lobe_boundary(zoa_lobes(tool.frf(W), W, cut, LOBES), grid).depth_limit[0])
    assert 0.9 * b > 1.1 * plain
    ss, speed = tool.state_space(), float(grid[0])
    assert simulate_milling(ss, cut, speed, 0.9 * b).verdict == "stable"
    assert simulate_milling(ss, cut, speed, 1.1 * b).verdict == "chatter"
    without = dataclasses.replace(cut, process_damping=0.0)
    assert simulate_milling(ss, without, speed, 0.9 * b).verdict == "chatter"


@pytest.mark.slow
def test_sdm_carries_process_damping() -> None:
    # Four-tooth slotting at 2500 rpm: SDM's limit with the time-varying velocity feedback
    # is within 2 % of the zero-order one (1.1 % without process damping), above the limit
    # without it, and the time domain agrees at 0.9× and 1.1× of it.
    cut = dataclasses.replace(_cut(3e4), teeth=4)
    tool, speed = _tool(), 2500.0 * RPM
    ss = tool.state_space()
    b, mu = critical_depth(ss, cut, speed, 20e-3)
    zoa = process_damped_boundary(tool.frf(W), W, cut, LOBES, np.array([speed]), 20e-3)
    assert b == pytest.approx(float(zoa.depth_limit[0]), rel=0.02)
    without, _ = critical_depth(ss, dataclasses.replace(cut, process_damping=0.0), speed, 20e-3)
    assert b > 1.3 * without
    assert abs(mu) == pytest.approx(1.0, abs=1e-3)
    assert simulate_milling(ss, cut, speed, 0.9 * b).verdict == "stable"
    assert simulate_milling(ss, cut, speed, 1.1 * b).verdict == "chatter"


def test_sdm_routes_agree_with_process_damping() -> None:
    # The formed map and the matrix-free Arnoldi map carry the same process-damping term.
    cut = dataclasses.replace(_cut(3e4), teeth=4)
    per = period_maps(_tool().state_space(), step_schedule(cut, 40), 2500.0 * RPM)
    depth = np.array([1e-4, 2.6e-4, 4e-4])
    rho_d, _ = radii(per, depth, "dense")
    rho_a, _ = radii(per, depth, "arnoldi")
    np.testing.assert_allclose(rho_a, rho_d, rtol=1e-6)
    plain = period_maps(
        _tool().state_space(), step_schedule(dataclasses.replace(cut, process_damping=0.0), 40),
        2500.0 * RPM,
    )  # fmt: skip
    assert np.all(rho_d < radii(plain, depth, "dense")[0])


def test_damped_frf_is_the_inverse_with_the_added_damping() -> None:
    # Both directions flexible, so G is invertible: (G⁻¹ + iω C_p)⁻¹ formed directly.
    tool = lobes.ModalStructure(
        modes_x=(lobes.Mode(FN, ZETA, STIFFNESS),),
        modes_y=(lobes.Mode(1.1 * FN, 0.02, 2 * STIFFNESS),),
    )
    cut = dataclasses.replace(_cut(3e4), radial_immersion=0.4, milling="up")
    frf, depth, speed = tool.frf(W), 5e-4, 8000.0 * RPM
    cp = process_damping_matrix(cut, depth, speed)
    direct = np.linalg.inv(np.linalg.inv(frf) + 1j * W[:, None, None] * cp)
    got = damped_frf(frf, W, cut, depth, speed)
    np.testing.assert_allclose(got, direct, rtol=1e-9, atol=1e-12 * np.abs(direct).max())
