"""`lobes design` on the flexible rotor of configs/qiao2020_flexible_design.yaml and with
``design.filters``: the batch kernel against the one-at-a-time AmbSpindle route, the two
damping classes, the designed filters in design.yaml through `lobes sweep`, SDM and time
domain on the design, bad filter input, and the rigid design's structural-mode band."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import lobes.design.run as design_run
from lobes.amb.bearings import Bearings
from lobes.amb.controllers import DecentralizedPID
from lobes.amb.rotor import Rotor
from lobes.amb.spindle import STABILITY_MARGIN, AmbSpindle
from lobes.cli import app
from lobes.config.build import build_problem
from lobes.config.design_build import build_design
from lobes.config.schema import parse_config
from lobes.design import station_kernel as sk
from lobes.design.candidates import controller_of
from lobes.design.evaluate import DesignProblem, class_damping_serial, evaluate, evaluate_serial
from lobes.design.loop_basis import loop_blocks
from lobes.design.optimize import SearchSettings
from lobes.design.rigid_band import GAIN_LEVEL, rigid_plant_band
from lobes.stability.sweep import run_sweep
from lobes.units import HZ

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "qiao2020_flexible_design.yaml"

# A design the bundled search finds (lobes design configs/qiao2020_flexible_design.yaml):
# feasible, with its notch at 4.06 kHz and a resonant 1.26 kHz low pass.
DESIGNED = [55.566, 0.435434, 110.954, 0.724783, 8638.46]
DESIGNED += [4060.07, 194.922, 20.531, 1261.71, 0.161404]  # notch, low pass
# Narrow ranges around it, so that a small search lands on a feasible design in seconds.
NARROW = """  bounds:
    translation_hz: [52, 60]
    translation_damping: [0.4, 0.47]
    tilt_hz: [105, 115]
    tilt_damping: [0.7, 0.75]
    derivative_filter_hz: [8000, 9000]
  filters:
    - notch: {frequency_hz: [4000, 4100], width_hz: [180, 210], depth_db: [19, 22]}
    - low_pass: {frequency_hz: [1250, 1270], damping_ratio: 0.161404}
