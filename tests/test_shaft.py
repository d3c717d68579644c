"""Flexible rotor: Timoshenko shaft elements, disks and the modal reduction (docs/theory.md §9).

Each test names its reference: closed forms of beam theory, hand-computed mass properties,
and the rigid rotor of lobes.amb.rotor as the stiff limit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sl
from typer.testing import CliRunner

from lobes.amb.flexible import CUTOFF_FLOOR, FlexibleRotor, modal_convergence, reduce
from lobes.amb.rotor import point_map
from lobes.amb.shaft import (
    Disk,
    Material,
    Section,
    ShaftModel,
    build_shaft,
    element_matrices,
    shear_coefficient,
)
from lobes.cli import app
from lobes.config.build import build_flexible_rotor
from lobes.config.schema import load_config, parse_config
from lobes.errors import InputError

STEEL = Material(2.1e11, 7850.0, 0.3)
runner = CliRunner()


def _plane_x(model: ShaftModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """xz-plane (x, θy) DOFs of every node, and the plane's M and K."""
    dof = (4 * np.arange(model.nodes.size)[:, None] + np.array([0, 3])).ravel()
    return dof, model.mass[np.ix_(dof, dof)], model.stiffness[np.ix_(dof, dof)]


def _stepped() -> tuple[list[Section], list[Disk]]:
    sections = [
        Section(-0.20, -0.05, 0.060),
        Section(-0.05, 0.05, 0.110, 0.020),
        Section(0.05, 0.30, 0.060, 0.030),
    ]
    disks = [Disk(0.0, 9.0, 0.030, 0.050), Disk(0.28, 1.5, 0.002, 0.001)]
    return sections, disks


# ---------------------------------------------------------------- element and section


def test_shear_coefficient_matches_cowper_limits():
    # Cowper (1966): solid circle 6(1+ν)/(7+6ν); thin-walled tube (m → 1) 2(1+ν)/(4+3ν)
    nu = 0.3
    assert shear_coefficient(nu, 0.0) == pytest.approx(6 * 1.3 / (7 + 1.8), rel=1e-14)
    assert shear_coefficient(nu, 1.0) == pytest.approx(2 * 1.3 / (4 + 0.9), rel=1e-14)


def test_element_stiffness_equals_the_closed_form_timoshenko_matrix():
    # Friswell et al. (2010), Eq. (5.118): K = EI/((1+Φ)L³) [[12, 6L, −12, 6L], [6L, (4+Φ)L²,
    # −6L, (2−Φ)L²], ...]; here from the shape functions by quadrature, an independent route.
    L, ei, kga = 0.07, 3.0e5, 4.0e8
    phi = 12 * ei / (kga * L**2)
    _, _, k, _ = element_matrices([L], [1.0], [1.0], [ei], [kga])
    ref = (
        ei
        / ((1 + phi) * L**3)
        * np.array(
            [
                [12, 6 * L, -12, 6 * L],
                [6 * L, (4 + phi) * L**2, -6 * L, (2 - phi) * L**2],
                [-12, -6 * L, 12, -6 * L],
                [6 * L, (2 - phi) * L**2, -6 * L, (4 + phi) * L**2],
            ]
        )
    )
    np.testing.assert_allclose(k[0], ref, rtol=1e-12, atol=1e-9 * np.abs(ref).max())


def test_element_mass_reduces_to_the_euler_bernoulli_consistent_mass():
    # Φ → 0 (κGA → ∞): ρAL/420 [[156, 22L, 54, −13L], ...] (Przemieniecki 1968)
    L, rho_a = 0.05, 3.0
    mt, _, _, _ = element_matrices([L], [rho_a], [0.0], [1.0], [1e30])
    ref = (
        rho_a
        * L
        / 420
        * np.array(
            [
                [156, 22 * L, 54, -13 * L],
                [22 * L, 4 * L**2, 13 * L, -3 * L**2],
                [54, 13 * L, 156, -22 * L],
                [-13 * L, -3 * L**2, -22 * L, 4 * L**2],
            ]
        )
    )
    np.testing.assert_allclose(mt[0], ref, rtol=1e-12, atol=1e-15)


