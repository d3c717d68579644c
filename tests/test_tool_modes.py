"""Tool modes in series with the AMB spindle (docs/theory.md §4): the receptance adds at the
tool point, the state space carries the modes as extra states, and every route agrees.

Rotor and bearings of Qiao & Tang (2020), Table 1."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lobes.amb.bearings import Bearings
from lobes.amb.controllers import DecentralizedPID, ModalDecoupling
from lobes.amb.rotor import Rotor
from lobes.amb.spindle import AmbSpindle
from lobes.config.build import build_problem
from lobes.config.schema import parse_config
from lobes.cutting import Cutting
from lobes.stability.sdm import Discretization, sdm_boundary
from lobes.stability.zoa import lobe_boundary, zoa_lobes
from lobes.structures import ModalStructure, Mode

TWO_PI = 2 * np.pi
RPM = TWO_PI / 60
ROTOR = Rotor(25.8, 0.2251, 0.3388)
BEARINGS = Bearings(-0.15, 0.15, 15.08e4, 37.7)
TOOL = ModalStructure(
    (Mode(TWO_PI * 2000, 0.025, 3e7), Mode(TWO_PI * 3100, 0.03, 8e7)),
    (Mode(TWO_PI * 2100, 0.02, 4e7),),
)
CUT = Cutting(teeth=4, kt=2173e6, kr=0.3, radial_immersion=0.5, milling="down")
W = np.linspace(TWO_PI * 200, TWO_PI * 5000, 4000)


def _spindle(**kw: object) -> AmbSpindle:
    return AmbSpindle.collocated(ROTOR, BEARINGS, tool_position=0.30, tool_modes=TOOL, **kw)  # type: ignore[arg-type]


# A spindle held a million times stiffer than the tool: the tool point sees the tool alone.
STIFF = ModalDecoupling.from_targets(ROTOR, (TWO_PI * 2e5, 0.1), (TWO_PI * 2e5, 0.1))
REAL = ModalDecoupling.from_targets(ROTOR, (TWO_PI * 150, 0.2), (TWO_PI * 250, 0.2), TWO_PI * 3000)


def test_stiff_spindle_frf_is_the_tool_modes() -> None:
    g = _spindle().tool_frf(STIFF, W, np.array([0.0, 12000 * RPM]))
    ref = TOOL.frf(W)
    scale = np.abs(ref).max()
    assert np.abs(g - ref).max() < 1e-4 * scale
    # and without them, the same spindle is five orders of magnitude stiffer
    bare = dataclasses.replace(_spindle(), tool_modes=None).tool_frf(STIFF, W, 0.0)
    assert np.abs(bare).max() < 1e-4 * scale


def test_tool_frf_is_spindle_plus_tool() -> None:
    sp = _spindle(amplifier_bandwidth=TWO_PI * 3000, sensor_bandwidth=TWO_PI * 1e4)
    bare = dataclasses.replace(sp, tool_modes=None)
    speeds = np.array([0.0, 15000 * RPM])
    g = sp.tool_frf(REAL, W, speeds)
    assert np.allclose(g, bare.tool_frf(REAL, W, speeds) + TOOL.frf(W), rtol=1e-12, atol=0)


@pytest.mark.parametrize("delay", [0.0, 50e-6])
@pytest.mark.parametrize("ctrl", [REAL, DecentralizedPID(3.08e5, 64.5, 0.0, TWO_PI * 4000)])
@pytest.mark.slow
def test_state_space_frf_equals_tool_frf(delay: float, ctrl: object) -> None:
    """Independent routes: (iωI − A)⁻¹ of the augmented state space against the 4×4 solves
    (delay exact) plus the tool receptance; Padé order 6 is good to ~1e-9 below 5 kHz."""
    sp = _spindle(
        amplifier_bandwidth=TWO_PI * 3000, sensor_bandwidth=TWO_PI * 1e4, loop_delay=delay
    )
    speed = 12000 * RPM
    ss = sp.state_space(ctrl, speed)  # type: ignore[arg-type]
    n_tool = 2 * 3
    bare = dataclasses.replace(sp, tool_modes=None).state_space(ctrl, speed)  # type: ignore[arg-type]
    assert ss.a.shape[0] == bare.a.shape[0] + n_tool
    g_ss = ss.frf(W)
    g = sp.tool_frf(ctrl, W, speed)[0]  # type: ignore[arg-type]
    assert np.abs(g_ss - g).max() < 1e-7 * np.abs(g).max()


@pytest.mark.parametrize("delay", [0.0, 50e-6])
def test_batched_poles_are_the_state_space_eigenvalues(delay: float) -> None:
    sp = _spindle(
        amplifier_bandwidth=TWO_PI * 3000, sensor_bandwidth=TWO_PI * 1e4, loop_delay=delay
    )
    speeds = np.array([0.0, 6000 * RPM, 15000 * RPM])
    poles = sp.poles(REAL, speeds)
    for lam, speed in zip(poles, speeds, strict=True):
        ref = np.linalg.eigvals(sp.state_space(REAL, speed).a)
        assert lam.size == ref.size
        # each pole of one list is a pole of the other, to rounding
        gap = np.abs(lam[:, None] - ref[None, :]).min(axis=1)
        assert gap.max() <= 1e-9 * np.abs(ref).max()


def test_sdm_on_stiff_spindle_equals_sdm_on_the_tool() -> None:
    """SDM on the augmented AMB state space (stiff spindle) against SDM on the tool's own
    modal state space, and both near ZOA's speeds of the lobe minima."""
    speeds = np.array([6000.0, 9000.0, 14000.0]) * RPM
    # The same map on both: the resolution rule could give them different step counts, as
    # it unfolds the chatter frequency near each structure's own dominant frequency.
    sdm = Discretization(40, resolve=False)
    amb = sdm_boundary(_spindle().state_space(STIFF, 0.0), CUT, speeds, 0.05, sdm)
    ref = sdm_boundary(TOOL.state_space(), CUT, speeds, 0.05, sdm)
    assert np.all(np.isfinite(ref.depth_limit))
    assert np.allclose(amb.depth_limit, ref.depth_limit, rtol=1e-3)


