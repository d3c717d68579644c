"""AMB spindle: controllers, tool FRF, closed-loop state space, modes (docs/theory.md §1–4)."""

from __future__ import annotations

import control
import numpy as np
import pytest
from conftest import rigid_rotor_plant
from scipy.optimize import linear_sum_assignment

import lobes.amb.spindle
from lobes.amb.bearings import Bearings
from lobes.amb.controllers import DecentralizedPID, ModalDecoupling
from lobes.amb.rotor import Rotor, station_map
from lobes.amb.spindle import AmbSpindle, iso_zone, kw_correction_frf
from lobes.errors import UnstableLoopError

TWO_PI = 2 * np.pi
# Qiao & Tang (2020), Table 1
ROTOR = Rotor(mass=25.8, transverse_inertia=0.2251, polar_inertia=0.3388)
KS, KI = 15.08e4, 37.7
SYMMETRIC = Bearings(-0.15, 0.15, KS, KI)
# An asymmetric layout with non-collocated sensors, to catch hand-written arms
ASYMMETRIC = Bearings(-0.12, 0.18, KS, KI)
PID = DecentralizedPID.from_translation_target(ROTOR, SYMMETRIC, TWO_PI * 150, 0.1)
MODAL = ModalDecoupling.from_targets(ROTOR, (TWO_PI * 150, 0.1), (TWO_PI * 400, 0.1))
PID_FILTERED = DecentralizedPID(PID.kp, PID.kd, ki=2e6, derivative_filter=TWO_PI * 2500)


def rel_err(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def assert_same_roots(actual, expected, rtol):
    """Equal as multisets (optimal matching), relative to each root's magnitude."""
    cost = np.abs(actual[:, None] - expected[None, :])
    rows, cols = linear_sum_assignment(cost)
    assert actual.size == expected.size
    assert np.all(cost[rows, cols] <= rtol * np.abs(expected[cols]))


def modal_poles(d, p, spin):
    """Roots of det(M s² + (G + D) s + P), companion form (Qiao & Tang 2020, Eq. 23)."""
    m = ROTOR.mass_matrix()
    c = ROTOR.gyroscopic(spin) + d
    minv = np.linalg.inv(m)
    a = np.block([[np.zeros((4, 4)), np.eye(4)], [-minv @ p, -minv @ c]])
    return np.linalg.eigvals(a)


# ---------------------------------------------------------------- controller gains


def test_pid_from_translation_target_matches_readme_example():
    # the README's example config: kp = 3.08e5 A/m, kd = 64.5 A s/m for 150 Hz, ζ = 0.1
    assert PID.kp == pytest.approx(3.08e5, rel=2e-3)
    assert PID.kd == pytest.approx(64.5, rel=2e-3)


def test_pid_translation_mode_lands_on_target():
    # Ideal loop, symmetric spindle: m ẍ + 2 ki kd ẋ + 2 (ki kp − ks) x = 0 is exactly
    # the 150 Hz, ζ = 0.1 target; the tilt mode follows from k_tilt = 2 k_eff l².
    sp = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30)
    modes = sp.closed_loop_modes(PID, 0.0)
    k_eff = KI * PID.kp - KS
    w_tilt = np.sqrt(2 * k_eff * 0.15**2 / ROTOR.transverse_inertia)
    z_tilt = 2 * KI * PID.kd * 0.15**2 / (2 * ROTOR.transverse_inertia * w_tilt)
    np.testing.assert_allclose(modes.natural_frequency, [TWO_PI * 150] * 2 + [w_tilt] * 2)
    np.testing.assert_allclose(modes.damping_ratio, [0.1, 0.1, z_tilt, z_tilt])


def test_modal_targets_follow_design_formulas():
    wt, wr = TWO_PI * 150, TWO_PI * 400
    assert MODAL.pt == pytest.approx(25.8 * wt**2)
    assert MODAL.dt == pytest.approx(2 * 0.1 * 25.8 * wt)
    assert MODAL.pr == pytest.approx(0.2251 * wr**2)
    assert MODAL.dr == pytest.approx(2 * 0.1 * 0.2251 * wr)