def test_matrices_are_symmetric_and_gyroscopic_is_skew():
    model = build_shaft(STEEL, *_stepped(), stations=[-0.15, 0.15, 0.3])
    np.testing.assert_array_equal(model.mass, model.mass.T)
    np.testing.assert_array_equal(model.stiffness, model.stiffness.T)
    np.testing.assert_array_equal(model.gyroscopic, -model.gyroscopic.T)
    assert np.linalg.eigvalsh(model.mass).min() > 0


def test_nodes_sit_at_every_station_and_disk():
    sections, disks = _stepped()
    stations = [-0.15, 0.1234, 0.30]
    model = build_shaft(STEEL, sections, disks, stations)
    for s in [*stations, *(d.position for d in disks), -0.05, 0.05]:
        assert np.min(np.abs(model.nodes - s)) < 1e-12
    assert np.diff(model.nodes).max() <= 0.5 / 40 + 1e-12


@pytest.mark.parametrize(
    ("sections", "disks", "stations", "match"),
    [
        ([Section(0, 0.1, 0.02), Section(0.12, 0.2, 0.02)], [], [], "gap"),
        ([Section(0, 0.1, 0.02), Section(0.08, 0.2, 0.02)], [], [], "overlaps"),
        ([Section(0, 0.1, 0.02)], [], [0.2], "off the shaft"),
        ([Section(0, 0.1, 0.02)], [Disk(-0.01, 1, 0, 0)], [], "off the shaft"),
    ],
)
def test_bad_geometry_is_refused(sections, disks, stations, match):
    with pytest.raises(ValueError, match=match):
        build_shaft(STEEL, sections, disks, stations)


def test_section_refuses_inner_not_below_outer():
    with pytest.raises(ValueError, match="inner diameter"):
        Section(0, 1, 0.02, 0.02)


# ---------------------------------------------------------------- mass properties


def test_mass_properties_of_stepped_hollow_shaft_and_disks_match_hand_computation():
    sections, disks = _stepped()
    rho = STEEL.density
    # by hand, cylinder by cylinder: m = ρπ(do²−di²)L/4, J_own = m((do²+di²)/16 + L²/12),
    # Jp = m(do²+di²)/8, then parallel axes to the centre of mass
    rows = [(-0.20, -0.05, 0.060, 0.0), (-0.05, 0.05, 0.110, 0.020), (0.05, 0.30, 0.060, 0.030)]
    m = [rho * np.pi * (do**2 - di**2) * (b - a) / 4 for a, b, do, di in rows]
    zc_s = [(a + b) / 2 for a, b, _, _ in rows]
    j_own = [
        mi * ((do**2 + di**2) / 16 + (b - a) ** 2 / 12)
        for mi, (a, b, do, di) in zip(m, rows, strict=True)
    ]
    jp = [mi * (do**2 + di**2) / 8 for mi, (_, _, do, di) in zip(m, rows, strict=True)]
    mass = sum(m) + 9.0 + 1.5
    zc = (sum(mi * z for mi, z in zip(m, zc_s, strict=True)) + 9.0 * 0.0 + 1.5 * 0.28) / mass
    jt = (
        sum(j + mi * (z - zc) ** 2 for j, mi, z in zip(j_own, m, zc_s, strict=True))
        + 0.030
        + 9.0 * zc**2
        + 0.002
        + 1.5 * (0.28 - zc) ** 2
    )
    model = build_shaft(STEEL, sections, disks, [-0.15, 0.15, 0.3])
    p = model.properties
    assert p.mass == pytest.approx(mass, rel=1e-13)
    assert p.centre_of_mass == pytest.approx(zc, rel=1e-12)
    assert p.transverse_inertia == pytest.approx(jt, rel=1e-12)
    assert p.polar_inertia == pytest.approx(sum(jp) + 0.050 + 0.001, rel=1e-12)
    # the FE mass matrix carries the same rigid-body inertia (shape functions are exact
    # for rigid motions), and rigid motions cost no strain energy
    r = model.rigid_modes()
    np.testing.assert_allclose(
        r.T @ model.mass @ r, np.diag([mass, mass, jt, jt]), rtol=1e-12, atol=1e-12 * mass
    )
    assert np.abs(model.stiffness @ r).max() < 1e-6 * np.abs(model.stiffness).max()
    g = r.T @ model.gyroscopic @ r
    assert g[2, 3] == pytest.approx(p.polar_inertia, rel=1e-12)


