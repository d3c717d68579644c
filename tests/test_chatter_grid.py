"""The chatter-frequency grid: refined around lightly damped modes (the closed form holds at
any damping), left alone where resolved, and warnings where no lobe reaches."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import CONFIGS, SLOT
from conftest import run_cli as _run
from conftest import write_config as _write


@pytest.mark.parametrize("zeta", [1e-6, 1e-9])
def test_light_damping_matches_the_closed_form(tmp_path: Path, zeta: float) -> None:
    # 1-DOF slotting: b_lim = 8kζ(1+ζ)/(N·Kt·Kr) (docs/theory.md §5). Before the fix the
    # 20000-point chatter grid missed the peak: 25× (ζ = 1e-6) to 88700× (1e-9) too deep.
    text = SLOT.replace("damping_ratio: 0.011", f"damping_ratio: {zeta:.1e}")
    out = tmp_path / "o"
    r = _run("sweep", str(_write(tmp_path, text)), "--out", str(out), "-q")
    assert r.exit_code == 0, r.output
    data = np.genfromtxt(out / "boundary.csv", delimiter=",", skip_header=1)
    k, n, kt, kr = 1.34005e6, 2, 6e8, 0.333333333333
    closed_mm = 8 * k * zeta * (1 + zeta) / (n * kt * kr) * 1e3
    assert np.nanmin(data[:, 3]) == pytest.approx(closed_mm, rel=1e-3)


def test_refinement_leaves_a_resolved_grid_alone() -> None:
    from lobes.chatter_grid import refine_near_modes
    from lobes.structures import ModalStructure, Mode

    w = np.linspace(600, 1600, 4000) * 2 * np.pi
    damped = ModalStructure(modes_x=(Mode(2 * np.pi * 922, 0.011, 1e6),))
    assert refine_near_modes(w, [damped]) is w
    light = ModalStructure(modes_x=(Mode(2 * np.pi * 922, 1e-7, 1e6),))
    fine = refine_near_modes(w, [light])
    assert np.all(np.diff(fine) > 0)
    assert fine[0] == w[0]
    assert fine[-1] == w[-1]
    # Points inside the half-power band 2ζωn around the mode.
    wn = 2 * np.pi * 922
    assert np.sum(np.abs(fine - wn) < 1e-7 * wn) >= 10


def test_check_says_how_many_points_the_refinement_added(tmp_path: Path) -> None:
    light = SLOT.replace("damping_ratio: 0.011", "damping_ratio: 1.0e-6")
    r = _run("check", str(_write(tmp_path, light)))
    assert r.exit_code == 0, r.output
    line = next(x for x in r.stdout.splitlines() if x.startswith("chatter frequencies"))
    found = re.findall(r"\((\d+) points: the (\d+) asked and (\d+)", line)
    total, asked, added = (int(v) for v in found[0])
    assert asked == 20000
    assert total == asked + added
    assert added > 0
    r = _run("check", str(_write(tmp_path, SLOT)))
    assert "(20000 points); spindle" in r.stdout


def test_empty_boundary_is_warned_naming_speeds_and_grid(tmp_path: Path) -> None:
    # 20 teeth with the default chatter grid: above about 2·ωc_max/N no lobe reaches.
    text = SLOT.replace("teeth: 2", "teeth: 20").replace(
        "  chatter_freq_hz: {min: 600, max: 1600, points: 20000}\n", ""
    )
    out = tmp_path / "o"
    r = _run("sweep", str(_write(tmp_path, text)), "--out", str(out), "-q")
    assert r.exit_code == 0, r.output
    data = np.genfromtxt(out / "boundary.csv", delimiter=",", skip_header=1)
    empty = np.isnan(data[:, 3])
    assert empty.sum() == 1404
    first = data[empty, 2].min()
    (warning,) = [x for x in r.stderr.splitlines() if "no lobe reaches" in x]
    assert f"no lobe reaches 1404 of 2000 spindle speeds ({first:.0f}–25000 rpm)" in warning
    assert "chatter grid 461–1844 Hz" in warning
    assert "sweep.chatter_freq_hz.max" in warning
    run = json.loads((out / "run.json").read_text())
    assert any("no lobe reaches 1404" in w for w in run["warnings"])


def test_speed_range_out_of_reach_is_warned(tmp_path: Path) -> None:
    text = SLOT.replace("min: 5000, max: 25000", "min: 5.0e5, max: 1.0e6")
    r = _run("sweep", str(_write(tmp_path, text)), "--out", str(tmp_path / "o"), "-q")
    assert r.exit_code == 0, r.output
    assert "no lobe reaches 2000 of 2000 spindle speeds (500000–1000000 rpm)" in r.stderr


def test_bundled_configs_have_no_empty_boundary_warning(tmp_path: Path) -> None:
    r = _run("sweep", str(CONFIGS / "benchmark_1dof_slot.yaml"), "--out", str(tmp_path), "-q")
    assert r.exit_code == 0
    assert "no lobe reaches" not in r.stderr
