"""Recommended cuts (docs/theory.md §5): removal rate and mean torque against their closed
forms, every row inside the boundary times the safety factor and the machine's limits, the
ranking, one row per pocket, and the CLI's recommendations.csv."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import BASE_CONFIG, KT
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from lobes.cli import app
from lobes.cutting import Cutting
from lobes.stability.recommend import (
    Machine,
    mean_torque,
    pockets,
    recommend,
    recommended_cases,
    removal_rate,
)
from lobes.stability.results import ABOVE_DEPTH_MAX, Boundary, CaseResult, SweepResult
from lobes.units import MM, RPM

runner = CliRunner()
TOL = 1e-12


def _result(*cases: tuple[str, str, np.ndarray, np.ndarray]) -> SweepResult:
    out = []
    for controller, label, speed, depth in cases:
        n = speed.size
        b = Boundary(speed, depth, np.full(n, 1e3), np.zeros(n, dtype=int))
        out.append(CaseResult(controller, None, label, b))
    return SweepResult("t", "zoa", tuple(out))


def _two_lobes(speed: np.ndarray) -> np.ndarray:
    """A boundary of two lobes crossing at 15000 rpm: pockets near 10000 and 20000 rpm."""
    rpm = speed / RPM
    a = 2e-3 / (1 + ((rpm - 10000) / 2500) ** 2)
    b = 3e-3 / (1 + ((rpm - 20000) / 2500) ** 2)
    return np.asarray(np.maximum(a, b) + 2e-4)


def test_removal_rate_closed_form() -> None:
    # a_p = 2 mm, a_e = 0.5 × 16 mm, f_z = 0.1 mm, 4 teeth, 10000 rpm:
    # Q = 2 · 8 · 0.1 · 4 · 10000 mm³/min = 64 cm³/min.
    cut = Cutting(4, 7e8, 0.3, 0.5, "down")
    q = removal_rate(2 * MM, cut, 0.1 * MM, 16 * MM, 10000 * RPM)
    assert float(q) * 6e7 == pytest.approx(64.0, rel=TOL)


@pytest.mark.parametrize(
    ("immersion", "milling", "integral"),
    [(1.0, "down", 2.0), (1.0, "up", 2.0), (0.5, "down", 1.0), (0.5, "up", 1.0)],
)
def test_mean_torque_closed_form(immersion: float, milling: str, integral: float) -> None:
    # T = (N/2π)(D/2) Kt a_p f_z ∫ sin φ dφ: the integral is 2 in slotting, 1 at half immersion.
    teeth, kt, depth, feed, diameter = 3, 7e8, 2e-3, 1e-4, 0.016
    cut = Cutting(teeth, kt, 0.3, immersion, milling)  # type: ignore[arg-type]
    expected = teeth / (2 * np.pi) * diameter / 2 * kt * depth * feed * integral
    assert float(mean_torque(depth, cut, feed, diameter)) == pytest.approx(expected, rel=TOL)


@pytest.mark.slow
@settings(max_examples=30, deadline=None)
@given(
    immersion=st.floats(0.01, 1.0),
    teeth=st.integers(1, 8),
    milling=st.sampled_from(["down", "up"]),
)
def test_mean_torque_is_the_average_over_a_revolution(
    immersion: float, teeth: int, milling: str
) -> None:
    # Independent of the closed form: sum the teeth's torques at many rotation angles (the
    # sampled arc ends leave about 1e-4 at the smallest immersions).
    cut = Cutting(teeth, 6e8, 0.3, immersion, milling)  # type: ignore[arg-type]
    depth, feed, diameter = 1e-3, 1e-4, 0.02
    lo, hi = cut.angles
    theta = (np.arange(200_000) + 0.5) / 200_000 * 2 * np.pi
    phi = np.mod(theta[:, None] + 2 * np.pi * np.arange(teeth) / teeth, 2 * np.pi)
    engaged = (phi >= lo) & (phi <= hi)
    torque = (cut.kt * depth * feed * np.sin(phi) * engaged).sum(axis=1) * diameter / 2
    assert float(mean_torque(depth, cut, feed, diameter)) == pytest.approx(torque.mean(), rel=1e-3)


boundaries = st.lists(
    st.one_of(st.floats(1e-5, 1e-2), st.just(np.inf)), min_size=3, max_size=60
).map(np.array)


@settings(max_examples=200, deadline=None)
@given(
    depth=boundaries,
    safety=st.floats(0.05, 1.0),
    power=st.one_of(st.none(), st.floats(10.0, 2e4)),
    torque=st.one_of(st.none(), st.floats(0.05, 50.0)),
)
def test_rows_inside_boundary_and_machine(
    depth: np.ndarray, safety: float, power: float | None, torque: float | None
) -> None:
    speed = np.linspace(3000, 30000, depth.size) * RPM
    cut = Cutting(4, 7e8, 0.3, 0.5, "down")
    feed, diameter = 1e-4, 0.016
    rec = recommend(
        _result(("", "", speed, depth)), cut, feed, diameter, safety, Machine(power, torque)
    )
    at = np.searchsorted(speed, rec.spindle_speed)
    np.testing.assert_array_equal(speed[at], rec.spindle_speed)  # grid speeds
    limit = depth[at]
    assert np.isfinite(limit).all()
    assert (rec.depth <= safety * limit * (1 + TOL)).all()
    assert (rec.depth > 0).all()
    np.testing.assert_allclose(rec.margin, limit / rec.depth, rtol=TOL)
    assert (rec.margin >= (1 - TOL) / safety).all()
    if power is not None:
        assert (rec.power <= power * (1 + TOL)).all()
    if torque is not None:
        assert (rec.torque <= torque * (1 + TOL)).all()
    np.testing.assert_allclose(rec.power, rec.torque * rec.spindle_speed, rtol=TOL)
    np.testing.assert_allclose(
        rec.removal_rate, removal_rate(rec.depth, cut, feed, diameter, rec.spindle_speed), rtol=TOL
    )
    # Ranked by removal rate; one row per pocket, its best speed.
    assert (np.diff(rec.removal_rate) <= 0).all()
    label = pockets(depth)
    assert sorted(label[at].tolist()) == sorted(set(label[label >= 0].tolist()))
    m = Machine(power, torque)
    for p, q in zip(label[at], rec.removal_rate, strict=True):
        idx = np.flatnonzero(label == p)
        own = recommend(_result(("", "", speed[idx], depth[idx])), cut, feed, diameter, safety, m)
        assert q == pytest.approx(own.removal_rate.max(), rel=1e-9)


def test_pockets_are_distinct_lobes() -> None:
    speed = np.linspace(5000, 25000, 401) * RPM
    depth = _two_lobes(speed)
    rec = recommend(_result(("", "", speed, depth)), Cutting(2, 6e8, 0.3, 1.0), 1e-4, 0.01, 0.8)
    rpm = rec.spindle_speed / RPM
    assert rec.depth.size == 2
    # Without machine limits Q ∝ b·Ω: each row sits on its pocket's high-speed flank, past
    # the peak, and the deeper, faster pocket ranks first.
    assert 20000 <= rpm[0] < 22500
    assert 10000 <= rpm[1] < 15000
    q = depth * speed
    for r in rpm:
        side = (np.abs(speed / RPM - r) < 5000) & ((speed / RPM < 15000) == (r < 15000))
        assert q[np.argmin(np.abs(speed / RPM - r))] == pytest.approx(q[side].max(), rel=TOL)
    np.testing.assert_allclose(rec.margin, 1 / 0.8, rtol=TOL)


def test_pockets_split_at_minima_and_gaps() -> None:
    d = np.array([1, 2, 3, 2, 1, 2, 4, np.inf, np.inf, 2, 3, 1.0])
    np.testing.assert_array_equal(pockets(d), [0, 0, 0, 0, 0, 1, 1, -1, -1, 2, 2, 2])


def test_torque_limit_reduces_the_depth() -> None:
    speed = np.linspace(5000, 25000, 401) * RPM
    depth = _two_lobes(speed)
    cut, feed, diameter = Cutting(2, 6e8, 0.3, 1.0), 1e-4, 0.01
    per_depth = float(mean_torque(1.0, cut, feed, diameter))
    t_max = 0.5 * 0.8 * 2e-3 * per_depth  # half the safe depth of the lower pocket
    free = recommend(_result(("", "", speed, depth)), cut, feed, diameter, 0.8)
    assert (free.torque > t_max).all()  # both pockets' best rows break the limit
    rec = recommend(_result(("", "", speed, depth)), cut, feed, diameter, 0.8, Machine(None, t_max))
    limit = depth[np.searchsorted(speed, rec.spindle_speed)]
    capped = rec.depth < 0.8 * limit * (1 - 1e-9)
    assert capped.any()
    np.testing.assert_allclose(rec.torque[capped], t_max, rtol=TOL)
    np.testing.assert_allclose(rec.depth[capped], t_max / per_depth, rtol=TOL)
    assert (rec.margin[capped] > 1 / 0.8).all()
    # Elsewhere the boundary binds, below the cap.
    np.testing.assert_allclose(rec.depth[~capped], 0.8 * limit[~capped], rtol=TOL)
    assert (rec.torque <= t_max * (1 + TOL)).all()


def test_power_limit_binds_at_high_speed() -> None:
    speed = np.linspace(5000, 25000, 401) * RPM
    depth = _two_lobes(speed)
    cut, feed, diameter = Cutting(2, 6e8, 0.3, 1.0), 1e-4, 0.01
    per_depth = float(mean_torque(1.0, cut, feed, diameter))
    free = recommend(_result(("", "", speed, depth)), cut, feed, diameter, 0.8)
    p_max = 0.5 * float(free.power.max())
    rec = recommend(_result(("", "", speed, depth)), cut, feed, diameter, 0.8, Machine(p_max))
    assert rec.power.max() == pytest.approx(p_max, rel=TOL)
    assert (rec.power <= p_max * (1 + TOL)).all()
    # Where power binds Q is the same at every speed: the row is the one of largest margin.
    q_p = float(removal_rate(p_max / (per_depth * speed), cut, feed, diameter, speed)[0])
    assert rec.removal_rate[0] == pytest.approx(q_p, rel=1e-9)
    depth_p = p_max / (per_depth * speed)
    bound = (0.8 * depth >= depth_p) & (speed > 15000 * RPM)
    assert rec.margin[0] == pytest.approx((depth / depth_p)[bound].max(), rel=TOL)


def test_speeds_stable_up_to_depth_max_are_left_out() -> None:
    # SDM: no limit below depth_max there, so no margin to take; the other speeds keep rows.
    speed = np.linspace(5000, 25000, 201) * RPM
    depth = _two_lobes(speed)
    kind = np.where(speed > 14000 * RPM, ABOVE_DEPTH_MAX, "hopf")
    b = Boundary(speed, depth, np.full(speed.size, 1e3), np.full(speed.size, -1), kind=kind)
    result = SweepResult("t", "sdm", (CaseResult("", None, "", b),))
    rec = recommend(result, Cutting(2, 6e8, 0.3, 1.0), 1e-4, 0.01)
    assert rec.depth.size == 1
    assert rec.spindle_speed[0] <= 14000 * RPM


def test_amb_rows_use_the_speed_consistent_case() -> None:
    speed = np.linspace(5000, 25000, 201) * RPM
    depth = _two_lobes(speed)
    result = _result(
        ("A", "0", speed, depth),
        ("A", "spindle", speed, 0.9 * depth),
        ("B", "0", speed, depth),
        ("B", "6000", speed, 1.1 * depth),
    )
    picked = [(c.controller, c.rotor_speed_label) for c in recommended_cases(result)]
    assert picked == [("A", "spindle"), ("B", "0"), ("B", "6000")]
    rec = recommend(result, Cutting(2, 6e8, 0.3, 1.0), 1e-4, 0.01)
    assert set(zip(rec.controller, rec.rotor_speed_label, strict=True)) == set(picked)
    assert (np.diff(rec.removal_rate) <= 0).all()  # every controller ranked together
    assert rec.rotor_speed_label[0] == "6000"  # the deepest boundary removes the most


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"feed_per_tooth": 0.0}, "feed_per_tooth"),
        ({"diameter": -1.0}, "diameter"),
        ({"safety": 0.0}, "safety"),
        ({"safety": 1.5}, "safety"),
    ],
)
def test_library_refuses_bad_values(kwargs: dict[str, float], word: str) -> None:
    args = {"feed_per_tooth": 1e-4, "diameter": 0.01, "safety": 0.8, **kwargs}
    speed = np.linspace(5000, 25000, 11) * RPM
    with pytest.raises(ValueError, match=word):
        recommend(_result(("", "", speed, _two_lobes(speed))), Cutting(2, 6e8, 0.3, 1.0), **args)
    with pytest.raises(ValueError, match="torque"):
        Machine(None, 0.0)


RECOMMEND = BASE_CONFIG.replace(
    "  milling: down\n", "  milling: down\n  tool_diameter_mm: 10\n  feed_per_tooth_mm: 0.1\n"
)


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def test_cli_writes_recommendations(tmp_path: Path) -> None:
    cfg = tmp_path / "c.yaml"
    cfg.write_text(RECOMMEND + "machine: {power_kw: 2, torque_nm: 1.5}\n")
    out = tmp_path / "res"
    r = runner.invoke(app, ["sweep", str(cfg), "--out", str(out)])
    assert r.exit_code == 0, r.output
    rows = _rows(out / "recommendations.csv")
    assert list(rows[0]) == [
        "controller", "rotor_speed_rpm", "spindle_speed_rpm", "depth_mm", "radial_immersion",
        "removal_rate_cm3_per_min", "power_kw", "torque_nm", "margin",
    ]  # fmt: skip
    assert len(rows) >= 3
    boundary = {
        float(b["spindle_speed_rpm"]): float(b["b_lim_mm"]) for b in _rows(out / "boundary.csv")
    }
    q = [float(x["removal_rate_cm3_per_min"]) for x in rows]
    assert q == sorted(q, reverse=True)
    for x in rows:
        b, d = boundary[float(x["spindle_speed_rpm"])], float(x["depth_mm"])
        assert d <= 0.8 * b * (1 + 1e-9)
        assert float(x["margin"]) == pytest.approx(b / d, rel=1e-8)
        assert float(x["power_kw"]) <= 2 * (1 + 1e-9)
        assert float(x["torque_nm"]) <= 1.5 * (1 + 1e-9)
        # Q = a_p·a_e·f_z·N·n in mm³/min, and the slotting torque N·D·Kt·a_p·f_z/(2π).
        rpm = float(x["spindle_speed_rpm"])
        assert float(x["removal_rate_cm3_per_min"]) == pytest.approx(
            d * 10 * 0.1 * 2 * rpm / 1e3, rel=1e-8
        )
        torque = 2 * 0.01 * KT * (d * MM) * 1e-4 / (2 * np.pi)
        assert float(x["torque_nm"]) == pytest.approx(torque, rel=1e-8)
    lines = [x for x in r.stdout.splitlines() if x.startswith("recommended ")]
    assert len(lines) == 3
    for i, (line, x) in enumerate(zip(lines, rows, strict=False), 1):
        assert line.startswith(f"recommended {i}: {float(x['spindle_speed_rpm']):.0f} rpm, ")
    summary = r.stdout.splitlines().index(lines[0])
    assert r.stdout.splitlines()[summary - 1].startswith("absolute limit")
    # run.json records the lines printed.
    import json

    assert json.loads((out / "run.json").read_text())["recommendations"] == lines
    # A sweep without a feed per tooth writes none, and takes the previous file away.
    cfg.write_text(BASE_CONFIG)
    r = runner.invoke(app, ["sweep", str(cfg), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert not (out / "recommendations.csv").exists()
    assert "recommended" not in r.stdout
    assert "recommendations" not in json.loads((out / "run.json").read_text())


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("tool_diameter_mm: 10", "tool_diameter_mm: 0", "cutting.tool_diameter_mm"),
        ("tool_diameter_mm: 10", "tool_diameter_mm: -5", "cutting.tool_diameter_mm"),
        ("feed_per_tooth_mm: 0.1", "feed_per_tooth_mm: 0", "cutting.feed_per_tooth_mm"),
        ("  tool_diameter_mm: 10\n", "", "cutting.tool_diameter_mm"),
        ("lobes: 12", "lobes: 12\n  depth_safety_factor: 0", "sweep.depth_safety_factor"),
        ("lobes: 12", "lobes: 12\n  depth_safety_factor: 1.2", "sweep.depth_safety_factor"),
        ("output:", "machine: {power_kw: 0}\noutput:", "machine.power_kw"),
        ("output:", "machine: {torque_nm: -1}\noutput:", "machine.torque_nm"),
    ],
)
def test_bad_input_is_one_line(tmp_path: Path, old: str, new: str, field: str) -> None:
    assert old in RECOMMEND
    cfg = tmp_path / "c.yaml"
    cfg.write_text(RECOMMEND.replace(old, new, 1))
    out = tmp_path / "res"
    r = runner.invoke(app, ["sweep", str(cfg), "--out", str(out)])
    assert r.exit_code == 2, r.output
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    text = RECOMMEND.replace(old, new, 1).splitlines()
    key = field.rsplit(".", 1)[1]
    line = next((i for i, x in enumerate(text, 1) if key in x), text.index("cutting:") + 1)
    assert re.search(rf"c\.yaml:{line}: {re.escape(field)}: ", r.stderr), r.stderr
    assert "Traceback" not in r.output
    assert not out.exists()


def test_feed_without_diameter_says_which_is_missing(tmp_path: Path) -> None:
    cfg = tmp_path / "c.yaml"
    cfg.write_text(RECOMMEND.replace("  tool_diameter_mm: 10\n", ""))
    r = runner.invoke(app, ["sweep", str(cfg)])
    assert r.exit_code == 2
    assert "cutting.tool_diameter_mm" in r.stderr
    assert "missing" in r.stderr
    cfg.write_text(BASE_CONFIG + "machine: {power_kw: 5}\n")
    r = runner.invoke(app, ["sweep", str(cfg)])
    assert r.exit_code == 2
    assert "cutting.feed_per_tooth_mm" in r.stderr
    assert "missing" in r.stderr


@pytest.mark.slow
def test_cli_amb_rows_are_speed_consistent_for_every_controller(tmp_path: Path) -> None:
    text = (
        Path(__file__).resolve().parents[1] / "configs" / "qiao2020_amb_spindle.yaml"
    ).read_text()
    for old, new in (
        (
            "  milling: down\n",
            "  milling: down\n  tool_diameter_mm: 20\n  feed_per_tooth_mm: 0.05\n",
        ),
        ("points: 2000}", "points: 200}"),
        ("points: 20000}", "points: 3000}"),
    ):
        assert old in text
        text = text.replace(old, new)
    cfg = tmp_path / "amb.yaml"
    cfg.write_text(text)
    out = tmp_path / "res"
    r = runner.invoke(app, ["sweep", str(cfg), "--out", str(out), "--quiet"])
    assert r.exit_code == 0, r.output
    rows = _rows(out / "recommendations.csv")
    assert {x["rotor_speed_rpm"] for x in rows} == {"spindle"}
    assert {x["controller"] for x in rows} == {"decentralized PID", "modal decoupling"}
    boundary = {
        (b["controller"], b["rotor_speed_rpm"], float(b["spindle_speed_rpm"])): float(b["b_lim_mm"])
        for b in _rows(out / "boundary.csv")
    }
    for x in rows:
        b = boundary[(x["controller"], "spindle", float(x["spindle_speed_rpm"]))]
        assert float(x["depth_mm"]) == pytest.approx(0.8 * b, rel=1e-8)  # no machine limits
    lines = [x for x in r.stdout.splitlines() if x.startswith("recommended ")]
    assert len(lines) == 3
    assert all(line.endswith(", rotor speed = spindle speed)") for line in lines)
