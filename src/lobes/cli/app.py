"""The ``lobes`` command line: load → validate → call the library → write → exit code."""

from __future__ import annotations

import functools
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import numpy as np
import typer

from lobes.config.build import build_model
from lobes.config.schema import load_config
from lobes.errors import InputError
from lobes.io.files import check_writable

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Milling stability lobes for AMB spindles, modal models and measured FRFs.",
)

F = TypeVar("F", bound=Callable[..., Any])

ConfigArg = Annotated[Path, typer.Argument(help="YAML config file", show_default=False)]
OutOpt = Annotated[
    Path | None, typer.Option("--out", help="output folder (default: the config's output.dir)")
]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="no progress messages")]


def _input_errors(func: F) -> F:
    """Turn bad input into one line on stderr and exit code 2; nothing else is caught."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except InputError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(2) from None

    return wrapper  # type: ignore[return-value]


def _progress(quiet: bool) -> Callable[[str], None] | None:
    if quiet or not sys.stderr.isatty():
        return None
    return lambda stage: typer.echo(f"… {stage}", err=True)


def _out_dir(out: Path | None, cfg_dir: str) -> tuple[Path, str]:
    return (out, "--out") if out is not None else (Path(cfg_dir), "output.dir")


@app.command()
@_input_errors
def sweep(
    config: ConfigArg,
    out: OutOpt = None,
    quiet: QuietOpt = False,
    overlay: Annotated[
        str | None,
        typer.Option(
            "--overlay", help="also draw the other method's boundary in lobes.png: zoa | sdm"
        ),
    ] = None,
) -> None:
    """Stability lobes and boundary: boundary.csv, lobes.csv, lobes.png, run.json."""
    from lobes.io.files import write_sweep
    from lobes.stability.sweep import SemiDiscretized, ZeroOrder, run_sweep

    if overlay not in (None, "zoa", "sdm"):
        raise InputError("--overlay", f"must be zoa or sdm, got {overlay!r}")

    t0 = time.perf_counter()
    cfg, base = load_config(config)
    model = build_model(cfg, base)
    out_dir, where = _out_dir(out, cfg.output.dir)
    check_writable(out_dir, where)
    for w in model.warnings:
        typer.echo(f"warning: {w}", err=True)
    result = run_sweep(model, progress=_progress(quiet))
    other = None
    if overlay is not None and overlay != result.method:
        sw = cfg.sweep
        method = (
            ZeroOrder(sw.lobes)
            if overlay == "zoa"
            else SemiDiscretized(sw.sdm_steps, sw.depth_max_mm * 1e-3)
        )
        other = run_sweep(model, progress=_progress(quiet), method=method)
    cap = cfg.output.lobes_depth_max_mm
    write_sweep(
        result,
        out_dir,
        {"load_and_solve": time.perf_counter() - t0},
        None if cap is None else cap * 1e-3,
        other,
    )
    for line in result.summary():
        typer.echo(line)
    typer.echo(f"wrote {out_dir}/boundary.csv, lobes.png, run.json")
    if other is not None:
        typer.echo(f"{other.method.upper()} overlay in lobes.png:")
        for line in other.summary():
            typer.echo(f"  {line}")


@app.command()
@_input_errors
def check(config: ConfigArg) -> None:
    """Validate the config; for an AMB spindle report the closed-loop modes and the
    sensitivity peaks (ISO 14839-3 zones) per controller and rotor speed."""
    from lobes.amb.spindle import AmbSpindle
    from lobes.reports import check_report

    cfg, base = load_config(config)
    model = build_model(cfg, base)
    for w in model.warnings:
        typer.echo(f"warning: {w}", err=True)
    hz = model.chatter_freq / (2 * np.pi)
    typer.echo(f"{cfg.name}: config is valid")
    typer.echo(
        f"chatter frequencies {hz[0]:.6g}–{hz[-1]:.6g} Hz ({hz.size} points); "
        f"spindle speeds {cfg.sweep.spindle_speed_rpm.min:g}–{cfg.sweep.spindle_speed_rpm.max:g}"
        f" rpm ({cfg.sweep.spindle_speed_rpm.points} points)"
    )
    if not isinstance(model.structure, AmbSpindle):
        return
    used = model.amb_speeds() * 60 / (2 * np.pi)
    typer.echo(
        f"AMB loop stable for every controller at the {used.size} rotor speed(s) the sweep uses "
        f"({used[0]:g}–{used[-1]:g} rpm)"
    )
    limits = cfg.check.sensitivity_zone_limits
    for rep in check_report(model, limits):
        rpm = rep.rotor_speed * 60 / (2 * np.pi)
        typer.echo(f"\n{rep.controller} at {rpm:g} rpm")
        typer.echo("  mode  frequency_hz  damping_ratio  whirl")
        for k in range(rep.damped_frequency.size):
            typer.echo(
                f"  {k:4d}  {rep.damped_frequency[k] / (2 * np.pi):12.2f}  "
                f"{rep.damping_ratio[k]:13.4f}  {rep.whirl[k]}"
            )
        peaks = ", ".join(
            f"{axis} {p:.2f} ({z})"
            for axis, p, z in zip(
                ("xA", "xB", "yA", "yB"), rep.sensitivity_peak, rep.zone, strict=True
            )
        )
        typer.echo(f"  sensitivity peak |S| (ISO 14839-3 zone, limits {limits}): {peaks}")


@app.command()
@_input_errors
def frf(
    config: ConfigArg,
    rotor_speed_rpm: Annotated[
        float | None,
        typer.Option("--rotor-speed-rpm", help="one rotor speed instead of the config's [rpm]"),
    ] = None,
    out: OutOpt = None,
) -> None:
    """Tool-point FRF in the milling frame: frf.csv, frf.png."""
    from lobes.io.files import write_frf
    from lobes.reports import frf_data

    if rotor_speed_rpm is not None and rotor_speed_rpm < 0:
        raise InputError("--rotor-speed-rpm", f"must be non-negative, got {rotor_speed_rpm:g}")
    cfg, base = load_config(config)
    model = build_model(cfg, base)
    out_dir, where = _out_dir(out, cfg.output.dir)
    check_writable(out_dir, where)
    data = frf_data(model, rotor_speed_rpm)
    write_frf(data, out_dir)
    typer.echo(f"wrote {out_dir}/frf.csv, frf.png ({len(data.cases)} case(s))")


@app.command()
@_input_errors
def campbell(config: ConfigArg, out: OutOpt = None) -> None:
    """Closed-loop whirl frequencies and damping against rotor speed: campbell.csv, .png."""
    from lobes.io.files import write_campbell
    from lobes.reports import campbell_data

    cfg, base = load_config(config)
    model = build_model(cfg, base)
    out_dir, where = _out_dir(out, cfg.output.dir)
    check_writable(out_dir, where)
    data = campbell_data(model)
    write_campbell(data, out_dir)
    typer.echo(f"wrote {out_dir}/campbell.csv, campbell.png")


@app.command()
@_input_errors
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
) -> None:
    """Time-domain milling simulation at one point: prints `verdict: stable` or
    `verdict: chatter` (and the chatter frequency); writes verify.csv, verify.png."""
    from lobes.config.build import state_space_of
    from lobes.io.files import write_verify
    from lobes.sim.milling import simulate_milling

    if spindle_speed_rpm <= 0:
        raise InputError("--spindle-speed-rpm", f"must be positive, got {spindle_speed_rpm:g}")
    if depth_mm <= 0:
        raise InputError("--depth-mm", f"must be positive, got {depth_mm:g}")
    if revolutions < 4:
        raise InputError("--revolutions", f"must be at least 4, got {revolutions}")
    cfg, base = load_config(config)
    model = build_model(cfg, base)
    speed = spindle_speed_rpm * 2 * np.pi / 60
    title = cfg.name
    ctrl = None
    if model.controllers:
        names = [n for n, _ in model.controllers]
        name = controller if controller is not None else names[0]
        if name not in names:
            raise InputError("--controller", f"no controller named {name!r} (have {names})")
        ctrl = dict(model.controllers)[name]
        # The rotor turns with the cutter: its gyroscopics are those of this speed.
        model.structure.check_stable(ctrl, np.array([speed]), name)  # type: ignore[union-attr]
        title = f"{cfg.name} — {name}"
    elif controller is not None:
        raise InputError("--controller", "only an amb_spindle structure has controllers")
    ss = state_space_of(model, ctrl, speed)
    out_dir, where = _out_dir(out, cfg.output.dir)
    check_writable(out_dir, where)
    sim = simulate_milling(ss, model.cutting, speed, depth_mm * 1e-3, revolutions=revolutions)
    title += f", {spindle_speed_rpm:g} rpm, {depth_mm:g} mm"
    write_verify(sim, model.cutting.teeth, speed, title, out_dir)
    if sim.verdict == "chatter":
        typer.echo(f"verdict: chatter at {sim.chatter_freq / (2 * np.pi):.1f} Hz")
    else:
        typer.echo("verdict: stable")
    typer.echo(f"wrote {out_dir}/verify.csv, verify.png")


@app.command()
@_input_errors
def simulate(config: ConfigArg, out: OutOpt = None) -> None:
    """Time-domain AMB simulation of the config's `simulation` scenario for every controller:
    simulation.csv, simulation.png, run.json; metrics on stdout."""
    from lobes import __version__
    from lobes.amb.spindle import AmbSpindle
    from lobes.io.files import write_simulation
    from lobes.sim.amb_loop import run_simulation

    t0 = time.perf_counter()
    cfg, base = load_config(config)
    if cfg.simulation is None:
        raise InputError("simulation", "`lobes simulate` needs a simulation section")
    model = build_model(cfg, base)
    if not isinstance(model.structure, AmbSpindle):
        raise InputError("structure", "`lobes simulate` needs an amb_spindle structure")
    out_dir, where = _out_dir(out, cfg.output.dir)
    check_writable(out_dir, where)
    result = run_simulation(model.structure, dict(model.controllers), cfg.simulation)
    run = {
        "version": __version__,
        "name": cfg.name,
        "config": cfg.model_dump(mode="json"),
        "warnings": list(model.warnings),
        "metrics": result.metrics,
        "wall_time_s": {"simulate": time.perf_counter() - t0},
    }
    write_simulation(result, f"{cfg.name}: {cfg.simulation.scenario}", run, out_dir)
    names = sorted({k for m in result.metrics.values() for k in m})
    width = max(len(n) for n in result.metrics) if result.metrics else 10
    typer.echo(f"{'metric':<34} " + " ".join(f"{n:>{max(width, 12)}}" for n in result.metrics))
    for key in names:
        vals = " ".join(
            f"{result.metrics[n].get(key, float('nan')):>{max(width, 12)}.4g}"
            for n in result.metrics
        )
        typer.echo(f"{key:<34} {vals}")
    typer.echo(f"wrote {out_dir}/simulation.csv, simulation.png, run.json")


from lobes.cli import design as _design  # noqa: E402, F401  (registers `lobes design`)