# ---------------------------------------------------------------- natural frequencies


def test_slender_free_free_beam_matches_euler_bernoulli():
    # Free-free Euler–Bernoulli beam: ω = (βL)² √(EI/(ρA L⁴)), βL = 4.7300, 7.8532, 10.9956
    # (Blevins (1979), Formulas for Natural Frequency and Mode Shape, Table 8-1); L/d = 200
    # keeps shear and rotary inertia below 1e-3 on the third mode.
    L, d = 1.0, 0.005
    sec = Section(0.0, L, d)
    rotor = reduce(build_shaft(STEEL, [sec]), n_bending=3)
    ei, rho_a = STEEL.youngs_modulus * sec.area_moment, STEEL.density * sec.area
    beta_l = np.array([4.73004074, 7.85320462, 10.99560784])
    ref = beta_l**2 * np.sqrt(ei / (rho_a * L**4))
    got = rotor.frequency[4::2]
    np.testing.assert_allclose(got, ref, rtol=3e-3)
    np.testing.assert_allclose(rotor.frequency[5::2], got, rtol=1e-12)  # both planes


def _ss_timoshenko(sec: Section, length: float, n: int) -> float:
    # Simply supported Timoshenko beam, w = W sin(αz), ψ = Ψ cos(αz), α = nπ/L, in
    # ρA ẅ = κGA(w'' − ψ'), ρI ψ̈ = EIψ'' + κGA(w' − ψ): the lower root ω² of
    # (κGAα² − ρAω²)(EIα² + κGA − ρIω²) − (κGAα)² = 0 (Timoshenko (1921); Han, Benaroya &
    # Wei (1999), J. Sound Vib. 225, Eq. (52)).
    kappa = shear_coefficient(STEEL.poisson_ratio, sec.inner_diameter / sec.outer_diameter)
    kga = kappa * STEEL.shear_modulus * sec.area
    ei, ra, ri = (
        STEEL.youngs_modulus * sec.area_moment,
        STEEL.density * sec.area,
        STEEL.density * sec.area_moment,
    )
    a = n * np.pi / length
    c2, c1, c0 = ra * ri, -(ra * (ei * a**2 + kga) + ri * kga * a**2), kga * a**2 * ei * a**2
    return float(np.sqrt(min(np.roots([c2, c1, c0]).real)))


@pytest.mark.parametrize("inner", [0.0, 0.06])
def test_thick_simply_supported_beam_matches_timoshenko_closed_form(inner):
    L = 0.5
    sec = Section(0.0, L, 0.1, inner)  # L/d = 5: shear lowers mode 3 by ~25% from E–B
    model = build_shaft(STEEL, [sec], max_element_length=L / 40)
    dof, mp, kp = _plane_x(model)
    free = np.ones(dof.size, bool)
    free[[0, dof.size - 2]] = False  # pinned: w = 0 at both ends, rotation free
    w = np.sqrt(sl.eigh(kp[np.ix_(free, free)], mp[np.ix_(free, free)], eigvals_only=True))[:3]
    ref = np.array([_ss_timoshenko(sec, L, n) for n in (1, 2, 3)])
    np.testing.assert_allclose(w, ref, rtol=3e-3)
    eb = (np.arange(1, 4) * np.pi / L) ** 2 * np.sqrt(
        STEEL.youngs_modulus * sec.area_moment / (STEEL.density * sec.area)
    )
    assert w[2] < 0.85 * eb[2]  # the thick beam is far from Euler–Bernoulli


def test_frequencies_converge_with_the_mesh_at_second_order():
    # The element holds the shear force constant along it (its static solution), while in a
    # mode it varies with the inertia load: an O(h) error in the shear strain, O(h²) in the
    # frequency, with a coefficient set by how much shear matters (docs/theory.md §9).
    sections, disks = _stepped()
    lengths = [0.04, 0.02, 0.01]
    fine = reduce(build_shaft(STEEL, sections, disks, max_element_length=0.0025), n_bending=4)
    errs = []
    for h in lengths:
        r = reduce(build_shaft(STEEL, sections, disks, max_element_length=h), n_bending=4)
        errs.append(np.abs(r.frequency[4::2] / fine.frequency[4::2] - 1).max())
    order = np.polyfit(np.log(lengths), np.log(errs), 1)[0]
    assert errs[0] > errs[1] > errs[2]
    assert order > 1.8
    default = reduce(build_shaft(STEEL, sections, disks), n_bending=4)
    assert np.abs(default.frequency[4::2] / fine.frequency[4::2] - 1).max() < 1e-3


