"""The ``lobes`` command line: load → validate → call the library → write → exit code.

Each command is thin; errors become one line and exit code 2 in :func:`input_errors`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, TypeVar

import typer

from lobes._threads import end_process_pool
from lobes.cli.progress import progress_bar
from lobes.config.build import build_problem, unstable_loop_input_error
from lobes.config.schema import Config, load_config
from lobes.errors import InputError, UnstableLoopError, UnstableStructureError
from lobes.io.files import check_writable
from lobes.problem import Problem
from lobes.structures import NoStateSpaceError
from lobes.units import HZ, MM, RPM

if TYPE_CHECKING:
    from lobes.sim.verify import VerifyResult

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    rich_markup_mode=None,
    help="Milling stability lobes for AMB spindles, modal models and measured FRFs.",
)

F = TypeVar("F", bound=Callable[..., Any])

INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for Ctrl-C (as _lobes_entry)


def _version(value: bool) -> None:
    if value:
        from lobes import __version__

        typer.echo(f"lobes {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="print the version and exit"
        ),
    ] = False,
) -> None:
    """Milling stability lobes for AMB spindles, modal models and measured FRFs."""


ConfigArg = Annotated[Path, typer.Argument(help="YAML config file", show_default=False)]
OutOpt = Annotated[
    Path | None, typer.Option("--out", help="output folder (default: the config's output.dir)")
]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="no progress bar")]
ControllerOpt = Annotated[
    str | None,
    typer.Option("--controller", help="one of the config's controllers (default: every one)"),
]


def input_errors(func: F) -> F:
    """Turn bad input (and domain errors that are the input's fault), and every OSError
    (the environment: disk full, read-only folder), into one line on stderr and exit
    code 2, and Ctrl-C into one line and exit code 130; nothing else is caught."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except KeyboardInterrupt:
            # Ctrl-C: one line and 128 + SIGINT; the outputs are renamed into place only once
            # all are written (lobes.io.output_set), so the previous ones are as they were.
            typer.echo("interrupted", err=True)
            raise typer.Exit(INTERRUPTED) from None
        except UnstableLoopError as exc:
            err = unstable_loop_input_error(exc)
        except NoStateSpaceError as exc:
            err = InputError("structure.frf_file", str(exc))
        except UnstableStructureError as exc:
            err = InputError("structure", str(exc))
        except InputError as exc:
            err = exc
        except OSError as exc:
            # The environment (a full disk, a read-only or vanished folder): one line naming
            # the path, never a traceback.
            path = exc.filename if exc.filename is not None else "output"
            err = InputError(str(path), f"cannot write: {exc.strerror or exc}")
        finally:
            end_process_pool()  # a command is one run: no worker waits for another
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None

    return wrapper  # type: ignore[return-value]


def _load(
    config: Path, warn: bool = False, method: str | None = None, command: str | None = None
) -> tuple[Config, Problem]:
    """The config and its problem; ``warn`` prints the problem's warnings (lobe sweeps);
    ``method`` (``--method``) in place of the config's ``sweep.method``; ``command``: a
    command other than the sweep, whose own model of the cut features is checked."""
    cfg, base = load_config(config)
    if method is not None:
        cfg = cfg.model_copy(update={"sweep": cfg.sweep.model_copy(update={"method": method})})
    problem = build_problem(cfg, base, command)
    for w in problem.warnings if warn else ():
        typer.echo(f"warning: {w}", err=True)
    for note in problem.notes if warn else ():  # e.g. the fit error per term, on stdout
        typer.echo(note)
    return cfg, problem


def _loop_warnings(problem: Problem, cfg: Config) -> tuple[str, ...]:
    """Warnings on a stable but barely damped or non-robust AMB loop, printed on stderr."""
    if problem.spindle is None:
        return ()
    from lobes.reports import check_report, loop_warnings

    limits = cfg.check.sensitivity_zone_limits
    out = tuple(loop_warnings(check_report(problem, limits, whirl=False), limits))
    for w in out:
        typer.echo(f"warning: {w}", err=True)
    return out


def _one_controller(problem: Problem, name: str | None) -> Problem:
    """``problem`` restricted to the controller ``--controller`` names (all if None)."""
    if name is None:
        return problem
    if problem.spindle is None:
        raise InputError("--controller", "only an amb_spindle structure has controllers")
    names = [n for n, _ in problem.controllers]
    if name not in names:
        raise InputError("--controller", f"no controller named {name!r}; the config has {names}")
    return problem.only(name)


def resolve_out_dir(out: Path | None, cfg: Config) -> Path:
    out_dir, where = (out, "--out") if out is not None else (Path(cfg.output.dir), "output.dir")
    check_writable(out_dir, where)
    return out_dir


def warn_line(message: str) -> None:
    """A warning of the library (e.g. of the file writers): one line on stderr."""
    typer.echo(f"warning: {message}", err=True)


def _wrote(out_dir: Path, paths: list[Path]) -> None:
    typer.echo(f"wrote {out_dir}/: {', '.join(p.name for p in paths)}")


@app.command(short_help="stability lobes and boundary")
@input_errors
def sweep(
    config: ConfigArg,
    out: OutOpt = None,
    quiet: QuietOpt = False,
    overlay: Annotated[
        str | None,
        typer.Option(
            "--overlay",
            help="also draw another method's boundary in lobes.png: zoa | sdm | multi_frequency",
        ),
    ] = None,
    method: Annotated[
        str | None,
        typer.Option(
            "--method",
            help="the method, in place of the config's sweep.method: "
            "auto | zoa | sdm | multi_frequency",
        ),
    ] = None,
) -> None:
    """Stability lobes and boundary: boundary.csv, lobes.csv, lobes.png, run.json; with
    cutting.feed_per_tooth_mm and tool_diameter_mm also recommendations.csv."""
    from lobes.config.build import build_recommendations
    from lobes.io.files import write_sweep
    from lobes.stability.methods import METHOD_NAMES
    from lobes.stability.results import METHOD_TITLES
    from lobes.stability.sweep import run_sweep

    if overlay not in (None, *METHOD_NAMES):
        raise InputError("--overlay", f"must be one of {', '.join(METHOD_NAMES)}, got {overlay!r}")
    if method not in (None, "auto", *METHOD_NAMES):
        names = ", ".join(("auto", *METHOD_NAMES))
        raise InputError("--method", f"must be one of {names}, got {method!r}")
    t0 = time.perf_counter()
    cfg, problem = _load(config, warn=True, method=method)
    if overlay is not None:
        from lobes.config.build import check_cut_features

        check_cut_features(problem, overlay)  # before the main sweep's work
    out_dir = resolve_out_dir(out, cfg)
    loop = _loop_warnings(problem, cfg)
    with progress_bar(quiet) as progress:
        result = run_sweep(problem, progress=progress)
    for w in result.warnings[len(problem.warnings) :]:  # the post-solve checks
        typer.echo(f"warning: {w}", err=True)
    if loop:
        result = dataclasses.replace(result, warnings=(*result.warnings, *loop))
    other = None
    if overlay is not None and overlay != result.method:
        with progress_bar(quiet) as progress:
            other = run_sweep(problem, method=overlay, progress=progress)
    cap = cfg.output.lobes_depth_max_mm
    rec = build_recommendations(cfg, result)
    with progress_bar(quiet) as progress:
        paths = write_sweep(
            result,
            out_dir,
            cfg.model_dump(mode="json"),
            {"load_and_solve": time.perf_counter() - t0},
            None if cap is None else cap * MM,
            other,
            progress,
            warn_line,
            rec,
        )
    if result.method != "zoa" and result.method_note:
        # Why sweep.method: auto ran a slower method than ZOA (and wrote no lobes.csv); after
        # the files, so that an error stays the only line on stderr.
        typer.echo(f"note: {result.method_note}", err=True)
    for line in result.summary():
        typer.echo(line)
    for note in result.notes[len(problem.notes) :]:  # the cases' own, e.g. runout's effect
        typer.echo(f"note: {note}")
    for line in rec.summary() if rec is not None else ():
        typer.echo(line)
    _wrote(out_dir, paths)
    if other is not None:
        typer.echo(f"{METHOD_TITLES[other.method]} overlay in lobes.png:")
        for line in other.summary():
            typer.echo(f"  {line}")


@app.command(short_help="validate a config; AMB: loop modes and sensitivity")
@input_errors
def check(
    config: ConfigArg,
    out: Annotated[
        Path | None,
        typer.Option("--out", help="also draw check.png (AMB) into this folder"),
    ] = None,
) -> None:
    """Validate the config; for an AMB spindle report the closed-loop modes and the
    sensitivity peaks (ISO 14839-3 zones) per controller and rotor speed; with --out DIR
    also draw the sensitivity and closed-loop transfer per bearing axis: check.png."""
    import numpy as np

    from lobes.reports import check_curves, check_report, loop_warnings

    flexible = _flexible_rotor_lines(config)
    for line in flexible:
        typer.echo(line)
    cfg, problem = _load(config, warn=True)
    hz = problem.chatter_freq / HZ
    rpm = problem.spindle_speed / RPM
    typer.echo(f"{cfg.name}: config is valid")
    asked = cfg.sweep.chatter_points
    points = f"{hz.size} points"
    if hz.size > asked:
        points += (
            f": the {asked} asked and {hz.size - asked} added around lightly damped modes, "
            "which the grid would not resolve"
        )
    typer.echo(
        f"chatter frequencies {hz[0]:.6g}–{hz[-1]:.6g} Hz ({points}); "
        f"spindle speeds {rpm[0]:g}–{rpm[-1]:g} rpm ({rpm.size} points)"
    )
    if problem.spindle is None:
        if out is not None:
            typer.echo("note: check.png draws an AMB loop: nothing written", err=True)
        return
    used = problem.rotor_speeds_used() / RPM
    typer.echo(
        f"AMB loop stable for every controller at the {used.size} rotor speed(s) the sweep uses "
        f"({used[0]:g}–{used[-1]:g} rpm)"
    )
    limits = cfg.check.sensitivity_zone_limits
    reports = check_report(problem, limits)
    for rep in reports:
        typer.echo(f"\n{rep.controller} at {rep.rotor_speed / RPM:g} rpm")
        rotor = np.flatnonzero(rep.structural & (rep.natural_frequency <= rep.model_band))
        rotor = rotor[np.argsort(rep.damped_frequency[rotor], kind="stable")]
        bending = rep.bending_class()
        if rotor.size:
            typer.echo("  rotor modes:")
            header = "  mode  frequency_hz  damping_ratio  whirl"
            typer.echo(header + ("     class" if flexible else ""))
        elif not rep.damped_frequency.size:
            typer.echo(
                "  no oscillatory modes: the linearized loop has only real poles, "
                + _real_poles(rep.poles)
            )
        for n, k in enumerate(rotor):
            kind = f"{'bending' if bending[k] else 'main':>10}" if flexible else ""
            typer.echo(
                f"  {n:4d}  {rep.damped_frequency[k] / HZ:12.2f}  "
                f"{rep.damping_ratio[k]:13.4f}  {rep.whirl[k]:<{8 if flexible else 0}}{kind}"
            )
        if flexible:
            above = int(np.count_nonzero(rep.natural_frequency > rep.model_band))
            if above:
                typer.echo(
                    f"  ({above} modes above the model's {rep.model_band / HZ:.4g} Hz band "
                    "not listed)"
                )
            classes = []
            for name, cls in (("main", False), ("bending", True)):
                zeta, wn = rep.least_damping(cls)
                if np.isfinite(zeta):
                    classes.append(f"{name} class ζ {zeta:.4f} ({wn / HZ:.1f} Hz)")
            typer.echo("  least damping: " + ", ".join(classes))
        other = np.flatnonzero(~rep.structural)
        other = other[np.argsort(rep.damped_frequency[other], kind="stable")]
        if other.size:
            listed = ", ".join(
                f"{rep.damped_frequency[k] / HZ:.0f} Hz (ζ {rep.damping_ratio[k]:.3f})"
                for k in other
            )
            typer.echo(f"  controller, filter and delay-approximation roots: {listed}")
        peaks = ", ".join(
            f"{axis} {p:.2f} ({z})"
            for axis, p, z in zip(
                ("xA", "xB", "yA", "yB"), rep.sensitivity_peak, rep.zone, strict=True
            )
        )
        typer.echo(f"  sensitivity peak |S| (ISO 14839-3 zone, limits {limits}): {peaks}")
    for w in loop_warnings(reports, limits):
        typer.echo(f"warning: {w}", err=True)
    if out is not None:
        from lobes.io.files import write_check

        _wrote(out, write_check(check_curves(problem, limits), out, warn=warn_line))


def _flexible_rotor_lines(config: Path) -> list[str]:
    """`lobes check`'s lines on a flexible rotor (``rotor.shaft`` or ``rotor.modal_file``):
    its mass properties and free-free bending modes, printed before the loop is built (so
    they show even when the loop is unstable); empty for any other config."""
    from lobes.config.build import analysis_band, build_flexible_rotor
    from lobes.config.load import locate
    from lobes.reports import flexible_rotor_lines

    cfg, folder = load_config(config)
    amb = cfg.structure.amb_spindle
    if amb is not None and amb.rotor.modal_file is not None:
        from lobes.config.build import build_modal_rotor
        from lobes.reports import modal_rotor_lines

        try:
            modal = build_modal_rotor(amb, folder)
        except InputError as exc:
            raise locate(cfg, exc) from None
        return modal_rotor_lines(modal, amb.rotor.modal_file)
    if amb is None or amb.rotor.shaft is None:
        return []
    fixed = [float(s) for s in cfg.sweep.rotor_speeds_rpm if s != "spindle"]
    top = max([cfg.sweep.spindle_speed_rpm.max, *fixed])
    band = analysis_band(cfg)
    try:
        rotor, stations = build_flexible_rotor(amb, band)
    except InputError as exc:
        raise locate(cfg, exc) from None
    return flexible_rotor_lines(rotor, stations, band, top * RPM)


def _real_poles(poles: Any) -> str:
    """'s = −4.19 1/s (×4), −35.8 1/s (×4)': real roots with their multiplicity."""
    import numpy as np

    values, counts = np.unique(np.round(poles.real, 6), return_counts=True)
    values, counts = values[::-1], counts[::-1]  # the slowest first
    return "s = " + ", ".join(
        f"{v:.4g} 1/s" + (f" (×{c})" if c > 1 else "") for v, c in zip(values, counts, strict=True)
    )


@app.command(short_help="tool-point FRF in the milling frame")
@input_errors
def frf(
    config: ConfigArg,
    rotor_speed_rpm: Annotated[
        float | None,
        typer.Option("--rotor-speed-rpm", help="one rotor speed instead of the config's [rpm]"),
    ] = None,
    controller: ControllerOpt = None,
    out: OutOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """Tool-point FRF in the milling frame: frf.csv, frf.png."""
    from lobes.io.files import write_frf
    from lobes.reports import NoSpindleError, frf_data

    if rotor_speed_rpm is not None and rotor_speed_rpm < 0:
        raise InputError("--rotor-speed-rpm", f"must be non-negative, got {rotor_speed_rpm:g}")
    cfg, problem = _load(config)
    problem = _one_controller(problem, controller)
    out_dir = resolve_out_dir(out, cfg)
    try:
        with progress_bar(quiet) as progress:
            speed = None if rotor_speed_rpm is None else rotor_speed_rpm * RPM
            data = frf_data(problem, speed, progress)
    except NoSpindleError as exc:
        raise InputError("--rotor-speed-rpm", str(exc)) from None
    with progress_bar(quiet) as progress:
        paths = write_frf(data, out_dir, progress, warn_line)
    _wrote(out_dir, paths)


@app.command(short_help="closed-loop whirl modes against rotor speed")
@input_errors
def campbell(
    config: ConfigArg, controller: ControllerOpt = None, out: OutOpt = None, quiet: QuietOpt = False
) -> None:
    """Closed-loop whirl frequencies and damping against rotor speed: campbell.csv,
    campbell.png."""
    from lobes.io.files import write_campbell
    from lobes.reports import NoSpindleError, campbell_data

    cfg, problem = _load(config)
    problem = _one_controller(problem, controller)
    out_dir = resolve_out_dir(out, cfg)
    try:
        data = campbell_data(problem)
    except NoSpindleError:
        raise InputError("structure", "`lobes campbell` needs an amb_spindle structure") from None
    with progress_bar(quiet) as progress:
        paths = write_campbell(data, out_dir, progress, warn_line)
    _wrote(out_dir, paths)


def _verify_lines(res: VerifyResult, spindle_speed_rpm: float) -> list[str]:
    """stdout of `lobes verify`: the verdict line first (the README's contract), then the
    rotor speed and the prediction (by the method that models the cut) with the ratio of the
    asked depth to it."""
    from lobes.sim.milling_verdict import DIVERGED_DEFLECTION

    sim = res.simulation
    line = f"verdict: {sim.verdict_label}"
    if sim.verdict == "not settled":
        line += (
            f" (the once-per-{sim.period_name} samples still converge, by "
            f"{100 * (1 - sim.decay):.2g}% per {sim.period_name}, and are "
            f"{100 * sim.unsettled:.2g}% of the forced response away "
            f"from it; at that rate --revolutions {_round_up(sim.settle_revolutions)} would "
            "settle them)"
        )
    elif sim.verdict == "diverged":
        line += (
            f" (the tool displacement passed {DIVERGED_DEFLECTION / MM:g} mm after "
            f"{1e3 * sim.time[-1]:.3g} ms, where the run stopped)"
        )
    lines = [line]
    if res.rotor_speed is not None:
        lines.append(f"rotor speed {res.rotor_speed / RPM:g} rpm (the rotor turns with the cutter)")
    if res.predicted_depth < float("inf"):
        lines.append(
            f"predicted boundary ({res.predicted_by}) at {spindle_speed_rpm:g} rpm: "
            f"{res.predicted_depth / MM:.4g} mm; asked depth is {res.depth_ratio:.3g}× that"
        )
    elif res.predicted_by != "zero-order":
        lines.append(
            f"predicted boundary ({res.predicted_by}) at {spindle_speed_rpm:g} rpm: no limit "
            f"up to {res.depth_max / MM:g} mm (sweep.depth_max_mm)"
        )
    elif res.absolute_depth < float("inf"):
        lines.append(
            f"predicted boundary (zero-order): the {res.lobes} lobes computed (sweep.lobes) do "
            f"not reach {spindle_speed_rpm:g} rpm; the absolute limit, stable at any speed, is "
            f"{res.absolute_depth / MM:.4g} mm; asked depth is "
            f"{res.depth / res.absolute_depth:.3g}× that"
        )
    else:
        lines.append("predicted boundary (zero-order): no limit on the chatter-frequency grid")
    return lines


def _round_up(revolutions: float) -> int:
    """A revolution count to suggest, rounded up to two significant figures (at least tens)."""
    if not math.isfinite(revolutions) or revolutions <= 0:
        return 0
    step = int(10 ** max(1, math.floor(math.log10(revolutions)) - 1))
    return math.ceil(revolutions / step) * step


@app.command(short_help="time-domain milling check of one cutting point")
@input_errors
def verify(
    config: ConfigArg,
    spindle_speed_rpm: Annotated[
        float, typer.Option("--spindle-speed-rpm", help="spindle speed [rpm]", show_default=False)
    ],
    depth_mm: Annotated[
        float, typer.Option("--depth-mm", help="axial depth of cut [mm]", show_default=False)
    ],
    controller: Annotated[
        str | None,
        typer.Option("--controller", help="AMB: the controller to use (default: the first)"),
    ] = None,
    revolutions: Annotated[
        int, typer.Option("--revolutions", help="spindle revolutions to simulate")
    ] = 60,
    out: OutOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """Time-domain milling simulation at one point: prints `verdict: stable`, `verdict:
    chatter at F Hz`, `verdict: not settled` or `verdict: diverged`, the rotor speed and the
    predicted boundary; writes verify.csv, verify.png."""
    from lobes.io.files import write_verify
    from lobes.sim.verify import verify_point

    if spindle_speed_rpm <= 0:
        raise InputError("--spindle-speed-rpm", f"must be positive, got {spindle_speed_rpm:g}")
    if depth_mm <= 0:
        raise InputError("--depth-mm", f"must be positive, got {depth_mm:g}")
    if revolutions < 4:
        raise InputError("--revolutions", f"must be at least 4, got {revolutions}")
    from lobes.ranges import implausible

    if (odd := implausible("depth_mm", depth_mm)) is not None:
        typer.echo(f"warning: --depth-mm: {odd}", err=True)
    cfg, problem = _load(config, command="verify")
    out_dir = resolve_out_dir(out, cfg)
    try:
        with progress_bar(quiet) as progress:
            res = verify_point(
                problem, spindle_speed_rpm * RPM, depth_mm * MM, controller, revolutions, progress
            )
    except KeyError as exc:
        raise InputError("--controller", str(exc.args[0])) from None
    title = f"{cfg.name} — {res.controller}" if res.controller else cfg.name
    title += f", {spindle_speed_rpm:g} rpm, {depth_mm:g} mm"
    with progress_bar(quiet) as progress:
        paths = write_verify(
            res.simulation,
            problem.cutting.teeth,
            res.spindle_speed,
            title,
            out_dir,
            progress,
            warn_line,
        )
    for line in _verify_lines(res, spindle_speed_rpm):
        typer.echo(line)
    for note in res.notes:
        typer.echo(f"note: {note}")
    for w in res.warnings:
        typer.echo(f"warning: {w}", err=True)
    _wrote(out_dir, paths)


@app.command(short_help="time-domain AMB simulation of the config's scenario")
@input_errors
def simulate(config: ConfigArg, out: OutOpt = None, quiet: QuietOpt = False) -> None:
    """Time-domain AMB simulation of the config's `simulation` scenario for every controller:
    simulation.csv, simulation.png, run.json; metrics on stdout."""
    from lobes.config.build import settings_from_config
    from lobes.io.files import write_simulation
    from lobes.sim.amb_loop import run_simulation

    t0 = time.perf_counter()
    cfg, problem = _load(config)
    if cfg.simulation is None:
        raise InputError("simulation", "`lobes simulate` needs a simulation section")
    if problem.spindle is None:
        raise InputError("structure", "`lobes simulate` needs an amb_spindle structure")
    out_dir = resolve_out_dir(out, cfg)
    settings = settings_from_config(cfg.simulation)
    with progress_bar(quiet) as progress:
        result = run_simulation(problem.spindle, dict(problem.controllers), settings, progress)
    with progress_bar(quiet) as progress:
        paths = write_simulation(
            result,
            f"{cfg.name}: {cfg.simulation.scenario}",
            out_dir,
            cfg.model_dump(mode="json"),
            problem.warnings,
            {"simulate": time.perf_counter() - t0},
            name=cfg.name,
            progress=progress,
            warn=warn_line,
        )
    for line in _metric_table(result.metrics):
        typer.echo(line)
    for note in result.notes:
        typer.echo(f"note: {note}")
    for w in result.warnings:  # after the files, as verify's: the run's own range
        typer.echo(f"warning: {w}", err=True)
    _wrote(out_dir, paths)


# SI metric keys end in their unit; print them in the units of the README.
_METRIC_UNITS = {"_m": ("µm", 1e6), "_s": ("s", 1.0), "_pct": ("%", 1.0)}


def _metric_table(metrics: dict[str, dict[str, float]]) -> list[str]:
    """Rows ``name [unit]  value per controller``: lengths in µm, times in s."""
    keys = sorted({k for m in metrics.values() for k in m})
    width = max([12, *(len(n) for n in metrics)])
    lines = [f"{'metric':<34} " + " ".join(f"{n:>{width}}" for n in metrics)]
    for key in keys:
        label, scale = key, 1.0  # ratios and anything unitless as they are
        for suffix, (unit, factor) in _METRIC_UNITS.items():
            if key.endswith(suffix):
                label, scale = f"{key[: -len(suffix)]} [{unit}]", factor
                break
        vals = " ".join(f"{metrics[n].get(key, float('nan')) * scale:>{width}.4g}" for n in metrics)
        lines.append(f"{label:<34} {vals}")
    return lines


from lobes.cli import design as _design  # noqa: E402, F401  (registers `lobes design`)
