"""Single-input single-output dynamics in series with an AMB controller (docs/theory.md §3).

Each element is a scalar transfer function ``F(s)``, the same on each of the four bearing
axes: the controller filters (notch, second-order low pass, lead–lag) and the general
rational ``C(s)`` of a transfer-function controller. Each gives its frequency response
(``transfer``, evaluated from its closed form) and a state-space realization
``(a, b, c, d)`` whose states stay of the order of the input (scaled forms, not companion
forms with entries near ``ω²``), so that the closed loop built from them stays well
conditioned.

With ``ω = 2π·frequency`` [rad/s]:

- notch: ``(s² + 2ζz ω s + ω²)/(s² + 2ζp ω s + ω²)``, ``ζp = width/(2·frequency)``,
  ``ζz = ζp·10^(−depth_db/20)``;
- low pass: ``ω²/(s² + 2ζ ω s + ω²)``;
- lead–lag: ``(1 + s/ωz)/(1 + s/ωp)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "LeadLag",
    "LowPass",
    "Notch",
    "RationalTransfer",
    "SisoDynamics",
    "SisoRealization",
    "SisoStateSpace",
    "cascade",
    "from_lti",
    "series_realization",
    "series_transfer",
]

SisoRealization = tuple[
    NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]
]
"""``(a (n, n), b (n, 1), c (1, n), d (1, 1))`` of ``F(s) = c (sI − a)⁻¹ b + d``."""


class SisoDynamics(Protocol):
    """A scalar ``F(s)`` with its frequency response and a state-space realization."""

    def transfer(self, omega: ArrayLike) -> NDArray[np.complex128]:
        """``F(iω)``, the shape of ``omega`` [rad/s]."""
        ...

    def realization(self) -> SisoRealization:
        """:data:`SisoRealization` of ``F``."""
        ...

    @property
    def prewarp(self) -> float | None:
        """The frequency [rad/s] that a bilinear (Tustin) discretization keeps exact: the
        notch's or low pass's centre, the lead–lag's peak of phase; None: none."""
        ...


def _positive(name: str, value: float) -> None:
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be positive and finite, got {value}")


def _s(omega: ArrayLike) -> NDArray[np.complex128]:
    return np.asarray(1j * np.asarray(omega, dtype=float), dtype=np.complex128)


def _second_order(w: float, zeta: float, c: tuple[float, float], d: float) -> SisoRealization:
    """States ``ω``-scaled: ``ẋ1 = ω x2``, ``ẋ2 = −ω x1 − 2ζω x2 + ω u``, so
    ``(sI − a)⁻¹ b = [ω², ω s]ᵀ/(s² + 2ζωs + ω²)``."""
    a = np.array([[0.0, w], [-w, -2.0 * zeta * w]])
    b = np.array([[0.0], [w]])
    return a, b, np.array([c]), np.array([[d]])


@dataclass(frozen=True)
class Notch:
    """``(s² + 2ζz ω s + ω²)/(s² + 2ζp ω s + ω²)``, ``ζp = width/(2 frequency)``,
    ``ζz = ζp·10^(−depth_db/20)``.

    frequency : float   centre ω [rad/s], > 0
    width : float       −3 dB width of the infinitely deep notch [rad/s], in (0, 2·frequency)
    depth_db : float    attenuation at the centre [dB], > 0: ``|F(iω)| = 10^(−depth_db/20)``

    The −3 dB points of a notch of finite depth are ``2ω√(ζp² − 2ζz²)`` apart: narrower
    than ``width`` by ``√(1 − 2·10^(−depth_db/10))`` (0.1 % at 30 dB), and none exist above
    ``1/√2`` (``depth_db`` below 3.01 dB).
    """

    frequency: float
    width: float
    depth_db: float

    def __post_init__(self) -> None:
        _positive("notch frequency", self.frequency)
        _positive("notch width", self.width)
        if self.width >= 2.0 * self.frequency:
            raise ValueError(
                f"notch width {self.width} must be below twice its frequency {self.frequency}"
            )
        _positive("notch depth [dB]", self.depth_db)

    @property
    def pole_damping(self) -> float:
        """``ζp`` [-]."""
        return self.width / (2.0 * self.frequency)

    @property
    def zero_damping(self) -> float:
        """``ζz`` [-]."""
        return self.pole_damping * float(10.0 ** (-self.depth_db / 20.0))

    @property
    def prewarp(self) -> float:
        return self.frequency

    def transfer(self, omega: ArrayLike) -> NDArray[np.complex128]:
        s, w = _s(omega), self.frequency
        num = s * s + 2.0 * self.zero_damping * w * s + w * w
        return np.asarray(num / (s * s + 2.0 * self.pole_damping * w * s + w * w))

    def realization(self) -> SisoRealization:
        # F = 1 + 2(ζz − ζp) ω s/(s² + 2ζp ω s + ω²)
        c = (0.0, 2.0 * (self.zero_damping - self.pole_damping))
        return _second_order(self.frequency, self.pole_damping, c, 1.0)


