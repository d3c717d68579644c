"""AMB position controllers: decentralized PID, modal decoupling, a transfer function per
axis, and filters in series with any of them (docs/theory.md §3).

Every controller reduces, for a given bearing/sensor geometry, to one linear law on the
sensed displacements ``y = [xA, xB, yA, yB]`` [m] (sensor order, rotor frame):

    i = −K_c(s) y,    K_c(s) = F(s)·[Kp + KI/s + Kd·s/(1 + s/ωd)]       (4×4 gain matrices)

with control currents ``i`` [A] in bearing order ``[xA, xB, yA, yB]`` and ``F(s)`` a scalar
product of series dynamics (:mod:`lobes.amb.filters`), the same on each axis (1 without
any). ``K_c`` carries the controller's sign convention of docs/theory.md §4: the loop
enters the dynamic stiffness as ``+ T_bᵀ ki K_c T_s``. ``ωd = None`` is a pure derivative.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lobes.amb.bearings import Bearings
from lobes.amb.filters import SisoDynamics, from_lti, series_realization, series_transfer
from lobes.amb.rotor import Rotor

__all__ = [
    "ControlLaw",
    "Controller",
    "ControllerRealization",
    "DecentralizedPID",
    "FilteredController",
    "ModalDecoupling",
    "TransferFunctionController",
]


def _finite(name: str, value: float) -> None:
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")


def _non_negative(name: str, value: float) -> None:
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be non-negative and finite, got {value}")


def _filter(value: float | None) -> None:
    if value is not None and not (np.isfinite(value) and value > 0):
        raise ValueError(f"derivative filter corner must be positive [rad/s], got {value}")


@dataclass(frozen=True)
class ControllerRealization:
    """State-space form of ``v = K_c(s) y`` (then ``i = −v``), in SI.

    ``ẋc = a xc + b y``,  ``v = c xc + d y + e ẏ``.
    a : (nc, nc)  b : (nc, 4)  c : (4, nc)  d : (4, 4) [A/m]  e : (4, 4) [A s/m]
    ``e`` is the pure-derivative gain (zero with a derivative filter); a closed loop can
    realize it because ``ẏ`` is a combination of plant states (the rotor's relative
    degree from force to displacement is two).
    """

    a: NDArray[np.float64]
    b: NDArray[np.float64]
    c: NDArray[np.float64]
    d: NDArray[np.float64]
    e: NDArray[np.float64]


@dataclass(frozen=True)
class ControlLaw:
    """``K_c(s) = F(s)·[Kp + KI/s + Kd s/(1 + s/ωd)]`` on sensed displacements.

    proportional : (4, 4) [A/m]      integral : (4, 4) [A/(m s)]
    derivative : (4, 4) [A s/m]      derivative_filter : ωd [rad/s], None = pure derivative
    series : tuple of SisoDynamics   ``F(s) = Π F_k(s)``, scalar, the same on each axis,
                                     dimensionless for filters (empty: ``F = 1``)
    """

    proportional: NDArray[np.float64]
    integral: NDArray[np.float64]
    derivative: NDArray[np.float64]
    derivative_filter: float | None = None
    series: tuple[SisoDynamics, ...] = ()

    def transfer(self, omega: ArrayLike) -> NDArray[np.complex128]:
        """``K_c(iω)`` [A/m], shape ``omega.shape + (4, 4)``; ``omega`` [rad/s].

        An integral term is infinite at ``ω = 0``.
        """
        s = 1j * np.asarray(omega, dtype=float)[..., None, None]
        k = self.proportional + s * self._derivative_factor(s) * self.derivative
        if np.any(self.integral):
            with np.errstate(divide="ignore", invalid="ignore"):
                k = k + self.integral / s
        if self.series:
            k = k * series_transfer(self.series, np.asarray(omega, dtype=float))[..., None, None]
        return k

    def _derivative_factor(self, s: NDArray[np.complex128]) -> NDArray[np.complex128]:
        if self.derivative_filter is None:
            return np.ones_like(s)
        return 1.0 / (1.0 + s / self.derivative_filter)

    def realization(self) -> ControllerRealization:
        """States: the series dynamics' (if any), then integrators of ``y`` (if any
        ``KI ≠ 0``), then derivative-filter states ``x_d = ωd/(s + ωd) y`` (if filtered and
        any ``Kd ≠ 0``); every block in groups of the four axes (state ``4k + j`` of axis
        ``j``).

        ``F`` is scalar, so ``F·K = K·F``: its states sit on the input side,
        ``y_f = F(s) y``, where a pure derivative ``Kd ẏ_f`` stays a map of the state, of
        ``y`` and of ``ẏ``.
        """
        pid = self._pid_realization()
        if not self.series:
            return pid
        af, bf, cf, df = series_realization(self.series)
        eye = np.eye(4)
        fa, fb, fc = np.kron(af, eye), np.kron(bf, eye), np.kron(cf, eye)
        dd = float(df[0, 0])
        # ẋ_f = A_f x_f + B_f y,  y_f = C_f x_f + d_f y,  ẏ_f = C_f (A_f x_f + B_f y) + d_f ẏ
        nf, nc = fa.shape[0], pid.a.shape[0]
        a = np.zeros((nf + nc, nf + nc))
        a[:nf, :nf] = fa
        a[nf:, :nf] = pid.b @ fc
        a[nf:, nf:] = pid.a
        b = np.vstack([fb, dd * pid.b])
        c = np.hstack([pid.d @ fc + pid.e @ fc @ fa, pid.c])
        d = dd * pid.d + pid.e @ fc @ fb
        return ControllerRealization(a, b, c, d, dd * pid.e)

    def _pid_realization(self) -> ControllerRealization:
        blocks_a: list[NDArray[np.float64]] = []
        blocks_b: list[NDArray[np.float64]] = []
        blocks_c: list[NDArray[np.float64]] = []
        d = self.proportional.astype(float).copy()
        e = np.zeros((4, 4))
        eye = np.eye(4)
        if np.any(self.integral):
            blocks_a.append(np.zeros((4, 4)))
            blocks_b.append(eye)
            blocks_c.append(self.integral.astype(float))
        if np.any(self.derivative):
            if self.derivative_filter is None:
                e = self.derivative.astype(float).copy()
            else:
                # s/(1 + s/ωd) y = ωd (y − x_d) with ẋ_d = ωd (y − x_d)
                wd = self.derivative_filter
                blocks_a.append(-wd * eye)
                blocks_b.append(wd * eye)
                blocks_c.append(-wd * self.derivative)
                d = d + wd * self.derivative
        nc = 4 * len(blocks_a)
        a = np.zeros((nc, nc))
        for j, blk in enumerate(blocks_a):
            a[4 * j : 4 * j + 4, 4 * j : 4 * j + 4] = blk
        b = np.vstack(blocks_b) if blocks_b else np.zeros((0, 4))
        c = np.hstack(blocks_c) if blocks_c else np.zeros((4, 0))
        return ControllerRealization(a, b, c, d, e)

    def without_series(self) -> ControlLaw:
        """The same law with ``F = 1``."""
        return replace(self, series=())


class Controller(Protocol):
    """A controller that yields its linear law for a given bearing and sensor geometry."""

    def law(self, bearings: Bearings, sensor_map: NDArray[np.float64]) -> ControlLaw:
        """The law ``K_c(s)``; ``sensor_map`` is ``T_s`` (q → sensed ``[xA, xB, yA, yB]``)."""
        ...


@dataclass(frozen=True)
class DecentralizedPID:
    """The same PID on each of the four bearing axes: ``i = −C(s) y`` per axis,
    ``C(s) = kp + ki/s + kd s/(1 + s/ωd)``.

    kp : float                        proportional gain [A/m]
    kd : float                        derivative gain [A s/m]
    ki : float                        integral gain [A/(m s)] (not the bearing's ki)
    derivative_filter : float | None  derivative low-pass corner ωd [rad/s]; None = pure
    """

    kp: float
    kd: float
    ki: float = 0.0
    derivative_filter: float | None = None

    def __post_init__(self) -> None:
        _finite("PID proportional gain kp", self.kp)
        _non_negative("PID derivative gain kd", self.kd)
        _non_negative("PID integral gain ki", self.ki)
        _filter(self.derivative_filter)

    @classmethod
    def from_translation_target(
        cls,
        rotor: Rotor,
        bearings: Bearings,
        frequency: float,
        damping_ratio: float,
        integral_gain: float = 0.0,
        derivative_filter: float | None = None,
    ) -> DecentralizedPID:
        """Gains that put the translational mode at ``frequency`` [rad/s], ``damping_ratio`` [-].

        Pure translation ``x`` with collocated sensors: each bearing gives
        ``f = ks x − ki (kp x + kd ẋ)``, so ``m ẍ + 2 ki kd ẋ + 2 (ki kp − ks) x = 0``.
        Matching ``ẍ + 2ζω ẋ + ω² x = 0``: per bearing ``k_eff = ki kp − ks = m ω²/2`` and
        ``ki kd = ζ ω m``, i.e. ``kp = (m ω²/2 + ks)/ki``, ``kd = ζ ω m / ki``.
        Exact for bearings symmetric about the centre of mass, no integral action, ideal
        amplifier and sensors; otherwise it is the stiffness and damping the rotor sees in
        pure translation, and the mode moves somewhat. Qiao & Tang (2020) Table 1 with 150 Hz,
        ζ = 0.1 gives kp = 3.08e5 A/m, kd = 64.5 A s/m.
        """
        if not (np.isfinite(frequency) and frequency > 0):
            raise ValueError(f"translation target frequency must be positive, got {frequency}")
        _non_negative("translation damping ratio", damping_ratio)
        m, ks, ki = rotor.mass, bearings.ks, bearings.ki
        kp = (m * frequency**2 / 2.0 + ks) / ki
        kd = damping_ratio * frequency * m / ki
        return cls(kp, kd, integral_gain, derivative_filter)

    def law(self, bearings: Bearings, sensor_map: NDArray[np.float64]) -> ControlLaw:
        """Diagonal law: the same ``C(s)`` on each sensed axis; geometry does not enter."""
        eye = np.eye(4)
        return ControlLaw(self.kp * eye, self.ki * eye, self.kd * eye, self.derivative_filter)

    def transfer(
        self, omega: ArrayLike, bearings: Bearings, sensor_map: NDArray[np.float64]
    ) -> NDArray[np.complex128]:
        """``K_c(iω)`` [A/m], shape ``omega.shape + (4, 4)``."""
        return self.law(bearings, sensor_map).transfer(omega)


@dataclass(frozen=True)
class ModalDecoupling:
    """Modal decoupling with negative-stiffness compensation (Qiao & Tang 2020 §3;
    docs/theory.md §3).

    pt : float   translational stiffness [N/m]      dt : translational damping [N s/m]
    pr : float   tilt stiffness [N m/rad]           dr : tilt damping [N m s/rad]
    derivative_filter : float | None   low-pass corner ωd on the damping terms [rad/s]

    From the sensed ``y``: ``q̂ = T_s⁻¹ y``; generalized force ``Q = −(P + D s) q̂``,
    ``P = diag(pt, pt, pr, pr)``, ``D = diag(dt, dt, dr, dr)``; bearing forces
    ``f = (T_bᵀ)⁻¹ Q``; currents ``i = (f − ks T_b q̂)/ki``. So
    ``K_c = [(T_bᵀ)⁻¹ (P + D s) T_s⁻¹ + ks T_b T_s⁻¹]/ki`` and, with ideal amplifier and
    sensors, ``T_bᵀ ki K_c T_s = P + D s + T_bᵀ ks T_b``: the loop closes to
    ``M q̈ + (G + D) q̇ + P q = 0`` for any bearing and sensor positions.
    The controller uses the nominal ``ks``, ``ki`` of the bearings it is given.
    """

    pt: float
    dt: float
    pr: float
    dr: float
    derivative_filter: float | None = None

    def __post_init__(self) -> None:
        _finite("modal translational stiffness pt", self.pt)
        _non_negative("modal translational damping dt", self.dt)
        _finite("modal tilt stiffness pr", self.pr)
        _non_negative("modal tilt damping dr", self.dr)
        _filter(self.derivative_filter)

    @classmethod
    def from_targets(
        cls,
        rotor: Rotor,
        translation: tuple[float, float],
        tilt: tuple[float, float],
        derivative_filter: float | None = None,
    ) -> ModalDecoupling:
        """Gains from ``(frequency [rad/s], damping ratio [-])`` targets for each mode.

        ``pt = m ωt²``, ``dt = 2 ζt m ωt``, ``pr = J ωr²``, ``dr = 2 ζr J ωr``: the modes
        of ``M q̈ + D q̇ + P q = 0`` at zero speed; gyroscopics split the tilt pair at speed.
        """
        (wt, zt), (wr, zr) = translation, tilt
        for name, w in (("translation", wt), ("tilt", wr)):
            if not (np.isfinite(w) and w > 0):
                raise ValueError(f"{name} target frequency must be positive, got {w}")
        m, j = rotor.mass, rotor.transverse_inertia
        return cls(m * wt**2, 2 * zt * m * wt, j * wr**2, 2 * zr * j * wr, derivative_filter)

    def law(self, bearings: Bearings, sensor_map: NDArray[np.float64]) -> ControlLaw:
        """The 4×4 law for this geometry (see the class docstring)."""
        tb = bearings.station_map()
        ts_inv = np.linalg.inv(sensor_map)
        tbt_inv = np.linalg.inv(tb.T)
        p = np.diag([self.pt, self.pt, self.pr, self.pr])
        d = np.diag([self.dt, self.dt, self.dr, self.dr])
        ki = bearings.ki
        kp = (tbt_inv @ p @ ts_inv + bearings.ks * tb @ ts_inv) / ki
        kd = tbt_inv @ d @ ts_inv / ki
        return ControlLaw(kp, np.zeros((4, 4)), kd, self.derivative_filter)

    def transfer(
        self, omega: ArrayLike, bearings: Bearings, sensor_map: NDArray[np.float64]
    ) -> NDArray[np.complex128]:
        """``K_c(iω)`` [A/m], shape ``omega.shape + (4, 4)``."""
        return self.law(bearings, sensor_map).transfer(omega)


@dataclass(frozen=True)
class TransferFunctionController:
    """A general decentralized controller: ``i = −C(s) y`` on each bearing axis.

    dynamics : SisoDynamics   ``C(s)`` [A/m], proper; :meth:`from_lti` takes a
                              python-control ``TransferFunction`` or ``StateSpace``, and
                              :class:`~lobes.amb.filters.RationalTransfer` coefficient lists.
    """

    dynamics: SisoDynamics

    @classmethod
    def from_lti(cls, system: Any) -> TransferFunctionController:
        """From a SISO continuous-time python-control system, ``C(s)`` in [A/m]."""
        return cls(from_lti(system))

    def law(self, bearings: Bearings, sensor_map: NDArray[np.float64]) -> ControlLaw:
        """``K_c = C(s)·I``: unit proportional gain, ``C`` in series; geometry does not enter."""
        zero = np.zeros((4, 4))
        return ControlLaw(np.eye(4), zero, zero, None, (self.dynamics,))

    def transfer(
        self, omega: ArrayLike, bearings: Bearings, sensor_map: NDArray[np.float64]
    ) -> NDArray[np.complex128]:
        """``K_c(iω)`` [A/m], shape ``omega.shape + (4, 4)``."""
        return self.law(bearings, sensor_map).transfer(omega)


@dataclass(frozen=True)
class FilteredController:
    """``controller`` with ``filters`` in series with each bearing axis's output, applied
    in order: ``K_c(s) = F_n(s) ⋯ F_1(s) K(s)``.

    controller : Controller              any controller with a ``law``
    filters : tuple of SisoDynamics      e.g. :class:`~lobes.amb.filters.Notch`,
                                         :class:`~lobes.amb.filters.LowPass`,
                                         :class:`~lobes.amb.filters.LeadLag`
    """

    controller: Controller
    filters: tuple[SisoDynamics, ...]

    def law(self, bearings: Bearings, sensor_map: NDArray[np.float64]) -> ControlLaw:
        """The controller's law with the filters appended to its series dynamics."""
        inner = self.controller.law(bearings, sensor_map)
        return replace(inner, series=(*inner.series, *self.filters))

    def transfer(
        self, omega: ArrayLike, bearings: Bearings, sensor_map: NDArray[np.float64]
    ) -> NDArray[np.complex128]:
        """``K_c(iω)`` [A/m], shape ``omega.shape + (4, 4)``."""
        return self.law(bearings, sensor_map).transfer(omega)
