"""Linear output-feedback decoupling (Li & Zeng (2023) §3) and the channel laws PD, fuzzy PD and
sliding mode (Li & Zeng (2023) §4) on the decoupled double integrators.

Plant in sensor coordinates ``y = T_s q = [xA, xB, yA, yB]`` [m] (docs/theory.md §1–3). From
``M q̈ + G(Ω) q̇ = T_bᵀ (ks T_b q + ki i)``:

    ÿ = A21 y + A22(Ω) ẏ + B21 i,   A21 = ks T_s M⁻¹ T_bᵀ T_b T_s⁻¹,
                                    A22 = −T_s M⁻¹ G(Ω) T_s⁻¹,   B21 = ki T_s M⁻¹ T_bᵀ

State ``X = [y, ẏ]``, ``A = [[0, I], [A21, A22]]``, ``B = [[0], [B21]]``, ``C = [I, 0]``.
Decoupling indices ``d_i = min{k : c_iᵀ Aᵏ B ≠ 0}`` (Li & Zeng (2023) Eq. (14)) are all 1, the
decoupling matrix ``B* = [c_iᵀ A^{d_i} B] = B21`` and, with ``M_k = 0`` in Li & Zeng (2023)
Eq. (15), the state feedback ``K = B*⁻¹ C A²  = B21⁻¹ [A21, A22]``. At ``Ω = 0`` its
velocity part vanishes, so it is an output feedback ``K = F C``:

    i = −F y + P r,    F = B21⁻¹ A21 = (ks/ki) T_b T_s⁻¹,   P = B21⁻¹

and ``H(s) = C (sI − A + B F C)⁻¹ B P = I/s²``: four independent double integrators
``ÿ_j = r_j`` in the virtual accelerations ``r`` [m/s²]. The axial channel is the same
with ``F_z = ksz/kiz``, ``P_z = m/kiz``. Li & Zeng (2023) prints ``B*`` and ``F`` numbers that do
not follow from its Table 1 (docs/theory.md §3); the tests check the property, not the prints.
At speed the gyroscopic term ``A22(Ω) ẏ`` returns and couples all four radial channels
(:meth:`OutputFeedbackDecoupling.coupling_rate`).

A channel law maps the error ``e = w − y`` [m] and its rate ``ė`` [m/s] to ``r``. Its
linearization at ``e = ė = 0`` is a PD ``r = kp e + kd ė`` ([1/s²], [1/s]), so every
output-feedback controller is also the linear law (``w = 0``)

    K_c(s) = F + P (kp + kd s),

which is Qiao & Tang's (2020) modal decoupling with ``P_modal = M kp``, ``D = M kd``; the lobe
engine uses it through :class:`OutputFeedbackController.law`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lobes.amb.bearings import Bearings
from lobes.amb.controllers import ControlLaw
from lobes.amb.rotor import Rotor

__all__ = [
    "FUZZY_KD_RULES",
    "FUZZY_KP_RULES",
    "ChannelLaw",
    "FuzzyPDChannel",
    "OutputFeedbackController",
    "OutputFeedbackDecoupling",
    "PDChannel",
    "SlidingModeChannel",
    "decouple",
    "decoupling_indices",
]


# ------------------------------------------------------------------ decoupling


def decoupling_indices(
    a: NDArray[np.float64], b: NDArray[np.float64], c: NDArray[np.float64], rtol: float = 1e-12
) -> tuple[NDArray[np.int_], NDArray[np.float64]]:
    """Decoupling indices ``d`` (p,) and decoupling matrix ``B*`` (p, m) of ``(A, B, C)``.

    ``d_i = min{k : c_iᵀ Aᵏ B ≠ 0, k < n}`` (``n − 1`` if none), Li & Zeng (2023) Eq. (14); a row
    counts as zero below ``rtol`` times the size of ``c_iᵀ Aᵏ`` times ``‖B‖`` (units of the
    Markov parameters differ by powers of [1/s], so the test is relative).
    """
    a, b, c = (np.asarray(x, dtype=float) for x in (a, b, c))
    n = a.shape[0]
    d = np.full(c.shape[0], n - 1, dtype=int)
    b_star = np.zeros((c.shape[0], b.shape[1]))
    b_norm = np.linalg.norm(b)
    for i in range(c.shape[0]):
        row = c[i]
        for k in range(n):
            markov = row @ b
            if np.linalg.norm(markov) > rtol * np.linalg.norm(row) * b_norm:
                d[i] = k
                b_star[i] = markov
                break
            row = row @ a
        else:
            b_star[i] = c[i] @ np.linalg.matrix_power(a, n - 1) @ b
    return d, b_star


@dataclass(frozen=True)
class OutputFeedbackDecoupling:
    """Output-feedback decoupling of the radial plant (module docstring), in SI.

    indices : ndarray (4,) int              decoupling indices d_i (all 1) [-]
    b_star : ndarray (4, 4)                 decoupling matrix B* = B21 [m/(s² A)]
    feedback : ndarray (4, 4)               F = B21⁻¹ A21 [A/m]
    compensation : ndarray (4, 4)           P = B21⁻¹ [A s²/m]
    a21 : ndarray (4, 4)                    [1/s²]
    b21 : ndarray (4, 4)                    [m/(s² A)]
    a22_unit : ndarray (4, 4)               A22(Ω)/Ω, the gyroscopic term per rad/s [-]
    Each 4×4 is block diagonal at ``Ω = 0``: the x plane [xA, xB], the y plane [yA, yB].
    """

    indices: NDArray[np.int_]
    b_star: NDArray[np.float64]
    feedback: NDArray[np.float64]
    compensation: NDArray[np.float64]
    a21: NDArray[np.float64]
    b21: NDArray[np.float64]
    a22_unit: NDArray[np.float64]

    def a22(self, spin: float) -> NDArray[np.float64]:
        """Gyroscopic velocity coupling ``A22(Ω)`` [1/s], (4, 4); spin Ω [rad/s]."""
        return float(spin) * self.a22_unit

    def state_space(
        self, spin: float = 0.0
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Plant ``(A (8, 8), B (8, 4), C (4, 8))`` with state ``[y, ẏ]``, spin Ω [rad/s]."""
        z = np.zeros((4, 4))
        a = np.block([[z, np.eye(4)], [self.a21, self.a22(spin)]])
        b = np.vstack([z, self.b21])
        c = np.hstack([np.eye(4), z])
        return a, b, c

    def transfer(self, s: ArrayLike, spin: float = 0.0) -> NDArray[np.complex128]:
        """Decoupled transfer ``H(s) = C (sI − A + B F C)⁻¹ B P`` from ``r`` [m/s²] to ``y``
        [m], shape ``s.shape + (4, 4)``; s [rad/s] complex, spin Ω [rad/s].
        ``I/s²`` at ``Ω = 0`` (Li & Zeng (2023) Eq. (17))."""
        a, b, c = self.state_space(spin)
        acl = a - b @ self.feedback @ c
        s_arr = np.asarray(s, dtype=complex)[..., None, None]
        x = np.linalg.solve(s_arr * np.eye(8) - acl, np.broadcast_to(b @ self.compensation, (8, 4)))
        return np.asarray(c @ x, dtype=np.complex128)

    def coupling_rate(self, spin: float) -> float:
        """Size of the coupling that returns at speed: ``‖A22(Ω)‖₂`` [1/s], spin Ω [rad/s].

        The decoupled loop is ``ÿ = r + A22(Ω) ẏ``: a velocity of 1 m/s on one channel
        accelerates the others by up to this many m/s². Compare it with a channel's
        derivative gain ``kd`` [1/s]: coupling matters once it is a fair part of ``kd``.
        """
        return float(np.linalg.norm(self.a22(spin), 2))


