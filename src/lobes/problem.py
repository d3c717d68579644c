"""A stability problem in SI: the cases to solve, the cutting, the grids, the method settings.

This is what the engine consumes. The config layer (:mod:`lobes.config.build`) builds one
from YAML, and a notebook can build one directly::

    tool = ModalStructure(modes_x=(Mode(2 * np.pi * 922, 0.011, 1.34e6),))
    problem = Problem.single(tool, Cutting(2, 6e8, 1 / 3, 1.0, "down"),
                             spindle_speed=np.linspace(5000, 25000, 400) * RPM,
                             chatter_freq=np.linspace(600, 1600, 4000) * HZ)
    result = run_sweep(problem)
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from lobes.amb.controllers import Controller
from lobes.amb.spindle import AmbSpindle
from lobes.cutting import Cutting, SpeedVariation
from lobes.structures import SpeedDependent, Structure

__all__ = ["Case", "Problem", "SweepSettings"]


@dataclass(frozen=True)
class Case:
    """One thing to solve: a fixed structure, or a speed-dependent one.

    controller : str                 the controller's name ('' unless an AMB spindle)
    rotor_speed_label : str          '' (no rotor speed), a number in rpm, or 'spindle'
    rotor_speed : float | None       [rad/s]; None for non-AMB or the speed-consistent case
    structure : Structure | None     the tool point of a fixed case
    family : SpeedDependent | None   the speed-dependent tool point of the consistent case,
                                     where the rotor speed equals the spindle speed
    """

    controller: str
    rotor_speed_label: str
    rotor_speed: float | None
    structure: Structure | None = None
    family: SpeedDependent | None = None

    def __post_init__(self) -> None:
        if (self.structure is None) == (self.family is None):
            raise ValueError("a case has exactly one of structure and family")

    @property
    def consistent(self) -> bool:
        """True where the rotor speed follows the spindle speed."""
        return self.family is not None

    def at(self, rotor_speed: float) -> Structure:
        """The tool point at ``rotor_speed`` [rad/s] (a fixed case ignores it)."""
        if self.family is not None:
            return self.family.at(rotor_speed)
        assert self.structure is not None
        return self.structure


@dataclass(frozen=True)
class SweepSettings:
    """Method settings a sweep can take by name.

    method : 'zoa' | 'sdm' | 'multi_frequency' | 'auto'   the default method ('auto':
                                       :func:`lobes.stability.methods.choose_method`)
    method_note : str                  why the config's ``sweep.method: auto`` became
                                       ``method`` ('' when the method was named)
    lobes : int                        ZOA lobe numbers k = 0 .. lobes − 1
    sdm_steps : int                    SDM steps per tooth period
    depth_max : float                  SDM search range for the critical depth [m]
    harmonics : int                    multi-frequency: harmonics −H .. H of A(t)
    """

    method: str = "zoa"
    lobes: int = 30
    sdm_steps: int = 160
    depth_max: float = 10e-3
    harmonics: int = 10
    method_note: str = ""


@dataclass(frozen=True)
class Problem:
    """Everything a sweep needs, in SI.

    cases : tuple of Case
    cutting : Cutting
    spindle_speed : ndarray, shape (n_speed,) [rad/s]
    chatter_freq : ndarray, shape (n_freq,) [rad/s]
    consistent_nodes : ndarray, shape (n_node,) [rad/s] or None; rotor speeds at which the
        speed-consistent boundary is computed and interpolated (consistent cases only)
    settings : SweepSettings
    name : str, used in titles
    warnings : tuple of str, things the user should know (also written to run.json)
    notes : tuple of str, information for the user, such as the fit error per term of a
        fitted measured FRF (printed on stdout, written to run.json)
    spindle : AmbSpindle | None, the AMB spindle behind the cases (check, Campbell, verify)
    controllers : tuple of (name, Controller), AMB only
    speed_variation : SpeedVariation | None, spindle speed variation about each speed of
        ``spindle_speed`` (its mean); None: constant speed
    """

    cases: tuple[Case, ...]
    cutting: Cutting
    spindle_speed: NDArray[np.float64]
    chatter_freq: NDArray[np.float64]
    consistent_nodes: NDArray[np.float64] | None = None
    settings: SweepSettings = field(default_factory=SweepSettings)
    name: str = ""
    warnings: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    spindle: AmbSpindle | None = None
    controllers: tuple[tuple[str, Controller], ...] = ()
    speed_variation: SpeedVariation | None = None

    @classmethod
    def single(
        cls,
        structure: Structure,
        cutting: Cutting,
        spindle_speed: NDArray[np.float64],
        chatter_freq: NDArray[np.float64],
        **kwargs: object,
    ) -> Problem:
        """A problem of one fixed structure; ``kwargs`` as the fields of :class:`Problem`."""
        case = Case("", "", None, structure=structure)
        return cls(
            (case,),
            cutting,
            np.asarray(spindle_speed, dtype=float),
            np.asarray(chatter_freq, dtype=float),
            **kwargs,  # type: ignore[arg-type]
        )

    def with_(self, **changes: object) -> Problem:
        """A copy with some fields changed (``dataclasses.replace``)."""
        return replace(self, **changes)  # type: ignore[arg-type]

    def rotor_speeds_used(self) -> NDArray[np.float64]:
        """Every rotor speed the sweep uses [rad/s], sorted: fixed ones and consistent nodes."""
        fixed = {c.rotor_speed for c in self.cases if c.rotor_speed is not None}
        nodes = set() if self.consistent_nodes is None else set(self.consistent_nodes.tolist())
        return np.array(sorted(fixed | nodes))

    def only(self, controller: str) -> Problem:
        """The problem of one named controller: its cases alone; KeyError naming those
        there are."""
        self.controller(controller)
        return replace(
            self,
            cases=tuple(c for c in self.cases if c.controller == controller),
            controllers=tuple((n, c) for n, c in self.controllers if n == controller),
        )

    def controller(self, name: str | None = None) -> tuple[str, Controller]:
        """The named controller (default: the first); KeyError naming those there are."""
        names = [n for n, _ in self.controllers]
        pick = names[0] if name is None and names else name
        if pick not in names:
            raise KeyError(f"no controller named {pick!r} (have {names})")
        return pick, dict(self.controllers)[pick]