# ---------------------------------------------------------------- gyroscopics


def _clamped_roots(model: ShaftModel, spin: float) -> np.ndarray:
    """Damped roots λ (Im > 0, ascending) with node 0 clamped, at spin Ω [rad/s]."""
    keep = np.arange(4, model.n_dof)
    m = model.mass[np.ix_(keep, keep)]
    k = model.stiffness[np.ix_(keep, keep)]
    g = model.gyroscopic[np.ix_(keep, keep)]
    n = keep.size
    a = np.block(
        [[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(m, k), -spin * np.linalg.solve(m, g)]]
    )
    lam, vec = np.linalg.eig(a)
    up = lam.imag > 1.0
    order = np.argsort(lam[up].imag)
    return lam[up][order], vec[:, up][:, order]


def test_overhung_disk_whirl_matches_closed_form_and_forward_rises():
    # Disk at the tip of a (nearly) massless cantilever: per whirl direction
    # (k11 − mω²)(k22 − Id ω² ± Ip Ω ω) − k12² = 0, + forward (Friswell et al. (2010) §3.6;
    # the tip stiffness from the Timoshenko flexibilities L³/3EI + L/κGA, L²/2EI, L/EI).
    L = 0.3
    light = Material(STEEL.youngs_modulus, STEEL.density * 1e-7, STEEL.poisson_ratio)
    sec = Section(0.0, L, 0.02)
    m_d, id_, ip = 2.0, 0.01, 0.018
    model = build_shaft(light, [sec], [Disk(L, m_d, id_, ip)], max_element_length=L / 4)
    ei = light.youngs_modulus * sec.area_moment
    kga = shear_coefficient(0.3, 0.0) * light.shear_modulus * sec.area
    flex = np.array([[L**3 / (3 * ei) + L / kga, L**2 / (2 * ei)], [L**2 / (2 * ei), L / ei]])
    (k11, k12), (_, k22) = np.linalg.inv(flex)
    spin = 2 * np.pi * 300.0
    lam, vec = _clamped_roots(model, spin)
    for sign, name in ((1, "forward"), (-1, "backward")):
        c = [
            m_d * id_,
            -sign * m_d * ip * spin,
            -(k11 * id_ + m_d * k22),
            sign * k11 * ip * spin,
            k11 * k22 - k12**2,
        ]
        roots = np.sort(np.roots(c).real[np.abs(np.roots(c).imag) < 1e-6])
        ref = roots[roots > 0][:2]
        got = []
        for lm, v in zip(lam[:4], vec.T[:4], strict=True):
            x, y = v[4 * (model.nodes.size - 2)], v[4 * (model.nodes.size - 2) + 1]
            # forward: y lags x by a quarter turn, x = cos ωt, y = sin ωt → Y = −iX
            forward = abs(y + 1j * x) < abs(y - 1j * x)
            if forward == (sign == 1):
                got.append(lm.imag)
        np.testing.assert_allclose(np.sort(got), ref, rtol=1e-5, err_msg=name)
    at_rest, _ = _clamped_roots(model, 0.0)
    assert lam[0].imag < at_rest[0].imag < lam[1].imag  # backward falls, forward rises


