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

__all__ = [
    "ACTIVE_FRACTION",
    "FLAT_RELATIVE",
    "ROUNDOFF_RELATIVE",
    "SETTLED_RELATIVE",
    "SMALL_MOTION",
    "plot_simulation",
]

FLAT_RELATIVE = 1e-6
"""A displacement panel whose peak-to-peak is below this fraction of the largest panel's
does not move: it is noted, not drawn."""

ROUNDOFF_RELATIVE = 1e-9
"""A panel whose peak-to-peak is below this fraction of its own level is round-off: flat."""

SMALL_MOTION = 1e-2
"""A length panel moving by less than this fraction of its level shows the deviation."""

_AXES = ("x_A", "x_B", "y_A", "y_B", "z")


ACTIVE_FRACTION = 0.5
"""Where every line is flat (within :data:`SETTLED_RELATIVE`) for more than this fraction
of the run, the time axis shows only the active part, with a margin."""

SETTLED_RELATIVE = 1e-2
"""A line counts as settled where it stays within this fraction of its peak-to-peak of its
first (before) or last (after) value."""

# Per controller: the first widest and lowest, later ones narrower on top, so that
# identical traces (two controllers placing the same poles) both show.
_WIDTHS = (2.6, 1.6, 0.9, 0.6)


def plot_simulation(result: SimulationResult, title: str = "", *, axes: Any = None) -> Figure:
    """The axis panels that move (of x_A, x_B, y_A, y_B, z) and the coil current i_xA
    against time [s]; for the start-up scenario also the tool point's x, y (milling frame)
    and its orbit (equal axes). Axes that do not move (:data:`FLAT_RELATIVE`,
    :data:`ROUNDOFF_RELATIVE`) are named together in one note in a panel of their own.

    axes : the Axes to draw on, in row order: as many as this function puts on a new
           Figure for the same result (two columns), or None for a new Figure with shared
           time axes (no pyplot, no backend change). Returns the Figure drawn on.
    Each panel picks its length unit (mm, µm, nm). Where the run is flat for most of its
    time (:data:`ACTIVE_FRACTION`), the time axis shows the active part and says so.
    Controllers are drawn widest first, so that one trace does not hide another.
    """
    startup = result.scenario == "startup"
    colors = controller_colors(result.controllers)
    t = result.time
    signals = [result.displacement[:, :, j] for j in range(4)] + [result.axial]
    largest = max(_ptp(s, result.reference[:, j]) for j, s in enumerate(signals))
    flat = [_flat(s, result.reference[:, j], largest) for j, s in enumerate(signals)]
    moving = [j for j in range(5) if not flat[j]]
    n_top = len(moving) + 1 + int(not all(not f for f in flat))  # the current, the note
    n_top += n_top % 2
    n_rows = n_top // 2 + int(startup)
    fig, grid, made = figure_axes(axes, (n_rows, 2), (11, 2.7 * n_rows), "plot_simulation")
    panels = list(grid.ravel())
    timed = panels[: len(moving) + 1] + (panels[-2:-1] if startup else [])
    if made:
        for ax in timed[1:]:
            ax.sharex(timed[0])
    for ax, j in zip(panels, moving, strict=False):
        _draw_signal(ax, t, signals[j], result.reference[:, j], _AXES[j], colors, largest)
    _draw_signal(panels[len(moving)], t, result.current[:, :, 0], None, "i_xA", colors, None)
    still = [j for j in range(5) if flat[j]]
    for ax in panels[len(moving) + 1 : n_top]:
        ax.set_axis_off()
    if still:
        lines = []
        for j in still:
            v = np.vstack([signals[j], result.reference[None, :, j]]) * 1e3  # [mm]
            lines.append(_flat_text(_AXES[j], v.mean(axis=1), np.ptp(v, axis=1).max(), "mm"))
        note(panels[len(moving) + 1], "\n".join(lines), width=60)
    if startup:
        _draw_tool(panels[-2], panels[-1], result, colors)
    window = _active_window(result, startup)
    if window is not None:
        lo, hi = window
        for ax in timed:
            ax.set_xlim(lo, hi)
            ax.set_xlabel(
                f"time [s]: {lo:.3g}–{hi:.3g} s of {t[0]:.3g}–{t[-1]:.3g} s shown, flat outside"
            )
    if made:
        rpm = result.rotor_speed * RAD_S_TO_RPM
        head = title or f"{result.scenario} response"
        fig.suptitle(f"{head} ({rpm:g} rpm, {result.sample_rate / 1e3:g} kHz sampling)")
    _legend(fig, panels[0], result.controllers, colors, made)
    return fig