"""


def _text(**replace: str) -> str:
    """The bundled flexible design config on coarse grids, with text replacements."""
    text = CONFIG.read_text(encoding="utf-8")
    text = text.replace("points: 1000}", "points: 120}").replace("points: 10000}", "points: 2500}")
    text = text.replace("[spindle]", "[spindle]\n  speed_consistent_nodes: 17")
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


def _narrow() -> str:
    text = _text()
    start = text.index("  bounds:\n")
    end = text.index("  constraints:\n")
    return text[:start] + NARROW + text[end:]


def _problem(text: str | None = None) -> DesignProblem:
    """The search's problem of the config on small grids, so that the one-at-a-time route
    takes seconds."""
    spec = build_design(parse_config(text or _text()), ROOT)
    p = design_run.design_problem(spec)
    top = float(p.rotor_speeds[-1])
    return dataclasses.replace(
        p,
        sensitivity_freq=np.geomspace(5.0, 1e4, 160) * HZ,
        chatter_freq=np.geomspace(10.0, 5000.0, 400) * HZ,
        rotor_speeds=np.linspace(0.0, top, 5),
        root_speeds=np.linspace(0.0, top, 3),
        spindle_speed=np.linspace(p.spindle_speed[0], p.spindle_speed[-1], 40),
    )


@pytest.mark.slow
def test_batch_kernel_equals_one_at_a_time_on_flexible_candidates() -> None:
    p = _problem()
    x = np.array(
        [
            DESIGNED,  # feasible
            [100, 0.2, 100, 0.4, 5000, 3900, 500, 8, 1700, 0.25],  # stable, |S| far above 3
            [150, 0.3, 150, 0.3, 3000, 3000, 800, 10, 1500, 0.5],  # unstable
        ]
    )
    batch, serial = evaluate(p, x), evaluate_serial(p, x)
    np.testing.assert_array_equal(batch.feasible, [True, False, False])
    np.testing.assert_array_equal(batch.feasible, serial.feasible)
    stable = np.array([True, True, False])
    for name in ("min_damping_ratio", "min_bending_damping_ratio"):
        np.testing.assert_allclose(
            getattr(batch, name)[stable], getattr(serial, name)[stable], rtol=1e-9
        )
    assert batch.min_bending_damping_ratio[2] < 0  # the unstable one is named so
    np.testing.assert_allclose(batch.sensitivity_peak[stable], serial.sensitivity_peak[stable],
                               rtol=1e-9)  # fmt: skip
    np.testing.assert_allclose(batch.boundary[0], serial.boundary[0], rtol=1e-9)
    # the design keeps its bending class above half its own damping, and its main class
    # above 5 %, while the high-|S| one is only refused by its sensitivity
    assert batch.min_bending_damping_ratio[0] >= 0.0025
    assert batch.min_damping_ratio[0] >= 0.05
    assert batch.max_sensitivity[1] > 3.0


def test_station_kernel_frf_and_sensitivity_equal_the_spindles() -> None:
    p = _problem()
    sp = p.spindle
    ctrl = controller_of(p.family, np.array(DESIGNED), sp.rigid_rotor, p.filters)
    law = sp.law(ctrl)
    speeds = np.array([0.0, 800.0, 1600.0])
    w = np.geomspace(20.0, 5000.0, 90) * HZ
    rec = sk.station_receptances(sp, w, speeds)
    frf = sk.tool_frf(sp, [law], rec, np.arange(speeds.size))  # (2, 2, 1, n_r, n_w)
    ref = sp.tool_frf(ctrl, w, speeds)  # (n_r, n_w, 2, 2)
    # cross entries vanish at rest: to round-off of the direct ones
    np.testing.assert_allclose(
        np.moveaxis(frf[:, :, 0], (0, 1), (2, 3)), ref, rtol=1e-8, atol=1e-10 * np.abs(ref).max()
    )
    curves = sk.sensitivity_curves(sp, [law], rec)[0]
    s = sp.output_sensitivity(ctrl, w, speeds)
    np.testing.assert_allclose(
        curves, np.abs(np.diagonal(s, axis1=-2, axis2=-1)).max(axis=0), rtol=1e-9
    )


@pytest.fixture(scope="module")
def result() -> design_run.DesignResult:
    spec = build_design(parse_config(_narrow()), ROOT)
    small = SearchSettings(popsize=2, maxiter=2, polish_evaluations=4)
    return design_run.run_design(spec, 1, settings=small, workers=1)


@pytest.mark.slow
def test_flexible_design_writes_its_filters_and_sweep_reproduces_it(
    result: design_run.DesignResult,
) -> None:
    d = result.designed
    assert d.stable
    assert d.min_damping_ratio >= 0.05
    assert d.min_bending_damping_ratio >= 0.0025  # half of the default 0.005
    assert d.max_sensitivity <= 3.0
    assert result.rigid_plant_band is None  # a flexible rotor: no rigid-rotor warning
    entry = result.config["controllers"][-1]
    assert entry["name"] == "designed"
    kinds = [next(iter(f)) for f in entry["filters"]]
    assert kinds == ["notch", "low_pass"]
    assert entry["filters"][1]["low_pass"]["damping_ratio"] == 0.161404  # held fixed
    notch = entry["filters"][0]["notch"]
    names = result.history.names
    assert notch["frequency_hz"] == pytest.approx(
        result.best[names.index("filters[0].notch.frequency_hz")]
    )
    # design.yaml through the plain `lobes sweep` route: the same limit, stable loop
    model = build_problem(parse_config(yaml.safe_dump(result.config)), ROOT)
    (case,) = [c for c in run_sweep(model).cases if c.controller == "designed"]
    assert case.boundary.depth_limit.min() == pytest.approx(d.limit, rel=1e-12)
    spindle = model.spindle
    assert spindle is not None
    ctrl = dict(model.controllers)["designed"]
    spindle.check_stable(ctrl, model.rotor_speeds_used(), "designed")
    main, bending = class_damping_serial(spindle, ctrl, np.linspace(0, result_top(model), 9))
    assert main >= 0.05
    assert bending >= 0.0025


def result_top(model: object) -> float:
    speeds = model.rotor_speeds_used()  # type: ignore[attr-defined]
    return float(np.max(speeds))


@pytest.mark.slow
def test_flexible_design_is_verified_by_sdm_and_time_domain(
    result: design_run.DesignResult,
) -> None:
    """SDM within 3 % of the design's ZOA boundary at its critical speed and at 12000 rpm;
    time-domain milling stable at 0.85× and chattering at 1.15× of the limit."""
    from lobes.sim.milling import simulate_milling
    from lobes.stability.sdm import Discretization, sdm_boundary

    model = build_problem(parse_config(yaml.safe_dump(result.config)), ROOT)
    ctrl = dict(model.controllers)["designed"]
    b = result.designed.boundary
    assert b is not None
    spindle = model.spindle
    assert spindle is not None
    k = int(np.argmin(b.depth_limit))
    hi = int(np.searchsorted(b.spindle_speed, 12000 * 2 * np.pi / 60))
    for i in (k, hi):
        s = float(b.spindle_speed[i])
        ss = spindle.state_space(ctrl, s)
        sdm = sdm_boundary(ss, model.cutting, np.array([s]), 5e-3, Discretization(60))
        assert sdm.depth_limit[0] == pytest.approx(b.depth_limit[i], rel=0.03)
    s = float(b.spindle_speed[k])
    ss = spindle.state_space(ctrl, s)
    limit = float(b.depth_limit[k])
    below = simulate_milling(ss, model.cutting, s, 0.85 * limit, revolutions=40)
    above = simulate_milling(ss, model.cutting, s, 1.15 * limit, revolutions=40)
    assert below.verdict == "stable"
    assert above.verdict == "chatter"


runner = CliRunner()


@pytest.mark.parametrize(
    ("old", "new", "field", "what"),
    [
        ("frequency_hz: [2500, 4500]", "frequency_hz: [4500, 2500]",
         "design.filters[0].notch.frequency_hz", "min (4500) must be below max (2500)"),
        ("- notch:", "- band_pass:", "design.filters[0].band_pass", "unknown key"),
        ("frequency_hz: [800, 4000]", "frequency_hz: [0, 4000]",
         "design.filters[1].low_pass.frequency_hz", "min 0 lies outside"),
        ("width_hz: [100, 2000]", "width_hz: [100, 6000]",
         "design.filters[0].notch.width_hz", "below 2× the least frequency_hz"),
        ("depth_db: [3, 30]", "depth_db: [-3, 30]",
         "design.filters[0].notch.depth_db", "min -3 lies outside"),
        ("depth_db: [3, 30]", "depth_db: [3, 30, 40]",
         "design.filters[0].notch.depth_db", "a range is [min, max]"),
        ("    max_sensitivity: 3.0", "    max_sensitivity: 3.0\n    min_bending_damping_ratio: 1.5",
         "design.constraints.min_bending_damping_ratio", "less than 1"),
    ],
)  # fmt: skip
def test_bad_design_filters_exit_2_naming_the_field(
    tmp_path: Path, old: str, new: str, field: str, what: str
) -> None:
    cfg = tmp_path / "c.yaml"
    cfg.write_text(_text(**{old: new}), encoding="utf-8")
    res = runner.invoke(app, ["design", str(cfg), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("error: ")
    assert field in lines[0]
    assert what in lines[0]
    assert not (tmp_path / "out").exists()


def test_bending_floor_defaults_to_half_the_modal_damping() -> None:
    spec = build_design(parse_config(_text()), ROOT)
    assert spec.constraints.min_bending_damping_ratio == pytest.approx(0.0025)
    text = _text(**{"modal_damping_ratio: 0.005": "modal_damping_ratio: 0.012"})
    spec = build_design(parse_config(text), ROOT)
    assert spec.constraints.min_bending_damping_ratio == pytest.approx(0.006)


def test_rigid_plant_band_of_a_pd_is_where_its_derivative_gain_falls_to_the_level() -> None:
    """Ideal hardware, collocated PD, small kp: above the suspension the loop gain is
    ``ki kd σ_max(T_b M⁻¹ T_bᵀ)/ω``, so it falls to the level at
    ``ω = ki kd σ_max / level``."""
    rotor = Rotor(25.8, 0.2251, 0.3388)
    bearings = Bearings(-0.15, 0.15, 15.08e4, 37.7)
    spindle = AmbSpindle.collocated(rotor, bearings, 0.3)
    kd = 64.5
    tb = bearings.station_map()
    sigma = np.linalg.svd(tb @ np.linalg.inv(rotor.mass_matrix()) @ tb.T, compute_uv=False)[0]
    expected = bearings.ki * kd * sigma / GAIN_LEVEL
    band = rigid_plant_band(spindle, DecentralizedPID(1e3, kd), 0.0)
    assert band == pytest.approx(expected, rel=5e-3)
    # a derivative filter takes gain away above its corner: the band is lower
    assert rigid_plant_band(spindle, DecentralizedPID(1e3, kd, 0.0, 2 * np.pi * 300), 0.0) < band


def test_filters_on_a_rigid_rotor_go_through_the_general_kernel() -> None:
    """design.filters on the rigid rotor of configs/qiao2020_design.yaml: the same batch
    against one-at-a-time agreement; no bending class."""
    rigid = (ROOT / "configs" / "qiao2020_design.yaml").read_text(encoding="utf-8")
    rigid = rigid.replace("points: 1000}", "points: 120}").replace(
        "points: 10000}", "points: 2500}"
    )
    text = rigid.replace(
        "  objective: absolute_limit",
        "  filters:\n    - low_pass: {frequency_hz: [1500, 6000], damping_ratio: 0.7}\n"
        "  objective: absolute_limit",
    )
    p = _problem(text)
    assert p.general
    assert not p.spindle.flexible
    # feasible; stable but below the damping floor (|S| 3.9); unstable
    x = np.array(
        [
            [131.5, 0.57, 250.0, 0.99, 2969.0, 6000.0],
            [131.5, 0.57, 250.0, 0.99, 2969.0, 3000.0],
            [131.5, 0.57, 435.7, 0.99, 2969.0, 3000.0],
        ]
    )
    batch, serial = evaluate(p, x), evaluate_serial(p, x)
    np.testing.assert_array_equal(batch.feasible, [True, False, False])
    np.testing.assert_array_equal(batch.feasible, serial.feasible)
    stable = np.array([True, True, False])
    np.testing.assert_allclose(
        batch.min_damping_ratio[stable], serial.min_damping_ratio[stable], rtol=1e-9
    )
    np.testing.assert_allclose(
        batch.sensitivity_peak[stable], serial.sensitivity_peak[stable], rtol=1e-9
    )
    assert batch.min_damping_ratio[2] < 0
    assert np.all(np.isinf(batch.min_bending_damping_ratio[stable]))
    ok = batch.feasible
    np.testing.assert_allclose(batch.boundary[ok], serial.boundary[ok], rtol=1e-9)


@pytest.mark.slow
def test_class_damping_probe_at_the_last_speed_agrees_with_every_eigenproblem() -> None:
    """The kernel decides stability on the last speed's eigenvalues first and takes the
    eigenvectors only of the candidates stable there: its figures are those of the
    eigenvalues at every speed, classed by the eigenvectors for the candidates stable at
    all of them; on candidates unstable at the probe, unstable only away from it (with the
    speeds reversed), and stable."""
    p = _problem()
    sp = p.spindle
    rng = np.random.default_rng(3)
    lo = np.array([50, 0.05, 50, 0.05, 500, 2500, 100, 3, 800, 0.15])
    hi = np.array([300, 1, 400, 1, 9000, 4500, 2000, 30, 4000, 1])
    near = np.clip(np.array(DESIGNED) * np.exp(rng.uniform(-0.4, 0.4, (14, lo.size))), lo, hi)
    far = np.exp(np.log(lo) + np.log(hi / lo) * rng.random((14, lo.size)))
    x = np.vstack([near, far])
    ctrls = [controller_of(p.family, row, sp.rigid_rotor, p.filters) for row in x]
    ports = [sp.closed_loop_ports(c, p.pade_order) for c in ctrls]
    a0, a1 = np.stack([q[0] for q in ports]), ports[0][1]
    speeds = np.linspace(0.0, float(p.rotor_speeds[-1]), 7)

    ((_, (basis,)),) = loop_blocks(sp, a0, a1, p.pade_order)
    bh = basis.conj().T
    h = (bh @ a0 @ basis)[:, None] + speeds[None, :, None, None] * (bh @ a1 @ basis)
    rotor = sp.rotor
    q_rows = rotor.mass_normalising_scale()[:, None] * basis[: rotor.n_coordinates]
    main, bending, ends = [], [], []
    for hc in h:
        zeta = sk._damping(np.linalg.eigvals(hc))
        ends.append(zeta[[0, -1]].min(axis=1) <= STABILITY_MARGIN)  # unstable at rest, top
        if zeta.min() <= STABILITY_MARGIN:
            main.append(zeta.min())
            bending.append(zeta.min())
            continue
        lam, vec = np.linalg.eig(hc)
        u = np.abs(q_rows @ vec) ** 2
        is_bending = u[:, rotor.bending].sum(axis=1) / u.sum(axis=1) > 0.5
        z = sk._damping(lam)
        main.append(np.where(is_bending, np.inf, z).min())
        bending.append(np.where(is_bending, z, np.inf).min())
    stable = np.minimum(main, bending) > STABILITY_MARGIN
    rest, top = np.array(ends).T
    # with the speeds reversed, one unstable at the top speed only is stable at the probe
    assert stable.any()
    assert (rest & top).any()
    assert (top & ~rest).any()
    for order in (speeds, speeds[::-1]):
        got = sk.class_damping(sp, a0, a1, order, p.pade_order)
        np.testing.assert_array_equal(got.stable, stable)
        np.testing.assert_allclose(got.main, main, rtol=1e-12)
        np.testing.assert_allclose(got.bending, bending, rtol=1e-12)


@pytest.mark.slow
def test_design_on_two_processes_is_the_design_on_one(result: design_run.DesignResult) -> None:
    """The search's populations, the fine check's rotor speeds and the verification's
    controllers split over two processes: the same figures, to the bit."""
    spec = build_design(parse_config(_narrow()), ROOT)
    small = SearchSettings(popsize=2, maxiter=2, polish_evaluations=4)
    two = design_run.run_design(spec, 1, settings=small, workers=2)
    np.testing.assert_array_equal(two.best, result.best)
    np.testing.assert_array_equal(two.sensitivity_designed, result.sensitivity_designed)
    pairs = zip((two.designed, *two.starting), (result.designed, *result.starting), strict=True)
    for a, b in pairs:
        assert (a.name, a.stable) == (b.name, b.stable)
        figures = ("min_damping_ratio", "min_bending_damping_ratio", "max_sensitivity", "limit")
        np.testing.assert_array_equal(
            [getattr(a, f) for f in figures], [getattr(b, f) for f in figures]
        )
        if a.boundary is not None and b.boundary is not None:
            np.testing.assert_array_equal(a.boundary.depth_limit, b.boundary.depth_limit)
