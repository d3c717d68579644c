"""design.png: the designed boundary against the config's controllers, its sensitivity,
and the search's convergence. Nothing here computes; matplotlib is imported lazily."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from lobes.design.results import DesignResult

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["design_figure"]


def design_figure(result: DesignResult, title: str, max_sensitivity: float) -> Figure:
    """Three panels: speed-consistent boundaries [mm] against spindle speed [rpm]; peak
    |S_o| per bearing axis against frequency [Hz] with the limit; best objective [mm]
    per generation with every feasible candidate."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 12), layout="constrained")
    fig.suptitle(title)
    ax_b, ax_s, ax_c = (fig.add_subplot(3, 1, i + 1) for i in range(3))
    for f in (*result.starting, result.designed):
        if f.boundary is None:
            continue
        rpm = f.boundary.spindle_speed * 60 / (2 * np.pi)
        bold = f is result.designed
        ax_b.plot(
            rpm,
            f.boundary.depth_limit * 1e3,
            lw=2.0 if bold else 1.0,
            color="black" if bold else None,
            label=f"{f.name}: limit {f.limit * 1e3:.3g} mm",
        )
    ax_b.set(
        xlabel="spindle speed [rpm]",
        ylabel="limiting depth [mm]",
        title="speed-consistent boundary (rotor speed = spindle speed), ZOA",
    )
    ax_b.set_ylim(bottom=0)
    ax_b.legend(fontsize=8)
    ax_b.grid(alpha=0.3)
    hz = result.sensitivity_freq / (2 * np.pi)
    for j, axis in enumerate(("xA", "xB", "yA", "yB")):
        ax_s.semilogx(hz, result.sensitivity_designed[:, j], label=axis)
    ax_s.axhline(max_sensitivity, color="red", ls="--", label=f"limit {max_sensitivity:g}")
    ax_s.set(
        xlabel="frequency [Hz]",
        ylabel="|S_o| (peak over rotor speeds)",
        title="designed: output sensitivity per bearing axis (ISO 14839-3)",
    )
    ax_s.legend(fontsize=8)
    ax_s.grid(alpha=0.3)
    h = result.history
    n = np.arange(h.objective.size)
    ax_c.plot(
        n[h.feasible],
        h.objective[h.feasible] * 1e3,
        ".",
        ms=3,
        alpha=0.5,
        label="feasible candidates",
    )
    ax_c.plot(
        h.evaluated_after_generation,
        h.best_per_generation * 1e3,
        "k-",
        lw=2,
        label="best after each generation",
    )
    ax_c.set(xlabel="candidates evaluated", ylabel="objective [mm]", title="convergence")
    ax_c.legend(fontsize=8)
    ax_c.grid(alpha=0.3)
    return fig