# ---------------------------------------------------------------- closed-loop physics


@pytest.mark.parametrize("spin", [0.0, 900.0, -1500.0])
def test_modal_decoupling_closes_to_modal_equation(spin):
    # Qiao & Tang (2020) Eq. (23), docs/theory.md §3: with an ideal loop,
    # M q̈ + (G + D) q̇ + P q = 0 for any bearing and sensor positions (negative-stiffness
    # compensation included).
    sp = AmbSpindle(ROTOR, ASYMMETRIC, -0.16, 0.23, 0.30)
    poles = np.linalg.eigvals(sp.state_space(MODAL, spin).a)
    p = np.diag([MODAL.pt, MODAL.pt, MODAL.pr, MODAL.pr])
    d = np.diag([MODAL.dt, MODAL.dt, MODAL.dr, MODAL.dr])
    expected = modal_poles(d, p, spin)
    assert_same_roots(poles, expected, rtol=1e-9)


def test_tilt_whirl_follows_gyroscopic_quadratic():
    # docs/theory.md §1: undamped tilt under modal decoupling, J ω² ∓ Jz Ω ω − pr = 0;
    # forward (+) rises with Ω, backward (−) falls.
    ctrl = ModalDecoupling.from_targets(ROTOR, (TWO_PI * 150, 0.1), (TWO_PI * 400, 0.0))
    sp = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30)
    speeds = np.array([300.0, 1000.0, 2000.0, 3000.0])
    j, jz, pr = ROTOR.transverse_inertia, ROTOR.polar_inertia, ctrl.pr
    fwd, bwd = [], []
    for spin in speeds:
        modes = sp.closed_loop_modes(ctrl, spin)
        tilt = np.abs(modes.damping_ratio) < 1e-9
        assert tilt.sum() == 2
        whirl = np.array(modes.whirl)[tilt]
        freq = modes.damped_frequency[tilt]
        fwd.append(freq[whirl == "forward"].item())
        bwd.append(freq[whirl == "backward"].item())
    disc = np.sqrt((jz * speeds) ** 2 + 4 * j * pr)
    np.testing.assert_allclose(fwd, (jz * speeds + disc) / (2 * j), rtol=1e-9)
    np.testing.assert_allclose(bwd, (-jz * speeds + disc) / (2 * j), rtol=1e-9)
    assert np.all(np.diff(fwd) > 0)
    assert np.all(np.diff(bwd) < 0)


def _split_translation_tilt(sp, ctrl):
    a = sp.state_space(ctrl, 0.0).a
    lam, vec = np.linalg.eig(a)
    q = vec[:4, lam.imag > 0]
    trans = np.linalg.norm(q[:2], axis=0)
    tilt = np.linalg.norm(q[2:], axis=0) * 0.15  # rad → m at the bearing arm
    return np.minimum(trans, tilt) / np.maximum(trans, tilt)


def test_symmetric_spindle_decouples_translation_and_tilt_at_rest():
    # docs/theory.md §1: equal bearings at ±l, Ω = 0: every mode is pure translation or pure tilt
    sym = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30)
    assert _split_translation_tilt(sym, PID).max() < 1e-9
    # the same PID on the asymmetric layout couples them: the check can fail
    asym = AmbSpindle.collocated(ROTOR, ASYMMETRIC, 0.30)
    assert _split_translation_tilt(asym, PID).max() > 1e-2