def test_jeffcott_disk_at_mid_span_has_no_gyroscopic_shift():
    # Jeffcott rotor: disk at the middle of a simply supported massless shaft, slope zero
    # there, ω = √(k/m) with 1/k = L³/(48EI) + L/(4κGA), at any speed.
    L = 0.4
    light = Material(STEEL.youngs_modulus, STEEL.density * 1e-7, STEEL.poisson_ratio)
    sec = Section(0.0, L, 0.02)
    model = build_shaft(light, [sec], [Disk(L / 2, 5.0, 0.02, 0.04)], max_element_length=L / 4)
    ei = light.youngs_modulus * sec.area_moment
    kga = shear_coefficient(0.3, 0.0) * light.shear_modulus * sec.area
    ref = np.sqrt(1 / (L**3 / (48 * ei) + L / (4 * kga)) / 5.0)
    pinned = [0, 1, model.n_dof - 4, model.n_dof - 3]
    keep = np.setdiff1d(np.arange(model.n_dof), pinned)
    for spin in (0.0, 2 * np.pi * 200):
        m = model.mass[np.ix_(keep, keep)]
        k = model.stiffness[np.ix_(keep, keep)]
        g = model.gyroscopic[np.ix_(keep, keep)]
        n = keep.size
        a = np.block(
            [[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(m, k), -spin * np.linalg.solve(m, g)]]
        )
        lam = np.linalg.eigvals(a)
        lowest = np.sort(lam.imag[lam.imag > 1.0])[:2]
        np.testing.assert_allclose(lowest, ref, rtol=1e-5)


def test_spinning_free_free_rotor_splits_bending_into_forward_and_backward():
    sections, disks = _stepped()
    rotor = reduce(build_shaft(STEEL, sections, disks), n_bending=4)
    f_rest = rotor.frequency[4]
    lo, hi = [], []
    for spin in (0.0, 2 * np.pi * 100, 2 * np.pi * 300):
        lam = rotor.eigenvalues(spin)
        w = np.sort(lam.imag[lam.imag > 1.0])
        pair = w[np.argsort(np.abs(w - f_rest))[:2]]
        lo.append(pair.min())
        hi.append(pair.max())
    assert lo[0] == pytest.approx(hi[0], rel=1e-9)
    assert lo[0] > lo[1] > lo[2]
    assert hi[0] < hi[1] < hi[2]
    np.testing.assert_array_equal(rotor.modal_gyroscopic, -rotor.modal_gyroscopic.T)


# ---------------------------------------------------------------- reduction


def _reduced(e_factor: float = 1.0, **kw) -> FlexibleRotor:
    sections, disks = _stepped()
    mat = Material(STEEL.youngs_modulus * e_factor, STEEL.density, STEEL.poisson_ratio)
    stations = [-0.15, 0.15, 0.3]
    return reduce(build_shaft(mat, sections, disks, stations), load_positions=stations, **kw)


def test_rigid_block_is_the_rigid_rotor():
    rotor = _reduced()
    rigid = rotor.rigid_rotor()
    np.testing.assert_allclose(rotor.modal_mass[:4, :4], rigid.mass_matrix(), rtol=1e-13)
    np.testing.assert_allclose(
        rotor.modal_gyroscopic[:4, :4], rigid.gyroscopic(1.0), atol=1e-12 * rigid.polar_inertia
    )
    np.testing.assert_allclose(rotor.modal_mass[4:, 4:], np.eye(rotor.n_modal - 4), atol=1e-12)
    # the basis is M-orthogonal: rigid and bending blocks do not couple
    off = rotor.modes[:, :4].T @ rotor.shaft.mass @ rotor.modes[:, 4:]
    assert np.abs(off).max() < 1e-10
    for s in (-0.2, -0.15, 0.0421, 0.3):
        np.testing.assert_allclose(
            rotor.point_map(s)[:, :4], point_map(float(rotor.rotor_frame(s))), atol=1e-14
        )