def _style(c: int, color: str) -> dict[str, Any]:
    """Line style of controller ``c`` (see :data:`_WIDTHS`)."""
    return {"color": color, "lw": _WIDTHS[min(c, len(_WIDTHS) - 1)], "zorder": 2 + c, "alpha": 0.9}


def _active_window(result: SimulationResult, startup: bool) -> tuple[float, float] | None:
    """The time span [s] where something happens, with a margin, or None when that is
    most of the run (:data:`ACTIVE_FRACTION`)."""
    t = result.time
    if t.size < 3:
        return None
    lines = [result.displacement[:, :, j] for j in range(4)] + [result.axial]
    lines += [result.current[:, :, 0], result.reference.T]
    if startup:
        lines += [result.tool[:, :, 0], result.tool[:, :, 1]]
    y = np.vstack(lines)  # (n_line, n)
    tol = SETTLED_RELATIVE * np.ptp(y, axis=1, keepdims=True)
    moves = tol[:, 0] > 0
    if not moves.any():
        return None
    y, tol = y[moves], tol[moves]
    left = np.abs(y - y[:, :1]) > tol
    right = np.abs(y - y[:, -1:]) > tol
    i0 = int(np.argmax(left.any(axis=0)))
    i1 = t.size - 1 - int(np.argmax(right.any(axis=0)[::-1]))
    span, whole = t[i1] - t[i0], t[-1] - t[0]
    if span >= ACTIVE_FRACTION * whole:
        return None
    margin = 0.15 * span + 0.01 * whole
    lo = t[0] if t[i0] - margin <= t[0] + 0.05 * whole else t[i0] - margin
    return float(lo), float(min(t[-1], t[i1] + margin))


def _ptp(y: np.ndarray, ref: np.ndarray | None) -> float:
    """The largest peak-to-peak of any line of a panel."""
    values = y if ref is None else np.vstack([y, ref[None]])
    return float(np.ptp(values, axis=1).max()) if values.size else 0.0


def _flat(y: np.ndarray, ref: np.ndarray, largest: float) -> bool:
    """Every line (each controller, the reference) is constant to round-off or moves by a
    negligible fraction of the largest panel."""
    values = np.vstack([y, ref[None]])
    spread = np.ptp(values, axis=1)
    level = np.max(np.abs(values), axis=1)
    return bool(np.all(spread <= np.maximum(ROUNDOFF_RELATIVE * level, FLAT_RELATIVE * largest)))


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
    if largest is not None:
        base, unit, factor = _length_scale(values, ref)
        ax.set_ylabel(f"{name} − {base * 1e3:.4g} mm [{unit}]" if base else f"{name} [{unit}]")
        y = y - base
        ref = None if ref is None else ref - base
    else:
        unit, factor = "A", 1.0
        ax.set_ylabel(f"{name} [{unit}]")
    ax.set_xlabel("time [s]")
    ax.grid(True, alpha=0.3)
    for c, controller in enumerate(colors):
        ax.plot(t, y[c] * factor, label=controller, **_style(c, colors[controller]))
    if ref is not None:
        ax.plot(t, ref * factor, "k--", lw=0.8, label="reference", zorder=10)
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
        style = _style(c, color)
        ax_t.plot(t, tool[:, 0], label=f"{controller}: x", **style)
        ax_t.plot(t, tool[:, 1], ls=":", label=f"{controller}: y", **style)
        ax_o.plot(tool[:, 0], tool[:, 1], label=controller, **{**style, "lw": style["lw"] * 0.7})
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

    handles = [Line2D([], [], **_style(i, colors[c])) for i, c in enumerate(controllers)]
    handles.append(Line2D([], [], color="k", ls="--", lw=0.8))
    labels = [*controllers, "reference"]
    if made:
        fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    else:
        first.legend(handles, labels, fontsize=8)