def decouple(
    rotor: Rotor, bearings: Bearings, sensor_map: NDArray[np.float64]
) -> OutputFeedbackDecoupling:
    """Output-feedback decoupling computed from the model (Li & Zeng (2023) §3), at ``Ω = 0``.

    sensor_map : ``T_s`` (4, 4), q → sensed ``[xA, xB, yA, yB]`` [m/m, m/rad].
    Raises ``ValueError`` if ``B*`` is singular or the state feedback needs velocities
    (then no output feedback ``F`` exists, Li & Zeng's (2023) rank condition after Eq. (16)).
    """
    ts = np.asarray(sensor_map, dtype=float)
    tb = bearings.station_map()
    m_inv = np.linalg.inv(rotor.mass_matrix())
    ts_inv = np.linalg.inv(ts)
    a21 = bearings.ks * ts @ m_inv @ tb.T @ tb @ ts_inv
    b21 = bearings.ki * ts @ m_inv @ tb.T
    a22_unit = -ts @ m_inv @ rotor.gyroscopic(1.0) @ ts_inv
    z = np.zeros((4, 4))
    a = np.block([[z, np.eye(4)], [a21, z]])
    b = np.vstack([z, b21])
    c = np.hstack([np.eye(4), z])
    d, b_star = decoupling_indices(a, b, c)
    if abs(np.linalg.det(b_star)) <= 1e-12 * np.prod(np.linalg.norm(b_star, axis=1)):
        raise ValueError("decoupling matrix B* is singular: the plant cannot be decoupled")
    # C* rows c_iᵀ A^{d_i + 1}; M_k = 0 puts all decoupled poles at s = 0 (Li & Zeng 2023, Eq. (15))
    c_star = np.stack([c[i] @ np.linalg.matrix_power(a, int(d[i]) + 1) for i in range(4)])
    k_state = np.linalg.solve(b_star, c_star)
    # output feedback K = F C exists iff the velocity columns of K vanish
    if np.linalg.norm(k_state[:, 4:]) > 1e-9 * np.linalg.norm(k_state[:, :4]):
        raise ValueError("the decoupling state feedback needs velocities: no output feedback")
    feedback = k_state[:, :4]
    compensation = np.asarray(np.linalg.inv(b_star), dtype=np.float64)  # Γ0 = I
    return OutputFeedbackDecoupling(d, b_star, feedback, compensation, a21, b21, a22_unit)


