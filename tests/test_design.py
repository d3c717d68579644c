"""`lobes design` end to end on configs/qiao2020_design.yaml (Qiao & Tang (2020) spindle on
real hardware with a tool mode), on coarse grids and a small search so that it runs in
seconds: the design meets its constraints, `lobes sweep` on design.yaml reproduces the
reported limit, the search repeats for a seed, and bad input exits 2 naming the field."""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import lobes.design.run as design_run
from lobes.cli import app
from lobes.config.build import build_problem
from lobes.config.design_build import build_design
from lobes.config.schema import parse_config
from lobes.design.optimize import SearchSettings, search
from lobes.design.results import SearchHistory
from lobes.errors import InputError
from lobes.stability.sweep import run_sweep

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "qiao2020_design.yaml"
SMALL = SearchSettings(popsize=3, maxiter=3, polish_evaluations=6)


def _text(**replace: str) -> str:
    """The bundled design config on coarse grids, with text replacements."""
    text = CONFIG.read_text(encoding="utf-8")
    text = text.replace("points: 1000}", "points: 120}").replace("points: 10000}", "points: 2500}")
    text = text.replace("[spindle]", "[spindle]\n  speed_consistent_nodes: 17")
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


def _run(text: str, seed: int = 1, settings: SearchSettings = SMALL) -> design_run.DesignResult:
    spec = build_design(parse_config(text), ROOT)
    return design_run.run_design(spec, seed, settings=settings, workers=1)


@pytest.fixture(scope="module")
def result() -> design_run.DesignResult:
    return _run(_text())


@pytest.mark.slow
def test_design_meets_both_constraints(result: design_run.DesignResult) -> None:
    d = result.designed
    assert d.stable
    assert d.min_damping_ratio >= 0.05
    assert d.max_sensitivity <= 3.0
    assert np.isfinite(d.limit)
    assert d.limit > 0
    # the constraints also hold in the search's own record of it
    h = result.history
    assert h.feasible.any()
    assert np.all(h.min_damping_ratio[h.feasible] >= 0.05)
    assert np.all(h.max_sensitivity[h.feasible] <= 3.0)


@pytest.mark.slow
def test_sweep_on_design_yaml_reproduces_the_limit(result: design_run.DesignResult) -> None:
    """design.yaml through the plain `lobes sweep` route: same boundary minimum."""
    model = build_problem(parse_config(yaml.safe_dump(result.config)), ROOT)
    sweep = run_sweep(model)
    (case,) = [c for c in sweep.cases if c.controller == "designed"]
    assert case.rotor_speed_label == "spindle"
    b = case.boundary
    assert b.depth_limit.min() == pytest.approx(result.designed.limit, rel=1e-12)
    k = int(np.argmin(b.depth_limit))
    assert b.spindle_speed[k] == pytest.approx(result.designed.limit_speed)
    # and `lobes check` accepts it: stable at every rotor speed the sweep uses
    spindle = model.spindle
    assert spindle is not None
    spindle.check_stable(dict(model.controllers)["designed"], model.rotor_speeds_used(), "designed")


@pytest.mark.slow
def test_rigid_design_warns_with_the_band_of_its_loop(result: design_run.DesignResult) -> None:
    """The rigid rotor's design names the frequency up to which its loop acts: where the
    designed loop's gain on the rigid rotor falls to 0.1 (lobes.design.rigid_band)."""
    from lobes.design.candidates import controller_of
    from lobes.design.rigid_band import rigid_plant_band

    spec = build_design(parse_config(_text()), ROOT)
    ctrl = controller_of(spec.family, result.best, spec.spindle.rigid_rotor)
    band = rigid_plant_band(spec.spindle, ctrl, spec.top_speed)
    assert result.rigid_plant_band == pytest.approx(band, rel=1e-12)
    # above the 3 kHz amplifier corner, below the 9 kHz end of the derivative-filter range
    assert 2 * np.pi * 1000 < band < 2 * np.pi * 9000
    (line,) = [w for w in result.warnings if "relies on there being no structural" in w]
    assert f"below {band / (2 * np.pi):.0f} Hz" in line
    assert any(f"{band / (2 * np.pi):.0f} Hz" in s for s in result.summary())