def test_forward_whirl_of_tool_point_turns_with_cutter():
    # docs/theory.md §1: in the milling frame the cutter's φ runs clockwise from +y towards +x,
    # and the rotor turns with the cutter, so a forward whirl orbit of the tool point, in
    # the library's milling-frame output, must advance φ = atan2(x, y); a backward recedes.
    sp = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30)
    spin = TWO_PI * 15000 / 60
    ss = sp.state_space(MODAL, spin)  # its C maps to the milling frame (= tool_frf's)
    lam, vec = np.linalg.eig(ss.a)
    tilt = (lam.imag > TWO_PI * 200) & (lam.imag < TWO_PI * 2000)  # translation at 150 Hz
    # forward = the tilt root whose frequency rises with Ω (see the quadratic test above)
    k_fwd = np.flatnonzero(tilt)[np.argmax(lam.imag[tilt])]
    k_bwd = np.flatnonzero(tilt)[np.argmin(lam.imag[tilt])]
    t = np.linspace(0, 1, 200)
    for k, sign in ((k_fwd, 1), (k_bwd, -1)):
        u_mill = ss.c @ vec[:, k]
        orbit = np.real(u_mill[:, None] * np.exp(1j * TWO_PI * t))
        phi = np.unwrap(np.arctan2(orbit[0], orbit[1]))
        assert np.all(sign * np.diff(phi) > 0)
    # and closed_loop_modes labels them so
    modes = sp.closed_loop_modes(MODAL, spin)
    for k, expected in ((k_fwd, "forward"), (k_bwd, "backward")):
        nearest = np.argmin(np.abs(modes.eigenvalue - lam[k]))
        assert modes.whirl[nearest] == expected


def test_campbell_agrees_with_modes_per_speed():
    sp = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30, amplifier_bandwidth=TWO_PI * 3000)
    speeds = np.array([0.0, 800.0, 1600.0])
    cb = sp.campbell(PID, speeds)
    assert cb.frequency.shape == cb.damping_ratio.shape == cb.whirl.shape
    for k, spin in enumerate(speeds):
        modes = sp.closed_loop_modes(PID, spin)
        n = modes.eigenvalue.size
        np.testing.assert_allclose(cb.frequency[k, :n], modes.damped_frequency)
        assert tuple(cb.whirl[k, :n]) == modes.whirl
        assert np.all(np.isnan(cb.frequency[k, n:]))
    # translation pair under PID at rest is one forward and one backward circular whirl
    assert sorted(cb.whirl[0, :2]) == ["backward", "forward"]


# ---------------------------------------------------------------- tool FRF


def test_static_tool_compliance_matches_hand_calculation_for_pd():
    # Rigid beam on two springs k = ki kp − ks at zA, zB, load at zt (statics):
    # R_A = F (zB − zt)/L, R_B = F (zt − zA)/L, u_t = [(zB − zt)² + (zt − zA)²] F/(k L²).
    za, zb, zt = ASYMMETRIC.a_position, ASYMMETRIC.b_position, 0.30
    sp = AmbSpindle.collocated(ROTOR, ASYMMETRIC, zt, amplifier_bandwidth=TWO_PI * 3000)
    k = KI * PID.kp - KS
    compliance = ((zb - zt) ** 2 + (zt - za) ** 2) / (k * (zb - za) ** 2)
    g = sp.tool_frf(PID, np.array([0.0]), np.array([0.0, 1500.0]))
    np.testing.assert_allclose(g[:, 0], np.broadcast_to(np.eye(2) * compliance, (2, 2, 2)))


def test_tool_frf_reciprocity_and_speed_reversal():
    # Collocated sensors: Z(Ω)ᵀ = Z(−Ω) (G skew, the control term T_bᵀ K T_b symmetric),
    # so receptances are reciprocal at Ω = 0 and G(Ω)ᵀ = G(−Ω).
    sp = AmbSpindle.collocated(
        ROTOR, ASYMMETRIC, 0.30, TWO_PI * 3000, TWO_PI * 10000, loop_delay=30e-6
    )
    w = TWO_PI * np.linspace(20, 2000, 300)
    g12 = sp.point_frf(PID_FILTERED, w, 0.0, 0.30, -0.05)
    g21 = sp.point_frf(PID_FILTERED, w, 0.0, -0.05, 0.30)
    np.testing.assert_allclose(g12, np.swapaxes(g21, -1, -2), rtol=1e-10, atol=0)
    g_pos, g_neg = sp.tool_frf(PID_FILTERED, w, np.array([1500.0, -1500.0]))
    assert np.abs(g_pos[:, 0, 1]).max() > 0.1 * np.abs(g_pos[:, 0, 0]).max()
    np.testing.assert_allclose(g_pos, np.swapaxes(g_neg, -1, -2), rtol=1e-10)
    # non-collocated sensors break reciprocity: the check has teeth
    off = AmbSpindle(ROTOR, ASYMMETRIC, -0.16, 0.23, 0.30)
    h12 = off.point_frf(PID, w, 0.0, 0.30, -0.05)
    h21 = off.point_frf(PID, w, 0.0, -0.05, 0.30)
    assert rel_err(h12, np.swapaxes(h21, -1, -2)) > 1e-3


