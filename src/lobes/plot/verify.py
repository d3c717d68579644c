"""The `lobes verify` figure: tool displacement of one milling simulation and its spectrum."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.plot._style import RAD_S_TO_HZ, figure_axes, note

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from lobes.sim.milling import MillingSimulation

__all__ = ["verify_figure"]

# Above this many samples a line per sample fills the axes into a solid block: draw the
# envelope over each tooth period instead.
_DENSE = 3000


def verify_figure(
    sim: MillingSimulation,
    teeth: int,
    spindle_speed: float,
    title: str,
    *,
    axes: Any = None,
) -> Figure:
    """Tool displacement [µm] against time [s] with the once-per-tooth samples marked (the
    band between its smallest and largest value over each tooth period when the samples are
    dense), and the amplitude spectrum of its last half [µm] against frequency [Hz] with the
    tooth-passing harmonics marked; ``spindle_speed`` [rad/s]. The title ends with the
    verdict.

    axes : two Axes (time, spectrum), or None for a new Figure (no pyplot, no backend
           change). Returns the Figure drawn on.
    """
    fig, grid, _ = figure_axes(axes, (2, 1), (9, 6.8), "verify_figure")
    _draw_time(grid[0, 0], sim, f"{title}: {sim.verdict_label}")
    _draw_spectrum(grid[1, 0], sim, teeth * spindle_speed * RAD_S_TO_HZ)
    return fig


def _draw_time(ax: Axes, sim: MillingSimulation, title: str) -> None:
    t = sim.time
    passes = sim.tooth_pass_index
    dense = t.size > _DENSE and passes.size > 2
    if dense:
        lo, hi = sim.envelope()
        t_env = t[passes[: lo.shape[0]]]
    for axis, name in enumerate("xy"):
        u = sim.displacement[:, axis] * 1e6
        color = f"C{axis}"
        if dense:
            ax.fill_between(
                t_env,
                lo[:, axis] * 1e6,
                hi[:, axis] * 1e6,
                step="post",
                color=color,
                alpha=0.3,
                lw=0,
                label=f"{name}, range over each tooth period",
            )
        else:
            ax.plot(t, u, lw=0.7, color=color, label=name)
        ax.plot(t[passes], u[passes], ".", ms=3, color=color, label=f"{name}, once per tooth")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tool displacement [µm]")
    ax.set_title(title)
    ax.legend(fontsize=8, ncol=2)
    ax.grid(True, alpha=0.3)


def _draw_spectrum(ax: Axes, sim: MillingSimulation, f_tooth: float) -> None:
    """Amplitude spectrum of the last half (transients have decayed or grown by then)."""
    ax.set_xlabel("frequency [Hz] (dotted: tooth-passing harmonics)")
    ax.set_ylabel("amplitude [µm]")
    ax.grid(True, alpha=0.3)
    if sim.verdict == "diverged":
        # a run of a fraction of a tooth period, cut short while growing: no spectrum to show
        note(ax, f"the run diverged and stopped at {sim.time[-1] * 1e3:.3g} ms: no spectrum")
        ax.set_xlim(0, 8 * f_tooth)
        return
    freq, amp = sim.spectrum()
    f = freq * RAD_S_TO_HZ
    for axis, name in enumerate("xy"):
        a = amp[:, axis] * 1e6
        if np.any(a > 0):
            ax.semilogy(f, np.where(a > 0, a, np.nan), lw=0.8, color=f"C{axis}", label=name)
    f_max = min(float(f[-1]), 8 * f_tooth) if f.size > 1 else 8 * f_tooth
    for h in range(1, int(f_max // f_tooth) + 1):
        ax.axvline(h * f_tooth, color="gray", ls=":", lw=0.8)
    if np.isfinite(sim.chatter_freq):
        ax.axvline(sim.chatter_freq * RAD_S_TO_HZ, color="C3", lw=1.2, label="chatter")
    peak = float(amp.max()) * 1e6 if amp.size else 0.0
    if peak > 0:
        ax.set_ylim(1e-5 * peak, 3 * peak)
        ax.legend(fontsize=8)
    ax.set_xlim(0, f_max)
    ax.set_title(
        "amplitude spectrum of the tool displacement, last half of the run (Hann window)",
        fontsize=9,
    )