@pytest.mark.slow
def test_designed_controller_is_written_in_the_configs_own_syntax(
    result: design_run.DesignResult,
) -> None:
    entry = result.config["controllers"][-1]
    assert entry["name"] == "designed"
    modal = entry["modal"]
    assert set(modal) == {"translation", "tilt", "derivative_filter_hz"}
    assert modal["tilt"]["frequency_hz"] == pytest.approx(result.best[2])
    # the starting controllers are kept, before it
    assert [c["name"] for c in result.config["controllers"]] == [
        "decentralized PID",
        "modal decoupling",
        "designed",
    ]


def test_the_search_repeats_for_a_seed() -> None:
    spec = build_design(parse_config(_text()), ROOT)
    problem, bounds = design_run.design_problem(spec, 5), spec.bounds
    tiny = SearchSettings(popsize=2, maxiter=1, polish_evaluations=3)
    names = ("a", "b", "c", "d", "e")
    a, b, c = (search(problem, bounds, names, seed, settings=tiny) for seed in (7, 7, 8))
    np.testing.assert_array_equal(a.parameters, b.parameters)
    np.testing.assert_array_equal(a.objective, b.objective)
    assert not np.array_equal(a.parameters, c.parameters)
    # every row lies inside the bounds; the polish rows are marked −1
    assert np.all((a.parameters >= bounds[:, 0]) & (a.parameters <= bounds[:, 1]))
    assert np.sum(a.generation == -1) == 3


@pytest.mark.slow
def test_unstable_starting_controller_leaves_design_yaml() -> None:
    """The bundled 400 Hz modal tilt is unstable on this hardware."""
    r = _run(
        _text(**{"tilt: {frequency_hz: 250,": "tilt: {frequency_hz: 400,"}),
        settings=SearchSettings(popsize=2, maxiter=1, polish_evaluations=0),
    )
    assert not r.starting[1].stable
    assert [c["name"] for c in r.config["controllers"]] == ["decentralized PID", "designed"]
    assert any("controllers[1]" in w and "unstable" in w for w in r.warnings)


def test_no_feasible_design_names_the_constraint() -> None:
    text = _text(**{"max_sensitivity: 3.0": "max_sensitivity: 1.05"})
    with pytest.raises(InputError, match=r"design\.constraints\.max_sensitivity") as exc:
        _run(text, settings=SearchSettings(popsize=2, maxiter=1, polish_evaluations=0))
    assert re.search(r"lowest peak sensitivity reached was \d", str(exc.value))