@pytest.mark.parametrize("ctrl", [PID, PID_FILTERED, MODAL], ids=["pd", "pid-filtered", "modal"])
def test_state_space_frf_equals_batch_frf(ctrl):
    sp = AmbSpindle(ROTOR, ASYMMETRIC, -0.16, 0.23, 0.30, TWO_PI * 3000, TWO_PI * 10000)
    w = TWO_PI * np.linspace(5, 3000, 400)
    spin = 1200.0
    g = sp.tool_frf(ctrl, w, spin)[0]
    assert rel_err(sp.state_space(ctrl, spin).frf(w), g) < 1e-9


def test_state_space_with_pade_delay_approaches_exact_delay():
    sp = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30, TWO_PI * 3000, None, loop_delay=50e-6)
    w = TWO_PI * np.linspace(5, 3000, 400)
    g = sp.tool_frf(PID, w, 1000.0)[0]
    err = [rel_err(sp.state_space(PID, 1000.0, pade_order=n).frf(w), g) for n in (1, 2, 4)]
    assert err[0] > 1e-5  # the delay matters at all
    assert err[1] < err[0]
    assert err[2] < 1e-9


def test_batch_frf_matches_independent_python_control_interconnect():
    # The rotor by hand (conftest.rigid_rotor_plant, from docs/theory.md §1), wired with
    # control.interconnect; shares no code with lobes.amb.spindle.
    za, zb, sa, sb, zt = -0.12, 0.18, -0.16, 0.23, 0.30
    m, j, jz = ROTOR.mass, ROTOR.transverse_inertia, ROTOR.polar_inertia
    spin, wa, ws = 1300.0, TWO_PI * 3000, TWO_PI * 10000
    kp, kd, kint, wd = PID_FILTERED.kp, PID_FILTERED.kd, PID_FILTERED.ki, TWO_PI * 2500

    rotor = rigid_rotor_plant(m, j, jz * spin, KS, KI, (za, zb), (sa, sb), zt)
    s = control.tf("s")
    blocks = [rotor]
    for k in range(4):
        sensor = control.tf2ss(ws / (s + ws), inputs=f"s{k}", outputs=f"m{k}", name=f"sens{k}")
        pid = -(kp + kint / s + kd * s / (1 + s / wd))
        ctrl = control.tf2ss(pid, inputs=f"m{k}", outputs=f"c{k}", name=f"pid{k}")
        amp = control.tf2ss(wa / (s + wa), inputs=f"c{k}", outputs=f"i{k}", name=f"amp{k}")
        blocks += [sensor, ctrl, amp]
    loop = control.interconnect(blocks, inplist=["fx", "fy"], outlist=["ux", "uy"])
    w = TWO_PI * np.linspace(5, 3000, 300)
    resp = control.frequency_response(loop, w)
    g_rotor = np.moveaxis(np.asarray(resp.complex), -1, 0)  # (n_w, 2, 2)
    g_mill = g_rotor * np.array([[1, -1], [-1, 1]])  # y_m = −y_r on both sides

    sp = AmbSpindle(ROTOR, Bearings(za, zb, KS, KI), sa, sb, zt, wa, ws)
    ctrl = DecentralizedPID(kp, kd, ki=kint, derivative_filter=wd)
    assert rel_err(sp.tool_frf(ctrl, w, spin)[0], g_mill) < 1e-9


