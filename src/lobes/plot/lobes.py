"""The stability-lobe chart of a sweep: lobes and boundaries [mm] against spindle speed [rpm]."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.plot._style import RAD_S_TO_HZ, RAD_S_TO_RPM, figure_axes, note
from lobes.stability.results import METHOD_TITLES, case_speed_text, lobe_minima_text

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from numpy.typing import NDArray

    from lobes.stability.recommend import Recommendations
    from lobes.stability.results import Boundary, CaseResult, LobeSet, SweepResult

__all__ = ["FLIP_STYLE", "lobes_figure"]


def lobes_figure(
    result: SweepResult,
    overlay: SweepResult | None = None,
    ceiling: float | None = None,
    *,
    ax: Axes | None = None,
    axes: Any = None,
    share_depth: bool = True,
    recommendations: Recommendations | None = None,
) -> Figure:
    """Lobes [mm] against spindle speed [rpm], after Qiao & Tang's (2020) Fig. 6: one panel
    per controller, one colour per rotor speed (thin lobes, the boundary drawn over them),
    and the speed-consistent boundary bold black. Returns the Figure drawn on.

    overlay : a second method's result (e.g. SDM over ZOA), its boundaries dashed
    ceiling : [m] lobe points above it are not drawn
    ax : one Axes to draw on (a result with one controller)
    axes : one Axes per controller, in the order of ``result.cases``
    share_depth : one depth scale for every panel, so that controllers compare by eye
    recommendations : recommended cuts; the best three are marked and numbered by rank
    Without ``ax``/``axes`` a new Figure is made (no pyplot, no backend change), its legends
    beside the panels. The stable region (below the speed-consistent boundary, or the lone
    case's, or the lowest of the cases') is shaded; lobe numbers k stand at each lobe's
    minimum inside the chart (ZOA); flip (period-doubling) parts of an SDM or
    multi-frequency boundary are marked, the rest being Hopf. Where only one lobe reaches
    the speed range, a note on the panel says where the lobes are.
    """
    if ax is not None and axes is not None:
        raise ValueError("give ax= or axes=, not both")
    controllers = list(dict.fromkeys(c.controller for c in result.cases))
    n = len(controllers)
    fig, grid, made = figure_axes(
        [ax] if ax is not None else axes,
        (n, 1),
        (12, 4.5 * n),
        "lobes_figure",
        sharey=share_depth,
    )
    panels = list(grid[:, 0])
    groups = [[c for c in result.cases if c.controller == name] for name in controllers]
    tops = []
    for panel, cases in zip(panels, groups, strict=True):
        tops.append(_draw_cases(panel, cases, result.method, ceiling))
        if overlay is not None:
            over = [c for c in overlay.cases if c.controller == cases[0].controller]
            _draw_overlay(panel, over, overlay.method, single=len(cases) == 1)
    for panel, top in zip(panels, tops, strict=True):
        depth = max(tops) if share_depth else top
        panel.set_ylim(0, 1.5 * depth if depth > 0 else 1.0)
    for panel, controller, cases in zip(panels, controllers, groups, strict=True):
        _shade_stable(panel, cases)
        _label_lobes(panel, cases)
        for i, case in enumerate(cases):
            _mark_above_depth_max(panel, case, _color(case, i), f"{_label_of(result.method)}: ")
        if recommendations is not None:
            _mark_recommendations(panel, recommendations, controller)
        if overlay is not None:
            over = [c for c in overlay.cases if c.controller == controller]
            for j, case in enumerate(over):
                color = _color(case, 3 if len(cases) == 1 else j)
                _mark_above_depth_max(
                    panel, case, color, f"{_label_of(overlay.method)}: ", overlay=True
                )
        panel.set_title(result.name + (f" — {controller}" if controller else ""))
        text = _where_the_lobes_are(cases)
        if text:
            note(panel, text, "upper center")  # the boundary stays below 2/3 of the height
        if made:
            # Beside the panel: the lobes reach every corner of it.
            panel.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
        else:
            panel.legend(loc="upper left", fontsize=8, framealpha=0.9)
    return fig


RECOMMENDED_MOST = 3
"""How many of the best recommended cuts the chart marks."""


def _mark_recommendations(ax: Axes, rec: Recommendations, controller: str) -> None:
    """The best recommended cuts of ``controller``'s panel, numbered by their overall rank."""
    label = "recommended cut (rank)"
    for i in range(min(RECOMMENDED_MOST, rec.depth.size)):
        if rec.controller[i] != controller:
            continue
        x, y = rec.spindle_speed[i] * RAD_S_TO_RPM, rec.depth[i] * 1e3
        # Not clipped: a pocket cut off by the speed range keeps its row on the range's edge.
        ax.plot(x, y, "*", color="tab:red", markersize=11, zorder=6, label=label, clip_on=False)
        ax.annotate(str(i + 1), (x, y), xytext=(5, 5), textcoords="offset points", color="tab:red")
        label = "_nolegend_"


