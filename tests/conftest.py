"""Shared fixtures and constants: the 1-DOF benchmark of docs/theory.md §6 (Insperger &
Stépán 2004). Test modules import the constants from here instead of redefining them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lobes.cli import app
from lobes.cutting import Cutting
from lobes.structures import ModalStructure, Mode

FN_HZ = 922.0
WN = 2 * np.pi * FN_HZ  # rad/s
ZETA = 0.011
MASS_KG = 0.03993
STIFFNESS = MASS_KG * WN**2  # N/m
KT = 6e8  # N/m²
KR = 1 / 3


@pytest.fixture
def one_dof() -> ModalStructure:
    return ModalStructure(modes_x=(Mode(2 * np.pi * FN_HZ, ZETA, STIFFNESS),))


@pytest.fixture
def slotting() -> Cutting:
    return Cutting(teeth=2, kt=KT, kr=KR, radial_immersion=1.0, milling="down")


BASE_CONFIG = """\
name: test
structure:
  modes:
    x: [{frequency_hz: 922, damping_ratio: 0.011, stiffness_n_per_m: 1.34005e6}]
cutting:
  teeth: 2
  kt_n_per_mm2: 600
  kr: 0.333333333333
  radial_immersion: 1.0
  milling: down
sweep:
  spindle_speed_rpm: {min: 5000, max: 25000, points: 400}
  chatter_freq_hz: {min: 600, max: 1600, points: 4000}
  lobes: 12
output:
  dir: out
"""


@pytest.fixture
def base_config() -> str:
    return BASE_CONFIG


# The command line, as the CLI tests drive it.
ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
SLOT = (CONFIGS / "benchmark_1dof_slot.yaml").read_text()
_RUNNER = CliRunner()


def write_config(tmp_path: Path, text: str, name: str = "c.yaml") -> Path:
    """``text`` written to ``tmp_path / name``; the path."""
    p = tmp_path / name
    p.write_text(text)
    return p


def run_cli(*args: str):  # type: ignore[no-untyped-def]
    """``lobes ARGS`` through typer's CliRunner (stdout and stderr apart)."""
    return _RUNNER.invoke(app, list(args))


def file_bytes(out: Path) -> dict[str, bytes]:
    """Every file in ``out`` by name, with its bytes."""
    return {p.name: p.read_bytes() for p in sorted(out.iterdir())}
