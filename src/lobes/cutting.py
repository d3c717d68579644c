"""Cutting geometry and force model: immersion angles and directional matrices.

Milling frame (Altintas): ``x`` = feed, ``y`` = normal; tooth angle ``φ`` measured
clockwise from ``+y``, seen from the spindle looking at the tool tip (docs/theory.md §1, §5).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Cutting",
    "SpeedVariation",
    "average_directional_matrix",
    "immersion_angles",
    "process_damping_matrix",
    "time_varying_directional_matrix",
]

Milling = Literal["down", "up"]


@dataclass(frozen=True)
class Cutting:
    """Cutting conditions in SI.

    teeth : int                 number of teeth N
    kt : float                  tangential cutting coefficient Kt [N/m²]
    kr : float                  radial-to-tangential coefficient ratio Kr = Kn/Kt [-]
    radial_immersion : float    a_e / D in (0, 1] [-]
    milling : "down" | "up"
    process_damping : float     C of the linear process-damping model [N/m]: on each engaged
                                tooth a force −C·b·v_n/V along its chip-thickness direction
                                (docs/theory.md §5); 0 switches it off
    tool_diameter : float | None   tool diameter D [m]; required when process_damping > 0,
                                with a helix and with runout
    helix_angle : float         helix angle β [rad] in [0, π/3); the edge at height z lags
                                by ψ = 2 z tan β / D
    pitch_angles : tuple of float, length teeth, or None
                                pitch angle j [rad]: from tooth j to tooth j+1 in the
                                direction of rotation, so tooth j cuts the surface tooth j+1
                                left pitch_j/Ω earlier; they sum to 2π; None: uniform 2π/N
    runout : tuple of float, length teeth, or None
                                radial offset of each tooth's edge [m]; None: no runout
    feed_per_tooth : float | None  feed per tooth f_z [m]; required with runout (it decides
                                which tooth last cut an angle)
    """

    teeth: int
    kt: float
    kr: float
    radial_immersion: float
    milling: Milling = "down"
    process_damping: float = 0.0
    tool_diameter: float | None = None
    helix_angle: float = 0.0
    pitch_angles: tuple[float, ...] | None = None
    runout: tuple[float, ...] | None = None
    feed_per_tooth: float | None = None

    def __post_init__(self) -> None:
        if not self.process_damping >= 0.0:
            raise ValueError(f"process_damping must be >= 0 N/m, got {self.process_damping}")
        has_diameter = self.tool_diameter is not None and self.tool_diameter > 0.0
        if self.process_damping > 0.0 and not has_diameter:
            raise ValueError("tool_diameter (> 0 m) is required when process_damping > 0")
        if not 0.0 <= self.helix_angle < np.pi / 3:
            raise ValueError(f"helix_angle must lie in [0, π/3) rad, got {self.helix_angle}")
        if self.helix_angle > 0.0 and not has_diameter:
            raise ValueError("tool_diameter (> 0 m) is required with a helix")
        if self.pitch_angles is not None:
            p = np.asarray(self.pitch_angles, dtype=float)
            if p.shape != (self.teeth,) or not np.all(p > 0.0):
                raise ValueError(f"pitch_angles must be {self.teeth} positive angles [rad]")
            if abs(p.sum() - 2 * np.pi) > 1e-9:
                raise ValueError(f"pitch_angles must sum to 2π rad, got {p.sum()}")
        if self.runout is not None:
            r = np.asarray(self.runout, dtype=float)
            if r.shape != (self.teeth,) or not np.all(np.isfinite(r)):
                raise ValueError(f"runout must be {self.teeth} finite offsets [m]")
            if not has_diameter:
                raise ValueError("tool_diameter (> 0 m) is required with runout")
            if not (self.feed_per_tooth is not None and self.feed_per_tooth > 0.0):
                raise ValueError("feed_per_tooth (> 0 m) is required with runout")

    @property
    def pitches(self) -> NDArray[np.float64]:
        """Pitch angle of each tooth, shape (teeth,) [rad] (uniform 2π/N unless given)."""
        if self.pitch_angles is None:
            return np.full(self.teeth, 2 * np.pi / self.teeth)
        return np.asarray(self.pitch_angles, dtype=float)

    @property
    def uniform_pitch(self) -> bool:
        """Whether every pitch is 2π/N (the tooth period is then the cut's period)."""
        return bool(np.allclose(self.pitches, 2 * np.pi / self.teeth, rtol=0.0, atol=1e-12))

    @property
    def straight(self) -> bool:
        """Straight teeth at uniform pitch without runout: the textbook cut."""
        has_runout = self.runout is not None and any(r != 0.0 for r in self.runout)
        return self.helix_angle == 0.0 and self.uniform_pitch and not has_runout

    @property
    def angles(self) -> tuple[float, float]:
        """Entry and exit angles ``(φst, φex)`` [rad]."""
        return immersion_angles(self.radial_immersion, self.milling)

    @property
    def alpha(self) -> NDArray[np.float64]:
        """Average directional matrix ``[α]``, shape (2, 2) [-]."""
        return average_directional_matrix(*self.angles, self.kr)


Waveform = Literal["sine", "triangle"]


@dataclass(frozen=True)
class SpeedVariation:
    """Spindle speed variation ``Ω(t) = Ω0 (1 + amplitude_ratio · w(t))``, where ``w`` is a
    unit sine or triangle of angular frequency ``frequency_ratio · Ω0``.

    amplitude_ratio : float   in [0, 1) [-]
    frequency_ratio : float   modulation frequency over the mean spindle speed, > 0 [-]
    waveform : 'sine' | 'triangle'
    """

    amplitude_ratio: float
    frequency_ratio: float
    waveform: Waveform = "sine"

    def __post_init__(self) -> None:
        if not 0.0 <= self.amplitude_ratio < 1.0:
            raise ValueError(f"amplitude_ratio must lie in [0, 1), got {self.amplitude_ratio}")
        if not (np.isfinite(self.frequency_ratio) and self.frequency_ratio > 0.0):
            raise ValueError(f"frequency_ratio must be > 0, got {self.frequency_ratio}")
        if self.waveform not in ("sine", "triangle"):
            raise ValueError(f"waveform must be 'sine' or 'triangle', got {self.waveform!r}")


def immersion_angles(radial_immersion: float, milling: Milling) -> tuple[float, float]:
    """Entry and exit angles ``(φst, φex)`` [rad] for ``a_e/D`` in (0, 1].

    Parameters
    ----------
    radial_immersion : float
        Radial depth over tool diameter ``a_e/D`` [-], in (0, 1].
    milling : 'down' or 'up'

    Returns
    -------
    (float, float)
        Entry and exit angles [rad], measured from ``+y`` clockwise (docs/theory.md §5).

    Examples
    --------
    >>> import numpy as np
    >>> [round(float(a / np.pi), 4) for a in immersion_angles(0.5, "down")]
    [0.5, 1.0]
    >>> [round(float(a / np.pi), 4) for a in immersion_angles(0.5, "up")]
    [0.0, 0.5]
    """
    if not 0.0 < radial_immersion <= 1.0:
        raise ValueError(f"radial_immersion must lie in (0, 1], got {radial_immersion}")
    if milling == "down":
        return float(np.arccos(2.0 * radial_immersion - 1.0)), float(np.pi)
    if milling == "up":
        return 0.0, float(np.arccos(1.0 - 2.0 * radial_immersion))
    raise ValueError(f"milling must be 'down' or 'up', got {milling!r}")


def average_directional_matrix(phi_start: float, phi_exit: float, kr: float) -> NDArray[np.float64]:
    """Altintas–Budak directional coefficients ``[α]``, shape (2, 2) [-].

    Each entry is the bracket of docs/theory.md §5 evaluated from ``phi_start`` to ``phi_exit``
    [rad]; the time average of the time-varying matrix is ``N/(2π)·[α]``.

    Parameters
    ----------
    phi_start, phi_exit : float
        Entry and exit angles [rad] (:func:`immersion_angles`).
    kr : float
        Radial to tangential cutting-coefficient ratio ``Kr = Kn/Kt`` [-].

    Returns
    -------
    ndarray, shape (2, 2)

    Examples
    --------
    Slotting (0 to π) gives ``[[−Kr π, −π], [π, −Kr π]]`` in closed form:

    >>> import numpy as np
    >>> (average_directional_matrix(0.0, np.pi, 0.3) / np.pi).round(12) + 0.0
    array([[-0.3, -1. ],
           [ 1. , -0.3]])
    """

    def bracket(phi: float) -> NDArray[np.float64]:
        c, s = np.cos(2 * phi), np.sin(2 * phi)
        return 0.5 * np.array(
            [
                [c - 2 * kr * phi + kr * s, -s - 2 * phi + kr * c],
                [-s + 2 * phi + kr * c, -c - 2 * kr * phi - kr * s],
            ]
        )

    return bracket(phi_exit) - bracket(phi_start)


def time_varying_directional_matrix(
    phi: ArrayLike, phi_start: float, phi_exit: float, kr: float
) -> NDArray[np.float64]:
    """Directional matrix of teeth at angles ``phi`` [rad], shape ``phi.shape + (2, 2)``.

    ``phi`` holds the angle of every tooth (last axis may be the tooth index: sum it to get
    the cutter's matrix). A tooth outside ``[phi_start, phi_exit]`` (mod 2π) contributes 0.
    The cutting force is ``F = ½·a·Kt·A·(u(t) − u(t − T))`` with ``a`` the axial depth.
    """
    p = np.asarray(phi, dtype=float)
    wrapped = np.mod(p, 2 * np.pi)
    in_cut = (wrapped >= phi_start) & (wrapped <= phi_exit)
    s, c = np.sin(2 * p), np.cos(2 * p)
    a = np.empty((*p.shape, 2, 2))
    a[..., 0, 0] = -(s + kr * (1 - c))
    a[..., 0, 1] = -((1 + c) + kr * s)
    a[..., 1, 0] = (1 - c) - kr * s
    a[..., 1, 1] = s - kr * (1 + c)
    return np.asarray(a * in_cut[..., None, None], dtype=float)


def process_damping_matrix(
    cutting: Cutting, depth: float, spindle_speed: float
) -> NDArray[np.float64]:
    """Tooth-period mean of the process-damping force per unit velocity, shape (2, 2) [N·s/m].

    ``C_p = (b·C/V)·(N/2π)·∫ u_n u_nᵀ dφ`` over the engaged arc, with ``u_n = (sin φ, cos φ)``
    the chip-thickness direction, ``V = π·D·n`` the cutting speed (``n`` in rev/s) and ``b``
    the axial depth ``depth`` [m]; ``spindle_speed`` in [rad/s] (docs/theory.md §5). The mean
    force is ``−C_p·q̇``: an added viscous damping on the tool.

    Examples
    --------
    Slotting: ``∫₀^π sin² = ∫₀^π cos² = π/2`` and the cross term vanishes.

    >>> import numpy as np
    >>> cut = Cutting(2, 6e8, 0.3, 1.0, "down", process_damping=1e5, tool_diameter=0.02)
    >>> v = np.pi * 0.02 * 10.0  # 10 rev/s
    >>> (process_damping_matrix(cut, 1e-3, 20 * np.pi) * v / (1e5 * 1e-3 * 2 / 4)).round(12) + 0.0
    array([[1., 0.],
           [0., 1.]])
    """
    if cutting.process_damping == 0.0:
        return np.zeros((2, 2))
    assert cutting.tool_diameter is not None
    phi_st, phi_ex = cutting.angles
    speed = cutting.tool_diameter * spindle_speed / 2.0  # V = π·D·Ω/(2π)

    def bracket(phi: float) -> NDArray[np.float64]:
        # Antiderivatives of sin², sin·cos, cos².
        s2, c2 = np.sin(2 * phi), np.cos(2 * phi)
        return np.array([[phi / 2 - s2 / 4, -c2 / 4], [-c2 / 4, phi / 2 + s2 / 4]])

    arc = bracket(phi_ex) - bracket(phi_st)
    scale = depth * cutting.process_damping / speed * cutting.teeth / (2 * np.pi)
    return np.asarray(scale * arc, dtype=float)
