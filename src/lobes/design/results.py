"""Frozen results of `lobes design`, in SI (parameters in the units of their names)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from lobes.design.spec import DesignConstraints
from lobes.stability.results import Boundary
from lobes.units import RPM

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["ON_BOUND_RELATIVE", "ControllerFigures", "DesignResult", "SearchHistory"]

ON_BOUND_RELATIVE = 0.005
"""A designed parameter within this fraction of its bound span from a bound sits on it."""


@dataclass(frozen=True)
class SearchHistory:
    """Every candidate the search evaluated, in order.

    parameters : (n_eval, n_p)       rows in the units of ``names``
    min_damping_ratio : (n_eval,) [-]
    max_sensitivity : (n_eval,) [-]  inf where the loop is unstable
    feasible : (n_eval,) bool
    objective : (n_eval,) [m]        nan unless feasible
    generation : (n_eval,) int       0 = the initial population; −1 = the local polish
    best_per_generation : (n_gen,) [m]  best feasible objective so far after each
                                        generation (nan while none is feasible)
    evaluated_after_generation : (n_gen,) int  candidates evaluated by then
    min_bending_damping_ratio : (n_eval,) [-]  least ζ of the bending class (inf: none, as
                                        on a rigid rotor)
    """

    names: tuple[str, ...]
    parameters: NDArray[np.float64]
    min_damping_ratio: NDArray[np.float64]
    max_sensitivity: NDArray[np.float64]
    feasible: NDArray[np.bool_]
    objective: NDArray[np.float64]
    generation: NDArray[np.int_]
    best_per_generation: NDArray[np.float64]
    evaluated_after_generation: NDArray[np.int_]
    min_bending_damping_ratio: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))


@dataclass(frozen=True)
class ControllerFigures:
    """One controller judged on the sweep's own grids (the `lobes sweep` route).

    name : str                      stable : bool (on the fine rotor-speed grid)
    min_damping_ratio : float [-]   max_sensitivity : float [-] (inf if unstable)
    limit : float [m]               the objective on the sweep's speed-consistent boundary
                                    (nan if unstable)
    limit_speed : float [rad/s]     where it is reached (nan if unstable)
    boundary : Boundary | None      the speed-consistent boundary (None if unstable)
    min_bending_damping_ratio : float [-]  least damping ratio of the bending class (inf:
                                    a rigid rotor, none)
    """

    name: str
    stable: bool
    min_damping_ratio: float
    max_sensitivity: float
    limit: float
    limit_speed: float
    boundary: Boundary | None
    min_bending_damping_ratio: float = float("inf")


@dataclass(frozen=True)
class DesignResult:
    """The outcome of a design run.

    family : 'modal' | 'decentralized'
    best : (n_p,)                       the designed parameters, as written to design.yaml
    designed : ControllerFigures        the designed controller
    starting : tuple of ControllerFigures, the config's own controllers
    history : SearchHistory
    config : dict                       design.yaml's content
    sensitivity_freq : (n_ws,) [rad/s]  sensitivity_designed : (n_ws, 4) [-], peak |S_jj|
                                        over rotor speeds, for the figure
    constraints : DesignConstraints     the limits the design meets
    bounds : (n_p, 2)                   the search range [min, max] of each parameter, in
                                        the units of ``history.names``
    name : str                          the config's name, for titles
    warnings : tuple of str             seed : int
    timings : dict of stage → wall time [s]
    rigid_plant_band : float | None [rad/s]  on a rigid rotor, the frequency above which
                                        the design relies on there being no structural mode
                                        (:func:`lobes.design.rigid_band.rigid_plant_band`);
                                        None on a flexible rotor
    """

    family: str
    best: NDArray[np.float64]
    designed: ControllerFigures
    starting: tuple[ControllerFigures, ...]
    history: SearchHistory
    config: dict[str, Any]
    sensitivity_freq: NDArray[np.float64]
    sensitivity_designed: NDArray[np.float64]
    constraints: DesignConstraints
    bounds: NDArray[np.float64]
    name: str = ""
    warnings: tuple[str, ...] = ()
    seed: int = 0
    timings: dict[str, float] = field(default_factory=dict)
    rigid_plant_band: float | None = None

    def plot(self, *, axes: Any = None) -> Figure:
        """:func:`lobes.plot.design_figure` of this result (``axes``: three Axes)."""
        from lobes.plot import design_figure

        return design_figure(self, axes=axes)

    def on_bound(self) -> NDArray[np.bool_]:
        """Per parameter (n_p,): the design sits on its search bound, within
        :data:`ON_BOUND_RELATIVE` of the bound span from it; the optimum may lie beyond."""
        lo, hi = self.bounds[:, 0], self.bounds[:, 1]
        near = ON_BOUND_RELATIVE * (hi - lo)
        return np.asarray((self.best - lo <= near) | (hi - self.best <= near))

    def summary(self) -> list[str]:
        """The design and its figures beside the starting controllers', as lines, then a
        warning for each parameter on its search bound (:meth:`on_bound`)."""
        names = self.history.names
        params = ", ".join(f"{n} {v:.4g}" for n, v in zip(names, self.best, strict=True))
        lines = [f"designed ({self.family}): {params}"]
        rows = (self.designed, *self.starting)
        width = max(len(f.name) for f in rows)
        # the bending class's column where there is one (a flexible rotor)
        bend = any(np.isfinite(f.min_bending_damping_ratio) for f in rows)
        lines.append(
            f"{'controller':<{width}}  {'limit_mm':>9}  {'at_rpm':>7}  "
            f"{'min_damping':>11}  {'max_|S|':>7}" + (f"  {'min_bending':>11}" if bend else "")
        )
        for f in rows:
            tail = f"  {f.min_bending_damping_ratio:>11.4f}" if bend else ""
            if not f.stable:
                lines.append(
                    f"{f.name:<{width}}  {'unstable':>9}  {'':>7}  {f.min_damping_ratio:>11.4f}  "
                    f"{'':>7}" + tail
                )
                continue
            rpm = f.limit_speed / RPM
            lines.append(
                f"{f.name:<{width}}  {f.limit * 1e3:>9.4g}  {rpm:>7.0f}"
                f"  {f.min_damping_ratio:>11.4f}  {f.max_sensitivity:>7.3f}" + tail
            )
        if self.rigid_plant_band is not None:
            lines.append(
                f"rigid rotor: the design relies on no structural mode below "
                f"{self.rigid_plant_band / (2 * np.pi):.0f} Hz (loop gain ≥ 0.1)"
            )
        for name, x, (lo, hi), on in zip(
            names, self.best, self.bounds, self.on_bound(), strict=True
        ):
            if on:
                lines.append(
                    f"warning: {name} {x:.4g} sits on its search bound [{lo:g}, {hi:g}]: "
                    f"widen design.bounds.{name}"
                )
        return lines