runner = CliRunner()


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("  objective: absolute_limit", "  bounds: {tilt_hz: [500, 400]}", "design.bounds.tilt_hz"),
        ("controller: modal", "controller: fuzzy", "design.controller"),
        ("controller: modal", "controller: decentralized\n  bounds: {tilt_hz: [100, 400]}",
         "design.bounds.tilt_hz"),
        ("objective: absolute_limit", "objective: {window_rpm: [9000, 8000]}",
         "design.objective.window_rpm"),
        ("  objective: absolute_limit", "  depth_tolerance: 0.5", "design.depth_tolerance"),
        ("  objective: absolute_limit", "  depth_tolerance: true", "design.depth_tolerance"),
        ("    max_sensitivity: 3.0", "    max_sensitivity: true",
         "design.constraints.max_sensitivity"),
        ("  milling: down",
         "  milling: down\n  tool_diameter_mm: 16\n  process_damping_n_per_m: 1e4",
         "cutting.process_damping_n_per_m"),
    ],
)  # fmt: skip
def test_bad_design_input_exits_2_naming_the_field(
    tmp_path: Path, old: str, new: str, field: str
) -> None:
    cfg = tmp_path / "c.yaml"
    cfg.write_text(_text(**{old: new}), encoding="utf-8")
    res = runner.invoke(app, ["design", str(cfg), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1
    assert field in lines[0]
    assert lines[0].startswith("error: ")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("family", "bound", "what"),
    [
        ("modal", "translation_hz: [-100, 100]", "min -100 lies outside"),
        ("modal", "tilt_damping: [0.1, 50]", "max 50 lies outside"),
        ("modal", "derivative_filter_hz: [0, 3000]", "min 0 lies outside"),
        ("decentralized", "kd_as_per_m: [-1, 10]", "min -1 lies outside"),
        ("decentralized", "ki_a_per_ms: [-5, 10]", "min -5 lies outside"),
    ],
)
def test_bounds_outside_the_controllers_range_are_refused_before_the_search(
    family: str, bound: str, what: str
) -> None:
    # They failed after the search, on a sampled value or on design.yaml's re-reading.
    text = _text(**{"controller: modal": f"controller: {family}\n  bounds:\n    {bound}"})
    key = bound.partition(":")[0]
    with pytest.raises(InputError) as exc:
        parse_config(text, "c.yaml")
    assert str(exc.value).startswith(f"c.yaml:{_line_of(text, bound)}: design.bounds.{key}: ")
    assert what in str(exc.value)
    assert "designed controller's" in str(exc.value)


def _line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def test_design_on_a_modal_structure_exits_2(tmp_path: Path) -> None:
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        """
structure:
  modes: {x: [{frequency_hz: 500, damping_ratio: 0.03, stiffness_n_per_m: 2e7}]}
cutting: {teeth: 4, kt_n_per_mm2: 2000, kr: 0.3, radial_immersion: 1.0}
sweep: {spindle_speed_rpm: {min: 2000, max: 10000, points: 50}}
design: {controller: modal}
""",
        encoding="utf-8",
    )
    res = runner.invoke(app, ["design", str(cfg), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2
    assert res.output.startswith(f"error: {cfg}:6: design: needs a structure.amb_spindle")


@pytest.mark.slow
def test_cli_writes_the_four_outputs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(design_run, "SETTINGS", SMALL)
    monkeypatch.setattr("lobes.design.optimize._workers", lambda: 1)  # no process start-up
    cfg = tmp_path / "c.yaml"
    cfg.write_text(_text(), encoding="utf-8")
    out = tmp_path / "out"
    res = runner.invoke(app, ["design", str(cfg), "--out", str(out), "--seed", "1", "--quiet"])
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "design.csv",
        "design.png",
        "design.yaml",
        "run.json",
    ]
    header = (out / "design.csv").read_text().splitlines()[0].split(",")
    assert header[-4:] == ["min_damping_ratio", "max_sensitivity", "feasible", "objective_mm"]
    run = json.loads((out / "run.json").read_text())
    assert run["command"] == "design"
    assert 1000 < run["rigid_plant_band_hz"] < 9000  # the rigid rotor's design band
    assert any("relies on there being no structural" in w for w in run["warnings"])
    for name, listed in run["files"].items():  # exactly the other three, with their hashes
        assert listed["sha256"] == hashlib.sha256((out / name).read_bytes()).hexdigest()
    assert sorted(run["files"]) == ["design.csv", "design.png", "design.yaml"]
    assert "designed" in res.output
    assert "decentralized PID" in res.output
    # design.yaml runs as it is
    res2 = runner.invoke(app, ["sweep", str(out / "design.yaml"), "--out", str(tmp_path / "s")])
    assert res2.exit_code == 0, res2.output
    assert "designed, rotor speed = spindle speed: absolute limit" in res2.output


# A plain script, no __main__ guard, as a new user writes one: the search on two processes.
PLAIN_SCRIPT = """\
import sys

import numpy as np

from lobes.config.design_build import build_design
from lobes.config.load import load_config
from lobes.design.optimize import SearchSettings
from lobes.design.run import run_design

spec = build_design(*load_config(sys.argv[1]))
tiny = SearchSettings(popsize=2, maxiter=1, polish_evaluations=3)
result = run_design(spec, 1, settings=tiny, workers=2)
np.save(sys.argv[2], np.column_stack([result.history.parameters, result.history.objective]))
"""


@pytest.mark.slow
def test_plain_script_searches_on_two_processes_as_on_one(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    cfg = tmp_path / "c.yaml"
    cfg.write_text(_text(), encoding="utf-8")
    script = tmp_path / "design.py"
    script.write_text(PLAIN_SCRIPT)
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    r = subprocess.run(
        [sys.executable, str(script), str(cfg), str(tmp_path / "h.npy")],
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    tiny = SearchSettings(popsize=2, maxiter=1, polish_evaluations=3)
    one = _run(_text(), seed=1, settings=tiny).history
    two = np.load(tmp_path / "h.npy")
    np.testing.assert_array_equal(two, np.column_stack([one.parameters, one.objective]))


@pytest.mark.slow
def test_design_is_verified_by_sdm_and_time_domain(result: design_run.DesignResult) -> None:
    """Other routes on the design: SDM within 2 % of the ZOA boundary at five
    speeds including the critical one; time-domain milling stable at 0.85× and chattering
    at 1.15× of the limit at the critical speed."""
    from lobes.sim.milling import simulate_milling
    from lobes.stability.sdm import Discretization, sdm_boundary

    model = build_problem(parse_config(yaml.safe_dump(result.config)), ROOT)
    ctrl = dict(model.controllers)["designed"]
    b = result.designed.boundary
    assert b is not None
    k = int(np.argmin(b.depth_limit))
    # 80 steps per tooth period resolve the 2.3 kHz tool mode with ≥ 8 steps per period
    # from 4000 rpm up (at 1500 rpm they would need ~300 steps)
    lo = int(np.searchsorted(b.spindle_speed, 4000 * 2 * np.pi / 60))
    picks = [k, *np.linspace(lo, b.spindle_speed.size - 1, 4).astype(int)]
    for i in picks:
        s = float(b.spindle_speed[i])
        ss = model.spindle.state_space(ctrl, s)  # type: ignore[union-attr]
        sdm = sdm_boundary(ss, model.cutting, np.array([s]), 5e-3, Discretization(80))
        assert sdm.depth_limit[0] == pytest.approx(b.depth_limit[i], rel=0.02)
    s = float(b.spindle_speed[k])
    ss = model.spindle.state_space(ctrl, s)  # type: ignore[union-attr]
    below = simulate_milling(ss, model.cutting, s, 0.85 * result.designed.limit, revolutions=60)
    above = simulate_milling(ss, model.cutting, s, 1.15 * result.designed.limit, revolutions=60)
    assert below.verdict == "stable"
    assert above.verdict == "chatter"


def test_ideal_hardware_is_allowed_with_a_warning() -> None:
    ideal = _text(
        **{
            "    amplifier_bandwidth_hz: 3000\n    sensor_bandwidth_hz: 10000\n"
            "    loop_delay_s: 50.0e-6\n": ""
        }
    )
    spec = build_design(parse_config(ideal), ROOT)
    assert spec.family == "modal"
    assert len(spec.warnings) == 1
    assert "ideal amplifier_bandwidth_hz, sensor_bandwidth_hz, loop_delay_s" in spec.warnings[0]
    assert build_design(parse_config(_text()), ROOT).warnings == ()


def _history(objective: list[float], sensitivity: list[float]) -> SearchHistory:
    n = len(objective)
    return SearchHistory(
        names=("a",),
        parameters=np.zeros((n, 1)),
        min_damping_ratio=np.full(n, 0.1),
        max_sensitivity=np.array(sensitivity),
        feasible=np.isfinite(objective),
        objective=np.array(objective),
        generation=np.zeros(n, dtype=int),
        best_per_generation=np.array([np.nanmax(objective)]),
        evaluated_after_generation=np.array([n]),
    )


def test_designs_rank_by_depth_then_within_the_tolerance_by_sensitivity() -> None:
    # Depths [m]: candidate 1 is 0.05 % shallower than 0 but has far more margin.
    h = _history([1.0e-3, 0.9995e-3, np.nan, 0.9e-3], [2.9, 1.2, 1.0, 1.0])
    assert design_run._ranked(h, 0.0).tolist() == [0, 1, 3]
    assert design_run._ranked(h, 1e-3).tolist() == [1, 0, 3]
    # Equal depths (to rounding) go by sensitivity even at tolerance 0.
    h = _history([1.0e-3, 1.0e-3 * (1 - 1e-12)], [2.9, 1.2])
    assert design_run._ranked(h, 0.0).tolist() == [1, 0]


def test_design_controller_refuses_a_negative_seed() -> None:
    from lobes.config.design_build import design_controller

    with pytest.raises(InputError, match="seed: must be a non-negative integer, got -1"):
        design_controller(CONFIG, seed=-1)


# --- design.png and the bound warning ----------------------------------------------------


def test_design_result_carries_the_search_bounds(result: design_run.DesignResult) -> None:
    from lobes.design.candidates import DEFAULT_BOUNDS, PARAMETERS

    assert result.history.names == PARAMETERS["modal"]
    expected = [DEFAULT_BOUNDS["modal"][name] for name in result.history.names]
    np.testing.assert_array_equal(result.bounds, expected)  # the config gives none
    assert np.all((result.best >= result.bounds[:, 0]) & (result.best <= result.bounds[:, 1]))


def test_a_parameter_on_its_search_bound_is_warned_and_marked(
    result: design_run.DesignResult,
) -> None:
    import dataclasses

    from lobes.plot import design_figure

    x = result.best
    bounds = result.bounds.copy()
    bounds[0] = [x[0], x[0] + 1000.0]  # on its lower bound
    bounds[2] = [x[2] - 1000.0, x[2] + 4.0]  # 0.4% of the span below the upper one: on it
    bounds[4] = [x[4] - 1000.0, x[4] + 20.0]  # 2% below: inside
    hit = dataclasses.replace(result, bounds=bounds)
    np.testing.assert_array_equal(hit.on_bound(), [True, False, True, False, False])
    warned = [line for line in hit.summary() if line.startswith("warning:")]
    names = result.history.names
    assert len(warned) == 2
    for k in (0, 2):
        lo, hi = bounds[k]
        assert any(
            f"{names[k]} {x[k]:.4g} sits on its search bound [{lo:g}, {hi:g}]: "
            f"widen design.bounds.{names[k]}" == w[len("warning: ") :]
            for w in warned
        )
    assert not [line for line in result.summary() if line.startswith("warning:")]
    ax = design_figure(hit).axes[3]
    red = [t.get_text() for t in ax.texts if t.get_color() == "red"]
    assert len(red) == 2
    assert all("on its bound" in t for t in red)
    assert any(f"design.bounds.{names[2]}" in t for t in red)


def test_design_figure_shows_every_sensitivity_curve_and_the_polish(
    result: design_run.DesignResult,
) -> None:
    import dataclasses

    from lobes.plot import design_figure

    s = result.sensitivity_designed
    fig = design_figure(result)
    ax_s, ax_c = fig.axes[1], fig.axes[2]
    curves = [ln for ln in ax_s.lines if not ln.get_label().startswith("limit")]
    # Qiao & Tang's (2020) rotor on identical bearings: the four curves are one.
    assert np.ptp(s, axis=1).max() <= 1e-9 * s.max()
    assert [ln.get_label() for ln in curves] == ["xA = xB = yA = yB"]
    # Where xB differs, it gets its own line, in its own dashes and width.
    s2 = s.copy()
    s2[:, 1] *= 1.05
    ax2 = design_figure(dataclasses.replace(result, sensitivity_designed=s2)).axes[1]
    curves = [ln for ln in ax2.lines if not ln.get_label().startswith("limit")]
    assert [ln.get_label() for ln in curves] == ["xA = yA = yB", "xB"]
    assert curves[0].get_linestyle() != curves[1].get_linestyle()
    assert curves[0].get_linewidth() > curves[1].get_linewidth()
    # The local polish (generation −1) is marked and named in the convergence panel.
    h = result.history
    polish = np.flatnonzero((h.generation == -1) & h.feasible)
    assert polish.size
    (marked,) = [ln for ln in ax_c.lines if ln.get_label().startswith("local polish")]
    np.testing.assert_array_equal(marked.get_xdata(), polish)
    assert ax_c.patches  # its span shaded
