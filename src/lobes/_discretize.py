"""Exact discretization of ``ẋ = A x + B u`` over a step: the one augmented ``expm``.

``expm([[A h, B h, 0], [0, 0, I], [0, 0, 0]])`` holds ``Φ = e^{A h}``, the zero-order-hold
input integral ``Γ0 = ∫₀^h e^{A(h−s)} ds B`` and, with ``first_order``, the ramp integral
``Γ1 = ∫₀^h e^{A(h−s)} (s/h) ds B`` (Van Loan 1978). Used by the sampled AMB loop, the
milling simulation and the semi-discretization.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

__all__ = ["hold_integrals"]


def hold_integrals(
    a: NDArray[np.float64], b: NDArray[np.float64], h: ArrayLike, first_order: bool = False
) -> tuple[NDArray[np.float64], ...]:
    """``(Φ, Γ0)`` or, with ``first_order``, ``(Φ, Γ0, Γ1)`` for step(s) ``h`` [s].

    a : (n, n); b : (n, m); h : scalar or (k,) → arrays of shape (n, n), (n, m) or with a
    leading (k,) axis.
    """
    steps = np.asarray(h, dtype=float)
    hs = np.atleast_1d(steps)
    n, m = b.shape
    size = n + (2 * m if first_order else m)
    big = np.zeros((hs.size, size, size))
    big[:, :n, :n] = a * hs[:, None, None]
    big[:, :n, n : n + m] = b * hs[:, None, None]
    if first_order:
        big[:, n : n + m, n + m :] = np.eye(m)
    e = scipy.linalg.expm(big)
    parts = [e[:, :n, :n], e[:, :n, n : n + m]]
    if first_order:
        parts.append(e[:, :n, n + m :])
    if steps.ndim == 0:
        return tuple(np.asarray(p[0]) for p in parts)
    return tuple(np.asarray(p) for p in parts)
