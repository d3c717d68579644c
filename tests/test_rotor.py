"""Rigid rotor kinematics and AMB linearization (docs/theory.md §1–2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from lobes.amb.bearings import MU0, Bearings, Electromagnet
from lobes.amb.rotor import ROTOR_TO_MILLING, Rotor, point_map, station_map, to_milling_frame

# Qiao & Tang (2020), Table 1
ROTOR = Rotor(mass=25.8, transverse_inertia=0.2251, polar_inertia=0.3388)

finite = st.floats(-1.0, 1.0, allow_nan=False)


@given(finite, finite, finite, finite, finite)
def test_point_map_is_small_angle_rigid_motion(x, y, tx, ty, z):
    # docs/theory.md §1: a rotation θ = (θx, θy) moves the point z·e_z by θ × z e_z
    # = (z θy, −z θx, 0); add the translation.
    u = point_map(z) @ np.array([x, y, tx, ty])
    expected = np.array([x, y]) + np.cross([tx, ty, 0.0], [0.0, 0.0, z])[:2]
    np.testing.assert_allclose(u, expected, atol=1e-12)


def test_station_map_orders_xa_xb_ya_yb():
    t = station_map(-0.1, 0.2)
    q = np.array([1e-3, 2e-3, 3e-3, 4e-3])
    xa, ya = point_map(-0.1) @ q
    xb, yb = point_map(0.2) @ q
    np.testing.assert_allclose(t @ q, [xa, xb, ya, yb])


def test_station_map_rejects_coinciding_stations():
    with pytest.raises(ValueError, match="same axial position"):
        station_map(0.1, 0.1)


@given(st.floats(-1e4, 1e4, allow_nan=False))
def test_gyroscopic_matrix_is_skew_and_does_no_work(spin):
    g = ROTOR.gyroscopic(spin)
    np.testing.assert_array_equal(g, -g.T)
    # Power of the gyroscopic force −G q̇ vanishes for any velocity.
    v = np.array([0.3, -1.2, 2.0, 0.7])
    assert abs(v @ g @ v) <= 1e-12 * (1 + abs(spin))


def test_gyroscopic_signs_follow_design():
    g = ROTOR.gyroscopic(100.0)
    assert g[2, 3] == pytest.approx(0.3388 * 100.0)
    assert g[3, 2] == pytest.approx(-0.3388 * 100.0)
    assert ROTOR.gyroscopic(np.array([0.0, 1.0, 2.0])).shape == (3, 4, 4)


def test_free_rotor_energy_is_conserved_with_gyroscopics():
    # Undamped rotor on springs K (symmetric): E = ½ q̇ᵀ M q̇ + ½ qᵀ K q is constant.
    from scipy.linalg import expm

    m = ROTOR.mass_matrix()
    k = np.diag([1e6, 1e6, 2e4, 2e4])
    minv = np.linalg.inv(m)
    a = np.block([[np.zeros((4, 4)), np.eye(4)], [-minv @ k, -minv @ ROTOR.gyroscopic(2000.0)]])
    x0 = np.array([1e-5, 0, 2e-4, -1e-4, 0, 1e-3, 0, 0.1])

    def energy(x):
        return 0.5 * x[4:] @ m @ x[4:] + 0.5 * x[:4] @ k @ x[:4]

    x1 = expm(a * 0.037) @ x0
    assert energy(x1) == pytest.approx(energy(x0), rel=1e-9)


def test_symmetric_bearings_decouple_translation_and_tilt():
    # Equal springs at ±l: Kb = T_bᵀ k T_b has no translation–tilt block at Ω = 0.
    t = station_map(-0.15, 0.15)
    kb = t.T @ (1e6 * np.eye(4)) @ t
    np.testing.assert_allclose(kb[:2, 2:], 0.0, atol=1e-12 * kb[0, 0])
    np.testing.assert_allclose(np.diag(kb), [2e6, 2e6, 2e6 * 0.15**2, 2e6 * 0.15**2])
    # and asymmetric bearings do couple them
    t = station_map(-0.1, 0.2)
    assert np.abs((t.T @ t)[:2, 2:]).max() == pytest.approx(0.1)


def test_reflection_is_an_involution_with_det_minus_one():
    assert np.linalg.det(ROTOR_TO_MILLING) == pytest.approx(-1.0)
    g = np.array([[1.0, 2.0j], [3.0, 4.0]])
    np.testing.assert_allclose(to_milling_frame(to_milling_frame(g)), g)
    np.testing.assert_allclose(to_milling_frame(g), [[1.0, -2.0j], [-3.0, 4.0]])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"mass": 0.0, "transverse_inertia": 1.0, "polar_inertia": 1.0}, "mass"),
        ({"mass": 1.0, "transverse_inertia": -1.0, "polar_inertia": 1.0}, "transverse"),
        ({"mass": 1.0, "transverse_inertia": 1.0, "polar_inertia": math.nan}, "polar"),
    ],
)
def test_rotor_rejects_non_positive_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Rotor(**kwargs)


def test_bearings_reject_bad_input():
    with pytest.raises(ValueError, match="same axial position"):
        Bearings(0.1, 0.1, 1e5, 30.0)
    with pytest.raises(ValueError, match="ks"):
        Bearings(-0.1, 0.1, -1e5, 30.0)
    with pytest.raises(ValueError, match="ki"):
        Bearings(-0.1, 0.1, 1e5, 0.0)
    with pytest.raises(ValueError, match="air gap"):
        Bearings.from_physical(-0.1, 0.1, 0.0, 2.0, 100, 1e-4)


def test_physical_coefficients_match_li_zeng_2023_formulas():
    # Li & Zeng (2023) Eqs. (1)–(4): k = μ0 N² A cos α / 4, ks = 4k i0²/g0³, ki = 4k i0/g0²
    g0, i0, n, area, alpha = 0.4e-3, 2.5, 120, 4e-4, math.pi / 8
    b = Bearings.from_physical(-0.15, 0.15, g0, i0, n, area, alpha)
    k = MU0 * n**2 * area * math.cos(alpha) / 4
    assert b.ks == pytest.approx(4 * k * i0**2 / g0**3)
    assert b.ki == pytest.approx(4 * k * i0 / g0**2)
    # ks/ki = i0/g0 whatever the magnet
    assert b.ks / b.ki == pytest.approx(i0 / g0)


def test_nonlinear_force_linearizes_to_ks_ki():
    # Central differences of the exact force at the bias point give ks and ki.
    m = Electromagnet(0.4e-3, 2.5, 120, 4e-4)
    h_u, h_i = 1e-9, 1e-6
    ks = (m.force(h_u, 0.0) - m.force(-h_u, 0.0)) / (2 * h_u)
    ki = (m.force(0.0, h_i) - m.force(0.0, -h_i)) / (2 * h_i)
    assert float(ks) == pytest.approx(m.displacement_stiffness, rel=1e-6)
    assert float(ki) == pytest.approx(m.current_stiffness, rel=1e-6)
    assert float(m.force(0.0, 0.0)) == 0.0
    # the magnet pulls the rotor further off centre: force along +u for u > 0
    assert float(m.force(0.1e-3, 0.0)) > 0
    with pytest.raises(ValueError, match="touches down"):
        m.force(0.4e-3, 0.0)
