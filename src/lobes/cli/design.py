"""`lobes design`: the AMB controller that cuts deepest without chatter on this hardware."""

from __future__ import annotations

import math
import sys
import time
from typing import TYPE_CHECKING, Annotated, Any

import typer

from lobes.cli.commands import (
    ConfigArg,
    OutOpt,
    QuietOpt,
    app,
    input_errors,
    resolve_out_dir,
    warn_line,
)
from lobes.errors import InputError

if TYPE_CHECKING:
    from lobes.config.schema import Config
    from lobes.design.results import DesignResult

__all__ = ["design"]


def _bar(quiet: bool) -> Any:
    if quiet or not sys.stderr.isatty():
        return None

    def show(gen: int, of: int, best: float, eta: float) -> None:
        best_text = "none feasible yet" if best != best else f"best {best * 1e3:.4g} mm"
        done = int(20 * gen / max(of, 1))
        typer.echo(
            f"\r[{'#' * done}{'.' * (20 - done)}] generation {gen}/{of}, {best_text}, "
            f"ETA {eta:.0f} s   ",
            err=True,
            nl=False,
        )

    return show


@app.command(short_help="search the AMB controller that cuts deepest without chatter")
@input_errors
def design(
    config: ConfigArg,
    out: OutOpt = None,
    seed: Annotated[int, typer.Option("--seed", help="seed of the search")] = 0,
    scheduler: Annotated[
        str | None,
        typer.Option("--scheduler", help="Dask scheduler address (optional extra `dask`)"),
    ] = None,
    quiet: QuietOpt = False,
) -> None:
    """Search the controller of the config's `design` section: design.yaml (the config plus
    the controller `designed`), design.csv, design.png, run.json."""
    from lobes.config.design_build import build_design
    from lobes.config.load import load_config
    from lobes.design.run import run_design
    from lobes.io.files import write_design

    if seed < 0:
        raise InputError("--seed", f"must be a non-negative integer, got {seed}")
    _check_scheduler(scheduler)
    t0 = time.perf_counter()
    cfg, base = load_config(config)
    out_dir = resolve_out_dir(out, cfg)
    result = run_design(build_design(cfg, base), seed, scheduler, progress=_bar(quiet))
    if not quiet and sys.stderr.isatty():
        typer.echo("", err=True)
    for w in result.warnings:
        typer.echo(f"warning: {w}", err=True)
    write_design(result, out_dir, _run_json(cfg, result, seed, t0), warn=warn_line)
    for line in result.summary():
        typer.echo(line)
    typer.echo(f"wrote {out_dir}/design.yaml, design.csv, design.png, run.json")


def _check_scheduler(scheduler: str | None) -> None:
    """Fail before loading anything when --scheduler is given without its extra."""
    if scheduler is not None:
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise InputError(
                "--scheduler", "needs dask.distributed: pip install 'lobes[dask]'"
            ) from None


def _run_json(cfg: Config, result: DesignResult, seed: int, t0: float) -> dict[str, Any]:
    """run.json's content; ``t0`` [s, perf_counter] is when the command started."""
    from lobes.io.files import run_record

    h = result.history
    return run_record(
        cfg.name,
        cfg.model_dump(mode="json"),
        result.warnings,
        {**result.timings, "load_and_design": time.perf_counter() - t0},
        seed=seed,
        design=dict(zip(h.names, result.best.tolist(), strict=True)),
        **(
            {}
            if result.rigid_plant_band is None
            else {"rigid_plant_band_hz": result.rigid_plant_band / (2 * math.pi)}
        ),
        evaluations=int(h.objective.size),
        generations=int(h.best_per_generation.size),
        summary=result.summary(),
    )
