"""The zero-order solution of a variable-pitch cutter (Altintas, Engin & Budak 1999): the
uniform cutter as a special case, and the characteristic equation at every root it reports."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import KR, KT, STIFFNESS, WN, ZETA

import lobes
from lobes.cutting import Cutting
from lobes.stability.zoa import lobe_boundary, zoa_lobes
from lobes.stability.zoa_pitch import pitch_boundary, pitch_sum
from lobes.units import HZ, RPM

TOOL = lobes.ModalStructure(
    modes_x=(lobes.Mode(WN, ZETA, STIFFNESS),), modes_y=(lobes.Mode(1.2 * WN, ZETA, STIFFNESS),)
)
W = np.linspace(500, 1800, 20000) * HZ
SPEEDS = np.linspace(5000, 25000, 120) * RPM
PITCH = tuple(np.radians([70.0, 110.0, 70.0, 110.0]))


def test_equal_pitches_sum_to_the_uniform_regeneration():
    s = pitch_sum(W, SPEEDS[:3], np.full(4, np.pi / 2))
    t = 2 * np.pi / (4 * SPEEDS[:3])
    np.testing.assert_allclose(s, 4 * (1 - np.exp(-1j * W[None] * t[:, None])), atol=1e-12)


@pytest.mark.parametrize(("ae", "milling"), [(1.0, "down"), (0.4, "up")])
@pytest.mark.slow
def test_uniform_pitch_through_the_root_search_is_the_lobe_boundary(ae, milling):
    cut = Cutting(4, KT, KR, ae, milling)
    frf = TOOL.frf(W)
    lobes_ = lobe_boundary(zoa_lobes(frf, W, cut, 40), SPEEDS)
    roots = pitch_boundary(frf, W, cut, SPEEDS)
    np.testing.assert_allclose(roots.depth_limit, lobes_.depth_limit, rtol=1e-4)
    np.testing.assert_allclose(roots.chatter_freq, lobes_.chatter_freq, rtol=1e-4)


@pytest.mark.slow
def test_every_reported_limit_solves_the_characteristic_equation():
    cut = Cutting(4, KT, KR, 0.5, "down", pitch_angles=PITCH)
    b = pitch_boundary(TOOL.frf(W), W, cut, SPEEDS)
    assert np.isfinite(b.depth_limit).all()
    g = TOOL.frf(b.chatter_freq)
    s = np.array(
        [pitch_sum(np.array([w]), np.array([om]), cut.pitches)[0, 0]
         for w, om in zip(b.chatter_freq, SPEEDS, strict=True)]
    )  # fmt: skip
    m = np.eye(2) - (b.depth_limit * KT / (4 * np.pi) * s)[:, None, None] * (cut.alpha @ g)
    assert np.max(np.abs(np.linalg.det(m))) < 1e-3


def test_zero_order_method_with_equal_pitches_given_is_the_uniform_tool():
    uniform = lobes.Cutting(4, KT, KR, 0.5)
    given = lobes.Cutting(4, KT, KR, 0.5, pitch_angles=(np.pi / 2,) * 4)
    out = []
    for c in (uniform, given):
        problem = lobes.Problem.single(TOOL, c, SPEEDS, W)
        out.append(lobes.run_sweep(problem, method="zoa").cases[0].boundary.depth_limit)
    np.testing.assert_allclose(out[1], out[0], rtol=1e-12)
