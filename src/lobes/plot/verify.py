"""The `lobes verify` figure: tool displacement of one milling simulation and its spectrum."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.plot._style import RAD_S_TO_HZ, figure_axes

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from lobes.sim.milling import MillingSimulation

__all__ = ["verify_figure"]


def verify_figure(
    sim: MillingSimulation,
    teeth: int,
    spindle_speed: float,
    title: str,
    *,
    axes: Any = None,
) -> Figure:
    """Tool displacement [µm] against time [s] with the once-per-tooth samples marked, and
    its spectrum [Hz] with the tooth-passing harmonics marked; ``spindle_speed`` [rad/s].

    axes : two Axes (time, spectrum), or None for a new Figure (no pyplot, no backend
           change). Returns the Figure drawn on.
    """
    fig, grid, _ = figure_axes(axes, (2, 1), (9, 6.8), "verify_figure")
    _draw_time(grid[0, 0], sim, title)
    _draw_spectrum(grid[1, 0], sim, teeth * spindle_speed * RAD_S_TO_HZ)
    return fig


def _draw_time(ax: Axes, sim: MillingSimulation, title: str) -> None:
    t = sim.time
    for axis, name in enumerate("xy"):
        u = sim.displacement[:, axis] * 1e6
        ax.plot(t, u, lw=0.7, color=f"C{axis}", label=f"{name}")
        ax.plot(
            t[sim.tooth_pass_index],
            u[sim.tooth_pass_index],
            ".",
            ms=3,
            color=f"C{axis}",
            label=f"{name}, once per tooth",
        )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tool displacement [µm]")
    verdict: str = sim.verdict
    if verdict == "chatter":
        verdict += f" at {sim.chatter_freq * RAD_S_TO_HZ:.1f} Hz"
    ax.set_title(f"{title}: {verdict}")
    ax.legend(fontsize=8, ncol=2)
    ax.grid(True, alpha=0.3)


def _draw_spectrum(ax: Axes, sim: MillingSimulation, f_tooth: float) -> None:
    """Amplitude spectrum of the second half (transients have decayed or grown by then)."""
    t = sim.time
    half = t.size // 2
    u = sim.displacement[half:] - sim.displacement[half:].mean(axis=0)
    spec = np.abs(np.fft.rfft(u, axis=0)).sum(axis=1)
    f = np.fft.rfftfreq(u.shape[0], t[1] - t[0])
    ax.semilogy(f, np.where(spec > 0, spec, np.nan), lw=0.8, color="C0")
    for h in range(1, int(f[-1] // f_tooth) + 1):
        ax.axvline(h * f_tooth, color="gray", ls=":", lw=0.8)
    if np.isfinite(sim.chatter_freq):
        ax.axvline(sim.chatter_freq * RAD_S_TO_HZ, color="C3", lw=1.2, label="chatter")
        ax.legend(fontsize=8)
    ax.set_xlim(0, min(f[-1], 8 * f_tooth))
    if np.nanmax(spec) > 0:
        ax.set_ylim(1e-5 * np.nanmax(spec), 3 * np.nanmax(spec))
    ax.set_xlabel("frequency [Hz] (dotted: tooth-passing harmonics)")
    ax.set_ylabel("spectrum [a.u.]")
    ax.grid(True, alpha=0.3)
