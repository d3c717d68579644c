"""Shared fixtures and constants: the 1-DOF benchmark of docs/theory.md §6 (Insperger &
Stépán 2004). Test modules import the constants from here instead of redefining them."""

from __future__ import annotations

from pathlib import Path
from typing import Any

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


def rigid_rotor_plant(
    mass: float,
    inertia: float,
    spin_inertia: float,
    ks: float,
    ki: float,
    bearings: tuple[float, float],
    sensors: tuple[float, float],
    tool: float,
) -> Any:
    """The rigid AMB rotor by hand from docs/theory.md §1 as a python-control system, sharing
    no code with lobes.amb: ``x(z) = x + z θy``, ``y(z) = y − z θx``, forces entering as
    virtual work. mass [kg], inertia (transverse) [kg m²], spin_inertia: polar inertia ×
    rotor speed [kg m²/s], ks [N/m], ki [N/A], positions [m] from the centre of mass.

    States [x, y, θx, θy, ẋ, ẏ, θ̇x, θ̇y]; inputs [ixA, ixB, iyA, iyB, fx_t, fy_t] (rotor
    frame) named i0..i3, fx, fy; outputs [sxA, sxB, syA, syB, ux_t, uy_t] named s0..s3, ux,
    uy."""
    import control

    def arms(z: float) -> np.ndarray:  # generalized force of (fx, fy) at z: [fx, fy, −z fy, z fx]
        return np.array([[1, 0], [0, 1], [0, -z], [z, 0]], dtype=float)

    def disp(z: float) -> np.ndarray:
        return arms(z).T

    (za, zb), (sa, sb), zt = bearings, sensors, tool
    kin = np.zeros((4, 8))
    kin[:, 4:] = np.eye(4)
    inv_m = np.diag([1 / mass, 1 / mass, 1 / inertia, 1 / inertia])
    stiff = ks * (arms(za) @ disp(za) + arms(zb) @ disp(zb))  # negative-stiffness pull
    gyro = np.zeros((4, 4))
    gyro[2, 3], gyro[3, 2] = spin_inertia, -spin_inertia
    a = np.vstack([kin, np.hstack([inv_m @ stiff, -inv_m @ gyro])])
    b_cur = np.hstack([arms(za)[:, [0]], arms(zb)[:, [0]], arms(za)[:, [1]], arms(zb)[:, [1]]])
    b = np.vstack([np.zeros((4, 6)), inv_m @ np.hstack([ki * b_cur, arms(zt)])])
    sens = np.vstack([disp(sa)[0], disp(sb)[0], disp(sa)[1], disp(sb)[1]])
    c = np.hstack([np.vstack([sens, disp(zt)]), np.zeros((6, 4))])
    return control.ss(
        a,
        b,
        c,
        0,
        inputs=[*(f"i{k}" for k in range(4)), "fx", "fy"],
        outputs=[*(f"s{k}" for k in range(4)), "ux", "uy"],
        name="rotor",
    )
