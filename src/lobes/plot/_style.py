"""Shared plotting helpers: figure creation (object-oriented, no pyplot, no backend switch),
axes validation, unit conversions for labels and on-chart notes."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.units import HZ, RPM

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "LINE_STYLES",
    "RAD_S_TO_HZ",
    "RAD_S_TO_RPM",
    "controller_colors",
    "figure_axes",
    "length_unit",
    "note",
    "runs",
    "side_legends",
    "wrapped_phase",
]

LINE_STYLES: tuple[Any, ...] = ("-", "--", ":", "-.", (0, (7, 2, 1, 2, 1, 2)), (0, (1, 3)))
"""One line style per rotor speed (frf.png, check.png), in order."""

# Label units: divide by the factors of lobes.units.
RAD_S_TO_RPM = 1 / RPM
RAD_S_TO_HZ = 1 / HZ


def figure_axes(
    axes: Any,
    shape: tuple[int, int],
    size: tuple[float, float],
    what: str,
    **subplots: Any,
) -> tuple[Figure, np.ndarray, bool]:
    """The figure and a ``shape`` array of Axes to draw on, and whether it was created here.

    ``axes`` None: a new :class:`matplotlib.figure.Figure` (not registered with pyplot, so it
    never switches or starts a backend; saving picks the Agg canvas by the file format).
    Otherwise the caller's Axes, ``shape[0] * shape[1]`` of them in any nesting, in row order.
    """
    if axes is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=size, layout="constrained")
        grid = fig.subplots(*shape, squeeze=False, **subplots)
        return fig, np.asarray(grid, dtype=object), True
    flat = np.asarray(axes, dtype=object).ravel()
    if flat.size != shape[0] * shape[1]:
        raise ValueError(f"{what} needs {shape[0] * shape[1]} Axes ({shape[0]}×{shape[1]})")
    fig = flat[0].figure
    while fig.figure is not fig:  # an Axes in a SubFigure: return the root Figure
        fig = fig.figure
    return fig, flat.reshape(shape), False


def controller_colors(names: Iterable[str]) -> dict[str, str]:
    """One colour per controller name, in first-seen order, the same in every panel."""
    return {name: f"C{i % 10}" for i, name in enumerate(dict.fromkeys(names))}


def length_unit(peak_m: float) -> tuple[str, float]:
    """A length unit for values up to ``peak_m`` [m] that keeps tick labels short:
    (name, factor from metres)."""
    if peak_m >= 1e-5:
        return "mm", 1e3
    if peak_m >= 1e-8:
        return "µm", 1e6
    return "nm", 1e9


def note(ax: Axes, text: str, loc: str = "center", width: int = 64) -> None:
    """A boxed note on ``ax`` in axes coordinates: why a panel shows less than expected.

    Lines are filled to ``width`` characters; the note stays out of the layout engine's
    reckoning, so it never shrinks the panels.
    """
    import textwrap

    text = "\n".join(textwrap.fill(line, width) for line in text.splitlines())
    x, y, ha, va = {
        "center": (0.5, 0.5, "center", "center"),
        "upper right": (0.98, 0.96, "right", "top"),
        "lower right": (0.98, 0.04, "right", "bottom"),
        "upper left": (0.02, 0.96, "left", "top"),
        "lower left": (0.02, 0.04, "left", "bottom"),
        "lower center": (0.5, 0.04, "center", "bottom"),
        "upper center": (0.5, 0.96, "center", "top"),
    }[loc]
    ax.text(
        x,
        y,
        text,
        transform=ax.transAxes,
        ha=ha,
        va=va,
        multialignment="left",
        fontsize=8,
        in_layout=False,
        bbox={"boxstyle": "round", "facecolor": "white", "edgecolor": "0.6", "alpha": 0.9},
        zorder=10,
    )


def runs(mask: Sequence[bool] | np.ndarray) -> list[tuple[int, int]]:
    """Index ranges ``[start, stop]`` (inclusive) of the True runs of a 1-D mask."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(m.astype(np.int8)))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def wrapped_phase(x: np.ndarray, unwrapped: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A phase curve [deg] against ``x`` in (−360, 0]: shifted whole by turns where it fits
    there, else wrapped, with a NaN where it wraps so that no vertical line joins the two
    ends of a turn."""
    shift = -360.0 * np.ceil(np.max(unwrapped) / 360.0)  # its maximum into (−360, 0]
    y = unwrapped + shift
    if np.min(y) > -360.0:
        return x, y
    y = -np.mod(-y, 360.0)  # in (−360, 0]
    breaks = np.flatnonzero(np.abs(np.diff(y)) > 180.0) + 1
    return np.insert(x.astype(float), breaks, np.nan), np.insert(y, breaks, np.nan)


def side_legends(
    fig: Figure,
    grid: Any,
    entries: Sequence[tuple[Sequence[Any], Sequence[str], str | None]],
    made: bool,
) -> None:
    """One legend per ``(handles, labels, title)`` entry beside the panels: outside the
    figure's right edge on a figure made here (``made``), else beside the last column of
    ``grid``'s rows (the caller's Axes), one row per entry."""
    for n, (handles, labels, title) in enumerate(entries):
        kw: dict[str, Any] = {"fontsize": 8, "title": title, "title_fontsize": 8}
        if made:
            kw["loc"] = "outside right upper" if n == 0 else "outside right lower"
            fig.legend(handles, labels, **kw)
        else:
            grid[n, -1].legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), **kw)