def test_stiff_shaft_receptance_approaches_the_rigid_rotor():
    # E × 1e4: the first bending mode at ~100× its frequency; in the AMB band (10 Hz–1 kHz)
    # the station receptances approach the rigid rotor's T(z) (−ω²M + iωΩG)⁻¹ T(z)ᵀ.
    rotor = _reduced(1e4)
    rigid = rotor.rigid_rotor()
    stations = [-0.15, 0.15, 0.3]
    w = 2 * np.pi * np.geomspace(10, 1000, 60)
    t = np.vstack([point_map(float(rotor.rotor_frame(s))) for s in stations])
    for spin in (0.0, 2 * np.pi * 250):
        z = -(w**2)[:, None, None] * rigid.mass_matrix() + 1j * w[:, None, None] * rigid.gyroscopic(
            spin
        )
        ref = t @ np.linalg.solve(z, np.broadcast_to(t.T.astype(complex), (w.size, 4, 6)))
        got = rotor.receptance(w, stations, spin=spin)
        err = np.linalg.norm(got - ref, axis=(1, 2)) / np.linalg.norm(ref, axis=(1, 2))
        assert err.max() < 1e-3
    # and the real shaft is not rigid in that band: the test can fail
    soft = _reduced()
    got = soft.receptance(w, stations)
    z = -(w**2)[:, None, None] * rigid.mass_matrix()
    ref = t @ np.linalg.solve(z, np.broadcast_to(t.T.astype(complex), (w.size, 4, 6)))
    assert (np.linalg.norm(got - ref, axis=(1, 2)) / np.linalg.norm(ref, axis=(1, 2))).max() > 1e-2