@dataclass(frozen=True)
class LowPass:
    """``ω²/(s² + 2ζ ω s + ω²)``: frequency ω [rad/s] > 0, damping_ratio ζ [-] > 0."""

    frequency: float
    damping_ratio: float

    def __post_init__(self) -> None:
        _positive("low-pass frequency", self.frequency)
        _positive("low-pass damping ratio", self.damping_ratio)

    @property
    def prewarp(self) -> float:
        return self.frequency

    def transfer(self, omega: ArrayLike) -> NDArray[np.complex128]:
        s, w = _s(omega), self.frequency
        return np.asarray(w * w / (s * s + 2.0 * self.damping_ratio * w * s + w * w))

    def realization(self) -> SisoRealization:
        return _second_order(self.frequency, self.damping_ratio, (1.0, 0.0), 0.0)


@dataclass(frozen=True)
class LeadLag:
    """``(1 + s/ωz)/(1 + s/ωp)``: zero ωz [rad/s] > 0, pole ωp [rad/s] > 0; a lead below
    ``ωz < ωp``, a lag above, unity at ``ωz = ωp``."""

    zero: float
    pole: float

    def __post_init__(self) -> None:
        _positive("lead-lag zero", self.zero)
        _positive("lead-lag pole", self.pole)

    @property
    def prewarp(self) -> float:
        return float(np.sqrt(self.zero * self.pole))

    def transfer(self, omega: ArrayLike) -> NDArray[np.complex128]:
        s = _s(omega)
        return np.asarray((1.0 + s / self.zero) / (1.0 + s / self.pole))

    def realization(self) -> SisoRealization:
        # (ωp/ωz)(s + ωz)/(s + ωp) = ωp/ωz + ωp (ωz − ωp)/ωz · 1/(s + ωp)
        wz, wp = self.zero, self.pole
        return (
            np.array([[-wp]]),
            np.array([[wp]]),
            np.array([[(wz - wp) / wz]]),
            np.array([[wp / wz]]),
        )


