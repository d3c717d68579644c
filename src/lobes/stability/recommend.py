"""Recommended cuts: the spindle speed and depth that remove the most metal without chatter,
within the spindle's power and torque (docs/theory.md §5, "Removal rate, torque and power").

At every speed of a case's boundary the deepest safe depth is ``safety × b_lim``, reduced to
the machine's torque or power limit where the mean cutting torque or power would exceed it.
The boundary is cut into pockets at its local minima (where lobes cross); each pocket keeps
its one row of highest removal rate, so the best rows are distinct lobes, not neighbouring
grid points; among rows of equal removal rate (where power binds it does not depend on
the speed) the one of largest margin. Rows of every case are ranked together by removal
rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from lobes.cutting import Cutting
from lobes.stability.results import CaseResult, SweepResult, case_speed_text, interior_maxima
from lobes.units import MM, RPM

__all__ = [
    "Machine",
    "Recommendations",
    "mean_torque",
    "pockets",
    "recommend",
    "recommended_cases",
    "removal_rate",
]

TIE = 1e-9
"""Removal rates within this relative distance of a pocket's best are equal [-]."""


@dataclass(frozen=True)
class Machine:
    """The spindle's limits; None where not limited.

    power : float | None    [W]
    torque : float | None   [N·m]
    """

    power: float | None = None
    torque: float | None = None

    def __post_init__(self) -> None:
        for name, v in (("power", self.power), ("torque", self.torque)):
            if v is not None and not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be positive, got {v}")


@dataclass(frozen=True)
class Recommendations:
    """Recommended cuts, best first (highest removal rate), n_row rows.

    controller : tuple of str, (n_row,)        '' unless the structure is an AMB spindle
    rotor_speed_label : tuple of str, (n_row,) as boundary.csv: '', 'spindle' or rpm
    spindle_speed : ndarray, shape (n_row,)    [rad/s]
    depth : ndarray, shape (n_row,)            recommended axial depth a_p [m]
    radial_immersion : float                   a_e/D [-]
    removal_rate : ndarray, shape (n_row,)     Q [m³/s]
    power : ndarray, shape (n_row,)            mean cutting power [W]
    torque : ndarray, shape (n_row,)           mean cutting torque [N·m]
    margin : ndarray, shape (n_row,)           boundary depth / recommended depth [-],
                                               ≥ 1/safety
    safety : float                             the depth safety factor in (0, 1] [-]
    """

    controller: tuple[str, ...]
    rotor_speed_label: tuple[str, ...]
    spindle_speed: NDArray[np.float64]
    depth: NDArray[np.float64]
    radial_immersion: float
    removal_rate: NDArray[np.float64]
    power: NDArray[np.float64]
    torque: NDArray[np.float64]
    margin: NDArray[np.float64]
    safety: float

    def summary(self, most: int = 3) -> list[str]:
        """One line per row for the best ``most`` rows, best first."""
        lines = []
        for i in range(min(most, self.depth.size)):
            speed = case_speed_text(self.controller[i], self.rotor_speed_label[i])
            where = ", ".join(t for t in (self.controller[i], speed) if t)
            lines.append(
                f"recommended {i + 1}: {self.spindle_speed[i] / RPM:.0f} rpm, depth "
                f"{self.depth[i] / MM:.3g} mm at a_e/D {self.radial_immersion:g}: "
                f"{self.removal_rate[i] * 6e7:.4g} cm³/min, {self.power[i] / 1e3:.3g} kW, "
                f"{self.torque[i]:.3g} N·m, margin {self.margin[i]:.3g}"
                + (f" ({where})" if where else "")
            )
        return lines


def removal_rate(
    depth: NDArray[np.float64] | float,
    cutting: Cutting,
    feed_per_tooth: float,
    diameter: float,
    spindle_speed: NDArray[np.float64] | float,
) -> NDArray[np.float64]:
    """Removal rate ``Q = a_p·a_e·f_z·N·Ω/(2π)`` [m³/s] for depth a_p [m], feed per tooth
    f_z [m], tool diameter D [m] (a_e = radial_immersion·D) and spindle speed Ω [rad/s]."""
    a_e = cutting.radial_immersion * diameter
    n_rev = np.asarray(spindle_speed, dtype=float) / (2 * np.pi)
    return np.asarray(np.asarray(depth, dtype=float) * a_e * feed_per_tooth * cutting.teeth * n_rev)


