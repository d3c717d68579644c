"""Figures from results. Nothing here computes a result; matplotlib is imported lazily."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from lobes.stability.results import FrfResult, SweepResult

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from lobes.amb.spindle import Campbell
    from lobes.sim.milling import MillingSimulation

__all__ = ["campbell_figure", "frf_figure", "lobes_figure", "verify_figure"]

_RAD_S_TO_RPM = 60 / (2 * np.pi)


def _figure(n_panels: int, height: float = 4.5) -> tuple[Figure, list[Any]]:
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, height * max(n_panels, 1)), layout="constrained")
    axes = [fig.add_subplot(n_panels, 1, i + 1) for i in range(n_panels)]
    return fig, axes


def _lobe_polyline(
    speed: np.ndarray, depth: np.ndarray, lo: float, hi: float
) -> tuple[np.ndarray, np.ndarray]:
    """Curves (lobe, branch) of ``speed`` (n_lobe, n_freq, 2) and ``depth`` (n_freq, 2)
    joined into one array each, NaN between curves; points off [lo, hi] become gaps."""
    s = np.moveaxis(speed, 2, 1)  # (n_lobe, 2, n_freq)
    d = np.broadcast_to(depth.T, s.shape)
    off = (s < lo) | (s > hi)
    d = np.where(off, np.nan, d)
    keep = ~np.all(np.isnan(d), axis=-1)  # curves with something to draw
    s, d = s[keep], d[keep]
    gap = np.full((s.shape[0], 1), np.nan)
    return (
        np.concatenate([s, gap], axis=1).ravel(),
        np.concatenate([d, gap], axis=1).ravel(),
    )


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
                # Every lobe and branch as one NaN-separated polyline: one artist per case.
                s, d = _lobe_polyline(speeds, depth_mm, lo, hi)
                ax.plot(s, d, color=color, lw=0.6, alpha=0.45)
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
                j = 3 if len(cases) == 1 else j  # a distinct colour over a single case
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


def frf_figure(frf: FrfResult) -> Figure:
    """Magnitude [m/N] and phase [deg] of xx, xy, yx, yy against frequency [Hz]: one colour
    per rotor speed, one line style per controller."""
    fig, _ = _figure(0)
    fig.set_size_inches(13, 6.5)
    axes = fig.subplots(2, 4, sharex=True)
    hz = frf.frequency / (2 * np.pi)
    controllers = list(dict.fromkeys(c for c, _ in frf.cases))
    speeds = list(dict.fromkeys(s for _, s in frf.cases))
    styles = ["-", "--", ":", "-."]
    for c, (controller, speed) in enumerate(frf.cases):
        color = f"C{speeds.index(speed)}"
        ls = styles[controllers.index(controller) % len(styles)]
        parts = [controller] if controller else []
        if speed:
            parts.append(f"{speed} rpm")
        label = ", ".join(parts) or frf.name
        for col, (i, j) in enumerate(((0, 0), (0, 1), (1, 0), (1, 1))):
            g = frf.frf[c, :, i, j]
            mag = np.abs(g)
            # Zero cross terms (a symmetric rotor at rest) have no place on a log axis.
            mag = np.where(mag > 0, mag, np.nan)
            axes[0, col].plot(hz, mag, color=color, ls=ls, lw=1.2, label=label)
            axes[1, col].plot(hz, np.degrees(np.angle(g)), color=color, ls=ls, lw=1.2)
    for col, name in enumerate(("xx", "xy", "yx", "yy")):
        axes[0, col].set_title(f"G{name}")
        if np.any(np.abs(frf.frf[..., col // 2, col % 2]) > 0):
            axes[0, col].set_yscale("log")
        axes[1, col].set_xlabel("frequency [Hz]")
        axes[1, col].set_ylim(-180, 180)
        for row in range(2):
            axes[row, col].grid(True, alpha=0.3)
    axes[0, 0].set_ylabel("magnitude [m/N]")
    axes[1, 0].set_ylabel("phase [deg]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"{frf.name}: tool-point FRF (milling frame)")
    return fig


def campbell_figure(campbells: list[tuple[str, Campbell]]) -> Figure:
    """Whirl frequency [Hz] and damping ratio against rotor speed [rpm], one column per
    controller; forward whirl ▲, backward ▼; the synchronous line 1× dotted."""
    fig, _ = _figure(0)
    fig.set_size_inches(6 * len(campbells), 7)
    axes = np.atleast_2d(fig.subplots(2, len(campbells), squeeze=False))
    for col, (name, cb) in enumerate(campbells):
        rpm = np.broadcast_to(cb.rotor_speed[:, None] * _RAD_S_TO_RPM, cb.frequency.shape)
        hz = cb.frequency / (2 * np.pi)
        for whirl, marker, color in (("forward", "^", "C3"), ("backward", "v", "C0")):
            sel = cb.whirl == whirl
            axes[0, col].scatter(rpm[sel], hz[sel], marker=marker, s=12, color=color, label=whirl)
            axes[1, col].scatter(rpm[sel], cb.damping_ratio[sel], marker=marker, s=12, color=color)
        top = cb.rotor_speed[-1] * _RAD_S_TO_RPM
        axes[0, col].plot([0, top], [0, top / 60], ls=":", color="gray", label="1× rotor speed")
        axes[0, col].set_title(name)
        axes[0, col].set_ylabel("whirl frequency [Hz]")
        axes[1, col].set_ylabel("damping ratio [-]")
        axes[1, col].set_xlabel("rotor speed [rpm]")
        for row in range(2):
            axes[row, col].grid(True, alpha=0.3)
        axes[0, col].legend(fontsize=8)
    return fig


def verify_figure(sim: MillingSimulation, teeth: int, spindle_speed: float, title: str) -> Figure:
    """Tool displacement [µm] against time [s] with the once-per-tooth samples marked, and
    its spectrum [Hz] with the tooth-passing harmonics marked; ``spindle_speed`` [rad/s]."""
    fig, (ax_t, ax_f) = _figure(2, height=3.4)
    t = sim.time
    for axis, name in enumerate("xy"):
        u = sim.displacement[:, axis] * 1e6
        ax_t.plot(t, u, lw=0.7, color=f"C{axis}", label=f"{name}")
        ax_t.plot(
            t[sim.tooth_pass_index],
            u[sim.tooth_pass_index],
            ".",
            ms=3,
            color=f"C{axis}",
            label=f"{name}, once per tooth",
        )
    ax_t.set_xlabel("time [s]")
    ax_t.set_ylabel("tool displacement [µm]")
    verdict: str = sim.verdict
    if verdict == "chatter":
        verdict += f" at {sim.chatter_freq / (2 * np.pi):.1f} Hz"
    ax_t.set_title(f"{title}: {verdict}")
    ax_t.legend(fontsize=8, ncol=2)
    ax_t.grid(True, alpha=0.3)

    half = t.size // 2  # the second half: transients have decayed or grown
    dt = t[1] - t[0]
    u = sim.displacement[half:] - sim.displacement[half:].mean(axis=0)
    spec = np.abs(np.fft.rfft(u, axis=0)).sum(axis=1)
    f = np.fft.rfftfreq(u.shape[0], dt)
    ax_f.semilogy(f, np.where(spec > 0, spec, np.nan), lw=0.8, color="C0")
    f_tooth = teeth * spindle_speed / (2 * np.pi)
    for h in range(1, int(f[-1] // f_tooth) + 1):
        ax_f.axvline(h * f_tooth, color="gray", ls=":", lw=0.8)
    if np.isfinite(sim.chatter_freq):
        ax_f.axvline(sim.chatter_freq / (2 * np.pi), color="C3", lw=1.2, label="chatter")
        ax_f.legend(fontsize=8)
    ax_f.set_xlim(0, min(f[-1], 8 * f_tooth))
    if np.nanmax(spec) > 0:
        ax_f.set_ylim(1e-5 * np.nanmax(spec), 3 * np.nanmax(spec))
    ax_f.set_xlabel("frequency [Hz] (dotted: tooth-passing harmonics)")
    ax_f.set_ylabel("spectrum [a.u.]")
    ax_f.grid(True, alpha=0.3)
    return fig