def _balanced(
    a: NDArray[np.float64], b: NDArray[np.float64], c: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """A diagonal similarity that balances ``a`` (``scipy.linalg.matrix_balance``): a
    companion form in SI has entries spanning many decades."""
    if a.shape[0] == 0:
        return a, b, c
    from scipy.linalg import matrix_balance  # scipy.linalg costs ~0.2 s of start-up

    _, (scale, _) = matrix_balance(a, permute=False, separate=True)
    return a * scale[None, :] / scale[:, None], b / scale[:, None], c * scale[None, :]


@dataclass(frozen=True)
class RationalTransfer:
    """``C(s) = num(s)/den(s)``, coefficients in powers of ``s``, highest first.

    numerator : (m + 1,)   denominator : (n + 1,), leading coefficient nonzero, ``m ≤ n``
    (proper). Units: those of ``C`` (A/m for a controller), times [s^k] per power ``k``.
    Leading zeros of the numerator are dropped.
    """

    numerator: NDArray[np.float64]
    denominator: NDArray[np.float64]
    prewarp: float | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        num = np.atleast_1d(np.asarray(self.numerator, dtype=float))
        den = np.atleast_1d(np.asarray(self.denominator, dtype=float))
        if num.ndim != 1 or den.ndim != 1 or num.size == 0 or den.size == 0:
            raise ValueError("numerator and denominator must be non-empty coefficient lists")
        if not (np.isfinite(num).all() and np.isfinite(den).all()):
            raise ValueError("transfer-function coefficients must be finite")
        if den[0] == 0:
            raise ValueError("the denominator's leading coefficient must be nonzero")
        nz = np.flatnonzero(num)
        num = num[nz[0] :] if nz.size else np.zeros(1)
        if num.size > den.size:
            raise ValueError(
                f"improper transfer function: numerator degree {num.size - 1} above "
                f"denominator degree {den.size - 1}"
            )
        object.__setattr__(self, "numerator", num / den[0])
        object.__setattr__(self, "denominator", den / den[0])

    def transfer(self, omega: ArrayLike) -> NDArray[np.complex128]:
        s = _s(omega)
        with np.errstate(divide="ignore", invalid="ignore"):  # a pole on the axis: inf
            return np.asarray(np.polyval(self.numerator, s) / np.polyval(self.denominator, s))

    def realization(self) -> SisoRealization:
        """Controllable canonical form, balanced."""
        den = self.denominator
        n = den.size - 1
        num = np.concatenate([np.zeros(den.size - self.numerator.size), self.numerator])
        d = num[0]
        r = num[1:] - d * den[1:]  # strictly proper remainder, highest power first
        a = np.zeros((n, n))
        if n:
            a[0] = -den[1:]
            a[1:, :-1] = np.eye(n - 1)
        b = np.zeros((n, 1))
        if n:
            b[0, 0] = 1.0
        c = r[None, :].astype(float)
        a, b, c = _balanced(a, b, c)
        return a, b, c, np.array([[d]])


@dataclass(frozen=True)
class SisoStateSpace:
    """``C(s) = c (sI − a)⁻¹ b + d``: a (n, n) [1/s], b (n, 1), c (1, n), d scalar; units
    of ``C`` (A/m for a controller) carried by ``c b`` and ``d``."""

    a: NDArray[np.float64]
    b: NDArray[np.float64]
    c: NDArray[np.float64]
    d: float
    prewarp: float | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        a = np.atleast_2d(np.asarray(self.a, dtype=float))
        n = a.shape[0] if a.size else 0
        a = a.reshape(n, n)
        b = np.asarray(self.b, dtype=float).reshape(n, 1)
        c = np.asarray(self.c, dtype=float).reshape(1, n)
        d = float(np.asarray(self.d, dtype=float).reshape(()))
        if not all(np.isfinite(m).all() for m in (a, b, c)) or not np.isfinite(d):
            raise ValueError("state-space matrices must be finite")
        for name, value in (("a", a), ("b", b), ("c", c), ("d", d)):
            object.__setattr__(self, name, value)

    def transfer(self, omega: ArrayLike) -> NDArray[np.complex128]:
        s = _s(omega)
        n = self.a.shape[0]
        if n == 0:
            return np.full(s.shape, complex(self.d))
        flat = s.reshape(-1)
        lhs = flat[:, None, None] * np.eye(n) - self.a
        with np.errstate(divide="ignore", invalid="ignore"):
            x = np.linalg.solve(lhs, np.broadcast_to(self.b, (flat.size, n, 1)))
        return np.asarray((self.c @ x)[:, 0, 0].reshape(s.shape) + self.d)

    def realization(self) -> SisoRealization:
        return self.a.copy(), self.b.copy(), self.c.copy(), np.array([[self.d]])


def series_transfer(parts: tuple[SisoDynamics, ...], omega: ArrayLike) -> NDArray[np.complex128]:
    """``Π_k F_k(iω)``, the shape of ``omega`` [rad/s]; 1 for no parts."""
    out = np.ones(np.shape(omega), dtype=complex)
    for p in parts:
        out = out * p.transfer(omega)
    return out


def series_realization(parts: tuple[SisoDynamics, ...]) -> SisoRealization:
    """:data:`SisoRealization` of ``F_n ⋯ F_1`` (``parts[0]`` sees the input first); states
    part by part in order. No parts: ``d = 1``, no states."""
    return cascade([p.realization() for p in parts])


def cascade(realizations: Sequence[SisoRealization]) -> SisoRealization:
    """Series connection of SISO realizations, the first one seeing the input first; the
    same algebra in continuous (``ẋ``) and discrete (``x⁺``) time."""
    a, b = np.zeros((0, 0)), np.zeros((0, 1))
    c, d = np.zeros((1, 0)), np.ones((1, 1))
    for ak, bk, ck, dk in realizations:
        n, m = a.shape[0], ak.shape[0]
        a_new = np.zeros((n + m, n + m))
        a_new[:n, :n] = a
        a_new[n:, :n] = bk @ c
        a_new[n:, n:] = ak
        a = a_new
        b = np.vstack([b, bk @ d])
        c = np.hstack([dk @ c, ck])
        d = dk @ d
    return a, b, c, d


def from_lti(system: Any) -> RationalTransfer | SisoStateSpace:
    """A python-control ``TransferFunction`` or ``StateSpace`` (SISO, continuous time) as
    :class:`RationalTransfer` or :class:`SisoStateSpace`, in the units of ``system``."""
    dt = getattr(system, "dt", 0)
    if dt not in (0, None):
        raise ValueError(f"the system must be continuous-time, got sampling time dt = {dt}")
    if getattr(system, "ninputs", None) != 1 or getattr(system, "noutputs", None) != 1:
        raise ValueError(
            "the system must be SISO (one input, one output): the same on each bearing axis"
        )
    if all(hasattr(system, k) for k in ("A", "B", "C", "D")):
        return SisoStateSpace(
            np.asarray(system.A, dtype=float),
            np.asarray(system.B, dtype=float),
            np.asarray(system.C, dtype=float),
            float(np.asarray(system.D, dtype=float).reshape(())),
        )
    if hasattr(system, "num") and hasattr(system, "den"):
        return RationalTransfer(
            np.asarray(system.num[0][0], dtype=float), np.asarray(system.den[0][0], dtype=float)
        )
    raise TypeError(
        f"expected a python-control TransferFunction or StateSpace, got {type(system).__name__}"
    )