def test_frf_chunking_does_not_change_result(monkeypatch):
    sp = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30, TWO_PI * 3000)
    w = TWO_PI * np.linspace(5, 3000, 37)
    speeds = np.linspace(0, 2000, 5)
    full = sp.tool_frf(MODAL, w, speeds)
    monkeypatch.setattr(lobes.amb.spindle, "CHUNK", 10)  # splits frequencies and speeds
    np.testing.assert_array_equal(sp.tool_frf(MODAL, w, speeds), full)
    assert full.shape == (5, 37, 2, 2)


def test_state_space_at_speed_with_amplifier_equals_batch_frf():
    sp = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30, TWO_PI * 3000)
    w = TWO_PI * np.linspace(50, 1000, 20)
    speed = TWO_PI * 6000 / 60
    assert rel_err(sp.state_space(PID, speed).frf(w), sp.tool_frf(PID, w, speed)[0]) < 1e-9


def test_kw_form_is_bearing_b_receptance_scaled_in_x():
    sp = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30)
    w = TWO_PI * np.linspace(50, 1000, 20)
    gb = sp.point_frf(PID, w, 500.0, 0.15, 0.15)
    g = kw_correction_frf(sp, PID, w, 500.0, kw=1.7)
    np.testing.assert_allclose(g[..., 0, :], 1.7 * gb[..., 0, :])
    np.testing.assert_allclose(g[..., 1, :], gb[..., 1, :])


# ---------------------------------------------------------------- stability, sensitivity


def test_unstable_loop_raises_input_error_naming_speed_and_mode():
    weak = DecentralizedPID(kp=0.9 * KS / KI, kd=PID.kd)  # ki kp < ks: net negative stiffness
    sp = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30)
    with pytest.raises(
        UnstableLoopError, match=r"closed loop unstable at 6000 rpm: mode at .* Hz"
    ) as e:
        sp.check_stable(weak, TWO_PI * 6000 / 60, "weak")
    assert e.value.controller == "weak"
    assert "damping ratio -1" in str(e.value)  # a real positive root
    sp.check_stable(PID, np.array([0.0, TWO_PI * 6000 / 60]), "baseline")  # no raise


def test_amplifier_lag_destabilizes_a_stiff_loop():
    # Phase lag of a slow amplifier on a stiff, lightly damped loop (Qiao & Tang (2020) §1)
    ctrl = ModalDecoupling.from_targets(ROTOR, (TWO_PI * 150, 0.1), (TWO_PI * 400, 0.02))
    sp = AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30, amplifier_bandwidth=TWO_PI * 1500)
    with pytest.raises(UnstableLoopError, match="unstable at 0 rpm"):
        sp.check_stable(ctrl, 0.0, "modal")
    AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.30).check_stable(ctrl, 0.0, "modal")


def test_output_sensitivity_equals_direct_inverse():
    # S_o = (I + P K_c)⁻¹ with P = H T_s Z_ol⁻¹ T_bᵀ ki, evaluated directly (away from
    # open-loop poles) against the push-through form in lobes.amb.spindle.
    sp = AmbSpindle(ROTOR, ASYMMETRIC, -0.16, 0.23, 0.30, TWO_PI * 3000, TWO_PI * 10000, 20e-6)
    w = TWO_PI * np.linspace(30, 2500, 120)
    spin = 700.0
    tb, ts = station_map(-0.12, 0.18), station_map(-0.16, 0.23)
    h = (
        1
        / (1 + 1j * w / (TWO_PI * 3000))
        / (1 + 1j * w / (TWO_PI * 10000))
        * np.exp(-1j * w * 20e-6)
    )[:, None, None]
    z_ol = (
        -(w**2)[:, None, None] * ROTOR.mass_matrix()
        + 1j * w[:, None, None] * (ROTOR.gyroscopic(spin))
        - KS * tb.T @ tb
    )
    kc = PID_FILTERED.transfer(w, ASYMMETRIC, ts)
    plant = h * ts @ np.linalg.solve(z_ol, np.broadcast_to(KI * tb.T, z_ol.shape))
    direct = np.linalg.inv(np.eye(4) + plant @ kc)
    s = sp.output_sensitivity(PID_FILTERED, w, spin)[0]
    assert rel_err(s, direct) < 1e-9
    peaks = sp.sensitivity_peaks(PID_FILTERED, spin, w)
    np.testing.assert_allclose(peaks, np.abs(np.diagonal(direct, axis1=1, axis2=2)).max(axis=0))
    assert sp.sensitivity_peaks(PID_FILTERED, np.array([spin, 0.0]), w).shape == (2, 4)


