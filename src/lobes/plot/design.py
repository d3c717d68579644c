"""design.png: the designed boundary against the config's controllers, its sensitivity,
and the search's convergence. Nothing here computes; matplotlib is imported lazily and the
backend is never changed."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.design.results import DesignResult
from lobes.plot._style import figure_axes
from lobes.units import HZ, MM, RPM

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["design_figure"]


def design_figure(result: DesignResult, *, axes: Any = None) -> Figure:
    """Three panels: speed-consistent boundaries [mm] against spindle speed [rpm]; peak
    |S_o| per bearing axis against frequency [Hz] with the result's limit; best objective
    [mm] per generation with every feasible candidate. ``axes``: three Axes to draw on."""
    fig, grid, own = figure_axes(axes, (3, 1), (9, 12), "design_figure")
    if own:
        fig.suptitle(result.name)
    ax_b, ax_s, ax_c = grid[:, 0]
    _boundaries(ax_b, result)
    _sensitivity(ax_s, result, result.constraints.max_sensitivity)
    _convergence(ax_c, result)
    return fig


def _boundaries(ax: Axes, result: DesignResult) -> None:
    """Speed-consistent boundaries [mm], the designed one bold."""
    for f in (*result.starting, result.designed):
        if f.boundary is None:
            continue
        rpm = f.boundary.spindle_speed / RPM
        bold = f is result.designed
        ax.plot(
            rpm,
            f.boundary.depth_limit / MM,
            lw=2.0 if bold else 1.0,
            color="black" if bold else None,
            label=f"{f.name}: limit {f.limit / MM:.3g} mm",
        )
    ax.set(
        xlabel="spindle speed [rpm]",
        ylabel="limiting depth [mm]",
        title="speed-consistent boundary (rotor speed = spindle speed), ZOA",
    )
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)


def _sensitivity(ax: Axes, result: DesignResult, max_sensitivity: float) -> None:
    """The designed peak |S_o| per bearing axis [-] with the limit."""
    hz = result.sensitivity_freq / HZ
    for j, axis in enumerate(("xA", "xB", "yA", "yB")):
        ax.semilogx(hz, result.sensitivity_designed[:, j], label=axis)
    ax.axhline(max_sensitivity, color="red", ls="--", label=f"limit {max_sensitivity:g}")
    ax.set(
        xlabel="frequency [Hz]",
        ylabel="|S_o| (peak over rotor speeds)",
        title="designed: output sensitivity per bearing axis (ISO 14839-3)",
    )
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)


def _convergence(ax: Axes, result: DesignResult) -> None:
    """Feasible candidates' objective [mm] and the best after each generation."""
    h = result.history
    n = np.arange(h.objective.size)
    ax.plot(
        n[h.feasible],
        h.objective[h.feasible] / MM,
        ".",
        ms=3,
        alpha=0.5,
        label="feasible candidates",
    )
    ax.plot(
        h.evaluated_after_generation,
        h.best_per_generation / MM,
        "k-",
        lw=2,
        label="best after each generation",
    )
    ax.set(xlabel="candidates evaluated", ylabel="objective [mm]", title="convergence")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
