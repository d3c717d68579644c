"""The fast kernels agree with the direct routes they replace.

- Tool FRF without delay: pole–residue sum (one eigen-decomposition per rotor speed)
  against the 4×4 solves of ``Z(iω; Ω)`` (``point_frf`` at the tool, which always solves).
- ZOA: the elementwise ``[α]·G`` and the closed-form ``b_lim = 2π/(N·Kt·Re λ)`` against
  the textbook ``Λ = −1/λ`` route on stacked matrices.
- Milling-frame map: the sign flip equals ``R G Rᵀ``.
"""

from __future__ import annotations

import numpy as np
import pytest

import lobes.amb.pole_residue
import lobes.amb.spindle
from lobes.amb.bearings import Bearings
from lobes.amb.controllers import DecentralizedPID, ModalDecoupling
from lobes.amb.rotor import ROTOR_TO_MILLING, Rotor, to_milling_frame
from lobes.amb.spindle import AmbSpindle
from lobes.cutting import Cutting
from lobes.stability.zoa import eig2x2, zoa_lobes

TWO_PI = 2 * np.pi
ROTOR = Rotor(25.8, 0.2251, 0.3388)
BEARINGS = Bearings(-0.15, 0.15, 15.08e4, 37.7)
PID = DecentralizedPID.from_translation_target(ROTOR, BEARINGS, TWO_PI * 150, 0.1)
PID_I = DecentralizedPID(3.08e5, 64.5, ki=2e6, derivative_filter=TWO_PI * 2500)
MODAL = ModalDecoupling.from_targets(ROTOR, (TWO_PI * 150, 0.1), (TWO_PI * 400, 0.1))
MODAL_F = ModalDecoupling.from_targets(
    ROTOR, (TWO_PI * 150, 0.1), (TWO_PI * 400, 0.1), derivative_filter=TWO_PI * 2500
)
W = TWO_PI * np.linspace(1, 3000, 3001)
SPEEDS = TWO_PI / 60 * np.array([0.0, 6000.0, 15000.0, -9000.0])


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.parametrize("ctrl", [PID, PID_I, MODAL], ids=["pd", "pid-filtered", "modal"])
@pytest.mark.parametrize(
    ("amp", "sens"), [(None, None), (TWO_PI * 3000, TWO_PI * 10000)], ids=["ideal", "filters"]
)
def test_pole_residue_tool_frf_equals_4x4_solves(ctrl, amp, sens) -> None:
    sp = AmbSpindle(ROTOR, BEARINGS, -0.16, 0.17, 0.30, amp, sens)
    fast = sp.tool_frf(ctrl, W, SPEEDS)
    solved = sp.point_frf(ctrl, W, SPEEDS, 0.30, 0.30)
    assert fast.shape == solved.shape == (SPEEDS.size, W.size, 2, 2)
    for k in range(SPEEDS.size):
        assert rel_err(fast[k], solved[k]) < 1e-10


@pytest.mark.parametrize("ctrl", [PID_I, MODAL_F], ids=["pid-filtered", "modal-filtered"])
@pytest.mark.parametrize(
    ("amp", "sens"), [(None, None), (TWO_PI * 3000, TWO_PI * 10000)], ids=["ideal", "filters"]
)
def test_pole_residue_sensitivity_equals_4x4_solves(ctrl, amp, sens) -> None:
    sp = AmbSpindle(ROTOR, BEARINGS, -0.16, 0.17, 0.30, amp, sens)
    w = np.concatenate([TWO_PI * np.geomspace(0.01, 0.9, 50), W])  # the static end too
    fast = sp.output_sensitivity(ctrl, w, SPEEDS)
    solved = sp._sensitivity_solved(ctrl, w, SPEEDS)
    assert fast.shape == solved.shape == (SPEEDS.size, w.size, 4, 4)
    assert rel_err(fast, solved) < 1e-9


def test_pole_block_size_does_not_change_the_frf(monkeypatch) -> None:
    sp = AmbSpindle.collocated(ROTOR, BEARINGS, 0.30)
    full = sp.tool_frf(MODAL, W, SPEEDS)
    monkeypatch.setattr(lobes.amb.pole_residue, "POLE_BLOCK", 7)
    assert rel_err(sp.tool_frf(MODAL, W, SPEEDS), full) < 1e-14


def test_ill_conditioned_eigenvectors_fall_back_to_solves(monkeypatch) -> None:
    sp = AmbSpindle.collocated(ROTOR, BEARINGS, 0.30)
    monkeypatch.setattr(lobes.amb.pole_residue, "_MAX_EIGVEC_COND", 0.0)  # every speed falls back
    np.testing.assert_array_equal(
        sp.tool_frf(PID, W, SPEEDS), sp.point_frf(PID, W, SPEEDS, 0.30, 0.30)
    )


def test_delay_keeps_the_exact_solves() -> None:
    sp = AmbSpindle.collocated(ROTOR, BEARINGS, 0.30, TWO_PI * 3000, loop_delay=50e-6)
    np.testing.assert_array_equal(
        sp.tool_frf(PID, W, SPEEDS), sp.point_frf(PID, W, SPEEDS, 0.30, 0.30)
    )


def test_sign_flip_is_the_reflection() -> None:
    rng = np.random.default_rng(1)
    g = rng.normal(size=(3, 5, 2, 2)) + 1j * rng.normal(size=(3, 5, 2, 2))
    r = ROTOR_TO_MILLING
    np.testing.assert_array_equal(to_milling_frame(g), r @ g @ r.T)


@pytest.mark.parametrize("immersion", [1.0, 0.3])
def test_zoa_closed_form_depth_equals_textbook_route(immersion) -> None:
    sp = AmbSpindle.collocated(ROTOR, BEARINGS, 0.30)
    cut = Cutting(4, 2173e6, 0.3, immersion, "down")
    g = sp.tool_frf(MODAL, W, TWO_PI * 100)[0]
    lobes_ = zoa_lobes(g, W, cut, 10)
    lam = eig2x2(cut.alpha @ g)  # stacked matmul; same root formulas
    np.testing.assert_allclose(
        np.sort_complex(lobes_.eigenvalues), np.sort_complex(lam), rtol=1e-12
    )
    big = -1.0 / lobes_.eigenvalues
    kappa = big.imag / big.real
    depth = -(2 * np.pi / (cut.teeth * cut.kt)) * big.real * (1 + kappa**2)
    ok = depth > 0
    np.testing.assert_array_equal(np.isfinite(lobes_.depth_limit), ok)
    np.testing.assert_allclose(lobes_.depth_limit[ok], depth[ok], rtol=1e-12)
    np.testing.assert_allclose(lobes_.phase[ok], (np.pi - 2 * np.arctan(kappa))[ok], rtol=1e-12)
