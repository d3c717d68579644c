"""lobes: milling stability lobes for AMB spindles, modal models and measured FRFs.

The public API, in the order of a calculation::

    cfg, base = lobes.load_config("configs/benchmark_1dof_slot.yaml")   # or build objects
    problem = lobes.build_problem(cfg, base)                             # SI objects
    result = lobes.run_sweep(problem, method="zoa")                      # or "sdm"
    lobes.write_sweep(result, Path("out"))                               # files
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    __version__: str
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


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("lobes")
    except PackageNotFoundError:  # pragma: no cover - a source tree, not installed
        return "0+unknown"


# The public names are imported on first use (PEP 562): `import lobes` stays instant, so
# the command line can take over Ctrl-C before numpy and scipy load. lobes.stability.sdm,
# lobes.sim.milling and lobes.sim.amb_loop are imported on use as well.
_WHERE = {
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
    "lobe_boundary": "lobes.stability.zoa",
    "zoa_lobes": "lobes.stability.zoa",
    "MeasuredFRF": "lobes.structures",
    "ModalStructure": "lobes.structures",
    "Mode": "lobes.structures",
    "NoStateSpaceError": "lobes.structures",
    "SpeedDependent": "lobes.structures",
    "StateSpace": "lobes.structures",
    "Structure": "lobes.structures",
}


def __getattr__(name: str) -> Any:
    if name == "__version__":
        globals()[name] = _version()
        return globals()[name]
    if name in _WHERE:
        value = getattr(import_module(_WHERE[name]), name)
        globals()[name] = value
        return value
    try:
        return import_module(f"lobes.{name}")  # a subpackage, as `lobes.amb`
    except ModuleNotFoundError:
        raise AttributeError(f"module 'lobes' has no attribute {name!r}") from None


def __dir__() -> list[str]:
    return sorted({*globals(), *_WHERE, "__version__"})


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
