"""Draw docs/helix.png, docs/runout.png and docs/process_damping.png: each cut feature against
the plain cut, on the 1-DOF benchmark mode (Insperger & Stépán 2004: 922 Hz, ζ = 0.011,
k = 1.34005e6 N/m, Kt = 600 N/mm², Kr = 1/3, down milling).

- helix: straight teeth against a 30° helix on a 16 mm tool, 2 teeth, a_e/D 0.5, SDM, with
  the mode 5× stiffer so that the limits (3–30 mm) span a real part of the edge's lag;
- runout: none against 0/10 µm at f_z = 0.05 mm, 2 teeth, a_e/D 0.5, SDM (the first tooth
  leaves the last 13 % of the arc); the dotted line is the speed whose third harmonic is the
  mode, where the forced response, not the runout, decides the engagement (docs/theory.md §7);
- process damping: C = 0 against C = 3·10⁴ N/m, 4 teeth, slotting, D = 20 mm, by the
  zero-order solution with the mean damping (§5), and SDM at a few speeds (markers).

Prints what the README quotes. Run: python docs/cut_features.py [helix|runout|damping ...]
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import lobes
from lobes.engagement import engagement
from lobes.stability.results import speed_ranges
from lobes.stability.sdm import Discretization, SdmBoundary, sdm_boundary
from lobes.stability.zoa import lobe_boundary, zoa_lobes
from lobes.stability.zoa_damped import process_damped_boundary
from lobes.units import HZ, MM, RPM

HERE = Path(__file__).resolve().parent
FN = 922 * HZ
ZETA = 0.011
K = 1.34005e6
KT, KR = 6e8, 1 / 3
SDM = Discretization(160)  # the sweep's default steps


def _tool(stiffness: float = K) -> lobes.ModalStructure:
    return lobes.ModalStructure(modes_x=(lobes.Mode(FN, ZETA, stiffness),))


def _axes(title: str) -> tuple[plt.Figure, plt.Axes]:
    fig, ax = plt.subplots(figsize=(8, 3.6), layout="constrained")
    ax.set_xlabel("spindle speed [rpm]")
    ax.set_ylabel("limit depth b_lim [mm]")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    return fig, ax


def _save(fig: plt.Figure, name: str) -> None:
    fig.savefig(HERE / name, dpi=80)
    plt.close(fig)
    print(f"wrote docs/{name} ({(HERE / name).stat().st_size / 1e3:.0f} kB)")


def _compare(
    label: str,
    grid: np.ndarray,
    feature: SdmBoundary,
    plain: SdmBoundary,
    at: tuple[float, ...],
) -> None:
    """Print the lowest limits, the change where both are Hopf limits, and both at ``at``
    [rpm] (the largest change sits on a lobe's edge, where either jumps, so it says little)."""
    a, b = feature.depth_limit, plain.depth_limit
    hopf = (feature.kind == "hopf") & (plain.kind == "hopf")
    change = np.abs(a[hopf] / b[hopf] - 1)
    print(
        f"{label}: lowest {np.min(a) / MM:.3f} mm (plain {np.min(b) / MM:.3f}); where both "
        f"are Hopf limits ({hopf.mean():.0%} of the speeds) the change is median "
        f"{np.median(change):.1%}, largest {change.max():.1%}"
    )
    for rpm in at:
        i = int(np.argmin(np.abs(grid / RPM - rpm)))
        print(
            f"  at {grid[i] / RPM:.0f} rpm: {a[i] / MM:.2f} mm ({feature.kind[i]}) against "
            f"{b[i] / MM:.2f} mm ({plain.kind[i]}), {a[i] / b[i] - 1:+.0%}"
        )


def helix() -> None:
    ss = _tool(5 * K).state_space()
    grid = np.linspace(5000, 25000, 161) * RPM
    straight = lobes.Cutting(2, KT, KR, 0.5, "down", tool_diameter=0.016)
    helical = dataclasses.replace(straight, helix_angle=np.radians(30.0))
    fig, ax = _axes("straight teeth against a 30° helix (16 mm, 2 teeth, a_e/D 0.5), SDM")
    got = {}
    for label, cut, colour in (
        ("straight", straight, "tab:blue"),
        ("helix 30°", helical, "tab:red"),
    ):
        b = sdm_boundary(ss, cut, grid, 0.05, SDM)
        got[label] = b
        ax.plot(grid / RPM, b.depth_limit / MM, color=colour, lw=1.4, label=label)
        flip = b.kind == "flip"
        ax.plot(grid[flip] / RPM, b.depth_limit[flip] / MM, ".", color=colour, ms=3)
    _compare("helix 30°", grid, got["helix 30°"], got["straight"], (9250, 14000, 16000))
    ax.set_ylim(0, 32)
    ax.legend(loc="upper left", fontsize=8, title="dots: flip", title_fontsize=8)
    _save(fig, "helix.png")


def runout() -> None:
    ss = _tool().state_space()
    grid = np.linspace(5000, 25000, 161) * RPM
    plain = lobes.Cutting(2, KT, KR, 0.5, "down", tool_diameter=0.016, feed_per_tooth=5e-5)
    offset = dataclasses.replace(plain, runout=(0.0, 10e-6))
    share = engagement(offset).cut_fraction(2)
    print(f"runout: share of the arc each tooth cuts {np.round(100 * share, 1)} %")
    fig, ax = _axes("no runout against 0/10 µm at f_z 0.05 mm (2 teeth, a_e/D 0.5), SDM")
    got = {}
    for label, cut, colour in (
        ("no runout", plain, "tab:blue"),
        ("runout 0/10 µm", offset, "tab:red"),
    ):
        b = sdm_boundary(ss, cut, grid, 0.02, SDM)
        got[label] = b
        ax.plot(grid / RPM, b.depth_limit / MM, color=colour, lw=1.4, label=label)
    _compare("runout 0/10 µm", grid, got["runout 0/10 µm"], got["no runout"], (12000, 18000, 20000))
    resonant = 60 * FN / (2 * np.pi) / 3
    ax.axvline(resonant, color="0.4", ls=":", lw=1)
    ax.text(resonant, 3.6, " 3·n = f_n", fontsize=8, color="0.3")
    ax.set_ylim(0, 4)
    ax.legend(loc="upper left", fontsize=8)
    _save(fig, "runout.png")


def damping() -> None:
    tool = _tool()
    w = np.linspace(600, 1600, 4000) * HZ
    grid = np.linspace(1000, 12000, 221) * RPM
    plain = lobes.Cutting(4, KT, KR, 1.0, "down", tool_diameter=0.02)
    damped = dataclasses.replace(plain, process_damping=3e4)
    frf = tool.frf(w)
    without = lobe_boundary(zoa_lobes(frf, w, plain, 80), grid).depth_limit
    with_ = process_damped_boundary(frf, w, damped, 80, grid, 10e-3).depth_limit
    fig, ax = _axes("without and with process damping C = 3·10⁴ N/m (4 teeth, slotting, D 20 mm)")
    ax.plot(grid / RPM, without / MM, color="tab:blue", lw=1.4, label="C = 0, ZOA")
    ax.plot(grid / RPM, with_ / MM, color="tab:red", lw=1.4, label="C = 3·10⁴ N/m, ZOA")
    ss = tool.state_space()
    for rpm in (1500.0, 2500.0, 5000.0):
        for cut, colour in ((plain, "tab:blue"), (damped, "tab:red")):
            b = sdm_boundary(ss, cut, np.array([rpm * RPM]), 10e-3, SDM).depth_limit[0]
            ax.plot(rpm, b / MM, "o", mfc="none", color=colour, ms=6)
            print(f"  SDM at {rpm:.0f} rpm, C = {cut.process_damping:g}: {b / MM:.3f} mm")
    ax.plot([], [], "o", mfc="none", color="0.3", label="SDM")
    for lo, hi in ((1000, 2000), (2000, 3000), (7000, 9000)):
        sel = (grid >= lo * RPM) & (grid <= hi * RPM)
        print(
            f"  {lo}-{hi} rpm: lowest {np.min(without[sel]) / MM:.3f} mm without, "
            f"{np.min(with_[sel]) / MM:.3f} mm with"
        )
    rise = with_ / without - 1
    print(f"  rise above 10 % at {speed_ranges(rise > 0.1, grid / RPM, 6)}")
    ax.set_ylim(0, 1.2)
    ax.legend(loc="upper left", fontsize=8)
    _save(fig, "process_damping.png")


if __name__ == "__main__":
    todo = sys.argv[1:] or ["helix", "runout", "damping"]
    for name in todo:
        {"helix": helix, "runout": runout, "damping": damping}[name]()
