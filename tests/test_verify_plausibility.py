"""`lobes verify` on runs that settle slowly or leave the linear range: "not settled" until
the run is long enough, and warnings beyond the air gap."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import CONFIGS
from conftest import run_cli as _run

import lobes


@pytest.mark.slow
def test_verify_li2023_step_is_not_settled_and_implausible(tmp_path: Path) -> None:
    # Before the fix: `verdict: stable` while the tool deflection in verify.csv reached 9.1 mm
    # and was still rising (the PD loop of Li & Zeng (2023) has a bandwidth of about 2 Hz).
    from lobes.sim.verify import verify_point
    from lobes.units import MM, RPM

    cfg = CONFIGS / "li2023_step.yaml"
    out = tmp_path / "v"
    r = _run("verify", str(cfg), "--spindle-speed-rpm", "10000", "--depth-mm", "0.05",
             "--out", str(out))  # fmt: skip
    assert r.exit_code == 0, r.output
    lines = r.stdout.splitlines()
    assert lines[0].startswith("verdict: not settled")
    assert "rotor speed 10000 rpm" in lines[1]
    c, base = lobes.load_config(cfg)
    res = verify_point(lobes.build_problem(c, base), 10000 * RPM, 0.05 * MM)
    assert res.simulation.verdict == "not settled"
    assert lines[2] == (
        f"predicted boundary (zero-order) at 10000 rpm: {res.predicted_depth / MM:.4g} mm; "
        f"asked depth is {0.05 * MM / res.predicted_depth:.3g}× that"
    )
    # The deflection in the file is implausible, and the warnings say so.
    data = np.genfromtxt(out / "verify.csv", delimiter=",", skip_header=1)
    assert np.abs(data[:, 2]).max() > 5  # mm
    assert "tool deflection reaches" in r.stderr
    assert "bearing axis" in r.stderr
    assert "touch down" in r.stderr


def _slow_structure_state_space(fn_hz: float):  # type: ignore[no-untyped-def]
    from lobes.structures import ModalStructure, Mode

    wn = 2 * np.pi * fn_hz
    return ModalStructure(
        modes_x=(Mode(wn, 0.7, 1e6),), modes_y=(Mode(wn, 0.7, 1e6),)
    ).state_space()


@pytest.mark.slow
def test_a_slow_drift_is_not_settled_until_the_run_is_long_enough() -> None:
    # A 1 Hz, ζ = 0.7 structure creeps to its static deflection with a time constant
    # 1/(ζωn) = 0.23 s: a 60-revolution run at 10000 rpm (0.36 s) is still drifting; ten
    # times as long has settled. The cut itself is far from any boundary.
    from lobes.cutting import Cutting
    from lobes.sim.milling import simulate_milling

    ss = _slow_structure_state_space(1.0)
    cut = Cutting(2, 6e8, 0.3, 0.5, "down")
    omega = 10000 * 2 * np.pi / 60
    short = simulate_milling(ss, cut, omega, 1e-4, revolutions=60)
    long = simulate_milling(ss, cut, omega, 1e-4, revolutions=600)
    assert short.verdict == "not settled"
    assert short.unsettled > 0.05
    assert long.verdict == "stable"
    assert long.unsettled < 0.05


def test_bearing_beyond_the_air_gap_is_a_warning() -> None:
    # configs/qiao2020_startup.yaml gives the magnet design (air gap 0.4 mm).
    import dataclasses

    from lobes.sim.verify import _plausibility, verify_point
    from lobes.units import MM, RPM

    c, base = lobes.load_config(CONFIGS / "qiao2020_startup.yaml")
    problem = lobes.build_problem(c, base)
    res = verify_point(problem, 10000 * RPM, 0.5 * MM, revolutions=8)
    assert res.warnings == ()
    probe = res.simulation.probe
    assert probe is not None
    assert probe.shape == (res.simulation.time.size, 4)
    # The probe is the rotor at the bearings: the rigid rotor's line through them passes
    # through the tool, in the rotor frame (y_milling = −y_rotor).
    sp = problem.spindle
    assert sp is not None
    f = (sp.tool_position - sp.bearings.a_position) / (
        sp.bearings.b_position - sp.bearings.a_position
    )
    x_tool = probe[:, 0] + f * (probe[:, 1] - probe[:, 0])
    y_tool = probe[:, 2] + f * (probe[:, 3] - probe[:, 2])
    u = res.simulation.displacement
    np.testing.assert_allclose(x_tool, u[:, 0], rtol=1e-9, atol=1e-12 * np.abs(u).max())
    np.testing.assert_allclose(-y_tool, u[:, 1], rtol=1e-9, atol=1e-12 * np.abs(u).max())
    scaled = dataclasses.replace(res.simulation, probe=probe * (0.5 * MM / np.abs(probe).max()))
    (warning,) = _plausibility(problem, scaled)
    assert "beyond the air gap of 0.4 mm" in warning
