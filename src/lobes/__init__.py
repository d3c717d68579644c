"""lobes: milling stability lobes for AMB spindles, modal models and measured FRFs.

The public API, in the order of a calculation::

    cfg, base = lobes.load_config("configs/benchmark_1dof_slot.yaml")   # or build objects
    problem = lobes.build_problem(cfg, base)                             # SI objects
    result = lobes.run_sweep(problem, method="zoa")                      # or "sdm"
    lobes.write_sweep(result, Path("out"))                               # files
"""

from __future__ import annotations

# No import runs here (not even typing): the console entry (lobes.cli._entry) turns a Ctrl-C
# during start-up into one line, and it can only do so once this package has been imported.
TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any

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

# The public API is imported on first use (PEP 562): `import lobes` stays light, so a
# console command that is interrupted while starting up, or needs only a part of the
# package, does not pay for all of it. Name → module that defines it.
_EXPORTS: dict[str, str] = {
    "MeasuredFRF": "lobes.structures",
    "ModalStructure": "lobes.structures",
    "Mode": "lobes.structures",
    "NoStateSpaceError": "lobes.structures",
    "SpeedDependent": "lobes.structures",
    "StateSpace": "lobes.structures",
    "Structure": "lobes.structures",
    "Bearings": "lobes.amb.bearings",
    "DecentralizedPID": "lobes.amb.controllers",
    "ModalDecoupling": "lobes.amb.controllers",
    "Rotor": "lobes.amb.rotor",
    "AmbSpindle": "lobes.amb.spindle",
    "ControlledSpindle": "lobes.amb.tool_point",
    "SpindleAtSpeed": "lobes.amb.tool_point",
    "build_problem": "lobes.config.build",
    "Config": "lobes.config.schema",
    "load_config": "lobes.config.schema",
    "parse_config": "lobes.config.schema",
    "Cutting": "lobes.cutting",
    "average_directional_matrix": "lobes.cutting",
    "immersion_angles": "lobes.cutting",
    "InputError": "lobes.errors",
    "UnstableLoopError": "lobes.errors",
    "UnstableStructureError": "lobes.errors",
    "read_frf_csv": "lobes.io.files",
    "write_sweep": "lobes.io.files",
    "Case": "lobes.problem",
    "Problem": "lobes.problem",
    "SweepSettings": "lobes.problem",
    "SemiDiscretization": "lobes.stability.methods",
    "ZeroOrder": "lobes.stability.methods",
    "method_named": "lobes.stability.methods",
    "Boundary": "lobes.stability.results",
    "CaseResult": "lobes.stability.results",
    "LobeSet": "lobes.stability.results",
    "SweepResult": "lobes.stability.results",
    "run_sweep": "lobes.stability.sweep",
    "DesignResult": "lobes.design.results",
    "design_controller": "lobes.design.run",
    "lobe_boundary": "lobes.stability.zoa",
    "zoa_lobes": "lobes.stability.zoa",
}
_SUBPACKAGES = frozenset(
    {"amb", "cli", "config", "design", "io", "plot", "sim", "stability", "cutting", "errors",
     "problem", "reports", "structures", "units"}
)  # fmt: skip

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
    "design_controller",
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


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(__import__(_EXPORTS[name], fromlist=[name]), name)
        globals()[name] = value
        return value
    if name == "__version__":
        # The version is written once, in pyproject.toml; importlib.metadata costs ~50 ms.
        from importlib.metadata import PackageNotFoundError, version

        try:
            return version("lobes")
        except PackageNotFoundError:  # pragma: no cover - a source tree, not installed
            return "0+unknown"
    if name in _SUBPACKAGES:
        return __import__(f"lobes.{name}", fromlist=["_"])
    raise AttributeError(f"module 'lobes' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