def test_cutoff_rule_keeps_the_modes_below_it():
    rotor = _reduced(max_frequency=2 * np.pi * 12e3)
    bend = rotor.frequency[rotor.bending & ~rotor.residual]
    assert rotor.cutoff == pytest.approx(2 * np.pi * 36e3)
    assert bend.max() <= rotor.cutoff
    full = reduce(rotor.shaft, n_bending=bend.size // 2 + 1)
    assert full.frequency[-1] > rotor.cutoff  # the next one is above it
    assert _reduced().cutoff == CUTOFF_FLOOR


def test_doubling_the_modes_kept_changes_station_receptance_below_a_thousandth():
    rotor = _reduced(max_frequency=2 * np.pi * 5000)
    w = 2 * np.pi * np.linspace(20, 5000, 400)
    for spin in (0.0, 2 * np.pi * 250):
        assert modal_convergence(rotor, w, [-0.15, 0.15, 0.3], spin) < 1e-3
    # without the residual pairs, truncation alone is far from converged: the check can fail
    bare = reduce(rotor.shaft, 2 * np.pi * 5000)
    assert modal_convergence(bare, w, [-0.15, 0.15, 0.3]) > 1e-3


def test_bending_modes_report_shapes_at_stations():
    rotor = _reduced()
    modes = rotor.bending_modes([-0.2, 0.3])
    assert modes.shape.shape == (modes.frequency.size, 2)
    assert np.all(np.diff(modes.frequency) > 0)
    assert np.abs(modes.shape).max() <= 1 + 1e-12
    # free-free first bending: the two ends move in phase, against the middle
    assert modes.shape[0, 0] * modes.shape[0, 1] > 0


# ---------------------------------------------------------------- config and command line

FLEXIBLE = Path(__file__).resolve().parents[1] / "configs" / "qiao2020_flexible.yaml"


def test_bundled_flexible_config_reproduces_the_rigid_rotor_mass_properties():
    # Qiao & Tang (2020) Table 1: m = 25.8 kg, J = 0.2251 kg m², Jz = 0.3388 kg m²; bearings
    # at ±0.15 m from the centre of mass
    cfg, _ = load_config(FLEXIBLE)
    assert cfg.structure.amb_spindle is not None
    rotor, stations = build_flexible_rotor(cfg.structure.amb_spindle)
    p = rotor.properties
    assert p.mass == pytest.approx(25.8, rel=1e-3)
    assert p.transverse_inertia == pytest.approx(0.2251, rel=1e-3)
    assert p.polar_inertia == pytest.approx(0.3388, rel=1e-3)
    assert abs(p.centre_of_mass) < 1e-3 * 0.15
    assert stations["bearing A"] == -0.15
    assert stations["tool"] == 0.30


@pytest.mark.slow
def test_check_prints_mass_properties_and_bending_modes_at_the_stations():
    r = runner.invoke(app, ["check", str(FLEXIBLE)])
    assert r.exit_code == 0, r.output
    out = r.output
    assert "mass 25.8 kg" in out
    assert "polar inertia 0.3388 kg m²" in out
    header = next(line for line in out.splitlines() if "frequency_hz" in line)
    for name in ("bearing A", "bearing B", "sensor A", "sensor B", "tool"):
        assert name in header
    first = out.splitlines()[out.splitlines().index(header) + 1].split()
    cfg, _ = load_config(FLEXIBLE)
    assert cfg.structure.amb_spindle is not None
    rotor, _ = build_flexible_rotor(cfg.structure.amb_spindle)
    assert float(first[1]) == pytest.approx(rotor.frequency[4] / (2 * np.pi), abs=0.06)
    assert "doubling the bending modes" in out


def _edited(old: str, new: str) -> str:
    text = FLEXIBLE.read_text()
    assert old in text
    return text.replace(old, new, 1)


@pytest.mark.parametrize(
    ("old", "new", "where", "what"),
    [
        (
            "z_start_m: 0.05, z_end_m: 0.30",
            "z_start_m: 0.06, z_end_m: 0.30",
            "structure.amb_spindle.rotor.shaft.sections[2].z_start_m",
            "gap",
        ),
        (
            "z_start_m: 0.05, z_end_m: 0.30",
            "z_start_m: 0.04, z_end_m: 0.30",
            "structure.amb_spindle.rotor.shaft.sections[2].z_start_m",
            "overlaps",
        ),
        (
            "a_position_m: -0.15",
            "a_position_m: -0.17",
            "structure.amb_spindle.bearings.a_position_m",
            "off the shaft",
        ),
        (
            "tool_position_m: 0.30",
            "tool_position_m: 0.31",
            "structure.amb_spindle.tool_position_m",
            "off the shaft",
        ),
        (
            "position_m: -0.0072",
            "position_m: 0.4",
            "structure.amb_spindle.rotor.disks[0].position_m",
            "off the shaft",
        ),
        (
            "outer_diameter_m: 0.090,",
            "outer_diameter_m: 0.0,",
            "structure.amb_spindle.rotor.shaft.sections[1].outer_diameter_m",
            "greater than 0",
        ),
        (
            "outer_diameter_m: 0.090, inner_diameter_m: 0.040",
            "outer_diameter_m: 0.090, inner_diameter_m: 0.090",
            "structure.amb_spindle.rotor.shaft.sections[1].inner_diameter_m",
            "below outer",
        ),
        (
            "modal_damping_ratio: 0.005",
            "modal_damping_ratio: 1.0",
            "structure.amb_spindle.rotor.modal_damping_ratio",
            "less than 1",
        ),
        (
            "modal_damping_ratio: 0.005",
            "modal_damping_ratio: 0.005\n      mass_kg: 25.8",
            "structure.amb_spindle.rotor.mass_kg",
            "not both",
        ),
    ],
)
def test_bad_flexible_rotor_is_one_line_naming_field_and_line(old, new, where, what, tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(_edited(old, new))
    r = runner.invoke(app, ["check", str(cfg)])
    assert r.exit_code == 2, r.output
    assert r.output.count("\n") == 1
    text = cfg.read_text()
    key = where.rsplit(".", 1)[-1]
    line = 1 + text[: text.index(new)].count("\n") + new.split(key)[0].count("\n")
    assert f"{cfg}:{line}: {where}:" in r.output
    assert what in r.output


def test_sensor_off_the_shaft_and_disks_without_shaft_are_refused():
    base = FLEXIBLE.read_text()
    text = base.replace(
        "    tool_position_m: 0.30",
        "    sensors: {a_position_m: -0.2, b_position_m: 0.15}\n    tool_position_m: 0.30",
    )
    with pytest.raises(
        InputError, match=r"sensors\.a_position_m: sensor A at -0.2 m is off the shaft"
    ):
        parse_config(text, "c.yaml")
    rigid = (
        (FLEXIBLE.parent / "qiao2020_design.yaml")
        .read_text()
        .replace(
            "polar_inertia_kgm2: 0.3388}", "polar_inertia_kgm2: 0.3388, modal_damping_ratio: 0.01}"
        )
    )
    with pytest.raises(
        InputError, match=r"rotor\.modal_damping_ratio: belongs to a flexible rotor"
    ):
        parse_config(rigid, "c.yaml")


def test_flexible_and_rigid_configs_round_trip_through_their_dump():
    for path in (FLEXIBLE, FLEXIBLE.parent / "qiao2020_design.yaml"):
        cfg, _ = load_config(path)
        assert parse_config(cfg.model_dump(mode="json"), "dump") == cfg