def _lobe_polyline(
    lobes: LobeSet, ceiling: float | None, lo: float, hi: float
) -> tuple[np.ndarray, np.ndarray]:
    """Every curve (lobe, branch) of ``lobes`` joined into one array of spindle speeds [rpm]
    and one of depths [mm], NaN between curves; points deeper than ``ceiling`` [m] or off
    [lo, hi] [rpm] become gaps.

    Only what is drawn is built: speeds at the frequencies where a branch lies below the
    ceiling (a property of frequency and branch alone), the points inside the chart, and
    one NaN per gap. The drawing is the same as evaluating every lobe at every frequency.
    """
    depth = lobes.depth_limit  # (n_freq, 2) [m], nan where not positive
    low = np.isfinite(depth) if ceiling is None else depth <= ceiling
    rows = np.flatnonzero(low.any(axis=1))
    if rows.size == 0:
        return np.empty(0), np.empty(0)
    # Lobe k reaches [lo, hi] only from chatter frequencies N·k·lo .. N·(k+1)·hi (the phase
    # ε lies in [0, 2π]): each lobe visits only its slice of the rows (sorted by frequency),
    # widened a hair for rounding; the exact test on the speeds below decides.
    w = lobes.chatter_freq[rows]
    to_rad = 1 / RAD_S_TO_RPM
    xs, ys = [], []
    for k in range(lobes.n_lobes):
        r0 = int(np.searchsorted(w, lobes.teeth * k * lo * to_rad * (1 - 1e-9), "left"))
        r1 = int(np.searchsorted(w, lobes.teeth * (k + 1) * hi * to_rad * (1 + 1e-9), "right"))
        if r1 > r0:
            x, y = _lobe_runs(lobes, k, rows[r0:r1], low, lo, hi)
            xs.append(x)
            ys.append(y)
    if not xs:
        return np.empty(0), np.empty(0)
    return np.concatenate(xs), np.concatenate(ys)


