"""Shared fixtures and constants: the 1-DOF benchmark of docs/theory.md §6 (Insperger &
Stépán 2004). Test modules import the constants from here instead of redefining them."""

from __future__ import annotations

import numpy as np
import pytest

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
