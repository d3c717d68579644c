"""lobes: milling stability lobes for AMB spindles, modal models and measured FRFs.

The public API, in the order of a calculation::

    cfg, base = lobes.load_config("configs/benchmark_1dof_slot.yaml")   # or build objects
    problem = lobes.build_problem(cfg, base)                             # SI objects
    result = lobes.run_sweep(problem, method="zoa")                      # or "sdm"
    lobes.write_sweep(result, Path("out"))                               # files
"""

from __future__ import annotations

from lobes.amb.bearings import Bearings
from lobes.amb.controllers import DecentralizedPID, ModalDecoupling
from lobes.amb.rotor import Rotor
from lobes.amb.spindle import AmbSpindle
from lobes.amb.tool_point import ControlledSpindle, SpindleAtSpeed
from lobes.config.build import build_problem
from lobes.config.schema import Config, load_config, parse_config
from lobes.cutting import Cutting, average_directional_matrix, immersion_angles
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


def __getattr__(name: str) -> str:
    # The version is written once, in pyproject.toml; importlib.metadata costs ~50 ms at
    # start-up, so it is read only when asked for.
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            return version("lobes")
        except PackageNotFoundError:  # pragma: no cover - a source tree, not installed
            return "0+unknown"
    raise AttributeError(f"module 'lobes' has no attribute {name!r}")


# lobes.stability.sdm, lobes.sim.milling and lobes.sim.amb_loop are imported on use
# (scipy.optimize and the time-domain machinery cost a third of a second at start-up).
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
    "SpindleAtSpeed",
    "StateSpace",
    "Structure",
    "SweepResult",
    "SweepSettings",
    "UnstableLoopError",
    "UnstableStructureError",
    "ZeroOrder",
    "__version__",
    "average_directional_matrix",
    "build_problem",
    "immersion_angles",
    "load_config",
    "lobe_boundary",
    "method_named",
    "parse_config",
    "read_frf_csv",
    "run_sweep",
    "write_sweep",
    "zoa_lobes",
]
