"""Figures of a :class:`lobes.sim.amb_loop.SimulationResult` in Li & Zeng's (2023) style
(one panel per axis, one colour per controller in every panel, the reference dashed) and,
for start-up, Qiao & Tang's (2020) tool point x, y and orbit. Draws only."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.plot._style import RAD_S_TO_RPM, controller_colors, figure_axes, length_unit, note

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from lobes.sim.amb_loop import SimulationResult

__all__ = ["FLAT_RELATIVE", "ROUNDOFF_RELATIVE", "SMALL_MOTION", "plot_simulation"]

FLAT_RELATIVE = 1e-6
"""A displacement panel whose peak-to-peak is below this fraction of the largest panel's
does not move: it is noted, not drawn."""

ROUNDOFF_RELATIVE = 1e-9
"""A panel whose peak-to-peak is below this fraction of its own level is round-off: flat."""

SMALL_MOTION = 1e-2
"""A length panel moving by less than this fraction of its level shows the deviation."""

_AXES = ("x_A", "x_B", "y_A", "y_B", "z")


def plot_simulation(result: SimulationResult, title: str = "", *, axes: Any = None) -> Figure:
    """Five axis panels (x_A, x_B, y_A, y_B, z) and the coil current i_xA against time [s];
    for the start-up scenario also the tool point's x, y (milling frame) and its orbit.

    axes : 3×2 Axes (4×2 for start-up), in row order, or None for a new Figure with shared
           time axes (no pyplot, no backend change). Returns the Figure drawn on.
    Each panel picks its length unit (mm, µm, nm); panels that do not move
    (:data:`FLAT_RELATIVE`, :data:`ROUNDOFF_RELATIVE`) carry a note instead of lines.
    """
    startup = result.scenario == "startup"
    n_rows = 4 if startup else 3
    fig, grid, made = figure_axes(axes, (n_rows, 2), (11, 2.7 * n_rows), "plot_simulation")
    panels = list(grid.ravel())
    if made:
        for ax in panels[1 : 7 if startup else 6]:
            ax.sharex(panels[0])
    colors = controller_colors(result.controllers)
    t = result.time
    signals = [result.displacement[:, :, j] for j in range(4)] + [result.axial]
    largest = max(_ptp(s, result.reference[:, j]) for j, s in enumerate(signals))
    for j, name in enumerate(_AXES):
        _draw_signal(panels[j], t, signals[j], result.reference[:, j], name, colors, largest)
    _draw_signal(panels[5], t, result.current[:, :, 0], None, "i_xA", colors, None)
    if startup:
        _draw_tool(panels[6], panels[7], result, colors)
    if made:
        rpm = result.rotor_speed * RAD_S_TO_RPM
        head = title or f"{result.scenario} response"
        fig.suptitle(f"{head} ({rpm:g} rpm, {result.sample_rate / 1e3:g} kHz sampling)")
    _legend(fig, panels[0], result.controllers, colors, made)
    return fig


def _ptp(y: np.ndarray, ref: np.ndarray | None) -> float:
    """The largest peak-to-peak of any line of a panel."""
    values = y if ref is None else np.vstack([y, ref[None]])
    return float(np.ptp(values, axis=1).max()) if values.size else 0.0


def _draw_signal(
    ax: Axes,
    t: np.ndarray,
    y: np.ndarray,
    ref: np.ndarray | None,
    name: str,
    colors: dict[str, str],
    largest: float | None,
) -> None:
    """One panel: ``y`` (n_c, n) per controller [m] (or [A] with ``largest`` None)."""
    values = y if ref is None else np.vstack([y, ref[None]])
    # Flat: every line (each controller, the reference) is constant to round-off or moves
    # by a negligible fraction of the largest panel.
    spread = np.ptp(values, axis=1) if values.size else np.zeros(1)
    level = np.max(np.abs(values), axis=1) if values.size else np.zeros(1)
    floor = FLAT_RELATIVE * largest if largest is not None else 0.0
    flat = bool(np.all(spread <= np.maximum(ROUNDOFF_RELATIVE * level, floor)))
    unit, factor = ("A", 1.0) if largest is None else ("mm", 1e3)  # the README's units
    if flat:
        ax.set_ylabel(f"{name} [{unit}]")
    elif largest is not None:
        base, unit, factor = _length_scale(values, ref)
        ax.set_ylabel(f"{name} − {base * 1e3:.4g} mm [{unit}]" if base else f"{name} [{unit}]")
        values, y = values - base, y - base
        ref = None if ref is None else ref - base
    else:
        ax.set_ylabel(f"{name} [{unit}]")
    ax.set_xlabel("time [s]")
    ax.grid(True, alpha=0.3)
    if flat:
        ax.set_yticks([])
        note(ax, _flat_text(name, values.mean(axis=1) * factor, spread.max() * factor, unit))
        return
    for c, controller in enumerate(colors):
        ax.plot(t, y[c] * factor, color=colors[controller], lw=1.2, label=controller)
    if ref is not None:
        ax.plot(t, ref * factor, "k--", lw=0.8, label="reference")
    ax.ticklabel_format(axis="y", useOffset=False)


def _length_scale(values: np.ndarray, ref: np.ndarray | None) -> tuple[float, str, float]:
    """(base [m], unit, factor from metres) for a moving length panel: its own unit, and
    the deviation from a base level where the motion is tiny against it (x_A held at
    0.125 mm moving by nanometres), so that the tick labels stay short."""
    whole = float(np.ptp(values))
    base = 0.0
    if whole < SMALL_MOTION * float(np.max(np.abs(values))):
        base = float(ref[0]) if ref is not None else float(np.median(values))
    unit, factor = length_unit(float(np.max(np.abs(values - base))))
    return base, unit, factor


def _flat_text(name: str, means: np.ndarray, spread: float, unit: str) -> str:
    if np.ptp(means) <= ROUNDOFF_RELATIVE * np.max(np.abs(means)):
        at = f"{means[0]:.4g} {unit} throughout"
    else:
        at = f"each line constant, {means.min():.4g} to {means.max():.4g} {unit}"
    extra = f" (peak-to-peak {spread:.1g} {unit})" if spread > 0 else ""
    return f"{name} does not move: {at}{extra}"


def _draw_tool(ax_t: Axes, ax_o: Axes, result: SimulationResult, colors: dict[str, str]) -> None:
    t = result.time
    unit, factor = length_unit(float(np.max(np.abs(result.tool))) if result.tool.size else 0.0)
    for c, controller in enumerate(colors):
        tool = result.tool[c] * factor
        color = colors[controller]
        ax_t.plot(t, tool[:, 0], color=color, lw=1.0, label=f"{controller}: x")
        ax_t.plot(t, tool[:, 1], color=color, lw=1.0, ls=":", label=f"{controller}: y")
        ax_o.plot(tool[:, 0], tool[:, 1], color=color, lw=0.8, label=controller)
    ax_t.set_xlabel("time [s]")
    ax_t.set_ylabel(f"tool point [{unit}]")
    note(ax_t, "solid: x (feed), dotted: y (normal)", "upper right")
    ax_t.grid(True, alpha=0.3)
    ax_o.set_xlabel(f"tool x (feed) [{unit}]")
    ax_o.set_ylabel(f"tool y (normal) [{unit}]")
    ax_o.set_aspect("equal", adjustable="datalim")
    ax_o.grid(True, alpha=0.3)
    for ax in (ax_t, ax_o):
        ax.ticklabel_format(useOffset=False)


def _legend(
    fig: Figure, first: Axes, controllers: tuple[str, ...], colors: dict[str, str], made: bool
) -> None:
    """One legend for every panel: the colours are the same throughout."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=colors[c], lw=1.2) for c in controllers]
    handles.append(Line2D([], [], color="k", ls="--", lw=0.8))
    labels = [*controllers, "reference"]
    if made:
        fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    else:
        first.legend(handles, labels, fontsize=8)
