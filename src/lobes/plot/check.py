"""check.png: the AMB loop per bearing axis, output sensitivity against the ISO 14839-3 zones
and the closed-loop transfer (magnitude and phase), per controller and reported rotor speed."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.plot._style import (
    LINE_STYLES,
    RAD_S_TO_HZ,
    RAD_S_TO_RPM,
    controller_colors,
    figure_axes,
    side_legends,
    wrapped_phase,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from lobes.reports import CheckCurves

__all__ = ["check_figure"]

_AXES = ("xA", "xB", "yA", "yB")


def check_figure(curves: CheckCurves, *, axes: Any = None) -> Figure:
    """|S_o| [-] with the ISO 14839-3 zone limits, and the closed-loop transfer T_o = 1 − S_o
    (magnitude [-] and phase [deg] in (−360°, 0]) against frequency [Hz], one column per
    bearing axis (xA, xB, yA, yB): one colour per controller, one line style per rotor speed.

    axes : 3×4 Axes (sensitivity, closed-loop magnitude and phase rows), or None for a new
           Figure with shared frequency axes (no pyplot, no backend change). Returns the
           Figure drawn on.
    """
    fig, grid, made = figure_axes(axes, (3, 4), (14, 9), "check_figure", sharex=True)
    hz = curves.frequency * RAD_S_TO_HZ
    colors = controller_colors(curves.controllers)
    rpm = curves.rotor_speed * RAD_S_TO_RPM
    phase = np.degrees(np.unwrap(np.angle(curves.closed_loop), axis=2))
    for c, controller in enumerate(curves.controllers):
        for k in range(rpm.size):
            style = {
                "color": colors[controller],
                "ls": LINE_STYLES[k % len(LINE_STYLES)],
                "lw": 1.2,
            }
            for j in range(4):
                grid[0, j].plot(hz, curves.sensitivity[c, k, :, j], **style)
                grid[1, j].plot(hz, np.abs(curves.closed_loop[c, k, :, j]), **style)
                grid[2, j].plot(*wrapped_phase(hz, phase[c, k, :, j]), **style)
    top = float(np.nanmax(curves.sensitivity, initial=0.0))
    for j, name in enumerate(_AXES):
        _style_column(grid[:, j], name, curves.zone_limits, top)
    grid[0, 0].set_ylabel("output sensitivity |S_o| [-]")
    grid[1, 0].set_ylabel("closed loop |T_o| = |1 − S_o| [-]")
    grid[2, 0].set_ylabel("closed-loop phase [deg]")
    if made:
        fig.suptitle(f"{curves.name}: AMB loop per bearing axis")
    _legends(fig, grid, curves.controllers, colors, rpm, made)
    return fig


def _style_column(
    column: np.ndarray, name: str, limits: tuple[float, float, float], top: float
) -> None:
    from matplotlib.ticker import MaxNLocator

    ax_s, ax_t, ax_p = column
    ax_s.set_title(name)
    for bound, zones in zip(limits, ("A/B", "B/C", "C/D"), strict=True):
        ax_s.axhline(bound, color="0.45", lw=0.8, ls="--", zorder=1)
        ax_s.annotate(
            f"zones {zones}: {bound:g}",
            (0.01, bound),
            xycoords=("axes fraction", "data"),
            xytext=(0, 2),
            textcoords="offset points",
            fontsize=7,
            color="0.35",
        )
    ax_s.set_ylim(0, 1.1 * max(top, limits[2]))
    ax_t.set_yscale("log")
    ax_p.yaxis.set_major_locator(MaxNLocator(nbins=7, steps=[1, 1.8, 4.5, 9, 10]))
    for ax in column:
        ax.set_xscale("log")
        ax.grid(True, alpha=0.3)
    ax_p.set_xlabel("frequency [Hz]")


def _legends(
    fig: Figure,
    grid: np.ndarray,
    controllers: tuple[str, ...],
    colors: dict[str, str],
    rpm: np.ndarray,
    made: bool,
) -> None:
    """Beside the panels: the colour of each controller, the line style of each speed."""
    from matplotlib.lines import Line2D

    entries = [
        (
            [Line2D([], [], color=colors[c], lw=2.0) for c in controllers],
            list(controllers),
            "controller",
        ),
        (
            [
                Line2D([], [], color="0.2", lw=1.2, ls=LINE_STYLES[k % len(LINE_STYLES)])
                for k in range(rpm.size)
            ],
            [f"{r:g}" for r in rpm],
            "rotor speed [rpm]",
        ),
    ]
    side_legends(fig, grid, entries, made)
