"""Settings of a time-domain AMB scenario in SI, and their conversion from the config."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lobes.amb.axial import AxialBearing
from lobes.config.simulation import SimulationConfig
from lobes.errors import InputError

__all__ = ["SCENARIOS", "SimulationSettings", "settings_from_config"]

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
    axial_target: tuple[float, float] = (2 * np.pi * 100.0, 0.7)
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
            raise InputError(
                "simulation.scenario",
                f"unknown scenario {self.scenario!r}; choose one of {', '.join(SCENARIOS)}",
            )
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise InputError("simulation.duration_s", f"must be positive, got {self.duration}")
        if not (np.isfinite(self.sample_rate) and self.sample_rate > 0):
            raise InputError(
                "simulation.sample_rate_hz", f"must be positive, got {self.sample_rate}"
            )
        if self.duration * self.sample_rate < 2:
            raise InputError("simulation.duration_s", "shorter than two samples")
        if self.current_limit is not None and not self.current_limit > 0:
            raise InputError(
                "simulation.current_limit_a", f"must be positive, got {self.current_limit}"
            )
        if self.output_every < 1:
            raise InputError("simulation.output_every", "must be at least 1")
        if self.disturbance_duration <= 0:
            raise InputError("simulation.disturbance.duration_s", "must be positive")


def settings_from_config(cfg: SimulationConfig) -> SimulationSettings:
    """The SI settings of a :class:`~lobes.config.simulation.SimulationConfig`."""
    ax = cfg.axial_bearing
    axial: AxialBearing | None = None
    if ax is not None:
        if ax.air_gap_m is not None:
            assert ax.bias_current_a is not None
            assert ax.turns is not None
            assert ax.pole_area_m2 is not None
            axial = AxialBearing.from_physical(
                ax.air_gap_m, ax.bias_current_a, ax.turns, ax.pole_area_m2
            )
        else:
            assert ax.displacement_stiffness_n_per_m is not None
            assert ax.current_stiffness_n_per_a is not None
            axial = AxialBearing(ax.displacement_stiffness_n_per_m, ax.current_stiffness_n_per_a)
    mm = 1e-3
    return SimulationSettings(
        scenario=cfg.scenario,
        duration=cfg.duration_s,
        sample_rate=cfg.sample_rate_hz,
        rotor_speed=cfg.rotor_speed_rpm * 2 * np.pi / 60,
        nonlinear_bearing=cfg.nonlinear_bearing,
        current_limit=cfg.current_limit_a,
        axial_bearing=axial,
        axial_target=(2 * np.pi * cfg.axial_pd.frequency_hz, cfg.axial_pd.damping_ratio),
        step_size=cfg.step.x_a_mm * mm,
        axial_step=cfg.step.z_mm * mm,
        level=cfg.disturbance.level_mm * mm
        if cfg.scenario == "disturbance"
        else cfg.tracking.others_mm * mm,
        disturbance_time=cfg.disturbance.time_s,
        disturbance_displacement=cfg.disturbance.displacement_mm * mm,
        disturbance_duration=cfg.disturbance.duration_s,
        tracking_mean=cfg.tracking.mean_mm * mm,
        tracking_amplitude=cfg.tracking.amplitude_mm * mm,
        tracking_frequency=cfg.tracking.frequency_rad_per_s,
        startup_offset=tuple(v * mm for v in cfg.startup.offset_mm),  # type: ignore[arg-type]
        switch_on_time=cfg.startup.switch_on_s,
        output_every=cfg.output_every,
    )


# ------------------------------------------------------------------ result
