"""Speed-dependent measurements: FRFs tap-tested at several spindle speeds give
the speed-consistent boundary of the exact speed-dependent structure, within 1% away from
cusps; bad input is refused."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_measured_errors import _fails
from test_measured_formats import EX

from lobes.config.build import build_problem
from lobes.config.schema import load_config
from lobes.cutting import Cutting
from lobes.stability.consistent import speed_consistent_boundary
from lobes.stability.sweep import run_sweep
from lobes.structures_speed import SpeedDependentFRF
from lobes.units import HZ, RPM

F = np.arange(200.0, 3200.0 + 1e-9, 1.0)
MEASURED_RPM = (0, 5000, 10000, 15000, 20000, 25000, 30000)
TOP = 30000 * RPM


def exact_frf(f_hz: np.ndarray, speed: float) -> np.ndarray:
    """The two-direction tool point whose modes soften with speed (bearing softening, 4% in
    frequency at the top speed), shape (n, 2, 2) [m/N]."""
    w = HZ * f_hz
    soft = 1 - 0.04 * (speed / TOP) ** 2
    g = np.zeros((f_hz.size, 2, 2), dtype=complex)
    for axis, modes in enumerate((EX.MODES_X, EX.MODES_Y)):
        for fn, z, k in modes:
            r = w / (HZ * fn * soft)
            g[:, axis, axis] += 1 / (k * soft**2 * (1 - r**2 + 2j * z * r))
    return g


def _write(tmp_path: Path) -> Path:
    entries = []
    for rpm in MEASURED_RPM:
        EX.write_csv(tmp_path / f"tap_{rpm}.csv", F, exact_frf(F, rpm * RPM))
        entries.append(f"    - {{spindle_speed_rpm: {rpm}, frf_file: tap_{rpm}.csv}}")
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        "structure:\n  frf_by_spindle_speed:\n" + "\n".join(entries) + "\n"
        "cutting: {teeth: 3, kt_n_per_mm2: 796, kr: 0.212, radial_immersion: 0.5}\n"
        "sweep:\n  spindle_speed_rpm: {min: 4000, max: 30000, points: 400}\n"
        "  chatter_freq_hz: {min: 300, max: 2000, points: 6000}\n  lobes: 40\n"
    )
    return cfg


@pytest.mark.slow
def test_speed_dependent_route_matches_exact_structure(tmp_path: Path) -> None:
    cfg, base = load_config(_write(tmp_path))
    model = build_problem(cfg, base)
    assert isinstance(model.cases[-1].family, SpeedDependentFRF)
    result = run_sweep(model)
    assert [c.rotor_speed_label for c in result.cases] == [
        *(f"{r:g}" for r in MEASURED_RPM),
        "spindle",
    ]
    got = result.cases[-1].boundary
    grid, w = model.spindle_speed, model.chatter_freq
    cut = Cutting(teeth=3, kt=796e6, kr=0.212, radial_immersion=0.5, milling="down")

    # The exact speed-dependent structure: every grid speed is its own node.
    def exact_over(nodes: np.ndarray) -> np.ndarray:
        return np.stack([exact_frf(w / HZ, s) for s in nodes])

    exact = speed_consistent_boundary(exact_over, grid, w, cut, 40, grid)
    lobe = exact.lobe
    steady = np.ones(grid.size, dtype=bool)
    for shift in range(-3, 4):  # away from cusps: the same lobe 3 grid points either side
        steady &= np.roll(lobe, shift) == lobe
    steady[:3] = steady[-3:] = False
    steady &= got.lobe == lobe
    assert steady.mean() > 0.8
    np.testing.assert_allclose(got.depth_limit[steady], exact.depth_limit[steady], rtol=0.01)
    # And the speed dependence matters: the 0-rpm measurement alone misses by more.
    static = result.cases[0].boundary.depth_limit
    assert np.max(np.abs(static[steady] / exact.depth_limit[steady] - 1)) > 0.05


def test_duplicate_speeds_and_range_refused(tmp_path: Path) -> None:
    cfg = _write(tmp_path)
    text = cfg.read_text()
    dup = tmp_path / "dup.yaml"
    dup.write_text(text.replace("spindle_speed_rpm: 5000,", "spindle_speed_rpm: 0,"))
    _fails(dup, "structure.frf_by_spindle_speed", "duplicate spindle speed 0 rpm")
    wide = tmp_path / "wide.yaml"
    wide.write_text(text.replace("max: 30000, points", "max: 32000, points"))
    _fails(wide, "sweep.spindle_speed_rpm", "outside the measured speeds 0–30000 rpm")
    sdm = tmp_path / "sdm.yaml"
    sdm.write_text(text + "  method: sdm\n")
    _fails(sdm, "no state-space model")


def test_bundled_by_speed_example_meets_each_measurement_at_its_speed() -> None:
    cfg, base = load_config(EX.OUT / "by_speed.yaml")
    result = run_sweep(build_problem(cfg, base))
    *each, consistent = result.cases
    assert [c.rotor_speed_label for c in each] == ["0", "15000", "30000"]
    # At a measured speed the speed-consistent limit is that measurement's own.
    top = consistent.boundary.depth_limit[-1]
    assert top == pytest.approx(each[-1].boundary.depth_limit[-1], rel=1e-12)
    assert top != pytest.approx(each[0].boundary.depth_limit[-1], rel=1e-3)


@pytest.mark.slow
def test_frf_command_shows_every_measured_speed(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from lobes.cli import app

    r = CliRunner().invoke(app, ["frf", str(EX.OUT / "by_speed.yaml"), "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    rows = (tmp_path / "frf.csv").read_text().splitlines()[1:]
    assert list(dict.fromkeys(row.split(",")[1] for row in rows)) == ["0", "15000", "30000"]


def test_a_structure_measured_at_spindle_speeds_is_named_by_its_measurements() -> None:
    """No rotor turns in a tap-tested machine: the cases are named by the speed each was
    measured at, and the speed-consistent one as interpolated between them, in the summary,
    in warnings and in the legend of lobes.png (an AMB spindle keeps its rotor speeds)."""
    import matplotlib

    matplotlib.use("Agg")
    from lobes.plot import lobes_figure
    from lobes.stability.methods import _title
    from lobes.stability.results import case_speed_text

    cfg, base = load_config(EX.OUT / "by_speed.yaml")
    problem = build_problem(cfg, base)
    result = run_sweep(problem)
    lines = result.summary()
    assert [line.split(":")[0] for line in lines] == [
        "measured at 0 rpm", "measured at 15000 rpm", "measured at 30000 rpm",
        "interpolated between the measured spindle speeds",
    ]  # fmt: skip
    assert "at 3 measured spindle speeds across it" in lines[-1]
    assert not any("rotor" in line for line in lines)
    assert _title(problem.cases[0]) == "measured at 0 rpm"
    fig = lobes_figure(result)
    legend = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts]
    assert "measured at 0 rpm" in legend
    assert "interpolated between the measured spindle speeds" in legend
    assert not any("rotor" in t for t in legend)
    import matplotlib.pyplot as plt

    plt.close(fig)
    assert case_speed_text("modal", "6000") == "rotor speed 6000 rpm"
    assert case_speed_text("modal", "spindle") == "rotor speed = spindle speed"