def test_zoa_on_stiff_spindle_equals_zoa_on_the_tool() -> None:
    grid = np.linspace(3000, 20000, 300) * RPM
    b_amb = lobe_boundary(zoa_lobes(_spindle().tool_frf(STIFF, W, 0.0)[0], W, CUT, 30), grid)
    b_ref = lobe_boundary(zoa_lobes(TOOL.frf(W), W, CUT, 30), grid)
    assert np.allclose(b_amb.depth_limit, b_ref.depth_limit, rtol=1e-3)


CONFIG = """
structure:
  amb_spindle:
    rotor: {mass_kg: 25.8, transverse_inertia_kgm2: 0.2251, polar_inertia_kgm2: 0.3388}
    bearings: {a_position_m: -0.15, b_position_m: 0.15,
               displacement_stiffness_n_per_m: 15.08e4, current_stiffness_n_per_a: 37.7}
    tool_position_m: 0.30
    tool_modes:
      x: [{frequency_hz: 2000, damping_ratio: 0.025, stiffness_n_per_m: 3e7}]
      y: [{frequency_hz: 2100, damping_ratio: 0.02, stiffness_n_per_m: 4e7}]
controllers:
  - name: pid
    decentralized: {translation: {frequency_hz: 150, damping_ratio: 0.1}}
cutting: {teeth: 4, kt_n_per_mm2: 2173, kr: 0.3, radial_immersion: 1.0}
sweep:
  spindle_speed_rpm: {min: 1500, max: 16000, points: 50}
"""


def test_config_builds_tool_modes_and_widens_the_band() -> None:
    model = build_problem(parse_config(CONFIG), base_dir=None)  # type: ignore[arg-type]
    sp = model.spindle
    assert sp is not None
    assert isinstance(sp, AmbSpindle)
    assert sp.tool_modes is not None
    assert sp.tool_modes.modes_x[0].natural_freq == pytest.approx(TWO_PI * 2000)
    assert sp.tool_modes.modes_y[0].stiffness == pytest.approx(4e7)
    # the default chatter band reaches past the tool modes
    assert model.chatter_freq[-1] >= TWO_PI * 2100


def test_config_rejects_a_bad_tool_mode() -> None:
    from lobes.errors import InputError

    bad = CONFIG.replace("damping_ratio: 0.02,", "damping_ratio: -0.02,")
    with pytest.raises(InputError, match=r"tool_modes\.y"):
        parse_config(bad)
