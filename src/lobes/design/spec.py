"""What `lobes design` is asked, in SI: the hardware, the cut, the sweep it must serve, the
family and bounds to search and the constraints every design must meet.

The config layer (:func:`lobes.config.design_build.build_design`) builds one from a config;
:func:`lobes.design.run.run_design` needs nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from lobes.amb.cases import AmbLayout
from lobes.amb.controllers import Controller
from lobes.amb.spindle import AmbSpindle
from lobes.cutting import Cutting
from lobes.design.candidates import Family, FilterSearch
from lobes.problem import SweepSettings

__all__ = ["DesignConstraints", "DesignSpec"]


@dataclass(frozen=True)
class DesignConstraints:
    """Limits every design must meet at every rotor speed from 0 to the top speed.

    min_damping_ratio : float [-]   least damping ratio of every closed-loop mode (of the
                                    main class on a flexible rotor)
    max_sensitivity : float [-]     largest peak |S_o| per bearing axis
    min_bending_damping_ratio : float [-]  least damping ratio of the bending class (a
                                    flexible rotor's; docs/theory.md §9)
    """

    min_damping_ratio: float
    max_sensitivity: float
    min_bending_damping_ratio: float = 0.0


@dataclass(frozen=True)
class DesignSpec:
    """A design run's input.

    name : str                             the config's name, for titles
    spindle : AmbSpindle                   cutting : Cutting
    controllers : tuple of (name, Controller), the config's own controllers (their loops
                                           not checked: an unstable one is left out)
    spindle_speed : ndarray, shape (n_speed,) [rad/s], the sweep's spindle speeds
    layout : AmbLayout                     the sweep's rotor speeds and chatter grid
    sweep : SweepSettings                  the sweep's method settings (ZOA lobes)
    family : 'modal' | 'decentralized'
    bounds : ndarray, shape (n_p, 2)       search range per parameter, in the units of
                                           :func:`lobes.design.candidates.parameter_names`
                                           (the family's, then the searched filter fields)
    constraints : DesignConstraints
    window : (lo, hi) [rad/s] or None      maximize the lowest limit inside it; None: over
                                           the whole spindle-speed range
    depth_tolerance : float [-]            designs within it of the deepest count as equal
    top_speed : float [rad/s]              highest rotor speed the design must serve
    config : dict                          the config as a mapping of the keys it sets;
                                           design.yaml is this plus the designed controller
    warnings : tuple of str                found while building
    filters : FilterSearch | None          ``design.filters``, searched with the gains
    """

    name: str
    spindle: AmbSpindle
    cutting: Cutting
    controllers: tuple[tuple[str, Controller], ...]
    spindle_speed: NDArray[np.float64]
    layout: AmbLayout
    sweep: SweepSettings
    family: Family
    bounds: NDArray[np.float64]
    constraints: DesignConstraints
    window: tuple[float, float] | None
    depth_tolerance: float
    top_speed: float
    config: dict[str, Any] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    filters: FilterSearch | None = None
