"""The tool-point FRF figure: magnitude, phase and real part of the four milling-frame terms."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.plot._style import (
    LINE_STYLES,
    RAD_S_TO_HZ,
    controller_colors,
    figure_axes,
    length_unit,
    note,
    side_legends,
    wrapped_phase,
)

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

_ZERO_TEXT = f"{ZERO_RELATIVE:g}".replace("e-0", "e-")
_TERMS = ((0, 0, "xx"), (0, 1, "xy"), (1, 0, "yx"), (1, 1, "yy"))
_STYLES = LINE_STYLES


def frf_figure(frf: FrfResult, *, axes: Any = None) -> Figure:
    """Magnitude [m/N], phase [deg] in (−360°, 0] and real part [m/N] of G_xx, G_xy, G_yx,
    G_yy against frequency [Hz]: one colour per controller, one line style per rotor speed.

    axes : 3×4 Axes (magnitude, phase and real-part rows; columns xx, xy, yx, yy), or None
           for a new Figure (no pyplot, no backend change). Returns the Figure drawn on.
    Terms that are numerically zero (:data:`ZERO_RELATIVE`) are left out and a sentence on
    the panel says so; the frequency axis is logarithmic when the grid spans more than
    :data:`LOG_FREQUENCY_SPAN`. A phase curve spanning a full turn is wrapped, broken
    where it wraps. The real part is what the zero-order limit reads: its negative minimum
    sets the limit (1 DOF: ``b = −1/(2 Ks N* min Re G)``, Altintas & Budak 1995).
    """
    fig, grid, made = figure_axes(axes, (3, 4), (14, 9.5), "frf_figure", sharex=True)
    hz = frf.frequency * RAD_S_TO_HZ
    colors = controller_colors(c for c, _ in frf.cases)
    speeds = list(dict.fromkeys(s for _, s in frf.cases))
    mag = np.abs(frf.frf)  # (n_case, n_freq, 2, 2)
    top = mag.max(axis=(1, 2, 3))
    shown = mag.max(axis=1) > ZERO_RELATIVE * top[:, None, None]  # (n_case, 2, 2)
    phase = np.degrees(np.unwrap(np.angle(frf.frf), axis=1))
    re_unit, re_factor = length_unit(float(np.max(np.abs(frf.frf.real), initial=0.0)))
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
            grid[0, col].plot(hz, mag[c, :, i, j], label=label, **style)
            grid[1, col].plot(*wrapped_phase(hz, phase[c, :, i, j]), **style)
            grid[2, col].plot(hz, frf.frf[c, :, i, j].real * re_factor, **style)
    log_x = hz[0] > 0 and hz[-1] / hz[0] > LOG_FREQUENCY_SPAN
    for col, (i, j, name) in enumerate(_TERMS):
        _style_column(grid[:, col], name, log_x, bool(shown[:, i, j].any()))
    _note_round_off(grid[0], frf, shown)
    grid[0, 0].set_ylabel("magnitude [m/N]")
    grid[1, 0].set_ylabel("phase [deg]")
    grid[2, 0].set_ylabel(f"real part [{re_unit}/N]\nits negative minimum sets the limit")
    if made:
        fig.suptitle(f"{frf.name}: tool-point FRF (milling frame)")
    _legends(fig, grid, frf, colors, speeds, made)
    return fig


def _case_label(controller: str, speed: str, name: str) -> str:
    parts = [controller] if controller else []
    if speed:
        parts.append(f"{speed} rpm")
    return ", ".join(parts) or name


def _legends(
    fig: Figure,
    grid: np.ndarray,
    frf: FrfResult,
    colors: dict[str, str],
    speeds: list[str],
    made: bool,
) -> None:
    """Two legends beside the panels: the colour of each controller, the line style of
    each rotor speed (none for a lone unnamed case)."""
    from matplotlib.lines import Line2D

    named = [c for c in colors if c]
    amb = any(c for c, _ in frf.cases) and not set(named) <= {"measured", "fitted"}
    entries = []
    if named:
        handles = [Line2D([], [], color=colors[c], lw=2.0) for c in named]
        entries.append((handles, named, "controller" if amb else None))
    if any(speeds):
        handles = [
            Line2D([], [], color="0.2", lw=1.2, ls=_STYLES[k % len(_STYLES)])
            for k in range(len(speeds))
        ]
        entries.append((handles, [s or "—" for s in speeds], "rotor speed [rpm]"))
    side_legends(fig, grid, entries, made)


def _zero_text(frf: FrfResult, shown: np.ndarray, terms: list[str]) -> str:
    """A sentence for the terms ``terms`` left out of some cases: which, where, and why
    (the cross terms of an AMB rotor at rest: no gyroscopic coupling yet)."""
    speeds = {s for _, s in frf.cases}
    if shown.any():
        where = f"at {_left_out(frf.cases, shown)}"
    elif len(speeds) == 1 and "" not in speeds:
        where = f"at {next(iter(speeds))} rpm"
    else:
        where = "in every case"
    names = ", ".join(f"G{t}" for t in terms[:-1]) + (" and " if len(terms) > 1 else "")
    names += f"G{terms[-1]}"
    verb = "are" if len(terms) > 1 else "is"
    text = (
        f"{names} {verb} zero to round-off {where} (below {_ZERO_TEXT} of the "
        "case's largest term), so not drawn" + (" there" if shown.any() else "")
    )
    at_rest = [s == "0" and bool(c) and not on for (c, s), on in zip(frf.cases, shown, strict=True)]
    if any(at_rest) and sum(at_rest) == int((~shown).sum()):
        text += ": at rest no gyroscopic coupling joins x and y"
    return text + "."


def _note_round_off(row: np.ndarray, frf: FrfResult, shown: np.ndarray) -> None:
    """One sentence per group of left-out terms, on the first panel of the group (xy and
    yx left out alike share one)."""
    groups: dict[tuple[bool, ...], list[int]] = {}
    for col, (i, j, _) in enumerate(_TERMS):
        on = shown[:, i, j]
        if on.all():
            continue
        groups.setdefault(tuple(on.tolist()), []).append(col)
    for on_key, cols in groups.items():
        on = np.array(on_key)
        terms = [_TERMS[c][2] for c in cols]
        text = _zero_text(frf, on, terms)
        if not on.any():  # empty panels: the sentence in the first, a pointer in the others
            for col in cols:
                note(row[col], text if col == cols[0] else f"see G{terms[0]}", width=28)
            continue
        # Room below the lowest line for the sentence: the lines keep the top 60%.
        ax = row[cols[0]]
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo * (hi / lo) ** -0.65, hi)
        note(ax, text, "lower center", width=34)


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


def _style_column(column: np.ndarray, name: str, log_x: bool, any_shown: bool) -> None:
    from matplotlib.ticker import MaxNLocator

    ax_mag, ax_phase, ax_re = column
    ax_mag.set_title(f"G{name}")
    if not any_shown:
        for ax in column:
            ax.set_yticks([])
    else:
        ax_mag.set_yscale("log")
        # Phase ticks at multiples of 45°/90°, whatever the range.
        ax_phase.yaxis.set_major_locator(MaxNLocator(nbins=7, steps=[1, 1.8, 4.5, 9, 10]))
        ax_re.axhline(0.0, color="0.5", lw=0.6)
    for ax in column:
        if log_x:
            ax.set_xscale("log")
        ax.grid(True, alpha=0.3)
    ax_re.set_xlabel("frequency [Hz]")
