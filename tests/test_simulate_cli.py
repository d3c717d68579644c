"""`lobes simulate` through the CLI on the bundled Li & Zeng (2023)
step config, and its bad inputs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lobes.cli import app

runner = CliRunner()
CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def _config(tmp_path: Path, old: str = "", new: str = "") -> Path:
    text = (CONFIGS / "li2023_step.yaml").read_text().replace("duration_s: 1.0", "duration_s: 0.6")
    if old:
        assert old in text
        text = text.replace(old, new)
    p = tmp_path / "sim.yaml"
    p.write_text(text)
    return p


@pytest.mark.slow
def test_simulate_writes_contract_columns_and_metrics(tmp_path: Path) -> None:
    out = tmp_path / "o"
    r = runner.invoke(app, ["simulate", str(_config(tmp_path)), "--out", str(out)])
    assert r.exit_code == 0, r.output
    header = (out / "simulation.csv").read_text().splitlines()[0].split(",")
    assert header[:11] == [
        "controller", "time_s", "x_a_mm", "x_b_mm", "y_a_mm", "y_b_mm", "z_mm",
        "i_xa_a", "i_xb_a", "i_ya_a", "i_yb_a",
    ]  # fmt: skip
    data = np.genfromtxt(out / "simulation.csv", delimiter=",", skip_header=1, usecols=(1, 2))
    # The step: x_A ends at the 0.125 mm command (PD settles in about 0.3 s, Li & Zeng (2023) §5.1).
    assert data[-1, 1] == pytest.approx(0.125, rel=0.02)
    run = json.loads((out / "run.json").read_text())
    assert set(run["metrics"]) == {"PD", "fuzzy PD", "SMC"}
    assert run["metrics"]["SMC"]["settling_time_s"] < 0.1
    assert "settling_time [s]" in r.stdout  # stdout in the README units
    assert (out / "simulation.png").stat().st_size > 0


@pytest.mark.parametrize(
    ("old", "new", "where"),
    [
        ("scenario: step", "scenario: jump", "simulation.scenario"),
        ("duration_s: 0.6", "duration_s: 0", "simulation.duration_s"),
        ("sample_rate_hz: 10000", "sample_rate_hz: 500", "sample_rate"),
        ("simulation:\n", "simulation_x:\n", "simulation_x"),
    ],
)
def test_simulate_bad_input(tmp_path: Path, old: str, new: str, where: str) -> None:
    out = tmp_path / "o"
    r = runner.invoke(app, ["simulate", str(_config(tmp_path, old, new)), "--out", str(out)])
    assert r.exit_code == 2, r.output
    assert len(r.stderr.strip().splitlines()) == 1
    assert where in r.stderr
    assert not out.exists()


def test_simulate_needs_a_simulation_section(tmp_path: Path) -> None:
    text = (CONFIGS / "qiao2020_amb_spindle.yaml").read_text()
    p = tmp_path / "c.yaml"
    p.write_text(text)
    r = runner.invoke(app, ["simulate", str(p), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2
    assert r.stderr.startswith("error: simulation:")
