"""Settings of a time-domain AMB scenario in SI."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lobes.amb.axial import AxialBearing
from lobes.units import HZ

__all__ = ["SCENARIOS", "SimulationSettings"]

SCENARIOS = ("step", "disturbance", "tracking", "startup")


@dataclass(frozen=True)
class SimulationSettings:
    """One simulation run, in SI (``SimulationConfig`` is its unit-carrying edge).

    scenario : str                  'step' | 'disturbance' | 'tracking' | 'startup'
    duration : float                simulated time [s] > 0
    sample_rate : float             controller sample rate [Hz]
    rotor_speed : float             constant rotor speed Ω [rad/s]
    nonlinear_bearing : bool        exact magnet force (needs the bearings' Electromagnet)
    current_limit : float | None    |i| ≤ limit on every coil command [A]; None: unlimited
    axial_bearing : AxialBearing | None   thrust bearing; None: z not simulated (z = 0)
    axial_target : (float, float)   (frequency [rad/s], damping ratio [-]) of the axial PD
                                    used with linear (radial-only) controllers
    step_size : float               step scenario: desired x_A [m] (others 0)
    axial_step : float              step scenario: desired z [m] (default 0)
    level : float                   disturbance/tracking: desired position of the
                                    non-tracking radial axes [m]
    disturbance_time : float        start of the disturbance pulse [s]
    disturbance_displacement : float   pulse size, as the displacement the pulse alone
                                    would give bearing A of the free rotor [m]
    disturbance_duration : float    pulse length [s]
    tracking_mean : float           square-wave centre on x_B [m]
    tracking_amplitude : float      square-wave amplitude [m] (±)
    tracking_frequency : float      square-wave angular frequency [rad/s]
    startup_offset : tuple (4,)     startup: initial [xA, xB, yA, yB] at the sensors [m]
    switch_on_time : float          startup: controller output enabled from here [s]
    output_every : int              keep every n-th sample in the result [-]
    """

    scenario: str = "step"
    duration: float = 1.0
    sample_rate: float = 10_000.0
    rotor_speed: float = 0.0
    nonlinear_bearing: bool = False
    current_limit: float | None = None
    axial_bearing: AxialBearing | None = None
    axial_target: tuple[float, float] = (HZ * 100.0, 0.7)
    step_size: float = 1.25e-4
    axial_step: float = 0.0
    level: float = 1.25e-4
    disturbance_time: float = 1.0
    disturbance_displacement: float = 2e-4
    disturbance_duration: float = 0.1
    tracking_mean: float = 1.4e-4
    tracking_amplitude: float = 3e-5
    tracking_frequency: float = 10.0
    startup_offset: tuple[float, float, float, float] = (4e-5, 6e-5, 0.0, 0.0)
    switch_on_time: float = 0.02
    output_every: int = 1

    def __post_init__(self) -> None:
        if self.scenario not in SCENARIOS:
            raise ValueError(
                f"unknown scenario {self.scenario!r}; choose one of {', '.join(SCENARIOS)}"
            )
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"duration must be positive [s], got {self.duration}")
        if not (np.isfinite(self.sample_rate) and self.sample_rate > 0):
            raise ValueError(f"sample rate must be positive [Hz], got {self.sample_rate}")
        if self.duration * self.sample_rate < 2:
            raise ValueError("the duration is shorter than two samples")
        if self.current_limit is not None and not self.current_limit > 0:
            raise ValueError(f"current limit must be positive [A], got {self.current_limit}")
        if self.output_every < 1:
            raise ValueError("output_every must be at least 1")
        if self.disturbance_duration <= 0:
            raise ValueError("the disturbance duration must be positive [s]")
        if self.scenario == "startup" and not self.switch_on_time < self.duration:
            raise ValueError(
                f"the controller switches on at {self.switch_on_time:g} s, not before the end "
                f"of the {self.duration:g} s run"
            )
        if not (np.isfinite(self.rotor_speed) and self.rotor_speed >= 0):
            raise ValueError(f"rotor speed must be finite and non-negative, got {self.rotor_speed}")


# ------------------------------------------------------------------ result
