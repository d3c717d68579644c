"""The tool-point FRF figure: magnitude and unwrapped phase of the four milling-frame terms."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.plot._style import RAD_S_TO_HZ, controller_colors, figure_axes, note

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from lobes.stability.results import FrfResult

__all__ = ["LOG_FREQUENCY_SPAN", "ZERO_RELATIVE", "frf_figure"]

ZERO_RELATIVE = 1e-9
"""A term whose largest |G_ij| is below this fraction of its case's largest term is round-off
(the cross terms of a symmetric rotor at rest, ~1e-21 m/N against ~1e-6 m/N) and not drawn."""

LOG_FREQUENCY_SPAN = 30.0
"""A frequency grid spanning more than this factor is drawn on a log axis (Li & Zeng's (2023)
loop has a mode at 1 Hz on a 5–2000 Hz grid)."""

_TERMS = ((0, 0, "xx"), (0, 1, "xy"), (1, 0, "yx"), (1, 1, "yy"))
_STYLES: tuple[Any, ...] = ("-", "--", ":", "-.", (0, (7, 2, 1, 2, 1, 2)), (0, (1, 3)))


def frf_figure(frf: FrfResult, *, axes: Any = None) -> Figure:
    """Magnitude [m/N] and unwrapped phase [deg] of G_xx, G_xy, G_yx, G_yy against
    frequency [Hz]: one colour per controller, one line style per rotor speed.

    axes : 2×4 Axes (magnitude row, phase row; columns xx, xy, yx, yy), or None for a new
           Figure (no pyplot, no backend change). Returns the Figure drawn on.
    Terms that are numerically zero (:data:`ZERO_RELATIVE`) are left out and named on the
    panel; the frequency axis is logarithmic when the grid spans more than
    :data:`LOG_FREQUENCY_SPAN`.
    """
    fig, grid, made = figure_axes(axes, (2, 4), (13, 7), "frf_figure", sharex=True)
    hz = frf.frequency * RAD_S_TO_HZ
    colors = controller_colors(c for c, _ in frf.cases)
    speeds = list(dict.fromkeys(s for _, s in frf.cases))
    mag = np.abs(frf.frf)  # (n_case, n_freq, 2, 2)
    top = mag.max(axis=(1, 2, 3))
    shown = mag.max(axis=1) > ZERO_RELATIVE * top[:, None, None]  # (n_case, 2, 2)
    phase = np.degrees(np.unwrap(np.angle(frf.frf), axis=1))
    handles: dict[str, Any] = {}
    for c, (controller, speed) in enumerate(frf.cases):
        label = _case_label(controller, speed, frf.name)
        style = {
            "color": colors[controller],
            "ls": _STYLES[speeds.index(speed) % len(_STYLES)],
            "lw": 1.2,
        }
        for col, (i, j, _) in enumerate(_TERMS):
            if not shown[c, i, j]:
                continue
            (line,) = grid[0, col].plot(hz, mag[c, :, i, j], label=label, **style)
            grid[1, col].plot(hz, phase[c, :, i, j], **style)
            handles.setdefault(label, line)
    log_x = hz[0] > 0 and hz[-1] / hz[0] > LOG_FREQUENCY_SPAN
    for col, (i, j, name) in enumerate(_TERMS):
        _style_column(grid[:, col], name, frf, shown[:, i, j], log_x)
    grid[0, 0].set_ylabel("magnitude [m/N]")
    grid[1, 0].set_ylabel("phase, unwrapped [deg]")
    if list(handles) == [frf.name]:
        handles = {}  # one unnamed case: the title names it
    if made:
        fig.suptitle(f"{frf.name}: tool-point FRF (milling frame)")
    if made and handles:
        fig.legend(
            list(handles.values()),
            list(handles),
            loc="outside lower center",
            ncol=min(len(handles), 4),
            fontsize=8,
        )
    elif handles:
        grid[0, -1].legend(
            list(handles.values()),
            list(handles),
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
            fontsize=7,
        )
    return fig


def _case_label(controller: str, speed: str, name: str) -> str:
    parts = [controller] if controller else []
    if speed:
        parts.append(f"{speed} rpm")
    return ", ".join(parts) or name


def _left_out(cases: tuple[tuple[str, str], ...], shown: np.ndarray) -> str:
    """The cases not drawn, short: a rotor speed alone when every controller is left out."""
    speeds = dict.fromkeys(s for _, s in cases)
    parts = []
    for speed in speeds:
        at = [c for (c, s), on in zip(cases, shown, strict=True) if s == speed and not on]
        every = len(at) == sum(s == speed for _, s in cases)
        rpm = f"{speed} rpm" if speed else ""
        if every and rpm:
            parts.append(rpm)
        else:
            parts += [", ".join(p for p in (c, rpm) if p) for c in at]
    return "; ".join(parts)


def _style_column(
    column: np.ndarray, name: str, frf: FrfResult, shown: np.ndarray, log_x: bool
) -> None:
    from matplotlib.ticker import MaxNLocator

    ax_mag, ax_phase = column
    left_out = _left_out(frf.cases, shown)
    if not shown.any():
        ax_mag.set_title(f"G{name}")
        note(ax_mag, f"numerically zero in every case (< {ZERO_RELATIVE:g} of the largest term)")
        for ax in column:
            ax.set_yticks([])
    else:
        ax_mag.set_yscale("log")
        # Phase ticks at multiples of 45°/90°/180°, whatever the unwrapped range.
        ax_phase.yaxis.set_major_locator(MaxNLocator(nbins=7, steps=[1, 1.8, 4.5, 9, 10]))
        if left_out:
            ax_mag.set_title(f"G{name}\nnot drawn, numerically zero: {left_out}", fontsize=9)
        else:
            ax_mag.set_title(f"G{name}")
    if log_x:
        ax_mag.set_xscale("log")
        ax_phase.set_xscale("log")
    ax_phase.set_xlabel("frequency [Hz]")
    for ax in column:
        ax.grid(True, alpha=0.3)
