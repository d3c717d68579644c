"""Zero-order solution: closed forms, the characteristic equation, scalings, independence of
numerical choices (chunking, structure source), and an independent root-finding boundary."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import KR, KT, STIFFNESS, ZETA
from scipy.optimize import brentq

from lobes.cutting import Cutting
from lobes.io.files import read_frf_csv
from lobes.stability import zoa
from lobes.stability.zoa import eig2x2, lobe_boundary, zoa_lobes
from lobes.structures import ModalStructure, Mode
from lobes.units import RPM


def test_single_mode_slotting_matches_closed_form(one_dof, slotting) -> None:
    # Altintas (2000), Manufacturing Automation: one mode in x, slotting,
    # min b_lim = 8kζ(1+ζ)/(N·Kt·Kr) = 0.298 mm for the 1-DOF benchmark (docs/theory.md §5).
    wn = one_dof.modes_x[0].natural_freq
    w = np.linspace(0.99 * wn, 1.03 * wn, 8001)
    lobes = zoa_lobes(one_dof.frf(w), w, slotting, 1)
    expected = 8 * STIFFNESS * ZETA * (1 + ZETA) / (2 * KT * KR)
    assert np.nanmin(lobes.depth_limit) == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize(("immersion", "milling"), [(1.0, "down"), (0.5, "up"), (0.3, "down")])
def test_absolute_limit_of_one_mode_is_the_closed_form(immersion: float, milling: str) -> None:
    """One mode in x (stiffness k, damping ζ) at any immersion.

    With G = [[g, 0], [0, 0]], [α]G has the eigenvalues αxx·g and 0, so
    b_lim(ωc) = 2π/(N·Kt·αxx·Re g(ωc)) (docs/theory.md §5), positive where αxx·Re g > 0.
    With u = 1 − r², r = ω/ωn: Re g = u/(k(u² + 4ζ²(1 − u))), stationary at u = ±2ζ, where
    Re g = −1/(4kζ(1 + ζ)) (r² = 1 + 2ζ, above resonance) and +1/(4kζ(1 − ζ)) (r² = 1 − 2ζ)
    (Tlusty; Altintas & Budak 1995). So the absolute limit is 8πkζ(1 ± ζ)/(N·Kt·|αxx|),
    + for αxx < 0 and − for αxx > 0, independent of the lobe number and of any speed
    range. In slotting αxx = −π·Kr, which gives 8kζ(1 + ζ)/(N·Kt·Kr).
    """
    mode = Mode(2 * np.pi * 922, ZETA, STIFFNESS)
    s = ModalStructure(modes_x=(mode,), modes_y=())
    cut = Cutting(2, KT, KR, immersion, milling)  # type: ignore[arg-type]
    axx = float(cut.alpha[0, 0])
    sign = 1.0 if axx < 0 else -1.0  # which side of the resonance chatters
    w = np.linspace(0.97, 1.03, 20001) * mode.natural_freq
    lobes = zoa_lobes(s.frf(w), w, cut, 30)
    a = lobes.absolute_limit()
    assert a is not None
    closed = 8 * np.pi * STIFFNESS * ZETA * (1 + sign * ZETA) / (2 * KT * abs(axx))
    assert a.depth == pytest.approx(closed, rel=1e-6)
    assert a.chatter_freq == pytest.approx(
        mode.natural_freq * np.sqrt(1 + sign * 2 * ZETA), rel=1e-5
    )
    assert a.grid_end == ""
    # The boundary on any speed grid lies at or above it, and touches it at the speed where
    # lobe 3 has its minimum.
    grid = np.linspace(a.spindle_speeds[3] * 0.9, a.spindle_speeds[3] * 1.1, 4001)
    b = lobe_boundary(lobes, grid)
    assert b.depth_limit.min() >= a.depth * (1 - 1e-12)
    assert b.depth_limit.min() == pytest.approx(a.depth, rel=1e-4)
    if immersion == 1.0:
        assert a.depth == pytest.approx(8 * STIFFNESS * ZETA * (1 + ZETA) / (2 * KT * KR), rel=1e-6)


def test_absolute_limit_on_the_end_of_the_chatter_grid_is_flagged(one_dof, slotting) -> None:
    # A grid that stops short of the minimum of Re g: the lowest limit is its upper end, and
    # the mode's own minimum, lower still, lies beyond it.
    wn = one_dof.modes_x[0].natural_freq
    w = np.linspace(1.001 * wn, 1.006 * wn, 2001)  # Re g < 0 from r = 1, least at r = 1.011
    a = zoa_lobes(one_dof.frf(w), w, slotting, 5).absolute_limit()
    assert a is not None
    assert a.grid_end == "upper"
    assert a.depth > 8 * STIFFNESS * ZETA * (1 + ZETA) / (2 * KT * KR)


def test_eig2x2_matches_numpy() -> None:
    rng = np.random.default_rng(1)
    m = rng.standard_normal((500, 2, 2)) + 1j * rng.standard_normal((500, 2, 2))
    ours = np.sort_complex(eig2x2(m))
    ref = np.sort_complex(np.linalg.eigvals(m))
    assert np.allclose(ours, ref, rtol=1e-12, atol=1e-12)


def test_eig2x2_small_root_without_cancellation() -> None:
    # Triangular: eigenvalues are the diagonal exactly; the naive (tr − √disc)/2 loses the
    # small root to cancellation (relative error ~1e-4 here).
    m = np.array([[1.0, 5.0], [0.0, 1e-12]], dtype=complex)
    big, small = eig2x2(m)
    assert big == pytest.approx(1.0, rel=1e-15)
    assert small == pytest.approx(1e-12, rel=1e-12)


def _two_dof() -> ModalStructure:
    return ModalStructure(
        modes_x=(Mode(2 * np.pi * 610, 0.035, 3.2e7), Mode(2 * np.pi * 1420, 0.018, 1.1e7)),
        modes_y=(Mode(2 * np.pi * 650, 0.03, 3.6e7),),
    )


def test_points_satisfy_characteristic_equation() -> None:
    # det[I + Λ[α]G] = 0 with Λ = −(N b Kt/4π)(1 − e^{−iωT}) (Altintas & Budak 1995) at every
    # (ωc, lobe, branch) the solver reports: an independent check of depth and speed.
    s = _two_dof()
    cut = Cutting(3, 8e8, 0.3, 0.5, "up")
    w = np.linspace(2 * np.pi * 300, 2 * np.pi * 2500, 3000)
    g = s.frf(w)
    lobes = zoa_lobes(g, w, cut, 5)
    speed = lobes.spindle_speed()  # (5, n, 2)
    period = 2 * np.pi / (cut.teeth * speed)
    b = np.nan_to_num(lobes.depth_limit[None])
    lam = -(cut.teeth * b * cut.kt / (4 * np.pi)) * (1 - np.exp(-1j * w[None, :, None] * period))
    a = cut.alpha @ g  # (n, 2, 2)
    eye = np.eye(2)
    det = np.linalg.det(eye + lam[..., None, None] * a[None, :, None])
    ok = np.isfinite(lobes.depth_limit)[None].repeat(5, axis=0)
    assert ok.sum() > 1000
    assert np.abs(det[ok]).max() < 1e-9


def test_limits_scale_with_kt_and_stiffness() -> None:
    w = np.linspace(2 * np.pi * 300, 2 * np.pi * 2500, 2000)
    cut = Cutting(3, 8e8, 0.3, 0.5, "down")
    grid = np.linspace(4000, 30000, 300) * RPM
    base = lobe_boundary(zoa_lobes(_two_dof().frf(w), w, cut, 20), grid)
    cut2 = Cutting(3, 2.5 * 8e8, 0.3, 0.5, "down")
    b_kt = lobe_boundary(zoa_lobes(_two_dof().frf(w), w, cut2, 20), grid)
    stiff = ModalStructure(
        tuple(Mode(m.natural_freq, m.damping_ratio, 3 * m.stiffness) for m in _two_dof().modes_x),
        tuple(Mode(m.natural_freq, m.damping_ratio, 3 * m.stiffness) for m in _two_dof().modes_y),
    )
    b_k = lobe_boundary(zoa_lobes(stiff.frf(w), w, cut, 20), grid)
    assert np.allclose(b_kt.depth_limit, base.depth_limit / 2.5, rtol=1e-12)
    assert np.allclose(b_k.depth_limit, base.depth_limit * 3, rtol=1e-12)
    assert np.array_equal(b_k.lobe, base.lobe)


@pytest.mark.parametrize("factor", [1e290, 1e-290, 2.0**-1000])
def test_limits_scale_with_the_frf_to_the_ends_of_float_range(factor: float) -> None:
    # b_lim ∝ 1/G: an FRF scaled by 1e±290 scales every limit by its inverse, without an
    # overflow in the quadratic's squares (which gave no limit at all; RuntimeWarnings fail
    # the test suite).
    w = np.linspace(2 * np.pi * 300, 2 * np.pi * 2500, 2000)
    cut = Cutting(3, 8e8, 0.3, 0.5, "down")
    grid = np.linspace(4000, 30000, 300) * RPM
    g = _two_dof().frf(w)
    base = lobe_boundary(zoa_lobes(g, w, cut, 20), grid)
    scaled = lobe_boundary(zoa_lobes(g * factor, w, cut, 20), grid)
    assert np.allclose(scaled.depth_limit * factor, base.depth_limit, rtol=1e-12)
    assert np.array_equal(scaled.lobe, base.lobe)


@pytest.mark.slow
def test_boundary_matches_independent_root_finding(one_dof, slotting) -> None:
    # At fixed spindle speeds, solve n_k(ωc) = n0 for ωc by bracketing on the exact FRF and
    # take the lowest depth over lobes: no grid interpolation involved.
    w = np.linspace(2 * np.pi * 600, 2 * np.pi * 1600, 20000)
    lobes = zoa_lobes(one_dof.frf(w), w, slotting, 12)
    speeds = np.array([5200.0, 7777.0, 9300.0, 12000.0, 16000.0, 24000.0]) * RPM
    boundary = lobe_boundary(lobes, speeds)

    def solve_at(wc: float, k: int) -> tuple[float, float]:
        one = zoa_lobes(one_dof.frf(np.array([wc])), np.array([wc]), slotting, k + 1)
        return float(one.spindle_speed([k])[0, 0, 0]), float(one.depth_limit[0, 0])

    for n0, got in zip(speeds, boundary.depth_limit, strict=True):
        best = np.inf
        for k in range(12):
            f = np.array([solve_at(x, k)[0] - n0 for x in w[::10]])
            valid = np.isfinite(f)
            for i in np.flatnonzero(valid[:-1] & valid[1:] & (np.sign(f[:-1]) != np.sign(f[1:]))):
                root = brentq(
                    lambda x, k=k, n0=n0: solve_at(x, k)[0] - n0,
                    w[::10][i],
                    w[::10][i + 1],
                    xtol=1e-9,
                )
                best = min(best, solve_at(root, k)[1])
        # 0.05 Hz grid; the steep side of a lobe near 9300 rpm is the worst case (2e-5).
        assert got == pytest.approx(best, rel=1e-4)


@pytest.mark.slow
def test_chunking_does_not_change_the_boundary(one_dof, slotting, monkeypatch) -> None:
    w = np.linspace(2 * np.pi * 600, 2 * np.pi * 1600, 5000)
    grid = np.linspace(5000, 25000, 500) * RPM
    lobes = zoa_lobes(one_dof.frf(w), w, slotting, 20)
    whole = lobe_boundary(lobes, grid)
    monkeypatch.setattr(zoa, "_CHUNK_POINTS", 1)  # one lobe per chunk
    chunked = lobe_boundary(lobes, grid)
    assert np.array_equal(whole.depth_limit, chunked.depth_limit)
    assert np.array_equal(whole.lobe, chunked.lobe)


def test_frf_file_gives_same_boundary_as_modes(tmp_path: Path) -> None:
    s = _two_dof()
    f_hz = np.linspace(300, 2500, 4000)
    g = s.frf(2 * np.pi * f_hz)
    lines = ["frequency_hz,xx_re,xx_im,yy_re,yy_im"]
    lines += [
        f"{f:.17g},{a.real:.17g},{a.imag:.17g},{d.real:.17g},{d.imag:.17g}"
        for f, a, d in zip(f_hz, g[:, 0, 0], g[:, 1, 1], strict=True)
    ]
    path = tmp_path / "tap.csv"
    path.write_text("\n".join(lines) + "\n")
    measured = read_frf_csv(path)
    w = 2 * np.pi * f_hz
    cut = Cutting(3, 8e8, 0.3, 0.5, "down")
    grid = np.linspace(4000, 30000, 300) * RPM
    a = lobe_boundary(zoa_lobes(s.frf(w), w, cut, 20), grid)
    b = lobe_boundary(zoa_lobes(measured.frf(w), w, cut, 20), grid)
    assert np.allclose(a.depth_limit, b.depth_limit, rtol=1e-9)


def test_boundary_is_lowest_lobe_everywhere(one_dof, slotting) -> None:
    # Every lobe point is a vertex of its lobe's polyline, so the boundary evaluated at that
    # point's own speed can be no higher than the point.
    w = np.linspace(2 * np.pi * 600, 2 * np.pi * 1600, 20000)
    lobes = zoa_lobes(one_dof.frf(w), w, slotting, 12)
    speed = lobes.spindle_speed()
    depth = np.broadcast_to(lobes.depth_limit, speed.shape)
    inside = np.isfinite(depth) & (speed > 5000 * RPM) & (speed < 25000 * RPM)
    pts_speed, pts_depth = speed[inside][::37], depth[inside][::37]
    order = np.argsort(pts_speed)
    grid, first = np.unique(pts_speed[order], return_index=True)
    boundary = lobe_boundary(lobes, grid)
    assert grid.size > 1000
    assert np.all(boundary.depth_limit <= pts_depth[order][first] * (1 + 1e-12))
