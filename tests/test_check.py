"""`lobes check` on AMB loops without oscillatory modes, with no robustness margin, or barely
stable."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import CONFIGS
from conftest import run_cli as _run
from conftest import write_config as _write

import lobes


def test_check_lists_the_real_poles_of_loops_without_modes() -> None:
    # Li & Zeng's (2023) fuzzy PD and sliding mode linearize to loops with only real poles:
    # before the fix the mode tables had a header and no rows.
    r = _run("check", str(CONFIGS / "li2023_step.yaml"))
    assert r.exit_code == 0, r.output
    blocks = r.stdout.split("\n\n")
    fuzzy = next(b for b in blocks if b.startswith("fuzzy PD at 0 rpm"))
    smc = next(b for b in blocks if b.startswith("SMC at 0 rpm"))
    for block in (fuzzy, smc):
        assert "mode  frequency_hz" not in block
        assert "only real poles" in block
    # The sliding surface (slope 100 1/s) and the reaching law (200 1/s, plus 1 1/s from
    # the switching gain over the boundary layer) set the poles of the linearized SMC.
    assert "s = -100 1/s (×4), -201 1/s (×4)" in smc


def test_zone_d_of_li2023_pd_is_physical_and_warned() -> None:
    # A decoupled PD loop of bandwidth ωc = sqrt(kp) = sqrt(150) rad/s ≈ 1.95 Hz far below
    # the open-loop unstable poles p = sqrt(ks_eff/m) of the negative stiffness must have a
    # static sensitivity of about (p/ωc)²; check the numbers independently of the report.
    from lobes.reports import check_report, loop_bandwidth

    c, base = lobes.load_config(CONFIGS / "li2023_step.yaml")
    problem = lobes.build_problem(c, base)
    rep = next(x for x in check_report(problem) if x.controller == "PD")
    sp = problem.spindle
    assert sp is not None
    # Per plane, rotor (m, J) on the negative stiffness ks at z = a, b: K = ks [[2, a + b],
    # [a + b, a² + b²]] (the bearings are not symmetric, so translation and tilt mix).
    m, j, ks = sp.rotor.mass, sp.rotor.transverse_inertia, sp.bearings.ks
    a, b = sp.bearings.a_position, sp.bearings.b_position
    k = ks * np.array([[2, a + b], [a + b, a**2 + b**2]])
    p = np.sort(np.sqrt(np.linalg.eigvals(np.diag([1 / m, 1 / j]) @ k).real))
    np.testing.assert_allclose(rep.open_loop_poles, np.repeat(p, 2), rtol=1e-9)
    assert p[0] == pytest.approx(np.sqrt(2 * ks / m), rel=0.01)  # about sqrt(ks_eff/m)
    assert loop_bandwidth(rep) == pytest.approx(np.sqrt(150.0), rel=1e-6)
    lo = (rep.open_loop_poles[0] / np.sqrt(150.0)) ** 2
    hi = (rep.open_loop_poles[-1] / np.sqrt(150.0)) ** 2
    assert lo < rep.sensitivity_peak.min() <= rep.sensitivity_peak.max() < hi
    # The peak is the static one: |S| at 0.01 Hz, which the old 1 Hz grid missed (2029).
    s0 = np.abs(
        np.diagonal(
            sp.output_sensitivity(
                dict(problem.controllers)["PD"], np.array([2 * np.pi * 1e-3]), 0.0
            )[0, 0]
        )
    )
    np.testing.assert_allclose(rep.sensitivity_peak, s0, rtol=1e-3)
    r = _run("check", str(CONFIGS / "li2023_step.yaml"))
    warning = next(x for x in r.stderr.splitlines() if x.startswith("warning: PD:"))
    assert "zone D" in warning
    assert "no robustness margin" in warning
    assert "this is physical" in warning


def _barely_stable(tmp_path: Path) -> Path:
    text = (CONFIGS / "qiao2020_amb_spindle.yaml").read_text()
    text = text.replace(
        "    tool_position_m: 0.30", "    tool_position_m: 0.30\n    loop_delay_s: 7.6538e-5"
    )
    text = text.replace("points: 2000", "points: 200").replace("points: 20000", "points: 4000")
    return _write(tmp_path, text)


@pytest.mark.slow
def test_barely_stable_loop_is_warned_in_check_and_sweep(tmp_path: Path) -> None:
    cfg = _barely_stable(tmp_path)
    r = _run("check", str(cfg))
    assert r.exit_code == 0, r.output
    assert "warning: modal decoupling: barely stable, damping ratio below 0.02" in r.stderr
    assert "warning: modal decoupling: peak sensitivity" in r.stderr
    assert "zone D" in r.stderr
    out = tmp_path / "o"
    r = _run("sweep", str(cfg), "--out", str(out), "-q")
    assert r.exit_code == 0, r.output
    assert "barely stable" in r.stderr
    warnings = json.loads((out / "run.json").read_text())["warnings"]
    assert any("barely stable" in w for w in warnings)
    assert any("zone D" in w for w in warnings)
    # The bundled config, without the delay, passes without either warning.
    r = _run("check", str(CONFIGS / "qiao2020_amb_spindle.yaml"))
    assert "barely stable" not in r.stderr
    assert "zone D" not in r.stderr
