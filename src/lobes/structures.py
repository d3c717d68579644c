"""Structures seen by the cutting process: a 2×2 tool-point FRF in the milling frame.

Every structure satisfies :class:`Structure`: ``frf(omega)`` with shape ``(n_freq, 2, 2)``
[m/N], ``state_space()`` for semi-discretization and time simulation (a measured FRF has
none and raises :class:`NoStateSpaceError`), and ``natural_freqs()`` for the default
chatter band. A structure whose dynamics change with rotor speed (an AMB spindle under a
controller) satisfies :class:`SpeedDependent`: ``at(rotor_speed)`` is a :class:`Structure`.
The sweep, the reports and the CLI dispatch through these two protocols only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "MeasuredFRF",
    "ModalStructure",
    "Mode",
    "NoStateSpaceError",
    "SpeedDependent",
    "StateSpace",
    "Structure",
]


class NoStateSpaceError(ValueError):
    """The structure is known only by its FRF (a measurement): no state-space model."""


class Structure(Protocol):
    """A tool point at fixed conditions, in the milling frame."""

    def frf(self, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
        """Receptance at ``omega`` (n_freq,) [rad/s], shape (n_freq, 2, 2) [m/N]."""
        ...

    def state_space(self) -> StateSpace:
        """``ẋ = A x + B f``, ``u = C x``; raises :class:`NoStateSpaceError` if none."""
        ...

    def natural_freqs(self) -> NDArray[np.float64]:
        """Known natural frequencies [rad/s], shape (n_mode,); empty if unknown."""
        ...


class SpeedDependent(Protocol):
    """A tool point whose dynamics depend on the rotor speed (gyroscopics, AMB loop)."""

    def at(self, rotor_speed: float) -> Structure:
        """The structure at ``rotor_speed`` [rad/s]."""
        ...

    def frf_over(
        self, omega: NDArray[np.float64], rotor_speeds: ArrayLike
    ) -> NDArray[np.complex128]:
        """Receptance, shape (n_speed, n_freq, 2, 2) [m/N], batched over rotor speeds."""
        ...

    def poles_over(self, rotor_speeds: ArrayLike) -> NDArray[np.complex128]:
        """Poles of the state space [rad/s], shape (n_speed, n_pole), batched over rotor
        speeds [rad/s]; ``n_pole`` 0 where there is no state space (measured)."""
        ...


@dataclass(frozen=True)
class Mode:
    """One real mode at the tool point.

    natural_freq : float   [rad/s]
    damping_ratio : float  [-]
    stiffness : float      modal stiffness k [N/m]
    """

    natural_freq: float
    damping_ratio: float
    stiffness: float

    def receptance(self, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
        """``1/(k(1 − r² + 2iζr))`` at ``omega`` [rad/s], r = ω/ωn [m/N]."""
        r = omega / self.natural_freq
        return np.asarray(
            1.0 / (self.stiffness * (1.0 - r**2 + 2j * self.damping_ratio * r)), dtype=complex
        )


@dataclass(frozen=True)
class StateSpace:
    """Linear structure ``ẋ = A x + B f``, ``u = C x``.

    a : ndarray, shape (n, n)   [SI]
    b : ndarray, shape (n, 2)   inputs: tool force (x, y) in the milling frame [N]
    c : ndarray, shape (2, n)   outputs: tool displacement (x, y) in the milling frame [m]
    """

    a: NDArray[np.float64]
    b: NDArray[np.float64]
    c: NDArray[np.float64]

    def frf(self, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
        """``C (iωI − A)⁻¹ B`` at ``omega`` [rad/s], shape (n_freq, 2, 2) [m/N]."""
        omega = np.asarray(omega, dtype=float)
        n = self.a.shape[0]
        z = 1j * omega[:, None, None] * np.eye(n) - self.a
        return self.c @ np.linalg.solve(z, np.broadcast_to(self.b, (omega.size, n, 2)))

    def state_space(self) -> StateSpace:
        return self

    def natural_freqs(self) -> NDArray[np.float64]:
        """Magnitudes of the oscillatory eigenvalues of ``A`` [rad/s]."""
        lam = np.linalg.eigvals(self.a)
        lam = lam[lam.imag > 0]
        return np.sort(np.abs(lam))


@dataclass(frozen=True)
class ModalStructure:
    """A sum of real modes per milling direction; no cross terms.

    modes_x, modes_y : tuples of Mode (empty: rigid in that direction)
    """

    modes_x: tuple[Mode, ...] = ()
    modes_y: tuple[Mode, ...] = ()

    def frf(self, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
        """Tool FRF at ``omega`` [rad/s], shape (n_freq, 2, 2) [m/N]."""
        omega = np.asarray(omega, dtype=float)
        g = np.zeros((omega.size, 2, 2), dtype=complex)
        for axis, modes in enumerate((self.modes_x, self.modes_y)):
            for mode in modes:
                g[:, axis, axis] += mode.receptance(omega)
        return g

    def natural_freqs(self) -> NDArray[np.float64]:
        """All natural frequencies [rad/s], shape (n_modes,)."""
        return np.array([m.natural_freq for m in (*self.modes_x, *self.modes_y)])

    def state_space(self) -> StateSpace:
        """Modal state space: per mode ``[q, q̇]``, ``q̈ = −ωn² q − 2ζωn q̇ + f·ωn²/k``."""
        modes = [(axis, m) for axis, ms in enumerate((self.modes_x, self.modes_y)) for m in ms]
        n = 2 * len(modes)
        a = np.zeros((n, n))
        b = np.zeros((n, 2))
        c = np.zeros((2, n))
        for j, (axis, m) in enumerate(modes):
            wn, z = m.natural_freq, m.damping_ratio
            a[2 * j, 2 * j + 1] = 1.0
            a[2 * j + 1, 2 * j] = -(wn**2)
            a[2 * j + 1, 2 * j + 1] = -2 * z * wn
            b[2 * j + 1, axis] = wn**2 / m.stiffness
            c[axis, 2 * j] = 1.0
        return StateSpace(a, b, c)


@dataclass(frozen=True)
class MeasuredFRF:
    """A measured (tap-test) FRF, interpolated linearly in real and imaginary parts.

    freq : ndarray, shape (n_meas,), strictly increasing [rad/s]
    h : ndarray, shape (n_meas, 2, 2) complex [m/N]; missing cross terms are zero
    """

    freq: NDArray[np.float64]
    h: NDArray[np.complex128]

    def frf(self, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
        """Tool FRF at ``omega`` [rad/s] inside the measured range, shape (n_freq, 2, 2)."""
        omega = np.asarray(omega, dtype=float)
        if omega.min() < self.freq[0] or omega.max() > self.freq[-1]:
            raise ValueError("frequency outside the measured range")
        g = np.empty((omega.size, 2, 2), dtype=complex)
        for i in range(2):
            for j in range(2):
                g[:, i, j] = np.interp(omega, self.freq, self.h[:, i, j].real) + 1j * np.interp(
                    omega, self.freq, self.h[:, i, j].imag
                )
        return g

    def state_space(self) -> StateSpace:
        raise NoStateSpaceError(
            "a measured FRF has no state-space model, so it cannot be semi-discretized or "
            "simulated: use the zero-order method, or add structure.fit to fit a modal model"
        )

    def natural_freqs(self) -> NDArray[np.float64]:
        return np.empty(0)
