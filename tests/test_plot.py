"""lobes.plot: figures draw into the caller's Axes, leave the backend alone, draw the result's
own data, and handle round-off terms, wrapped phase, flat panels, offsets, colours, Campbell
scaling, the Li & Zeng (2023) Campbell gaps and lobe charts without lobes. Results come from
the library API on the bundled configs, with small grids."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import pytest
from conftest import BASE_CONFIG
from matplotlib.colors import to_hex
from matplotlib.figure import Figure

import lobes
from lobes.config.build import settings_from_config
from lobes.io.files import write_campbell, write_frf, write_simulation, write_sweep
from lobes.plot import (
    campbell_figure,
    frf_figure,
    lobes_figure,
    plot_simulation,
    verify_figure,
)
from lobes.plot.frf import ZERO_RELATIVE
from lobes.reports import campbell_data, frf_data
from lobes.sim.amb_loop import SimulationResult, run_simulation
from lobes.units import RPM

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def _model(name: str, *subs: tuple[str, str]) -> tuple[lobes.Config, lobes.Problem]:
    text = (CONFIGS / name).read_text()
    for old, new in subs:
        assert old in text
        text = text.replace(old, new)
    cfg = lobes.parse_config(text)
    return cfg, lobes.build_problem(cfg, CONFIGS)


@pytest.fixture(scope="module")
def one_dof_sweep() -> lobes.SweepResult:
    return lobes.run_sweep(lobes.build_problem(lobes.parse_config(BASE_CONFIG), CONFIGS))


def one_dof_sweep_cutting() -> lobes.Cutting:
    return lobes.build_problem(lobes.parse_config(BASE_CONFIG), CONFIGS).cutting


@pytest.fixture(scope="module")
def li_model() -> tuple[lobes.Config, lobes.Problem]:
    return _model("li2023_step.yaml", ("duration_s: 1.0", "duration_s: 0.2"))


@pytest.fixture(scope="module")
def li_sweep(li_model: tuple[lobes.Config, lobes.Problem]) -> lobes.SweepResult:
    return lobes.run_sweep(li_model[1])


@pytest.fixture(scope="module")
def li_simulation(li_model: tuple[lobes.Config, lobes.Problem]) -> SimulationResult:
    cfg, model = li_model
    return run_simulation(
        model.spindle, dict(model.controllers), settings_from_config(cfg.simulation)
    )


@pytest.fixture(scope="module")
def startup_simulation() -> SimulationResult:
    cfg, model = _model("qiao2020_startup.yaml")  # 0.3 s: settled after about 0.1 s
    return run_simulation(
        model.spindle, dict(model.controllers), settings_from_config(cfg.simulation)
    )


@pytest.fixture(scope="module")
def qiao_frf() -> Any:
    # Rotor speeds 0, 1500, 6000, 15000, 16000 rpm: at 0 the symmetric rotor's cross terms
    # are round-off (~1e-21 m/N against ~1e-6 m/N).
    return frf_data(_model("qiao2020_amb_spindle.yaml", ("points: 20000", "points: 1000"))[1])


@pytest.fixture(scope="module")
def li_campbell(li_model: tuple[lobes.Config, lobes.Problem]) -> Any:
    return campbell_data(li_model[1], np.linspace(0, 20000, 41) * RPM)


def _texts(ax: Any) -> str:
    return "\n".join(t.get_text() for t in ax.texts)


# --- notebook use: the caller's Axes, the caller's backend, nothing left open ------------


@pytest.mark.slow
def test_results_plot_themselves_on_the_callers_axes(
    qiao_frf: Any,
    li_campbell: Any,
    li_simulation: SimulationResult,
    one_dof_sweep: lobes.SweepResult,
) -> None:
    # Each result's .plot draws the same figure as its lobes.plot function, on given Axes.
    for result, draw in (
        (qiao_frf, lambda r, axes=None: frf_figure(r, axes=axes)),
        (li_simulation, lambda r, axes=None: plot_simulation(r, axes=axes)),
    ):
        fig = draw(result)
        own = result.plot(axes=np.array(fig.axes).reshape(np.shape(fig.axes)))
        assert own is fig
        again = result.plot()
        assert len(again.axes) == len(fig.axes)
    fig = Figure()
    ax = fig.add_subplot()
    assert one_dof_sweep.plot(ax=ax) is fig
    assert len(ax.lines) == len(lobes_figure(one_dof_sweep).axes[0].lines)
    name, campbell = li_campbell[0]
    fig = campbell.plot(name)
    assert len(fig.axes) == len(campbell_figure([(name, campbell)]).axes)


def test_lobes_figure_draws_on_the_callers_axes(one_dof_sweep: lobes.SweepResult) -> None:
    fig = Figure()
    ax = fig.add_subplot()
    out = lobes_figure(one_dof_sweep, ax=ax)
    assert out is fig
    assert fig.axes == [ax]
    b = one_dof_sweep.cases[0].boundary
    drawn = [line for line in ax.lines if line.get_label() == "ZOA boundary"]
    assert len(drawn) == 1
    # The line is the result's own data in user units: nothing recomputed.
    x, y = (np.asarray(a, dtype=float) for a in drawn[0].get_data())
    np.testing.assert_allclose(x, b.spindle_speed * 60 / (2 * np.pi), rtol=1e-12)
    np.testing.assert_allclose(y, np.where(np.isfinite(b.depth_limit), b.depth_limit * 1e3, np.nan))


def test_lobes_figure_draws_the_constant_speed_boundary_beside_the_varied_one(
    one_dof_sweep: lobes.SweepResult,
) -> None:
    # A result under a speed variation carries its constant-speed boundary; the chart draws
    # both, each from the result's own data.
    case = one_dof_sweep.cases[0]
    b = case.boundary
    varied = dataclasses.replace(b, depth_limit=1.5 * b.depth_limit)
    result = dataclasses.replace(
        one_dof_sweep, cases=(dataclasses.replace(case, boundary=varied, constant_speed=b),)
    )
    fig = Figure()
    ax = fig.add_subplot()
    lobes_figure(result, ax=ax)
    lines = {line.get_label(): line for line in ax.lines}
    const = lines["ZOA boundary, constant speed"]
    var = lines["ZOA boundary, with spindle speed variation"]
    assert const.get_linestyle() == "--"
    finite = np.isfinite(b.depth_limit)
    np.testing.assert_allclose(np.asarray(const.get_ydata())[finite], b.depth_limit[finite] * 1e3)
    np.testing.assert_allclose(
        np.asarray(var.get_ydata())[finite], 1.5 * b.depth_limit[finite] * 1e3
    )


def test_lobes_figure_draws_one_panel_per_controller_on_given_axes(
    li_sweep: lobes.SweepResult,
) -> None:
    fig = Figure()
    axes = fig.subplots(3, 1)
    assert lobes_figure(li_sweep, axes=axes) is fig
    controllers = [c.controller for c in li_sweep.cases]
    for ax, name in zip(axes, controllers, strict=True):
        assert ax.get_title().endswith(name)
        assert ax.lines
    with pytest.raises(ValueError, match="3 Axes"):
        lobes_figure(li_sweep, ax=fig.add_subplot(4, 1, 4))


def _builders(
    one_dof: lobes.SweepResult, frf: Any, campbell: Any, sim: SimulationResult
) -> list[Any]:
    return [
        lambda: lobes_figure(one_dof),
        lambda: frf_figure(frf),
        lambda: campbell_figure(campbell),
        lambda: plot_simulation(sim, "t"),
    ]


@pytest.mark.slow
def test_drawing_keeps_the_callers_backend(
    one_dof_sweep: lobes.SweepResult,
    qiao_frf: Any,
    li_campbell: Any,
    li_simulation: SimulationResult,
) -> None:
    import io

    import matplotlib.pyplot as plt

    before = matplotlib.get_backend()
    n_open = len(plt.get_fignums())
    try:
        matplotlib.use("svg")  # a backend the package must not switch away from
        import lobes.plot  # noqa: F401

        for build in _builders(one_dof_sweep, qiao_frf, li_campbell, li_simulation):
            fig = build()
            fig.savefig(io.BytesIO(), format="png", dpi=40)
            assert matplotlib.get_backend().lower() == "svg"
        assert len(plt.get_fignums()) == n_open  # nothing registered with pyplot
    finally:
        matplotlib.use(before)


@pytest.mark.slow
def test_writers_leave_no_figure_open(
    tmp_path: Path,
    one_dof_sweep: lobes.SweepResult,
    qiao_frf: Any,
    li_campbell: Any,
    li_simulation: SimulationResult,
) -> None:
    import matplotlib.pyplot as plt

    n_open = len(plt.get_fignums())
    write_sweep(one_dof_sweep, tmp_path / "s")
    write_frf(qiao_frf, tmp_path / "f")
    write_campbell(li_campbell, tmp_path / "c")
    write_simulation(li_simulation, "t", tmp_path / "m")
    assert len(plt.get_fignums()) == n_open
    for name in ("s/lobes.png", "f/frf.png", "c/campbell.png", "m/simulation.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_verify_figure_draws_on_given_axes() -> None:
    from lobes.sim.milling import simulate_milling

    model = lobes.build_problem(lobes.parse_config(BASE_CONFIG), CONFIGS)
    speed = 10000 * RPM
    ss = model.cases[0].at(speed).state_space()
    sim = simulate_milling(ss, model.cutting, speed, 1e-4, revolutions=10)
    fig = Figure()
    axes = fig.subplots(2, 1)
    assert verify_figure(sim, model.cutting.teeth, speed, "t", axes=axes) is fig
    x = np.asarray(axes[0].lines[0].get_ydata(), dtype=float)
    np.testing.assert_allclose(x, sim.displacement[:, 0] * 1e6)
    # The result of lobes.sim.verify draws the same figure itself.
    from lobes.sim.verify import verify_point

    res = verify_point(model, speed, 1e-4, revolutions=10)
    own = res.plot("t", axes=Figure().subplots(2, 1))
    np.testing.assert_allclose(own.axes[0].lines[0].get_ydata(), x)


# --- frf.png -----------------------------------------------------------------------------


def test_frf_leaves_out_round_off_terms(qiao_frf: Any) -> None:
    fig = frf_figure(qiao_frf)
    top = fig.axes[:4]  # magnitude row: xx, xy, yx, yy
    mag = np.abs(qiao_frf.frf)
    for col, (i, j) in enumerate(((0, 0), (0, 1), (1, 0), (1, 1))):
        for line in top[col].lines:
            y = np.asarray(line.get_ydata(), dtype=float)
            assert np.nanmax(y) > ZERO_RELATIVE * mag.max()
        nonzero = mag[:, :, i, j].max(axis=1) > ZERO_RELATIVE * mag.max(axis=(1, 2, 3))
        assert len(top[col].lines) == nonzero.sum()
    cross = mag[:, :, 0, 1].max(axis=1) > ZERO_RELATIVE * mag.max(axis=(1, 2, 3))
    zero_speed = {s for (_, s), on in zip(qiao_frf.cases, cross, strict=True) if not on}
    assert zero_speed == {"0"}  # the symmetric rotor at rest
    # A plain sentence in the panel, not a title: which terms, where, and why.
    assert top[1].get_title() == "Gxy"
    text = " ".join(_texts(top[1]).split())
    assert "Gxy and Gyx are zero to round-off at 0 rpm" in text
    assert "gyroscopic" in text
    assert not _texts(top[0])


def test_frf_phase_lies_in_minus_360_to_0(qiao_frf: Any) -> None:
    fig = frf_figure(qiao_frf)
    lines = [line for ax in fig.axes[4:8] for line in ax.lines]
    assert lines
    wrapped = 0
    for line in lines:
        y = np.asarray(line.get_ydata(), dtype=float)
        finite = y[np.isfinite(y)]
        assert np.all(finite > -360.0)
        assert np.all(finite <= 0.0)
        # Broken (NaN) where it wraps: no vertical line joins the ends of a turn.
        steps = np.diff(y)
        assert np.all(np.abs(steps[np.isfinite(steps)]) <= 180.0)
        wrapped += int(np.isnan(y).any())
    assert wrapped  # the cross terms turn through more than 360°
    assert fig.axes[4].get_ylabel() == "phase [deg]"


def test_frf_draws_the_real_part_that_sets_the_limit(qiao_frf: Any) -> None:
    fig = frf_figure(qiao_frf)
    row = fig.axes[8:12]
    assert "real part [µm/N]" in row[0].get_ylabel()
    assert "negative minimum sets the limit" in row[0].get_ylabel()
    mag = np.abs(qiao_frf.frf)
    for col, (i, j) in enumerate(((0, 0), (0, 1), (1, 0), (1, 1))):
        on = mag[:, :, i, j].max(axis=1) > ZERO_RELATIVE * mag.max(axis=(1, 2, 3))
        ys = [np.asarray(ln.get_ydata(), dtype=float) for ln in row[col].lines]
        drawn = [y for y in ys if y.size == qiao_frf.frequency.size]  # not the zero line
        assert len(drawn) == on.sum()
        for y, c in zip(drawn, np.flatnonzero(on), strict=True):
            np.testing.assert_allclose(y, qiao_frf.frf[c, :, i, j].real * 1e6)


def test_frf_frequency_axis_is_log_where_the_grid_spans_decades(
    li_model: tuple[lobes.Config, lobes.Problem], one_dof_sweep: lobes.SweepResult
) -> None:
    wide = frf_data(li_model[1])  # 5–2000 Hz, the loop's modes at 1–3 Hz
    assert {ax.get_xscale() for ax in frf_figure(wide).axes} == {"log"}
    narrow = frf_data(lobes.build_problem(lobes.parse_config(BASE_CONFIG), CONFIGS))  # 600–1600
    assert {ax.get_xscale() for ax in frf_figure(narrow).axes} == {"linear"}


def test_frf_one_colour_per_controller_one_style_per_speed_legends_off_the_axes(
    qiao_frf: Any,
) -> None:
    fig = frf_figure(qiao_frf)
    colour: dict[str, set[str]] = {}
    style: dict[str, set[Any]] = {}
    for line in fig.axes[0].lines:
        controller, speed = line.get_label().rsplit(", ", 1)
        colour.setdefault(controller, set()).add(to_hex(line.get_color()))
        style.setdefault(speed, set()).add(str(line._unscaled_dash_pattern))  # (offset, dashes)
    assert set(colour) == {c for c, _ in qiao_frf.cases}
    assert all(len(c) == 1 for c in colour.values())
    assert len({next(iter(c)) for c in colour.values()}) == len(colour)
    assert all(len(s) == 1 for s in style.values())
    assert len({next(iter(s)) for s in style.values()}) == len(style)  # distinct dashes
    assert all(ax.get_legend() is None for ax in fig.axes)
    titles = {leg.get_title().get_text(): leg for leg in fig.legends}
    assert set(titles) == {"controller", "rotor speed [rpm]"}
    speeds = [t.get_text() for t in titles["rotor speed [rpm]"].get_texts()]
    assert speeds == list(dict.fromkeys(s for _, s in qiao_frf.cases))


# --- simulation.png ----------------------------------------------------------------------


def test_simulation_folds_panels_that_do_not_move_into_one_note(
    li_simulation: SimulationResult,
) -> None:
    fig = plot_simulation(li_simulation)
    x_a, x_b, current, still = fig.axes
    # A step on x_A after decoupling: y and z stay exactly at rest, so they get no panel.
    for j in (2, 3):
        assert np.ptp(li_simulation.displacement[:, :, j]) == 0
    assert [ax.get_ylabel().split(" ")[0] for ax in (x_a, x_b, current)] == ["x_A", "x_B", "i_xA"]
    assert not still.lines
    assert not still.axison
    text = _texts(still)
    for name in ("y_A", "y_B", "z"):
        assert f"{name} does not move" in text
    assert len(x_a.lines) == len(li_simulation.controllers) + 1  # and the reference
    assert x_b.lines  # nanometres of coupling: small, but it moves


def test_simulation_treats_round_off_as_flat_and_has_no_offsets(
    li_simulation: SimulationResult,
) -> None:
    # z held at 0.125 mm with round-off on top: no offset label such as `1e-14+1.25e-1`.
    noise = 1e-17 * np.sin(np.arange(li_simulation.time.size))
    sim = dataclasses.replace(
        li_simulation, axial=np.full_like(li_simulation.axial, 1.25e-4) + noise
    )
    fig = plot_simulation(sim)
    still = fig.axes[-1]
    assert not any(ax.get_ylabel().startswith("z ") for ax in fig.axes)
    assert "z does not move" in _texts(still)
    assert "0 to 0.125 mm" in " ".join(_texts(still).split())  # the reference stays at 0
    fig.draw_without_rendering()
    for ax in fig.axes:
        assert ax.yaxis.get_offset_text().get_text() == ""
    # x_A held at 0.125 mm, moving by a nanometre: drawn as the deviation, in nm.
    wiggle = 1e-9 * np.sin(np.linspace(0, 20, li_simulation.time.size))
    x = li_simulation.displacement.copy()
    x[:, :, 0] = 1.25e-4 + wiggle
    ref = li_simulation.reference.copy()
    ref[:, 0] = 1.25e-4
    fig = plot_simulation(dataclasses.replace(sim, displacement=x, reference=ref))
    x_a = fig.axes[0]
    assert x_a.get_ylabel() == "x_A − 0.125 mm [nm]"
    y = np.asarray(x_a.lines[0].get_ydata(), dtype=float)
    np.testing.assert_allclose(y, wiggle * 1e9, atol=1e-9)


def test_simulation_colours_are_the_same_in_every_panel(
    startup_simulation: SimulationResult,
) -> None:
    fig = plot_simulation(startup_simulation)
    seen: dict[str, set[str]] = {}
    for ax in fig.axes:
        for line in ax.lines:
            name = line.get_label().split(": ")[0]
            if name in startup_simulation.controllers:
                seen.setdefault(name, set()).add(to_hex(line.get_color()))
    assert set(seen) == set(startup_simulation.controllers)
    assert all(len(c) == 1 for c in seen.values())
    assert len({next(iter(c)) for c in seen.values()}) == len(seen)
    # The tool-point panels (where the colours used to differ) are among them.
    assert {line.get_label() for line in fig.axes[6].lines} >= {
        f"{c}: {a}" for c in startup_simulation.controllers for a in "xy"
    }


def test_simulation_keeps_each_controllers_trace_in_sight(
    startup_simulation: SimulationResult,
) -> None:
    # Both Qiao & Tang (2020) controllers place the same translational poles: their x_A
    # traces nearly coincide, so the one drawn later must be narrower and on top.
    fig = plot_simulation(startup_simulation)
    for ax in fig.axes[:5]:
        drawn = [ln for ln in ax.lines if ln.get_label() in startup_simulation.controllers]
        widths = [ln.get_linewidth() for ln in drawn]
        orders = [ln.get_zorder() for ln in drawn]
        assert widths == sorted(widths, reverse=True)
        assert len(set(widths)) == len(widths)
        assert orders == sorted(orders)
    orbit = fig.axes[-1]
    assert orbit.get_aspect() == 1.0
    assert orbit.get_adjustable() == "datalim"


def test_simulation_trims_the_time_axis_to_where_something_happens(
    startup_simulation: SimulationResult, li_simulation: SimulationResult
) -> None:
    # Start-up: the rotor has settled long before the run ends.
    fig = plot_simulation(startup_simulation)
    t = startup_simulation.time
    x_a = fig.axes[0]
    lo, hi = x_a.get_xlim()
    assert lo == t[0]
    assert hi < t[0] + 0.5 * (t[-1] - t[0])
    assert "shown, flat outside" in x_a.get_xlabel()
    # Whatever is cut is flat: x_A there is within 1% of its swing of its last value.
    x = startup_simulation.displacement[:, :, 0]
    after = t > hi
    assert after.any()
    assert np.all(np.abs(x[:, after] - x[:, -1:]) <= 0.01 * np.ptp(x, axis=1, keepdims=True))
    # The step response of Li & Zeng (2023) moves until near its end: the whole run.
    fig = plot_simulation(li_simulation)
    t = li_simulation.time
    assert fig.axes[0].get_xlim()[1] >= t[-1]
    assert fig.axes[0].get_xlabel() == "time [s]"


# --- check.png ---------------------------------------------------------------------------


def test_check_figure_draws_sensitivity_zones_and_closed_loop_per_axis() -> None:
    from lobes.plot import check_figure
    from lobes.reports import check_curves

    model = _model("qiao2020_amb_spindle.yaml", ("points: 20000", "points: 500"))[1]
    curves = check_curves(model)
    fig = check_figure(curves)
    n_c, n_s = curves.sensitivity.shape[:2]
    assert [ax.get_title() for ax in fig.axes[:4]] == ["xA", "xB", "yA", "yB"]
    for j in range(4):
        s_ax, t_ax, p_ax = fig.axes[j], fig.axes[4 + j], fig.axes[8 + j]
        drawn = [ln for ln in s_ax.lines if np.size(ln.get_xdata()) == curves.frequency.size]
        assert len(drawn) == n_c * n_s
        np.testing.assert_allclose(drawn[0].get_ydata(), curves.sensitivity[0, 0, :, j])
        zones = sorted(
            float(ln.get_ydata()[0]) for ln in s_ax.lines if np.size(ln.get_xdata()) == 2
        )
        assert zones == sorted(curves.zone_limits)
        assert s_ax.get_ylim()[1] >= max(curves.sensitivity[..., j].max(), zones[-1])
        np.testing.assert_allclose(
            t_ax.lines[0].get_ydata(), np.abs(curves.closed_loop[0, 0, :, j])
        )
        for line in p_ax.lines:
            y = np.asarray(line.get_ydata(), dtype=float)
            assert np.all((y[np.isfinite(y)] > -360) & (y[np.isfinite(y)] <= 0))
    titles = {leg.get_title().get_text() for leg in fig.legends}
    assert titles == {"controller", "rotor speed [rpm]"}


# --- campbell.png ------------------------------------------------------------------------


def test_campbell_title_shared_x_and_scaled_to_the_modes(li_campbell: Any) -> None:
    fig = campbell_figure(li_campbell)
    assert fig.get_suptitle()
    first = fig.axes[0]
    assert all(first.get_shared_x_axes().joined(first, ax) for ax in fig.axes)
    top_hz = max(np.nanmax(cb.frequency) for _, cb in li_campbell) / (2 * np.pi)
    one_x_hz = li_campbell[0][1].rotor_speed[-1] / (2 * np.pi)  # 333 Hz at 20000 rpm
    for ax in fig.axes[: len(li_campbell)]:
        hi = ax.get_ylim()[1]
        assert top_hz <= hi <= 1.5 * top_hz < one_x_hz


def test_campbell_shades_and_explains_speeds_without_whirl_modes(li_campbell: Any) -> None:
    fig = campbell_figure(li_campbell)
    n = len(li_campbell)
    for col, (name, cb) in enumerate(li_campbell):
        ax = fig.axes[col]
        count = np.isfinite(cb.frequency).sum(axis=1)
        missing = count < count.max()
        rpm = cb.rotor_speed / RPM
        shaded = np.zeros(rpm.size, dtype=bool)
        for patch in ax.patches:
            xs = patch.get_path().transformed(patch.get_patch_transform()).vertices[:, 0]
            shaded |= (rpm >= xs.min()) & (rpm <= xs.max())
        np.testing.assert_array_equal(shaded, missing, err_msg=name)
        if missing.any():
            assert "over-damped" in _texts(ax)
            assert fig.axes[n + col].patches  # the damping panel is shaded too
    # Li & Zeng (2023) configs: fuzzy PD and SMC have none at low speed, PD has all.
    gaps = {
        name: bool(np.any(np.isfinite(cb.frequency).sum(axis=1) == 0)) for name, cb in li_campbell
    }
    assert gaps == {"PD": False, "fuzzy PD": True, "SMC": True}


def test_campbell_draws_the_tooth_passing_line(
    li_model: tuple[lobes.Config, lobes.Problem], li_campbell: Any
) -> None:
    teeth = li_model[1].cutting.teeth
    assert all(cb.teeth == teeth for _, cb in li_campbell)  # campbell_data carries them
    fig = campbell_figure(li_campbell)
    for ax, (_, cb) in zip(fig.axes[: len(li_campbell)], li_campbell, strict=True):
        slopes = {}
        for line in ax.lines:
            x, y = (np.asarray(a, dtype=float) for a in line.get_data())
            if line.get_linestyle() != "None" and x.size == 2:
                slopes[line.get_label()] = (y[1] - y[0]) / (x[1] - x[0])  # [Hz/rpm]
        assert slopes[f"{teeth}× rotor speed (tooth passing)"] == pytest.approx(teeth / 60)
        assert slopes["1× rotor speed"] == pytest.approx(1 / 60)
        assert cb.rotor_speed[-1] / RPM == pytest.approx(20000)
    # A diagram without a cutter draws no tooth-passing line.
    name, cb = li_campbell[0]
    bare = campbell_figure([(name, dataclasses.replace(cb, teeth=None))])
    assert not [ln for ln in bare.axes[0].lines if "tooth" in ln.get_label()]


def test_campbell_markers_and_damping_axis_do_not_mislead(li_model: Any) -> None:
    from lobes.plot.campbell import DAMPING_MIN_SPAN

    # Qiao & Tang (2020) modal decoupling: ζ 0.1 falling to 0.089, a 1% change.
    model = _model("qiao2020_amb_spindle.yaml", ("points: 20000", "points: 1000"))[1]
    data = campbell_data(model, np.linspace(0, 16000, 9) * RPM)
    fig = campbell_figure(data)
    n = len(data)
    for col, (_, cb) in enumerate(data):
        ax_z = fig.axes[n + col]
        lo, hi = ax_z.get_ylim()
        assert lo <= 0.0
        assert hi - lo >= DAMPING_MIN_SPAN
        assert hi >= np.nanmax(cb.damping_ratio)
        # Forward marks stand on their point, backward ones hang from it: a forward and a
        # backward mode at one frequency do not overlap into an hourglass.
        marks = {ln.get_label(): ln for ln in fig.axes[col].lines if ln.get_marker() != "None"}
        up = marks["forward"].get_marker()
        down = marks["backward"].get_marker()
        assert np.min(np.asarray(up)[:, 1]) >= 0
        assert np.max(np.asarray(down)[:, 1]) <= 0
        assert marks["forward"].get_markersize() <= 6


# --- lobes.png without lobes -------------------------------------------------------------


def test_lobe_chart_says_where_the_lobes_are_when_none_show(
    li_sweep: lobes.SweepResult, one_dof_sweep: lobes.SweepResult
) -> None:
    fig = lobes_figure(li_sweep)
    for ax, case in zip(fig.axes, li_sweep.cases, strict=True):
        assert case.lobes is not None
        assert np.unique(case.boundary.lobe).tolist() == [0]
        text = _texts(ax)
        assert "only lobe 0" in text
        # The note gives the absolute limit the summary prints: the lowest of any lobe.
        assert case.absolute is not None
        assert case.absolute.depth == np.nanmin(case.lobes.depth_limit)
        assert f"{case.absolute.depth * 1e3:.4g} mm" in text
    # Where lobes show (the 1-DOF benchmark, many lobes in range), no note.
    assert len(np.unique(one_dof_sweep.cases[0].boundary.lobe)) > 1
    texts = [t.get_text() for t in lobes_figure(one_dof_sweep).axes[0].texts]
    assert texts
    assert all(t.startswith("k=") for t in texts)  # the lobe numbers only


# --- lobes.png: stable region, lobe numbers, legend, shared depth, flip parts -------------


@pytest.fixture(scope="module")
def sdm_sweep() -> lobes.SweepResult:
    # The 1-DOF benchmark at a_e/D = 0.05 has flip lobes (Insperger & Stépán 2004).
    return lobes.run_sweep(
        _model(
            "benchmark_1dof_ae005.yaml",
            ("method: zoa", "method: sdm\n  sdm_steps: 40"),
            ("points: 2000}", "points: 60}"),
        )[1]
    )


def _fill_top(ax: Any, x: np.ndarray) -> np.ndarray:
    """The upper edge of the stable-region fill of ``ax`` at ``x``."""
    from matplotlib.collections import PolyCollection

    (fill,) = [c for c in ax.collections if isinstance(c, PolyCollection)]
    v = fill.get_paths()[0].vertices
    upper = v[v[:, 1] > 0]
    order = np.argsort(upper[:, 0], kind="stable")
    return np.interp(x, upper[order, 0], upper[order, 1])


def test_lobe_chart_shades_the_stable_region_under_the_boundary(
    one_dof_sweep: lobes.SweepResult, li_sweep: lobes.SweepResult
) -> None:
    fig = lobes_figure(one_dof_sweep)
    ax = fig.axes[0]
    b = one_dof_sweep.cases[0].boundary
    rpm = b.spindle_speed / RPM
    top = ax.get_ylim()[1]
    np.testing.assert_allclose(_fill_top(ax, rpm), np.minimum(b.depth_limit * 1e3, top))
    # Several rotor speeds and the speed-consistent case: shaded under the latter.
    coarse = (("points: 20000", "points: 1500"), ("points: 2000}", "points: 200}"))
    qiao = lobes.run_sweep(_model("qiao2020_amb_spindle.yaml", *coarse)[1])
    names = dict.fromkeys(c.controller for c in qiao.cases)
    for ax, name in zip(lobes_figure(qiao).axes, names, strict=True):
        (own,) = [c for c in qiao.cases if (c.controller, c.rotor_speed_label) == (name, "spindle")]
        ob = own.boundary
        np.testing.assert_allclose(_fill_top(ax, ob.spindle_speed / RPM), ob.depth_limit * 1e3)


def test_lobe_chart_numbers_the_lobes_at_their_minima_inside_the_chart(
    one_dof_sweep: lobes.SweepResult,
) -> None:
    ax = lobes_figure(one_dof_sweep).axes[0]
    a = one_dof_sweep.cases[0].absolute
    assert a is not None
    lo, hi = ax.get_xlim()
    rpm = a.spindle_speeds / RPM
    inside = {f"k={k}" for k in np.flatnonzero((rpm >= lo) & (rpm <= hi))}
    assert inside == {"k=1", "k=2", "k=3", "k=4"}  # 5000–25000 rpm
    labels = {t.get_text(): t for t in ax.texts if t.get_text().startswith("k=")}
    assert set(labels) == inside
    for text, t in labels.items():
        x, y = t.xy  # type: ignore[attr-defined]
        assert x == pytest.approx(rpm[int(text[2:])])
        assert y == pytest.approx(a.depth * 1e3)
        assert t.get_fontsize() < 9


def test_lobe_chart_marks_the_best_recommended_cuts(one_dof_sweep: lobes.SweepResult) -> None:
    from lobes.stability.recommend import recommend

    rec = recommend(one_dof_sweep, one_dof_sweep_cutting(), 1e-4, 0.01)
    assert rec.depth.size > 3
    ax = lobes_figure(one_dof_sweep, recommendations=rec).axes[0]
    (stars,) = [ln for ln in ax.get_legend_handles_labels()[0] if ln.get_label().startswith("rec")]
    ranks = {t.get_text(): t.xy for t in ax.texts if t.get_text() in {"1", "2", "3", "4"}}  # type: ignore[attr-defined]
    assert set(ranks) == {"1", "2", "3"}
    for i in range(3):
        x, y = ranks[str(i + 1)]
        assert x == pytest.approx(rec.spindle_speed[i] / RPM)
        assert y == pytest.approx(rec.depth[i] * 1e3)
    assert stars.get_marker() == "*"
    assert not any(t.get_text() == "1" for t in lobes_figure(one_dof_sweep).axes[0].texts)


def test_lobe_chart_keeps_the_legend_off_the_lobes(one_dof_sweep: lobes.SweepResult) -> None:
    fig = lobes_figure(one_dof_sweep)
    fig.draw_without_rendering()
    ax = fig.axes[0]
    legend = ax.get_legend()
    assert legend is not None
    assert legend.get_window_extent().x0 >= ax.get_window_extent().x1


def test_lobe_chart_panels_share_one_depth_scale(li_sweep: lobes.SweepResult) -> None:
    shared = {lobes_figure(li_sweep).axes[i].get_ylim() for i in range(3)}
    assert len(shared) == 1
    own = {lobes_figure(li_sweep, share_depth=False).axes[i].get_ylim() for i in range(3)}
    assert len(own) == 3  # the controllers' limits differ
    # On the caller's Axes too.
    axes = Figure().subplots(3, 1)
    lobes_figure(li_sweep, axes=axes)
    assert len({ax.get_ylim() for ax in axes}) == 1


@pytest.mark.slow
def test_lobe_chart_marks_the_flip_parts_of_an_sdm_boundary(
    sdm_sweep: lobes.SweepResult,
) -> None:
    from matplotlib.colors import to_rgba

    from lobes.plot.lobes import FLIP_STYLE

    b = sdm_sweep.cases[0].boundary
    assert b.kind is not None
    kinds = set(b.kind.tolist())
    assert {"hopf", "flip"} <= kinds
    ax = lobes_figure(sdm_sweep).axes[0]
    flip = [line for line in ax.lines if to_rgba(line.get_color()) == to_rgba(FLIP_STYLE["color"])]
    assert len(flip) == 1
    y = np.asarray(flip[0].get_ydata(), dtype=float)
    drawn = np.isfinite(y)
    np.testing.assert_array_equal(drawn, (b.kind == "flip") & np.isfinite(b.depth_limit))
    np.testing.assert_allclose(y[drawn], b.depth_limit[drawn] * 1e3)
    assert flip[0].get_linewidth() > 2 * max(
        line.get_linewidth() for line in ax.lines if line is not flip[0]
    )
    labels = ax.get_legend_handles_labels()[1]
    assert any("flip" in s and "Hopf" in s for s in labels)
    # A ZOA chart has no flip parts.
    zoa = lobes_figure(lobes.run_sweep(_model("benchmark_1dof_slot.yaml")[1])).axes[0]
    assert not any(to_rgba(line.get_color()) == to_rgba(FLIP_STYLE["color"]) for line in zoa.lines)
