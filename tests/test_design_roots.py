"""Closed-loop roots by secular continuation (lobes.design.roots) against dense eigvals."""

from __future__ import annotations

import numpy as np
import pytest

from lobes.amb.bearings import Bearings
from lobes.amb.rotor import Rotor
from lobes.amb.spindle import AmbSpindle
from lobes.design.candidates import controller_of
from lobes.design.loop_basis import loop_blocks
from lobes.design.roots import closed_loop_roots


def _matched(a: np.ndarray, b: np.ndarray) -> float:
    """Largest relative distance from any root of ``a`` to the nearest of ``b`` and back."""
    d = np.abs(a[..., :, None] - b[..., None, :])
    return float(max((d.min(-1) / np.abs(a)).max(), (d.min(-2) / np.abs(b)).max()))


def _stack(n_c: int, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n_c, n, n)) + 1j * rng.normal(size=(n_c, n, n))
    return a - 3 * np.eye(n)


@pytest.mark.parametrize("speeds", [np.linspace(0, 3, 7), np.linspace(0.5, 2, 4)])
def test_rank_one_update_matches_eigvals(speeds: np.ndarray) -> None:
    rng = np.random.default_rng(1)
    a0 = _stack(20, 9, 0)
    u, v = rng.normal(size=9) + 1j * rng.normal(size=9), rng.normal(size=9)
    a1 = np.outer(u, v.conj())
    lam = closed_loop_roots(a0, a1, speeds)
    ref = np.linalg.eigvals(a0[:, None] + speeds[:, None, None] * a1)
    assert lam.shape == ref.shape
    assert _matched(lam, ref) < 1e-10


def test_roots_the_update_cannot_move_stay_and_the_others_move() -> None:
    """A block the update does not reach (the translation of symmetric bearings) keeps its
    poles; the other block's roots move with the speed."""
    a0 = np.zeros((5, 8, 8), dtype=complex)
    a0[:, :4, :4], a0[:, 4:, 4:] = _stack(5, 4, 2), _stack(5, 4, 3)
    a1 = np.zeros((8, 8), dtype=complex)
    a1[5, 5] = 2j
    speeds = np.linspace(0, 4, 5)
    lam = closed_loop_roots(a0, a1, speeds)
    ref = np.linalg.eigvals(a0[:, None] + speeds[:, None, None] * a1)
    assert _matched(lam, ref) < 1e-10
    assert not np.allclose(lam[:, 0], lam[:, -1])


def test_update_of_higher_rank_falls_back_to_eigvals() -> None:
    a0, a1 = _stack(3, 6, 4), _stack(1, 6, 5)[0]
    speeds = np.array([0.0, 1.0, 2.0])
    lam = closed_loop_roots(a0, a1, speeds)
    assert _matched(lam, np.linalg.eigvals(a0[:, None] + speeds[:, None, None] * a1)) < 1e-12


def _spindle(offset: float) -> AmbSpindle:
    """Qiao & Tang's (2020) spindle with real hardware, bearings shifted by ``offset`` [m]."""
    two_pi = 2 * np.pi
    bearings = Bearings(-0.15 + offset, 0.15 + offset, 15.08e4, 37.7)
    rotor = Rotor(25.8, 0.2251, 0.3388)
    return AmbSpindle.collocated(rotor, bearings, 0.30, two_pi * 3000, two_pi * 1e4, 50e-6)


@pytest.mark.parametrize(("offset", "n_blocks"), [(0.0, 2), (0.02, 1)])
def test_loop_blocks_carry_every_root_once(offset: float, n_blocks: int) -> None:
    """Symmetric bearings split the +i half into translation and tilt; off-centre ones do
    not. Either way the blocks' roots and their conjugates are the loop's."""
    spindle = _spindle(offset)
    x = np.array([[150.0, 0.3, 200.0, 0.3, 3000.0], [300.0, 0.5, 120.0, 0.2, 5000.0]])
    ports = [spindle.closed_loop_ports(controller_of("modal", row, spindle.rotor)) for row in x]
    a0, a1 = np.stack([p[0] for p in ports]), ports[0][1]
    groups = loop_blocks(spindle, a0, a1, 6)
    assert len(groups) == 1
    idx, blocks = groups[0]
    np.testing.assert_array_equal(idx, [0, 1])
    assert len(blocks) == n_blocks
    speed = 1200.0
    half = np.concatenate(
        [np.linalg.eigvals(b.conj().T @ (a0 + speed * a1) @ b) for b in blocks], axis=-1
    )
    ref = np.linalg.eigvals(a0 + speed * a1)
    assert _matched(np.concatenate([half, half.conj()], axis=-1), ref) < 1e-9
