"""Figures of a :class:`lobes.sim.amb_loop.SimulationResult` in Li & Zeng's (2023)
style (one panel per axis, one line per controller, the reference dashed) and, for
start-up, Qiao & Tang's (2020) tool point x, y and orbit. Draws only; matplotlib is imported
inside the functions."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from lobes.sim.amb_loop import SimulationResult

__all__ = ["plot_simulation"]

_AXES = ("x_A", "x_B", "y_A", "y_B", "z")


def plot_simulation(result: SimulationResult, title: str = "") -> Any:
    """A matplotlib Figure of ``result``: five axis panels [mm] against time [s]; for the
    startup scenario also the tool point's x, y (milling frame) and its orbit [mm]."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    startup = result.scenario == "startup"
    n_rows = 4 if startup else 3
    fig, axes = plt.subplots(n_rows, 2, figsize=(11, 2.6 * n_rows), squeeze=False)
    t = result.time
    mm = 1e3
    panels = [ax for row in axes for ax in row]
    for j, label in enumerate(_AXES):
        ax = panels[j]
        for c, name in enumerate(result.controllers):
            y = result.displacement[c, :, j] if j < 4 else result.axial[c]
            ax.plot(t, y * mm, label=name, lw=1.2)
        ax.plot(t, result.reference[:, j] * mm, "k--", lw=0.8, label="reference")
        ax.set_ylabel(f"{label} [mm]")
        ax.set_xlabel("time [s]")
        ax.grid(True, alpha=0.3)
    panels[0].legend(fontsize=8)
    ax = panels[5]
    for c, name in enumerate(result.controllers):
        ax.plot(t, result.current[c, :, 0], label=name, lw=1.0)
    ax.set_ylabel("i_xA [A]")
    ax.set_xlabel("time [s]")
    ax.grid(True, alpha=0.3)
    if startup:
        ax_t, ax_o = panels[6], panels[7]
        for c, name in enumerate(result.controllers):
            ax_t.plot(t, result.tool[c, :, 0] * mm, lw=1.0, label=f"{name}: x")
            ax_t.plot(t, result.tool[c, :, 1] * mm, lw=1.0, ls=":", label=f"{name}: y")
            ax_o.plot(result.tool[c, :, 0] * mm, result.tool[c, :, 1] * mm, lw=0.8, label=name)
        ax_t.set_xlabel("time [s]")
        ax_t.set_ylabel("tool point [mm]")
        ax_t.legend(fontsize=7)
        ax_t.grid(True, alpha=0.3)
        ax_o.set_xlabel("tool x (feed) [mm]")
        ax_o.set_ylabel("tool y (normal) [mm]")
        ax_o.set_aspect("equal", adjustable="datalim")
        ax_o.legend(fontsize=7)
        ax_o.grid(True, alpha=0.3)
    rpm = result.rotor_speed * 60 / (2 * 3.141592653589793)
    head = title or f"{result.scenario} response"
    fig.suptitle(f"{head} ({rpm:g} rpm, {result.sample_rate / 1e3:g} kHz sampling)")
    fig.tight_layout()
    return fig
