"""Bases that split the closed loop of an isotropic AMB spindle into smaller blocks.

The loop commutes with the quarter turn ``J`` of the x/y pairs (isotropy), so it splits on
the ``±i`` eigenspaces of ``J``; the ``+i`` half (the complex ``x + iy`` form) carries
every root once, with the ``−i`` half its conjugate (docs/theory.md §3). When the
bearings and sensors also sit symmetrically about the centre of mass, with the same law
at both, it commutes with the parity ``S`` (tilt angles change sign, bearing A ↔ B) as
well, and the ``+i`` half splits again into its translation (``S = +1``) and tilt
(``S = −1``) blocks: eigenproblems of a quarter of the states, ~15× cheaper at 44 states.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from lobes.amb.spindle import AmbSpindle

__all__ = ["loop_blocks"]

_J4 = np.array([[0, 0, -1, 0], [0, 0, 0, -1], [1, 0, 0, 0], [0, 1, 0, 0]], dtype=float)
"""Quarter turn of the four axis channels [xA, xB, yA, yB]: (x, y) → (−y, x)."""
_JQ = np.array([[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 0, -1], [0, 0, 1, 0]], dtype=float)
"""Quarter turn of ``q = [x, y, θx, θy]``: (x, y) → (−y, x), (θx, θy) → (−θy, θx)."""
_S4 = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 1], [0, 0, 1, 0]], dtype=float)
"""Parity of the axis channels: A ↔ B."""
_SQ = np.diag([1.0, 1.0, -1.0, -1.0])
"""Parity of ``q``: the tilt angles change sign."""


def _state_operator(
    spindle: AmbSpindle,
    n: int,
    pade_order: int,
    on_q: NDArray[np.float64],
    on_ch: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The operator (n, n) acting as ``on_q`` on q and q̇ and as ``on_ch`` on every group of
    four channels, in the state order of ``AmbSpindle.closed_loop_ports``."""
    from scipy.linalg import block_diag

    n_sens = 4 if spindle.sensor_bandwidth is not None else 0
    n_amp = 4 if spindle.amplifier_bandwidth is not None else 0
    blocks: list[NDArray[np.floating[Any]]] = [on_q, on_q]
    if n_sens:
        blocks.append(on_ch)
    if spindle.loop_delay > 0:
        blocks.append(np.kron(on_ch, np.eye(pade_order)))  # Padé states axis by axis
    n_ctrl = (
        n - 2 * on_q.shape[0] - n_sens - n_amp - (4 * pade_order if spindle.loop_delay > 0 else 0)
    )
    if n_ctrl:
        blocks.append(np.kron(np.eye(n_ctrl // 4), on_ch))  # blocks of four channels
    if n_amp:
        blocks.append(on_ch)
    return np.asarray(block_diag(*blocks))


def coordinate_turn(spindle: AmbSpindle) -> NDArray[np.float64]:
    """Quarter turn of the rotor's coordinates ``q`` (n_q, n_q): :data:`_JQ` on the rigid
    motions and, on a flexible rotor, ``(b_xz, b_yz) → (−b_yz, b_xz)`` on each bending or
    residual pair (the yz-plane coordinate is the xz-plane mode turned by a quarter turn,
    :func:`lobes.amb.flexible.reduce`)."""
    n_q = spindle.rotor.n_coordinates
    out = np.zeros((n_q, n_q))
    out[:4, :4] = _JQ
    pair = np.array([[0.0, -1.0], [1.0, 0.0]])
    for k in range(4, n_q, 2):
        out[k : k + 2, k : k + 2] = pair
    return out


def _commutes(op: NDArray[np.float64], a: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether ``op`` commutes with each matrix of ``a`` (..., n, n), to 1e-9 of its size."""
    err = np.abs(op @ a - a @ op).max(axis=(-2, -1))
    return np.asarray(err <= 1e-9 * np.maximum(np.abs(a).max(axis=(-2, -1)), 1.0))


def loop_blocks(
    spindle: AmbSpindle, a0: NDArray[np.float64], a1: NDArray[np.float64], pade_order: int
) -> list[tuple[NDArray[np.int_], list[NDArray[np.complex128]]]]:
    """Groups of the candidates of ``A(Ω) = a0[c] + Ω a1`` (a0 (n_c, n, n), a1 (n, n)):
    each the candidates' indices and orthonormal bases (n, m_k) whose blocks
    ``Pᴴ A(Ω) P`` carry every closed-loop root once, up to conjugation: the ``+i`` half
    of ``J``, split by the parity for the candidates whose loop commutes with it. Each
    candidate's bases depend on its own loop only, not on the others in the batch.

    Raises ValueError if a loop is not isotropic.
    """
    n = a0.shape[-1]
    j = _state_operator(spindle, n, pade_order, coordinate_turn(spindle), _J4)
    if not (_commutes(j, a0).all() and _commutes(j, a1)):
        raise ValueError("the closed loop is not isotropic in x and y")
    if spindle.flexible:  # no parity of the bending coordinates is modelled
        even = np.zeros(a0.shape[0], dtype=bool)
    else:
        s = _state_operator(spindle, n, pade_order, _SQ, _S4)
        even = _commutes(s, a0) & _commutes(s, a1)
    groups = []
    if even.any():
        # iJ has eigenvalue −1 on the +i half; iJ + 3S separates S = ±1 there (2 and −4)
        val, vec = np.linalg.eigh(1j * j + 3 * s)
        bases = [np.asarray(vec[:, np.abs(val - v) < 0.5]) for v in (2.0, -4.0)]
        groups.append((np.flatnonzero(even), bases))
    if not even.all():
        val, vec = np.linalg.eigh(1j * j)  # Hermitian; J v = i v ⇔ (iJ) v = −v
        groups.append((np.flatnonzero(~even), [np.asarray(vec[:, val < 0])]))
    return groups