@pytest.mark.parametrize(
    ("peak", "zone"), [(1.0, "A"), (2.999, "A"), (3.0, "B"), (3.99, "B"), (4.0, "C"), (5.0, "D")]
)
def test_iso_zone_boundaries(peak, zone):
    # ISO 14839-3: A < 3 (9.5 dB) ≤ B < 4 (12 dB) ≤ C < 5 (14 dB) ≤ D
    assert iso_zone(peak) == zone


# ---------------------------------------------------------------- input validation


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: AmbSpindle(ROTOR, SYMMETRIC, 0.1, 0.1, 0.3), "sensors A and B"),
        (
            lambda: AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.3, amplifier_bandwidth=0.0),
            "amplifier bandwidth",
        ),
        (
            lambda: AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.3, sensor_bandwidth=-1.0),
            "sensor bandwidth",
        ),
        (lambda: AmbSpindle.collocated(ROTOR, SYMMETRIC, 0.3, loop_delay=-1e-6), "loop delay"),
        (lambda: DecentralizedPID(1e5, 10.0, derivative_filter=0.0), "derivative filter"),
        (lambda: DecentralizedPID(1e5, -10.0), "derivative gain"),
        (lambda: ModalDecoupling.from_targets(ROTOR, (0.0, 0.1), (1.0, 0.1)), "translation"),
        (
            lambda: DecentralizedPID.from_translation_target(ROTOR, SYMMETRIC, -1.0, 0.1),
            "frequency",
        ),
    ],
)
def test_constructors_reject_bad_input(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_rotor_participation_separates_rotor_modes_from_loop_states() -> None:
    # An ideal loop (no filters, no delay): every oscillatory root is a rotor mode, wholly.
    ideal = AmbSpindle(ROTOR, SYMMETRIC, -0.15, 0.15, 0.3)
    modes = ideal.closed_loop_modes(PID, TWO_PI * 100)
    np.testing.assert_allclose(modes.rotor_participation, 1.0, atol=1e-9)
    # Real hardware: the four rigid-body pairs stay rotor modes; the Padé (50 µs, order 6)
    # and 10 kHz sensor roots above 5 kHz are not.
    real = AmbSpindle(ROTOR, SYMMETRIC, -0.15, 0.15, 0.3, TWO_PI * 3000, TWO_PI * 10000, 50e-6)
    modes = real.closed_loop_modes(PID, TWO_PI * 100)
    assert np.all((modes.rotor_participation >= 0) & (modes.rotor_participation <= 1 + 1e-12))
    rotor = modes.natural_frequency[modes.structural] / TWO_PI
    assert rotor.size == 4
    assert np.all(rotor < 1000)
    assert np.all(modes.natural_frequency[~modes.structural] / TWO_PI > 3000)


@pytest.mark.parametrize("order", [1, 2, 3, 6, 10])
def test_pade_realization_is_python_controls_to_the_bit(order: int) -> None:
    # The loop delay's Padé states, built without importing python-control: the same
    # coefficients as control.pade and the same companion matrices as control.tf2ss.
    import control

    from lobes.amb.pole_residue import companion_realization, pade_coefficients

    num, den = pade_coefficients(order)
    assert (num, den) == tuple(control.pade(1.0, order))
    sys = control.tf2ss(num, den)
    for ours, theirs in zip(
        companion_realization(num, den), (sys.A, sys.B, sys.C, sys.D), strict=True
    ):
        np.testing.assert_array_equal(ours, np.asarray(theirs, dtype=float))
