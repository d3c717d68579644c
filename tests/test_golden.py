"""Every bundled config gives the boundary.csv it gave at the recorded commit.

The reference files in ``tests/data/golden`` were written by ``lobes sweep`` at commit a32f9e8,
before any module moved. ZOA boundaries must agree to 1e-12 relative (the CSV's printed
digits); the SDM one to 0.5%.
Regenerate them only for a change that is meant to move the numbers, and say so in the commit.
Regenerated on purpose since: qiao2020_design (the light-damping grid refinement) and
both speed-consistent configs when the consistent boundary began to refine its nodes
(qiao2020_amb_spindle moved by at most 0.05%, qiao2020_design by 0.65% at its barely damped
controller; the worst error against the exact per-speed solution is unchanged,
benchmarks/consistent_nodes.py), and variable_pitch when the several-delay SDM began to
solve its crossing by interpolation of log ρ (until the estimate moves by less than 1e-5
relative) instead of ``brentq`` to its 1e-4 tolerance (moved by at most 3.9e-5, chatter
frequencies by 5.2e-6). Written when its config was added: qiao2020_filters, variable_pitch,
speed_variation (its varied boundary to 1e-3: that root search's tolerance is 1e-4 and it
continues from the neighbouring speed, whose chunk on the process pool depends
on the cores).
"""

from __future__ import annotations

import csv
import gzip
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lobes.cli import app

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden"
# The flexible rotor's configs have no recorded boundary: tests/test_flexible_loop.py checks
# its loop against the rigid spindle, the state space and python-control, and
# tests/test_design_flexible.py the design config's route.
FLEXIBLE = {"qiao2020_flexible", "qiao2020_flexible_design"}
CONFIGS = sorted(c for c in (ROOT / "configs").glob("*.yaml") if c.stem not in FLEXIBLE)


def _read(path: Path) -> list[dict[str, str]]:
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt", newline="") as f:  # type: ignore[operator]
        return list(csv.DictReader(f))


def _compare(new: list[dict[str, str]], old: list[dict[str, str]], rtol: float) -> None:
    assert len(new) == len(old)
    for key in ("controller", "rotor_speed_rpm", "lobe"):
        assert [r[key] for r in new] == [r[key] for r in old], key
    for key in ("spindle_speed_rpm", "b_lim_mm", "chatter_freq_hz"):
        a = np.array([float(r[key]) if r[key] else np.nan for r in new])
        b = np.array([float(r[key]) if r[key] else np.nan for r in old])
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b), err_msg=key)
        ok = ~np.isnan(b)
        np.testing.assert_allclose(a[ok], b[ok], rtol=rtol, atol=0, err_msg=key)


_SLOW = {
    "qiao2020_design",
    "qiao2020_amb_spindle",
    "qiao2020_filters",
    "li2023_tracking",
    "li2023_disturbance",
    "li2023_step",
    "variable_pitch",
    "speed_variation",
}  # seconds each (speed_variation: a minute)

# Relative tolerance per config where the boundary is not ZOA's (the default 1e-12).
_RTOL = {"speed_variation": 1e-3}


@pytest.mark.parametrize(
    "config",
    [
        pytest.param(c, id=c.stem, marks=[pytest.mark.slow] if c.stem in _SLOW else [])
        for c in CONFIGS
    ],
)
def test_bundled_config_boundary_unchanged(config: Path, tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["sweep", str(config), "--out", str(tmp_path), "--quiet"])
    assert result.exit_code == 0, result.output
    _compare(
        _read(tmp_path / "boundary.csv"),
        _read(GOLDEN / f"{config.stem}.boundary.csv.gz"),
        _RTOL.get(config.stem, 1e-12),
    )


def test_sdm_boundary_unchanged(tmp_path: Path) -> None:
    config = GOLDEN / "sdm_slot.yaml"
    result = CliRunner().invoke(app, ["sweep", str(config), "--out", str(tmp_path), "--quiet"])
    assert result.exit_code == 0, result.output
    _compare(_read(tmp_path / "boundary.csv"), _read(GOLDEN / "sdm_slot.boundary.csv.gz"), 5e-3)