def _lobe_runs(
    lobes: LobeSet, k: int, rows: NDArray[np.int_], low: NDArray[np.bool_], lo: float, hi: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lobe ``k``'s two branches on frequency ``rows`` as runs of (speed [rpm], depth [mm])
    points inside [lo, hi] [rpm] and ``low``, a NaN before each run."""
    # Curves laid end to end: (branch, frequency row), shape (2, n_rows).
    period = (lobes.phase[rows].T + 2 * np.pi * k) / lobes.chatter_freq[rows]
    speed = (2 * np.pi * RAD_S_TO_RPM / lobes.teeth) / period
    drawn = low[rows].T & (speed >= lo) & (speed <= hi)
    # A point starts a new run after a gap, at a break in the frequency rows, or where a
    # curve begins; a NaN goes before each run start.
    begins = np.ones(drawn.shape, dtype=bool)
    begins[..., 1:] = ~drawn[..., :-1] | (np.diff(rows) > 1)
    at = np.flatnonzero(drawn.ravel())
    runs = np.cumsum(begins.ravel()[at])
    pos = np.arange(at.size) + runs  # room for one NaN before each run
    x = np.full(at.size + (runs[-1] if at.size else 0), np.nan)
    y = x.copy()
    x[pos] = speed.ravel()[at]
    depth_mm = (lobes.depth_limit[rows] * 1e3).T.ravel()  # (branch, row)
    y[pos] = depth_mm[at]
    return x, y


def _label_of(method: str) -> str:
    return METHOD_TITLES.get(method, method)


def _label(case: CaseResult, method: str) -> str:
    return case_speed_text(case.controller, case.rotor_speed_label) or (
        f"{_label_of(method)} boundary"
    )


def _color(case: CaseResult, i: int) -> str:
    """The speed-consistent case black, the others by their index in the panel."""
    return "black" if case.rotor_speed_label == "spindle" else f"C{i}"


def _finite(depth_mm: np.ndarray) -> np.ndarray:
    return np.where(np.isfinite(depth_mm), depth_mm, np.nan)


def _draw_cases(ax: Axes, cases: list[CaseResult], method: str, ceiling: float | None) -> float:
    """Lobes, boundaries and absolute limits of one panel; returns the depth [mm] the
    panel should show (the 99th percentile of its boundaries), before any margin."""
    top = 0.0
    lo = hi = 0.0
    for i, case in enumerate(cases):
        consistent = case.rotor_speed_label == "spindle"
        color = _color(case, i)
        b = case.boundary
        rpm = b.spindle_speed * RAD_S_TO_RPM
        lo, hi = rpm[0], rpm[-1]
        if case.lobes is not None:
            # Every lobe and branch as one NaN-separated polyline: one artist per case.
            s, d = _lobe_polyline(case.lobes, ceiling, lo, hi)
            ax.plot(s, d, color=color, lw=0.6, alpha=0.45)
        depth = b.depth_limit * 1e3
        label = _label(case, method)
        if case.constant_speed is not None:
            # Speed variation is judged against the constant speed it varies about.
            ax.plot(
                case.constant_speed.spindle_speed * RAD_S_TO_RPM,
                _finite(case.constant_speed.depth_limit * 1e3),
                color=color, lw=1.2, ls="--", label=f"{label}, constant speed", zorder=2.8,
            )  # fmt: skip
            label += ", with spindle speed variation"
        ax.plot(
            rpm,
            _finite(depth),
            color=color,
            lw=2.6 if consistent or len(cases) == 1 else 1.8,
            label=label,
            zorder=3,
        )
        _mark_flip(ax, b, depth)
        finite = depth[np.isfinite(depth)]
        if finite.size:
            top = max(top, float(np.percentile(finite, 99)))
        a = case.absolute
        if a is not None:
            ax.axhline(
                a.depth * 1e3,
                color=color,
                lw=1.0,
                ls=":",
                label=f"absolute limit {a.depth * 1e3:.4g} mm"
                + (f" ({_label(case, method)})" if len(cases) > 1 else ""),
                zorder=2,
            )
    ax.set_xlim(lo, hi)
    ax.set_xlabel("spindle speed [rpm]")
    ax.set_ylabel("axial depth of cut [mm]")
    ax.grid(True, alpha=0.3)
    return top


FLIP_STYLE: dict[str, Any] = {
    "color": "#e6ab02",
    "lw": 7.0,
    "alpha": 0.5,
    "solid_capstyle": "butt",
    "zorder": 2.5,
}
"""How the flip (period-doubling) parts of a boundary are marked: a gold band behind the
line, whatever the line's colour and dashes (the case colours are C0…C9)."""


def _mark_flip(ax: Axes, b: Boundary, depth_mm: np.ndarray) -> None:
    """A band behind the flip parts of ``b`` (SDM and multi-frequency ``kind``); the legend
    names the flip band once per panel and the rest of the boundary as Hopf."""
    if b.kind is None:
        return
    flip = np.asarray(b.kind == "flip") & np.isfinite(depth_mm)
    if not flip.any():
        return
    label = "flip (period doubling) part; unmarked: Hopf"
    if any(line.get_label() == label for line in ax.lines):
        label = "_nolegend_"
    rpm = b.spindle_speed * RAD_S_TO_RPM
    ax.plot(rpm, np.where(flip, depth_mm, np.nan), label=label, **FLIP_STYLE)


def _shade_stable(ax: Axes, cases: list[CaseResult]) -> None:
    """Shade the stable region: below the speed-consistent boundary where there is one,
    else below the lone case's or the lowest of the cases' (stable at every rotor speed
    drawn). Where no lobe reaches, or SDM finds the cut stable up to its ``depth_max``,
    the shading goes up to the top of the chart or to ``depth_max``."""
    own = [c for c in cases if c.rotor_speed_label == "spindle"]
    shaded = own if own else cases
    top = ax.get_ylim()[1]
    depth = []
    for case in shaded:
        b = case.boundary
        d = np.where(np.isfinite(b.depth_limit), b.depth_limit * 1e3, top)
        if b.depth_max is not None:
            d = np.where(b.above_depth_max(), min(b.depth_max * 1e3, top), d)
        depth.append(d)
    if own:
        label = "stable: below the speed-consistent boundary"
    elif len(cases) == 1:
        label = "stable: below the boundary"
    else:
        label = "stable at every rotor speed drawn"
    rpm = shaded[0].boundary.spindle_speed * RAD_S_TO_RPM
    ax.fill_between(
        rpm,
        0.0,
        np.minimum(np.min(depth, axis=0), top),
        facecolor="tab:green",
        alpha=0.12,
        lw=0,
        label=label,
        zorder=0.5,
    )
    ax.set_ylim(top=top)


def _label_lobes(ax: Axes, cases: list[CaseResult]) -> None:
    """'k=…' above each lobe's minimum (the absolute limit, reached by lobe k at
    ``absolute.spindle_speeds[k]``) where it lies inside the chart, in the case's colour;
    a label that would touch one already placed is left out."""
    import matplotlib.patheffects as pe

    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    placed: list[tuple[float, float]] = []
    for i, case in enumerate(cases):
        a = case.absolute
        if a is None or case.lobes is None or not a.spindle_speeds.size:
            continue
        depth = a.depth * 1e3
        if not y0 <= depth <= y1:
            continue
        fy = (depth - y0) / (y1 - y0)
        for k, speed in enumerate(a.spindle_speeds * RAD_S_TO_RPM):
            if not x0 <= speed <= x1:
                continue
            fx = (speed - x0) / (x1 - x0)
            if any(abs(fx - px) < 0.035 and abs(fy - py) < 0.05 for px, py in placed):
                continue
            placed.append((fx, fy))
            ax.annotate(
                f"k={k}",
                (speed, depth),
                xytext=(0, 4),
                textcoords="offset points",
                ha="center",
                va="bottom",
                fontsize=7,
                color=_color(case, i),
                path_effects=[pe.withStroke(linewidth=2.0, foreground="white")],
                annotation_clip=True,
                zorder=6,
            )


def _draw_overlay(ax: Axes, cases: list[CaseResult], method: str, single: bool) -> None:
    for j, case in enumerate(cases):
        color = _color(case, 3 if single else j)  # a distinct colour over a single case
        depth = case.boundary.depth_limit * 1e3
        ax.plot(
            case.boundary.spindle_speed * RAD_S_TO_RPM,
            _finite(depth),
            color=color,
            lw=1.6,
            ls="--",
            label=f"{case.title + ', ' if case.title else ''}{_label_of(method)} boundary",
            zorder=4,
        )
        _mark_flip(ax, case.boundary, depth)


def _mark_above_depth_max(
    ax: Axes, case: CaseResult, color: str, prefix: str, overlay: bool = False
) -> None:
    """A hatched band from ``depth_max`` (or, if that is off the chart, a strip along its
    top) to the top of the axes over the speeds stable up to ``depth_max`` (SDM): the limit
    lies somewhere above there, not nowhere. Draw after the axis limits are set."""
    from lobes.plot._style import runs

    b = case.boundary
    above = b.above_depth_max()
    if not above.any():
        return
    rpm = b.spindle_speed * RAD_S_TO_RPM
    half = 0.5 * (rpm[-1] - rpm[0]) / max(rpm.size - 1, 1)  # a lone speed still shows
    y_top = ax.get_ylim()[1]
    cap = b.depth_max * 1e3 if b.depth_max is not None else np.inf
    y0 = min(cap, (0.90 if overlay else 0.94) * y_top)
    label = f"{prefix}> depth_max" + (f" {cap:.4g} mm" if np.isfinite(cap) else "")
    for start, stop in runs(above):
        x = [max(rpm[start] - half, rpm[0]), min(rpm[stop] + half, rpm[-1])]
        ax.fill_between(
            x, y0, y_top, facecolor="none", edgecolor=color, hatch="//" if not overlay else "\\\\",
            lw=0.8, label=label, zorder=5,
        )  # fmt: skip
        label = "_nolegend_"
    ax.set_ylim(top=y_top)


def _where_the_lobes_are(cases: list[CaseResult]) -> str:
    """A note for a panel on which no lobe pocket shows: every case's boundary lies on one
    lobe (ZOA cases; SDM boundaries carry no lobe number). Empty when lobes show."""
    lines: list[str] = []
    for case in cases:
        b = case.boundary
        on = b.lobe[(b.lobe >= 0) & np.isfinite(b.depth_limit)]
        if case.lobes is None or np.unique(on).size != 1:
            return ""
        rpm = b.spindle_speed * RAD_S_TO_RPM
        hz = b.chatter_freq[np.isfinite(b.chatter_freq)] * RAD_S_TO_HZ
        head = f"rotor {case.rotor_speed_label} rpm: " if len(cases) > 1 else ""
        lines.append(
            f"{head}only lobe {on[0]} reaches {rpm[0]:.0f}–{rpm[-1]:.0f} rpm "
            f"(chatter at {hz.min():.3g}–{hz.max():.3g} Hz), so no pocket between lobes "
            "shows here."
        )
        lines.append(_lowest_lobe(case))
    return "\n".join(line for line in lines if line)


def _lowest_lobe(case: CaseResult) -> str:
    """Where the lowest limit of any lobe lies: depth, chatter frequency, spindle speeds,
    from the case's absolute limit (the figure the summary prints)."""
    a = case.absolute
    if a is None:
        return ""
    b = case.boundary
    at = lobe_minima_text(a, (float(b.spindle_speed[0]), float(b.spindle_speed[-1])))
    text = (
        f"Absolute limit (lowest of any lobe, stable at any speed): {a.depth * 1e3:.4g} mm "
        f"(chatter at {a.chatter_freq * RAD_S_TO_HZ:.4g} Hz), reached at {at}."
    )
    if a.grid_end:
        text += (
            f"\nThat is the {a.grid_end} end of the chatter-frequency grid: the structure's "
            "modes may lie beyond it, and the limit with them lower still."
        )
    return text
