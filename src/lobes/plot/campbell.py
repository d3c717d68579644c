"""The Campbell diagram: closed-loop whirl frequency and damping against rotor speed."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.plot._style import RAD_S_TO_HZ, RAD_S_TO_RPM, figure_axes, note, runs

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from lobes.amb.modes import Campbell

__all__ = ["campbell_figure"]

# lobes.amb.spindle counts a root as a whirl mode when Im λ > 0 and ζ < 0.99.
_MODE_DAMPING_LIMIT = 0.99
_WHIRLS = (("forward", "^", "C3"), ("backward", "v", "C0"))


def campbell_figure(
    campbells: list[tuple[str, Campbell]], *, axes: Any = None, title: str | None = None
) -> Figure:
    """Whirl frequency [Hz] and damping ratio [-] against rotor speed [rpm], one column per
    controller; forward whirl ▲, backward ▼; the synchronous line 1× dotted.

    axes : 2×n Axes (frequency row, damping row; one column per controller), or None for a
           new Figure with shared x-axes (no pyplot, no backend change). Returns the Figure.
    The frequency axis is scaled to the modes, not to the 1× line. Speeds with fewer modes
    than the others (roots there over-damped, ζ ≥ 0.99, so no whirl) are shaded and noted.
    """
    n = len(campbells)
    fig, grid, made = figure_axes(axes, (2, n), (5.5 * n, 7), "campbell_figure", sharex=True)
    if made:
        for ax in grid[0, 1:]:
            ax.sharey(grid[0, 0])
    hz_top = max(
        (float(np.nanmax(cb.frequency)) for _, cb in campbells if np.isfinite(cb.frequency).any()),
        default=0.0,
    )
    for col, (name, cb) in enumerate(campbells):
        _draw_column(grid[:, col], name, cb)
        if hz_top > 0:
            grid[0, col].set_ylim(0, 1.15 * hz_top * RAD_S_TO_HZ)
    if made:
        fig.suptitle(title or "Campbell diagram: closed-loop whirl modes")
        handles, labels = grid[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    else:
        grid[0, 0].legend(fontsize=8)
    return fig


def _draw_column(column: np.ndarray, name: str, cb: Campbell) -> None:
    ax_f, ax_z = column
    rpm = cb.rotor_speed * RAD_S_TO_RPM
    grid_rpm = np.broadcast_to(rpm[:, None], cb.frequency.shape)
    hz = cb.frequency * RAD_S_TO_HZ
    for whirl, marker, color in _WHIRLS:
        sel = cb.whirl == whirl
        ax_f.scatter(grid_rpm[sel], hz[sel], marker=marker, s=12, color=color, label=whirl)
        ax_z.scatter(grid_rpm[sel], cb.damping_ratio[sel], marker=marker, s=12, color=color)
    if rpm.size:
        ax_f.plot([0, rpm[-1]], [0, rpm[-1] / 60], ls=":", color="gray", label="1× rotor speed")
    _mark_missing(ax_f, ax_z, rpm, np.isfinite(cb.frequency).sum(axis=1), cb.max_frequency)
    ax_f.set_title(name)
    ax_f.set_ylabel("whirl frequency [Hz]")
    ax_z.set_ylabel("damping ratio [-]")
    ax_z.set_xlabel("rotor speed [rpm]")
    for ax in column:
        ax.grid(True, alpha=0.3)


def _mark_missing(
    ax_f: Axes, ax_z: Axes, rpm: np.ndarray, count: np.ndarray, band: float = np.inf
) -> None:
    """Shade the speeds with fewer whirl modes than the most found, and say why (``band``
    [rad/s]: the flexible rotor's model band, above which modes are left out)."""
    if not count.size or count.min() == count.max():
        return
    spans = []
    for a, b in runs(count < count.max()):
        lo = rpm[a] if a == 0 else 0.5 * (rpm[a - 1] + rpm[a])
        hi = rpm[b] if b == rpm.size - 1 else 0.5 * (rpm[b] + rpm[b + 1])
        for ax in (ax_f, ax_z):
            ax.axvspan(lo, hi, color="0.5", alpha=0.15, lw=0)
        spans.append(f"{rpm[a]:.0f}–{rpm[b]:.0f} rpm" if b > a else f"{rpm[a]:.0f} rpm")
    ax_z.axhline(_MODE_DAMPING_LIMIT, color="0.4", ls="--", lw=0.8)
    fewer = "no whirl mode" if count.min() == 0 else "fewer whirl modes"
    note(
        ax_f,
        f"{', '.join(spans)} (shaded): {fewer}. The roots there are over-damped "
        f"(real, or ζ ≥ {_MODE_DAMPING_LIMIT:g}, dashed below): they do not whirl"
        + (
            f"; or a mode crossed {band * RAD_S_TO_HZ:.4g} Hz, the top of the flexible "
            "rotor's model band."
            if np.isfinite(band)
            else "."
        ),
        "upper left",
        width=40,
    )