# ------------------------------------------------------------------ channel laws


class ChannelLaw(Protocol):
    """A law on decoupled double integrators: error → virtual acceleration."""

    def acceleration(
        self, error: NDArray[np.float64], error_rate: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Virtual acceleration ``r`` [m/s²] from ``e = w − y`` [m] and ``ė`` [m/s],
        elementwise over channels (any shape)."""
        ...

    def linear_gains(self) -> tuple[float, float]:
        """``(kp [1/s²], kd [1/s])`` of the linearization at ``e = ė = 0``."""
        ...


def _positive(name: str, value: float) -> None:
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be positive and finite, got {value}")


@dataclass(frozen=True)
class PDChannel:
    """``r = kp e + kd ė`` on each channel (Li & Zeng (2023) §5.1: kp = 150, kd = 20).

    kp : float   [1/s²]      kd : float   [1/s]
    Closed channel ``s² + kd s + kp``: with the paper's gains, poles −10 ± 7.07j.
    """

    kp: float = 150.0
    kd: float = 20.0

    def __post_init__(self) -> None:
        _positive("PD channel kp [1/s²]", self.kp)
        _positive("PD channel kd [1/s]", self.kd)

    def acceleration(
        self, error: NDArray[np.float64], error_rate: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``r = kp e + kd ė`` [m/s²]."""
        return self.kp * error + self.kd * error_rate

    def linear_gains(self) -> tuple[float, float]:
        """``(kp, kd)`` [1/s², 1/s]."""
        return self.kp, self.kd


# Li & Zeng (2023) Table 2, rows e = NB..PB, columns de/dt = NB..PB; entries are the output sets
# as indices -3..3 for NB, NM, NS, ZO, PS, PM, PB.
_NB, _NM, _NS, _ZO, _PS, _PM, _PB = range(-3, 4)
FUZZY_KP_RULES: NDArray[np.int_] = np.array(
    [[_PB] * 7, [_PS] * 7, [_PS] * 7, [_ZO] * 7, [_PS] * 7, [_PS] * 7, [_PB] * 7]
)
FUZZY_KD_RULES: NDArray[np.int_] = np.array(
    [
        [_NS] * 7,
        [_PS] * 7,
        [_PB, _PB, _PB, _PB, _PS, _PS, _PB],
        [_PB] * 7,
        [_PB, _PS, _PS, _PB, _PB, _PB, _PB],
        [_PS] * 7,
        [_NS] * 7,
    ]
)
FUZZY_KP_RULES.setflags(write=False)
FUZZY_KD_RULES.setflags(write=False)


def _memberships(x: NDArray[np.float64], half_range: float) -> NDArray[np.float64]:
    """Degrees of membership in seven triangular sets NB..PB, shape ``x.shape + (7,)``.

    Centres at ``j·U/3``, ``j = −3..3``, half-width ``U/3``: neighbours cross at 0.5 and
    the degrees sum to one. Inputs beyond the domain ``[−U, U]`` are clipped, so NB and
    PB act as shoulders.
    """
    step = half_range / 3.0
    u = np.clip(np.asarray(x, dtype=float), -half_range, half_range) / step
    centres = np.arange(-3, 4, dtype=float)
    return np.asarray(np.maximum(0.0, 1.0 - np.abs(u[..., None] - centres)), dtype=float)


@dataclass(frozen=True)
class FuzzyPDChannel:
    """Fuzzy self-tuning PD (Li & Zeng (2023) §4.1, Table 2): ``r = (kp + Δkp) e + (kd + Δkd) ė``.

    kp, kd : float              initial gains [1/s²], [1/s] (paper: 150, 20)
    error_range : float         domain of e is [−U, U] [m] (paper 2.5e-5)
    error_rate_range : float    domain of de/dt [m/s] (paper 5e-5)
    delta_kp_range : float      Δkp ∈ [−R, R] [1/s²] (paper 30)
    delta_kd_range : float      Δkd ∈ [−R, R] [1/s] (paper 20)

    The paper draws its membership shapes only in Figs. 5–6. Here: seven equal triangles
    per variable (centres at the paper's seven break points), inputs clipped to their
    domains; product ``μ_e μ_ė`` as rule strength; output sets seven equal triangles with
    centres ``−R, −2R/3, …, R``; sum aggregation and centroid defuzzification, which for
    equal symmetric output triangles is exactly the strength-weighted mean of their centres.
    At the origin the rules give Δkp = ZO = 0 and Δkd = PB = +R, so the linearization is
    ``(kp, kd + R)``.
    """

    kp: float = 150.0
    kd: float = 20.0
    error_range: float = 2.5e-5
    error_rate_range: float = 5e-5
    delta_kp_range: float = 30.0
    delta_kd_range: float = 20.0

    def __post_init__(self) -> None:
        _positive("fuzzy PD kp [1/s²]", self.kp)
        _positive("fuzzy PD kd [1/s]", self.kd)
        _positive("fuzzy PD error range [m]", self.error_range)
        _positive("fuzzy PD error-rate range [m/s]", self.error_rate_range)
        _positive("fuzzy PD Δkp range [1/s²]", self.delta_kp_range)
        _positive("fuzzy PD Δkd range [1/s]", self.delta_kd_range)
        # Table 2 never lowers kp and lowers kd by at most R/3 (NS): gains stay positive
        if self.kd - self.delta_kd_range / 3.0 <= 0:
            raise ValueError("fuzzy PD kd + Δkd can turn negative: need kd > Δkd range / 3")

    def deltas(
        self, error: NDArray[np.float64], error_rate: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(Δkp [1/s²], Δkd [1/s])`` from e [m] and de/dt [m/s], elementwise."""
        mu_e = _memberships(error, self.error_range)  # (..., 7)
        mu_d = _memberships(error_rate, self.error_rate_range)  # (..., 7)
        w = mu_e[..., :, None] * mu_d[..., None, :]  # (..., 7, 7), sums to 1
        dkp = np.einsum("...ij,ij->...", w, FUZZY_KP_RULES) * (self.delta_kp_range / 3.0)
        dkd = np.einsum("...ij,ij->...", w, FUZZY_KD_RULES) * (self.delta_kd_range / 3.0)
        return dkp, dkd

    def acceleration(
        self, error: NDArray[np.float64], error_rate: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``r = (kp + Δkp) e + (kd + Δkd) ė`` [m/s²]."""
        dkp, dkd = self.deltas(error, error_rate)
        return (self.kp + dkp) * error + (self.kd + dkd) * error_rate

    def linear_gains(self) -> tuple[float, float]:
        """Gains at ``e = ė = 0``: ``∂r/∂e = kp + Δkp(0, 0)`` (the product rule's other
        term carries a factor e = 0), likewise for kd [1/s², 1/s]."""
        dkp, dkd = self.deltas(np.zeros(()), np.zeros(()))
        return self.kp + float(dkp), self.kd + float(dkd)


@dataclass(frozen=True)
class SlidingModeChannel:
    """Sliding mode with the exponential reaching law (Li & Zeng (2023) §4.2) and a boundary layer.

    surface_slope : float    v in ``s = v e + ė`` [1/s] (paper 100)
    switching_gain : float   ε in ``ṡ = −ε sgn(s) − k s`` [m/s²] (paper 0.001)
    reaching_gain : float    k [1/s]; the paper gives none. Default 200 = 2v: the reaching
                             pole sits an octave above the sliding pole −v, so the surface
                             dynamics set the response (2% settling ≈ 0.046 s)
    boundary_layer : float   φ [m/s]: ``sgn(s)`` is replaced by ``sat(s/φ)``; default
                             1e-3 m/s, i.e. the surface value of a 10 µm error at v = 100

    On the decoupled channel ``ÿ = r`` (Li & Zeng (2023): A21 = A22 = 0, B21 = I) and with a
    constant reference, ``ṡ = v ė − r``, so the reaching law gives
    ``r = v ė + ε sat(s/φ) + k s``. Li & Zeng's (2023) Eq. (25) prints ``− ε sgn(s) − k s``: a sign
    slip, with which ``V̇ = sṡ > 0``. Inside the layer the law is the PD
    ``kp = v K``, ``kd = v + K`` with ``K = k + ε/φ``: closed channel ``(s + v)(s + K)``.
    """

    surface_slope: float = 100.0
    switching_gain: float = 1e-3
    reaching_gain: float = 200.0
    boundary_layer: float = 1e-3

    def __post_init__(self) -> None:
        _positive("sliding-mode surface slope v [1/s]", self.surface_slope)
        _positive("sliding-mode switching gain ε [m/s²]", self.switching_gain)
        _positive("sliding-mode reaching gain k [1/s]", self.reaching_gain)
        _positive("sliding-mode boundary layer φ [m/s]", self.boundary_layer)

    def surface(
        self, error: NDArray[np.float64], error_rate: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``s = v e + ė`` [m/s]."""
        return self.surface_slope * error + error_rate

    def acceleration(
        self, error: NDArray[np.float64], error_rate: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``r = v ė + ε sat(s/φ) + k s`` [m/s²]."""
        s = self.surface(error, error_rate)
        sat = np.clip(s / self.boundary_layer, -1.0, 1.0)
        return self.surface_slope * error_rate + self.switching_gain * sat + self.reaching_gain * s

    def linear_gains(self) -> tuple[float, float]:
        """Inside the boundary layer: ``(v K, v + K)``, ``K = k + ε/φ`` [1/s², 1/s]."""
        big_k = self.reaching_gain + self.switching_gain / self.boundary_layer
        return self.surface_slope * big_k, self.surface_slope + big_k


# ------------------------------------------------------------------ the controller


@dataclass(frozen=True)
class OutputFeedbackController:
    """Output-feedback decoupling with a channel law: a :class:`lobes.amb.controllers.Controller`.

    rotor : Rotor                  the model the decoupling is computed from (P needs M)
    channel : ChannelLaw           PDChannel | FuzzyPDChannel | SlidingModeChannel
    hold_compensation : bool       sampled-data only: apply F to the mean position over the
                                   coming hold interval instead of the sample (see
                                   :mod:`lobes.sim.amb_loop`); no effect on the linear law

    The decoupler uses the nominal ``ks``, ``ki`` of the bearings it is given and the
    rotor's nominal inertia; gyroscopics are neglected as in Li & Zeng (2023).
    """

    rotor: Rotor
    channel: ChannelLaw
    hold_compensation: bool = True

    def decoupling(
        self, bearings: Bearings, sensor_map: NDArray[np.float64]
    ) -> OutputFeedbackDecoupling:
        """The decoupling for this geometry (:func:`decouple`)."""
        return decouple(self.rotor, bearings, sensor_map)

    def law(self, bearings: Bearings, sensor_map: NDArray[np.float64]) -> ControlLaw:
        """Linear law ``K_c(s) = F + P (kp + kd s)`` with the channel's linearization,
        kp [A/m], kd [A s/m] as 4×4 matrices; pure derivative."""
        dec = self.decoupling(bearings, sensor_map)
        kp, kd = self.channel.linear_gains()
        p = dec.compensation
        return ControlLaw(dec.feedback + kp * p, np.zeros((4, 4)), kd * p, None)

    def transfer(
        self, omega: ArrayLike, bearings: Bearings, sensor_map: NDArray[np.float64]
    ) -> NDArray[np.complex128]:
        """``K_c(iω)`` [A/m], shape ``omega.shape + (4, 4)``; omega [rad/s]."""
        return self.law(bearings, sensor_map).transfer(omega)
