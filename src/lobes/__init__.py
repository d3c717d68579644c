"""lobes: milling stability lobes for AMB spindles, modal models and measured FRFs.

The public API, in the order of a calculation::

    cfg, base = lobes.load_config("configs/benchmark_1dof_slot.yaml")   # or build objects
    problem = lobes.build_problem(cfg, base)                             # SI objects
    result = lobes.run_sweep(problem, method="zoa")                      # or "sdm"
    lobes.write_sweep(result, Path("out"))                               # files

``import lobes`` loads the numerical core (numpy, scipy, pydantic), never
typer or matplotlib: the command line lives in :mod:`lobes.cli`, and :mod:`lobes.plot`
imports matplotlib only when a figure is drawn.
"""

from importlib.metadata import PackageNotFoundError, version

from lobes import (
    amb,
    cli,
    config,
    cutting,
    design,
    engagement,
    errors,
    fit,
    io,
    plot,
    problem,
    progress,
    reports,
    sim,
    spindle_speed,
    stability,
    structures,
    units,
)
from lobes.amb.bearings import Bearings
from lobes.amb.controllers import DecentralizedPID, ModalDecoupling
from lobes.amb.rotor import Rotor
from lobes.amb.spindle import AmbSpindle
from lobes.amb.tool_point import ControlledSpindle, SpindleAtSpeed
from lobes.config.build import build_problem
from lobes.config.design_build import design_controller
from lobes.config.schema import Config, load_config, parse_config
from lobes.cutting import Cutting, SpeedVariation, average_directional_matrix, immersion_angles
from lobes.design.results import DesignResult
from lobes.errors import InputError, UnstableLoopError, UnstableStructureError
from lobes.io.files import read_frf_csv, write_sweep
from lobes.problem import Case, Problem, SweepSettings
from lobes.stability.methods import SemiDiscretization, ZeroOrder, method_named
from lobes.stability.results import Boundary, CaseResult, LobeSet, SweepResult
from lobes.stability.sweep import run_sweep
from lobes.stability.zoa import lobe_boundary, zoa_lobes
from lobes.structures import (
    MeasuredFRF,
    ModalStructure,
    Mode,
    NoStateSpaceError,
    SpeedDependent,
    StateSpace,
    Structure,
)

try:
    __version__ = version("lobes")
except PackageNotFoundError:  # pragma: no cover - a source tree, not installed
    __version__ = "0+unknown"

__all__ = [
    "AmbSpindle",
    "Bearings",
    "Boundary",
    "Case",
    "CaseResult",
    "Config",
    "ControlledSpindle",
    "Cutting",
    "DecentralizedPID",
    "DesignResult",
    "InputError",
    "LobeSet",
    "MeasuredFRF",
    "ModalDecoupling",
    "ModalStructure",
    "Mode",
    "NoStateSpaceError",
    "Problem",
    "Rotor",
    "SemiDiscretization",
    "SpeedDependent",
    "SpeedVariation",
    "SpindleAtSpeed",
    "StateSpace",
    "Structure",
    "SweepResult",
    "SweepSettings",
    "UnstableLoopError",
    "UnstableStructureError",
    "ZeroOrder",
    "__version__",
    "amb",
    "average_directional_matrix",
    "build_problem",
    "cli",
    "config",
    "cutting",
    "design",
    "design_controller",
    "engagement",
    "errors",
    "fit",
    "immersion_angles",
    "io",
    "load_config",
    "lobe_boundary",
    "method_named",
    "parse_config",
    "plot",
    "problem",
    "progress",
    "read_frf_csv",
    "reports",
    "run_sweep",
    "sim",
    "spindle_speed",
    "stability",
    "structures",
    "units",
    "write_sweep",
    "zoa_lobes",
]
