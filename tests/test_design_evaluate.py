"""The batch kernel of `lobes design` against the one-at-a-time AmbSpindle route.

Spindle of Qiao & Tang (2020), Table 1, with a 3 kHz amplifier, 10 kHz sensors, a 50 µs
loop delay and a tool mode; candidates drawn at random inside the default bounds, so
that stable, unstable, feasible and infeasible ones all occur."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lobes.amb.bearings import Bearings
from lobes.amb.rotor import Rotor
from lobes.amb.spindle import AmbSpindle
from lobes.cutting import Cutting
from lobes.design.candidates import DEFAULT_BOUNDS, PARAMETERS, controller_of
from lobes.design.evaluate import DesignProblem, evaluate, evaluate_serial
from lobes.structures import ModalStructure, Mode

TWO_PI = 2 * np.pi
RPM = TWO_PI / 60
ROTOR = Rotor(25.8, 0.2251, 0.3388)
BEARINGS = Bearings(-0.15, 0.15, 15.08e4, 37.7)
TOOL = ModalStructure((Mode(TWO_PI * 2200, 0.025, 3e7),), (Mode(TWO_PI * 2300, 0.025, 3.5e7),))
SPINDLE = AmbSpindle.collocated(ROTOR, BEARINGS, 0.30, TWO_PI * 3000, TWO_PI * 1e4, 50e-6, TOOL)
CUT = Cutting(teeth=4, kt=2173e6, kr=0.3, radial_immersion=1.0, milling="down")


def _problem(family: str, spindle: AmbSpindle = SPINDLE) -> DesignProblem:
    return DesignProblem(
        spindle=spindle,
        cutting=CUT,
        family=family,  # type: ignore[arg-type]
        chatter_freq=np.geomspace(TWO_PI * 50, TWO_PI * 4000, 500),
        sensitivity_freq=np.geomspace(TWO_PI * 10, TWO_PI * 5000, 150),
        spindle_speed=np.linspace(3000, 16000, 60) * RPM,
        rotor_speeds=np.linspace(0, 16000, 5) * RPM,
        lobes=25,
        window=None,
        min_damping_ratio=0.05,
        max_sensitivity=3.0,
    )


def _candidates(family: str, n: int, seed: int) -> np.ndarray:
    bounds = np.array([DEFAULT_BOUNDS[family][p] for p in PARAMETERS[family]])
    rng = np.random.default_rng(seed)
    return bounds[:, 0] + (bounds[:, 1] - bounds[:, 0]) * rng.random((n, bounds.shape[0]))


@pytest.mark.parametrize(
    ("family", "spindle"),
    [
        ("modal", SPINDLE),
        ("decentralized", SPINDLE),
        ("modal", dataclasses.replace(SPINDLE, loop_delay=0.0, amplifier_bandwidth=None)),
        # bearings off centre: no translation/tilt split of the loop
        ("modal", dataclasses.replace(SPINDLE, bearings=Bearings(-0.13, 0.17, 15.08e4, 37.7))),
    ],
)
def test_batch_equals_one_at_a_time(family: str, spindle: AmbSpindle) -> None:
    problem = _problem(family, spindle)
    x = _candidates(family, 24, seed=3)
    if family == "decentralized":  # PID gains that mostly work: near the 150 Hz target
        x[:, 0] = np.geomspace(1.5e5, 6e5, 24)
        x[:, 1] = np.geomspace(20, 200, 24)[::-1]
        x[:, 2] = np.linspace(0, 2e6, 24)
    batch, serial = evaluate(problem, x), evaluate_serial(problem, x)
    stable = serial.min_damping_ratio > 0
    # feasible and infeasible candidates both occur, or the comparison proves little
    assert serial.feasible.any()
    assert not serial.feasible.all()
    np.testing.assert_array_equal(batch.feasible, serial.feasible)
    np.testing.assert_array_equal(batch.min_damping_ratio > 0, stable)
    np.testing.assert_allclose(
        batch.min_damping_ratio[stable], serial.min_damping_ratio[stable], rtol=0, atol=1e-9
    )
    np.testing.assert_allclose(
        batch.sensitivity_peak[stable], serial.sensitivity_peak[stable], rtol=1e-9
    )
    f = serial.feasible
    np.testing.assert_allclose(batch.boundary[f], serial.boundary[f], rtol=1e-8)
    np.testing.assert_allclose(batch.objective[f], serial.objective[f], rtol=1e-8)
    assert np.all(np.isnan(batch.objective[~f]))


def test_window_objective_is_the_lowest_limit_in_the_window() -> None:
    lo, hi = 8000 * RPM, 12000 * RPM
    problem = dataclasses.replace(_problem("modal"), window=(lo, hi))
    x = np.array([[150.0, 0.3, 200.0, 0.3, 3000.0]])
    ev = evaluate(problem, x)
    assert ev.feasible[0]
    grid = problem.spindle_speed
    inside = (grid >= lo) & (grid <= hi)
    assert ev.objective[0] == ev.boundary[0, inside].min()
    assert ev.objective[0] >= ev.boundary[0].min()


def test_unstable_candidate_is_infeasible_and_named_by_its_damping() -> None:
    """The bundled modal tilt at 400 Hz, ζ = 0.1, on this hardware: unstable (a root
    with negative damping), as AmbSpindle.check_stable says."""
    x = np.array([[150.0, 0.1, 400.0, 0.1, 9000.0]])
    ev = evaluate(_problem("modal"), x)
    assert ev.min_damping_ratio[0] < 0
    assert not ev.feasible[0]
    assert np.isinf(ev.max_sensitivity[0])
    from lobes.errors import UnstableLoopError

    with pytest.raises(UnstableLoopError, match="unstable"):
        SPINDLE.check_stable(
            controller_of("modal", x[0], ROTOR), _problem("modal").rotor_speeds, "c"
        )


@pytest.mark.parametrize("family", ["modal", "decentralized"])
def test_a_candidates_figures_do_not_depend_on_its_batch(family: str) -> None:
    """Bit for bit: the Dask route splits a population differently from the local one,
    and the search must not see the difference."""
    problem = _problem(family)
    x = _candidates(family, 12, seed=5)
    if family == "decentralized":  # PID gains that mostly work; some without integrator
        x[:, 0] = np.geomspace(1.5e5, 6e5, 12)
        x[:, 1] = np.geomspace(20, 200, 12)[::-1]
        x[:, 2] = np.where(np.arange(12) % 3 == 0, 0.0, 1e6)
    whole = evaluate(problem, x)
    assert whole.feasible.any()
    for step in (1, 5):
        parts = [evaluate(problem, x[i : i + step]) for i in range(0, 12, step)]
        for name in ("min_damping_ratio", "sensitivity_peak", "boundary", "objective"):
            got = np.concatenate([getattr(p, name) for p in parts])
            np.testing.assert_array_equal(got, getattr(whole, name), err_msg=f"{name}, {step}")
