"""Figures from results. Nothing here computes a result; matplotlib is imported lazily."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.results import SweepResult

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["lobes_figure"]

_RAD_S_TO_RPM = 60 / (2 * np.pi)


def _figure(n_panels: int, height: float = 4.5) -> tuple[Figure, list[Any]]:
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, height * n_panels), layout="constrained")
    axes = [fig.add_subplot(n_panels, 1, i + 1) for i in range(n_panels)]
    return fig, axes


def lobes_figure(
    result: SweepResult, overlay: SweepResult | None = None, ceiling: float | None = None
) -> Figure:
    """Lobes [mm] against spindle speed [rpm], after the first paper's Fig. 6: one panel
    per controller, one colour per rotor speed (thin lobes, the boundary drawn over them),
    and the speed-consistent boundary bold black. ``overlay`` adds a second method's
    boundaries (e.g. SDM over ZOA) dashed. ``ceiling`` [m] hides lobe points above it.
    """
    controllers = list(dict.fromkeys(c.controller for c in result.cases))
    fig, axes = _figure(len(controllers))
    for ax, controller in zip(axes, controllers, strict=True):
        cases = [c for c in result.cases if c.controller == controller]
        top = 0.0
        lo = hi = 0.0
        for i, case in enumerate(cases):
            consistent = case.rotor_speed_label == "spindle"
            color = "black" if consistent else f"C{i}"
            b = case.boundary
            rpm = b.spindle_speed * _RAD_S_TO_RPM
            lo, hi = rpm[0], rpm[-1]
            if case.lobes is not None:
                speeds = case.lobes.spindle_speed() * _RAD_S_TO_RPM
                depth_mm = case.lobes.depth_limit * 1e3
                if ceiling is not None:
                    depth_mm = np.where(depth_mm <= ceiling * 1e3, depth_mm, np.nan)
                for k in range(speeds.shape[0]):
                    for branch in range(2):
                        s = speeds[k, :, branch]
                        if s.max() < lo or s.min() > hi:
                            continue
                        ax.plot(s, depth_mm[:, branch], color=color, lw=0.6, alpha=0.45)
            depth = b.depth_limit * 1e3
            if case.rotor_speed_label and not consistent:
                label = f"rotor speed {case.rotor_speed_label} rpm"
            elif consistent:
                label = "rotor speed = spindle speed"
            else:
                label = f"{result.method.upper()} boundary"
            ax.plot(
                rpm,
                np.where(np.isfinite(depth), depth, np.nan),
                color=color,
                lw=2.6 if consistent or len(cases) == 1 else 1.8,
                label=label,
                zorder=3,
            )
            finite = depth[np.isfinite(depth)]
            if finite.size:
                top = max(top, float(np.percentile(finite, 99)))
        if overlay is not None:
            for j, case in enumerate(c for c in overlay.cases if c.controller == controller):
                rpm = case.boundary.spindle_speed * _RAD_S_TO_RPM
                depth = case.boundary.depth_limit * 1e3
                ax.plot(
                    rpm,
                    np.where(np.isfinite(depth), depth, np.nan),
                    color="black" if case.rotor_speed_label == "spindle" else f"C{j}",
                    lw=1.6,
                    ls="--",
                    label=f"{case.title + ', ' if case.title else ''}"
                    f"{overlay.method.upper()} boundary",
                    zorder=4,
                )
        ax.set_xlim(lo, hi)
        ax.set_ylim(0, 1.5 * top if top > 0 else 1.0)
        ax.set_xlabel("spindle speed [rpm]")
        ax.set_ylabel("axial depth of cut [mm]")
        ax.set_title(result.name + (f" — {controller}" if controller else ""))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    return fig
