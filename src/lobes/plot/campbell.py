"""The Campbell diagram: closed-loop whirl frequency and damping against rotor speed."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.plot._style import RAD_S_TO_HZ, RAD_S_TO_RPM, figure_axes, note, runs

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from lobes.amb.modes import Campbell

__all__ = ["DAMPING_MIN_SPAN", "campbell_figure"]

# lobes.amb.spindle counts a root as a whirl mode when Im λ > 0 and ζ < 0.99.
_MODE_DAMPING_LIMIT = 0.99
# Triangles standing on (forward) and hanging from (backward) their point: a forward and
# a backward mode at one frequency make a two-coloured diamond, not an hourglass.
_UP = [(-1.0, 0.0), (1.0, 0.0), (0.0, 1.7), (-1.0, 0.0)]  # base on the marker's point
_DOWN = [(x, -y) for x, y in _UP]
_WHIRLS: tuple[tuple[str, Any, str], ...] = (("forward", _UP, "C3"), ("backward", _DOWN, "C0"))
_MARKER_SIZE = 5.0

DAMPING_MIN_SPAN = 0.05
"""The damping axis spans at least this much [-] from 0 (or from the least damping if it
is negative), so that a 1% change does not fill the panel."""


def campbell_figure(
    campbells: list[tuple[str, Campbell]], *, axes: Any = None, title: str | None = None
) -> Figure:
    """Whirl frequency [Hz] and damping ratio [-] against rotor speed [rpm], one column per
    controller; forward whirl ▲ (standing on its point), backward ▼ (hanging from it),
    hollow for the roots of the bending class of a flexible rotor; the
    synchronous line 1× dotted and, where the diagram carries the cutter's teeth N, the
    tooth-passing line N× dashed; the damping axis from 0 (:data:`DAMPING_MIN_SPAN`).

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
        # at most three entries a row per column: a flexible rotor's six fit one column
        ncol = min(len(labels), 3 * n)
        fig.legend(handles, labels, loc="outside lower center", ncol=ncol, fontsize=8)
    else:
        grid[0, 0].legend(fontsize=8)
    return fig


def _draw_column(column: np.ndarray, name: str, cb: Campbell) -> None:
    ax_f, ax_z = column
    rpm = cb.rotor_speed * RAD_S_TO_RPM
    grid_rpm = np.broadcast_to(rpm[:, None], cb.frequency.shape)
    hz = cb.frequency * RAD_S_TO_HZ
    bending = np.zeros(hz.shape, dtype=bool) if cb.bending is None else cb.bending
    for whirl, marker, color in _WHIRLS:
        for cls, label, fill in ((~bending, whirl, color), (bending, f"{whirl}, bending", "none")):
            sel = (cb.whirl == whirl) & cls
            if fill == "none" and not sel.any():
                continue  # a rigid rotor, or no bending root drawn: no legend entry
            style = {
                "ls": "none", "marker": marker, "ms": _MARKER_SIZE, "color": color, "mfc": fill,
            }  # fmt: skip
            ax_f.plot(grid_rpm[sel], hz[sel], label=label, **style)
            ax_z.plot(grid_rpm[sel], cb.damping_ratio[sel], **style)
    if rpm.size:
        top = rpm[-1] / 60  # [Hz] at the top speed, 1×
        ax_f.plot([0, rpm[-1]], [0, top], ls=":", color="gray", label="1× rotor speed")
        if cb.teeth:
            ax_f.plot(
                [0, rpm[-1]],
                [0, cb.teeth * top],
                ls="--",
                lw=1.0,
                color="0.35",
                label=f"{cb.teeth}× rotor speed (tooth passing)",
            )
    _mark_missing(ax_f, ax_z, rpm, np.isfinite(cb.frequency).sum(axis=1), cb.max_frequency)
    _damping_limits(ax_z, cb.damping_ratio)
    ax_f.set_title(name)
    ax_f.set_ylabel("whirl frequency [Hz]")
    ax_z.set_ylabel("damping ratio [-]")
    ax_z.set_xlabel("rotor speed [rpm]")
    for ax in column:
        ax.grid(True, alpha=0.3)


def _damping_limits(ax: Axes, zeta: np.ndarray) -> None:
    """From 0 (or the least damping, if negative) to a little above the most, spanning at
    least :data:`DAMPING_MIN_SPAN`; not far above 1 when the modes are near it."""
    finite = zeta[np.isfinite(zeta)]
    if not finite.size:
        return
    lo = min(0.0, float(finite.min()))
    hi = float(finite.max())
    top = max(hi + 0.1 * (hi - lo), lo + DAMPING_MIN_SPAN)
    if hi <= 1.0:
        top = min(top, max(1.05, lo + DAMPING_MIN_SPAN))
    ax.set_ylim(lo, top)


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
