"""lobes: milling stability lobes for AMB spindles, modal models and measured FRFs."""

from __future__ import annotations

from lobes.amb.bearings import Bearings
from lobes.amb.controllers import DecentralizedPID, ModalDecoupling
from lobes.amb.rotor import Rotor
from lobes.amb.spindle import AmbSpindle
from lobes.config.build import Model, build_model
from lobes.config.schema import Config, load_config, parse_config
from lobes.cutting import Cutting, average_directional_matrix, immersion_angles
from lobes.errors import InputError
from lobes.io.files import read_frf_csv, write_sweep
from lobes.stability.results import CaseResult, SweepResult
from lobes.stability.sweep import SemiDiscretized, ZeroOrder, run_sweep
from lobes.stability.zoa import Boundary, LobeSet, lobe_boundary, zoa_lobes
from lobes.structures import MeasuredFRF, ModalStructure, Mode, StateSpace

__version__ = "0.1.0"

# lobes.stability.sdm, lobes.sim.milling and lobes.sim.amb_loop are imported on use
# (scipy.optimize and the time-domain machinery cost a third of a second at start-up).
__all__ = [
    "AmbSpindle",
    "Bearings",
    "Boundary",
    "CaseResult",
    "Config",
    "Cutting",
    "DecentralizedPID",
    "InputError",
    "LobeSet",
    "MeasuredFRF",
    "ModalDecoupling",
    "ModalStructure",
    "Mode",
    "Model",
    "Rotor",
    "SemiDiscretized",
    "StateSpace",
    "SweepResult",
    "ZeroOrder",
    "__version__",
    "average_directional_matrix",
    "build_model",
    "immersion_angles",
    "load_config",
    "lobe_boundary",
    "parse_config",
    "read_frf_csv",
    "run_sweep",
    "write_sweep",
    "zoa_lobes",
]
