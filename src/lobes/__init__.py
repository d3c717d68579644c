"""lobes: milling stability lobes for AMB spindles, modal models and measured FRFs."""

from __future__ import annotations

from lobes.cutting import Cutting, average_directional_matrix, immersion_angles
from lobes.errors import InputError
from lobes.structures import MeasuredFRF, ModalStructure, Mode, StateSpace

__version__ = "0.1.0"

__all__ = [
    "Cutting",
    "InputError",
    "MeasuredFRF",
    "ModalStructure",
    "Mode",
    "StateSpace",
    "__version__",
    "average_directional_matrix",
    "immersion_angles",
]
