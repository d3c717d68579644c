"""Draw the README's figures of configs/qiao2020_flexible.yaml: the Campbell diagram with the
bending modes and the closed-loop output sensitivity at bearing A.

Writes docs/qiao2020_flexible_campbell.png and docs/qiao2020_flexible_sensitivity.png.
Run: python docs/flexible_figures.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import lobes
from lobes.plot import campbell_figure
from lobes.reports import campbell_data

HERE = Path(__file__).resolve().parent
CONFIG = HERE.parent / "configs" / "qiao2020_flexible.yaml"
RPM = 2 * np.pi / 60
SPEEDS_RPM = (0.0, 8000.0, 16000.0)


def main() -> None:
    cfg, folder = lobes.load_config(CONFIG)
    problem = lobes.build_problem(cfg, folder)
    fig = campbell_figure(
        campbell_data(problem, np.linspace(0, 16000, 41) * RPM),
        title="Flexible Qiao & Tang (2020) rotor: closed-loop whirl modes",
    )
    fig.savefig(HERE / "qiao2020_flexible_campbell.png", dpi=80)

    spindle = problem.spindle
    assert spindle is not None
    name, ctrl = problem.controllers[0]
    hz = np.logspace(0, 4, 3000)
    s = spindle.output_sensitivity(ctrl, 2 * np.pi * hz, np.array(SPEEDS_RPM) * RPM)
    fig = Figure(figsize=(6.5, 3.6), layout="constrained")
    ax = fig.add_subplot()
    for k, speed in enumerate(SPEEDS_RPM):
        ax.semilogx(hz, np.abs(s[k, :, 0, 0]), label=f"{speed:g} rpm")
    for level in (3.0, 4.0, 5.0):
        ax.axhline(level, color="0.5", ls="--", lw=0.8)
    ax.text(1.1, 5.2, "ISO 14839-3 zone limits 3, 4, 5", fontsize=7, va="bottom", color="0.35")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("|S_o| at sensor A, x [-]")
    ax.set_title(f"Output sensitivity, {name}, flexible rotor", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, title="rotor speed", title_fontsize=8)
    fig.savefig(HERE / "qiao2020_flexible_sensitivity.png", dpi=90)


if __name__ == "__main__":
    main()
