"""lobes: milling stability lobes for AMB spindles, modal models and measured FRFs."""

from __future__ import annotations

from lobes.amb import AmbSpindle
from lobes.bearings import Bearings
from lobes.config import Config, load_config, parse_config
from lobes.controllers import DecentralizedPID, ModalDecoupling
from lobes.cutting import Cutting, average_directional_matrix, immersion_angles
from lobes.errors import InputError
from lobes.io import read_frf_csv, write_sweep
from lobes.model import Model, build_model
from lobes.results import CaseResult, SweepResult
from lobes.rotor import Rotor
from lobes.structures import MeasuredFRF, ModalStructure, Mode, StateSpace
from lobes.sweep import SemiDiscretized, ZeroOrder, run_sweep
from lobes.zoa import Boundary, LobeSet, lobe_boundary, zoa_lobes

__version__ = "0.1.0"

# lobes.sdm, lobes.milling_sim and lobes.simulate are imported on use (scipy.optimize and
# the time-domain machinery cost a third of a second at start-up).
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