def mean_torque(
    depth: NDArray[np.float64] | float, cutting: Cutting, feed_per_tooth: float, diameter: float
) -> NDArray[np.float64]:
    """Mean cutting torque over a revolution [N·m] at depth a_p [m]:
    ``T = (N/2π)·(D/2)·Kt·a_p·f_z·(cos φst − cos φex)``, the linear force model
    ``F_t = Kt·a_p·f_z·sin φ`` over the engaged arc (docs/theory.md §5)."""
    phi_st, phi_ex = cutting.angles
    arc = np.cos(phi_st) - np.cos(phi_ex)  # ∫ sin φ dφ over [φst, φex]
    per_depth = cutting.teeth / (2 * np.pi) * diameter / 2 * cutting.kt * feed_per_tooth * arc
    return np.asarray(np.asarray(depth, dtype=float) * per_depth)


def pockets(depth_limit: NDArray[np.float64]) -> NDArray[np.int_]:
    """A pocket number for every speed of a boundary (n_speed,), −1 where the limit is not
    finite. A new pocket starts after each interior local minimum (where two lobes cross)
    and after each run of speeds without a finite limit."""
    finite = np.isfinite(depth_limit)
    minima = np.zeros(depth_limit.size, dtype=bool)
    minima[interior_maxima(np.where(finite, -depth_limit, np.nan))] = True
    start = np.zeros(depth_limit.size, dtype=bool)
    start[1:] = minima[:-1] | (finite[1:] & ~finite[:-1])
    label = np.cumsum(start)
    return np.where(finite, label, -1)


def recommended_cases(result: SweepResult) -> tuple[CaseResult, ...]:
    """The cases recommendations are made for: per controller, the speed-consistent case
    (rotor speed = spindle speed) when there is one, else every fixed rotor speed case."""
    out: list[CaseResult] = []
    for controller in dict.fromkeys(c.controller for c in result.cases):
        own = [c for c in result.cases if c.controller == controller]
        consistent = [c for c in own if c.rotor_speed_label == "spindle"]
        out += consistent or own
    return tuple(out)


def recommend(
    result: SweepResult,
    cutting: Cutting,
    feed_per_tooth: float,
    diameter: float,
    safety: float = 0.8,
    machine: Machine | None = None,
) -> Recommendations:
    """The best cut of every pocket of every recommended case, ranked by removal rate.

    Parameters
    ----------
    result : the sweep (its boundaries)
    cutting : the cutting the sweep was solved for
    feed_per_tooth : f_z [m] > 0
    diameter : tool diameter D [m] > 0
    safety : the depth safety factor in (0, 1] [-]: depth ≤ safety × b_lim
    machine : the spindle's power and torque limits (None: unlimited)
    """
    if not (np.isfinite(feed_per_tooth) and feed_per_tooth > 0):
        raise ValueError(f"feed_per_tooth must be positive [m], got {feed_per_tooth}")
    if not (np.isfinite(diameter) and diameter > 0):
        raise ValueError(f"diameter must be positive [m], got {diameter}")
    if not 0 < safety <= 1:
        raise ValueError(f"safety must lie in (0, 1], got {safety}")
    machine = machine or Machine()
    per_depth = float(mean_torque(1.0, cutting, feed_per_tooth, diameter))
    rows: list[tuple[str, str, float, float, float]] = []
    for case in recommended_cases(result):
        b = case.boundary
        usable = np.isfinite(b.depth_limit) & ~b.above_depth_max()
        limit = np.where(usable, b.depth_limit, np.nan)
        depth = safety * limit
        if machine.torque is not None:
            depth = np.minimum(depth, machine.torque / per_depth)
        if machine.power is not None:
            depth = np.minimum(depth, machine.power / (per_depth * b.spindle_speed))
        q = removal_rate(depth, cutting, feed_per_tooth, diameter, b.spindle_speed)
        margin = limit / depth
        label = pockets(limit)
        for p in np.unique(label[label >= 0]):
            idx = np.flatnonzero(label == p)
            # Where power binds, Q = P_max·a_e·f_z·N/(2π·T/a_p) at every speed: of rows
            # equal in Q but for round-off, the one farthest from the boundary.
            best = idx[q[idx] >= q[idx].max() * (1 - TIE)]
            k = int(best[np.argmax(margin[best])])
            rows.append(
                (case.controller, case.rotor_speed_label, b.spindle_speed[k], depth[k], limit[k])
            )
    speed = np.array([r[2] for r in rows], dtype=float)
    depth = np.array([r[3] for r in rows], dtype=float)
    limit = np.array([r[4] for r in rows], dtype=float)
    q = removal_rate(depth, cutting, feed_per_tooth, diameter, speed)
    order = np.argsort(-q, kind="stable")
    torque = mean_torque(depth, cutting, feed_per_tooth, diameter)
    return Recommendations(
        controller=tuple(rows[i][0] for i in order),
        rotor_speed_label=tuple(rows[i][1] for i in order),
        spindle_speed=speed[order],
        depth=depth[order],
        radial_immersion=cutting.radial_immersion,
        removal_rate=q[order],
        power=(torque * speed)[order],
        torque=torque[order],
        margin=(limit / depth)[order],
        safety=safety,
    )
