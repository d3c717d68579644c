"""Which tooth cuts whose surface (runout) and the directional matrix averaged over the depth
(helix), checked against direct computation: the chip of every pass, and the average over z of
straight-tooth matrices by quadrature."""

from __future__ import annotations

import numpy as np
import pytest

from lobes.cutting import Cutting, time_varying_directional_matrix
from lobes.engagement import directional_antiderivative, engagement, tooth_matrices

KT, KR = 6e8, 0.3
D = 0.016


def _cut(**kw: object) -> Cutting:
    base: dict[str, object] = {"tool_diameter": D, "feed_per_tooth": 1e-4}
    base.update(kw)
    teeth = int(base.pop("teeth", 3))  # type: ignore[call-overload]
    ae = float(base.pop("ae", 1.0))  # type: ignore[arg-type]
    return Cutting(teeth, KT, KR, ae, "down", **base)  # type: ignore[arg-type]


def test_without_runout_each_tooth_cuts_the_whole_arc_behind_the_next():
    p = np.radians([100.0, 120.0, 140.0])
    e = engagement(_cut(pitch_angles=tuple(p)))
    np.testing.assert_array_equal(e.tooth, [0, 1, 2])
    np.testing.assert_array_equal(e.surface, [1, 2, 0])
    np.testing.assert_allclose(e.lag, p, rtol=0, atol=1e-15)
    np.testing.assert_allclose(e.cut_fraction(3), 1.0)


@pytest.mark.parametrize("runout", [(5e-6, -3e-6, 20e-6), (0.0, 80e-6, 0.0), (30e-6, 0.0, 0.0)])
def test_runout_pieces_are_the_deepest_earlier_pass_with_a_positive_chip(runout):
    cut = _cut(runout=runout, ae=0.7)
    e = engagement(cut)
    n, fz = cut.teeth, cut.feed_per_tooth
    r = np.asarray(runout)
    phi_st, phi_ex = cut.angles
    # Brute force on a fine grid: every tooth against every earlier pass.
    phi = np.linspace(phi_st, phi_ex, 20001)[1:-1]
    for j in range(n):
        ahead = [(j + m) % n for m in range(1, n + 1)]
        lag = np.array([2 * np.pi * m / n for m in range(1, n + 1)])
        h = (n * fz * lag[:, None] / (2 * np.pi)) * np.sin(phi) + r[j] - r[ahead][:, None]
        k = np.array(ahead)[np.argmin(h, axis=0)]
        cutting = h.min(axis=0) > 0
        mine = np.full(phi.size, -1)
        for t, s, lo, hi in zip(e.tooth, e.surface, e.lo, e.hi, strict=True):
            if t == j:
                mine[(phi > lo) & (phi < hi)] = s
        expect = np.where(cutting, k, -1)
        # Grid points within a hair of a breakpoint may fall either way.
        assert np.mean(mine == expect) > 0.9995


def test_a_tooth_whose_runout_deficit_exceeds_the_feed_never_cuts():
    # N = 2: tooth 2 meets tooth 1's surface with chip f_z sin φ + r2 − r1 ≤ 0 for r1 − r2 ≥ f_z.
    cut = _cut(teeth=2, runout=(1.2e-4, 0.0))
    e = engagement(cut)
    np.testing.assert_array_equal(e.tooth, [0])
    np.testing.assert_array_equal(e.surface, [0])  # its own pass, one revolution back
    np.testing.assert_allclose(e.lag, [2 * np.pi])
    np.testing.assert_allclose(e.cut_fraction(2), [1.0, 0.0])


def test_antiderivative_differentiates_to_the_directional_matrix():
    phi = np.linspace(-1.0, 7.0, 50)
    step = 1e-6
    num = directional_antiderivative(phi + step, KR) - directional_antiderivative(phi - step, KR)
    np.testing.assert_allclose(
        num / (2 * step), time_varying_directional_matrix(phi, 0.0, 2 * np.pi, KR), atol=1e-8
    )


@pytest.mark.parametrize("psi", [0.05, 0.9, 3.0, 7.5])
def test_helix_matrix_is_the_average_over_the_depth_of_straight_tooth_matrices(psi):
    lo, hi = np.radians(60.0), np.pi
    phi = np.linspace(-0.3, 2 * np.pi + 0.3, 41)
    z = (np.arange(40000) + 0.5) / 40000  # midpoint rule over z/b in [0, 1]
    straight = time_varying_directional_matrix(phi[:, None] - psi * z[None, :], lo, hi, KR)
    np.testing.assert_allclose(
        tooth_matrices(phi, lo, hi, KR, psi), straight.mean(axis=1), atol=2e-4
    )
