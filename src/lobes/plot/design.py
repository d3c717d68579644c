"""design.png: the designed boundary against the config's controllers, its sensitivity,
and the search's convergence. Nothing here computes; matplotlib is imported lazily and the
backend is never changed."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.design.results import DesignResult
from lobes.plot._style import figure_axes
from lobes.units import HZ, MM, RPM

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["design_figure"]


_AXIS_NAMES = ("xA", "xB", "yA", "yB")
# Curves equal to round-off share a line; otherwise each its own, widest first.
_SAME_RELATIVE = 1e-9
_GROUP_STYLES: tuple[dict[str, Any], ...] = (
    {"lw": 2.4, "ls": "-"},
    {"lw": 1.7, "ls": "--"},
    {"lw": 1.2, "ls": "-."},
    {"lw": 0.9, "ls": ":"},
)


def design_figure(result: DesignResult, *, axes: Any = None) -> Figure:
    """Four panels: speed-consistent boundaries [mm] against spindle speed [rpm]; peak
    |S_o| per bearing axis against frequency [Hz] with the result's limit (axes whose
    curves are equal to round-off share one line, named ``xA = xB = …``); best objective
    [mm] per generation with every feasible candidate, the local polish marked; each
    designed parameter's place in its search bounds, those on a bound in red.
    ``axes``: four Axes to draw on."""
    fig, grid, own = figure_axes(
        axes, (4, 1), (9, 14), "design_figure", gridspec_kw={"height_ratios": [3, 3, 3, 2]}
    )
    if own:
        fig.suptitle(result.name)
    ax_b, ax_s, ax_c, ax_p = grid[:, 0]
    _boundaries(ax_b, result)
    _sensitivity(ax_s, result, result.constraints.max_sensitivity)
    _convergence(ax_c, result)
    _parameters(ax_p, result)
    return fig


def _boundaries(ax: Axes, result: DesignResult) -> None:
    """Speed-consistent boundaries [mm], the designed one bold."""
    for f in (*result.starting, result.designed):
        if f.boundary is None:
            continue
        rpm = f.boundary.spindle_speed / RPM
        bold = f is result.designed
        ax.plot(
            rpm,
            f.boundary.depth_limit / MM,
            lw=2.0 if bold else 1.0,
            color="black" if bold else None,
            label=f"{f.name}: limit {f.limit / MM:.3g} mm",
        )
    ax.set(
        xlabel="spindle speed [rpm]",
        ylabel="limiting depth [mm]",
        title="speed-consistent boundary (rotor speed = spindle speed), ZOA",
    )
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)


def _same_groups(curves: np.ndarray) -> list[list[int]]:
    """Columns of ``curves`` (n, k) grouped by equality to round-off, in first-seen order."""
    groups: list[list[int]] = []
    scale = float(np.max(np.abs(curves[np.isfinite(curves)]), initial=0.0))
    for j in range(curves.shape[1]):
        for g in groups:
            d = np.abs(curves[:, j] - curves[:, g[0]])
            if np.all(np.nan_to_num(d, nan=0.0) <= _SAME_RELATIVE * scale):
                g.append(j)
                break
        else:
            groups.append([j])
    return groups


def _sensitivity(ax: Axes, result: DesignResult, max_sensitivity: float) -> None:
    """The designed peak |S_o| per bearing axis [-] with the limit."""
    hz = result.sensitivity_freq / HZ
    s = result.sensitivity_designed
    for n, group in enumerate(_same_groups(s)):
        style = _GROUP_STYLES[n % len(_GROUP_STYLES)]
        ax.semilogx(
            hz,
            s[:, group[0]],
            color=f"C{n}",
            zorder=2 + n,
            label=" = ".join(_AXIS_NAMES[j] for j in group),
            **style,
        )
    ax.axhline(max_sensitivity, color="red", ls="--", label=f"limit {max_sensitivity:g}")
    ax.set(
        xlabel="frequency [Hz]",
        ylabel="|S_o| (peak over rotor speeds)",
        title="designed: output sensitivity per bearing axis (ISO 14839-3)",
    )
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)


def _convergence(ax: Axes, result: DesignResult) -> None:
    """Feasible candidates' objective [mm], the best after each generation, and the local
    polish (generation −1) marked."""
    h = result.history
    n = np.arange(h.objective.size)
    searched = h.feasible & (h.generation >= 0)
    polish = h.generation == -1
    ax.plot(
        n[searched],
        h.objective[searched] / MM,
        ".",
        ms=3,
        alpha=0.5,
        label="feasible candidates (differential evolution)",
    )
    ax.plot(
        h.evaluated_after_generation,
        h.best_per_generation / MM,
        "k-",
        lw=2,
        label="best after each generation",
    )
    if polish.any():
        first, last = int(n[polish].min()), int(n[polish].max())
        ax.axvspan(first - 0.5, last + 0.5, color="C1", alpha=0.12, lw=0)
        feasible = polish & h.feasible
        ax.plot(
            n[feasible],
            h.objective[feasible] / MM,
            "x",
            ms=4,
            color="C1",
            label=f"local polish (Nelder–Mead): candidates {first}–{last}",
        )
    ax.set(xlabel="candidates evaluated", ylabel="objective [mm]", title="convergence")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)


def _parameters(ax: Axes, result: DesignResult) -> None:
    """Each designed parameter's place between its search bounds (0 = min, 1 = max), those
    on a bound (:meth:`DesignResult.on_bound`) in red, with what to widen."""
    names = result.history.names
    lo, hi = result.bounds[:, 0], result.bounds[:, 1]
    where = (result.best - lo) / np.where(hi > lo, hi - lo, 1.0)
    on = result.on_bound()
    y = np.arange(len(names))[::-1]
    ax.hlines(y, 0.0, 1.0, color="0.6", lw=3)
    for k, name in enumerate(names):
        color = "red" if on[k] else "black"
        ax.plot(where[k], y[k], "o", color=color, ms=6, zorder=3)
        text = f"{result.best[k]:.4g}  [{lo[k]:g}, {hi[k]:g}]"
        if on[k]:
            text += f": on its bound, widen design.bounds.{name}"
        right = where[k] > 0.5
        ax.annotate(
            text,
            (where[k], y[k]),
            xytext=(-8 if right else 8, 6),
            textcoords="offset points",
            ha="right" if right else "left",
            fontsize=8,
            color=color,
        )
    ax.set_yticks(y, names)
    ax.set_xlim(-0.03, 1.03)
    ax.set_ylim(-0.7, len(names) - 0.3)
    ax.set(
        xlabel="place in the search bounds (0: min, 1: max)",
        title="designed parameters in their search bounds",
    )
    ax.grid(axis="x", alpha=0.3)
