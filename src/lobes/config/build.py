"""From a validated config to library objects in SI: structure, cutting, grids, cases.

This is the only place where config models become core objects; the core never sees a
config. Constructor ``ValueError``s become :class:`InputError`s naming the config field.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from lobes.amb.axial import AxialBearing
from lobes.amb.bearings import Bearings
from lobes.amb.cases import AmbLayout, amb_problem
from lobes.amb.controllers import (
    Controller,
    DecentralizedPID,
    FilteredController,
    ModalDecoupling,
    TransferFunctionController,
)
from lobes.amb.filters import LeadLag, LowPass, Notch, RationalTransfer, SisoDynamics
from lobes.amb.flexible import FlexibleRotor, reduce
from lobes.amb.modal_rotor import ModalRotor
from lobes.amb.rotor import Rotor
from lobes.amb.shaft import Disk, Material, Section, build_shaft
from lobes.amb.spindle import AmbSpindle
from lobes.chatter_grid import chatter_grid, modal_band
from lobes.config.load import located
from lobes.config.measured import build_measured
from lobes.config.plausible import unit_warnings
from lobes.config.schema import Config
from lobes.config.schema_amb import AmbSpindleConfig
from lobes.config.schema_controller import (
    ControllerConfig,
    FilterConfig,
    ModalGainsConfig,
    TargetConfig,
)
from lobes.config.schema_modes import ModeConfig, ModesConfig
from lobes.config.schema_sweep import RangeConfig
from lobes.config.simulation import SimulationConfig, build_output_feedback_controller
from lobes.cutting import Cutting, SpeedVariation
from lobes.errors import InputError, UnstableLoopError
from lobes.problem import Case, Problem, SweepSettings
from lobes.sim.settings import SimulationSettings
from lobes.stability.recommend import Machine, Recommendations, recommend
from lobes.stability.results import SweepResult
from lobes.structures import ModalStructure, Mode
from lobes.units import HZ, MM, RPM

__all__ = [
    "amb_layout",
    "analysis_band",
    "build_controller",
    "build_controllers",
    "build_cutting",
    "build_filters",
    "build_flexible_rotor",
    "build_modal_rotor",
    "build_problem",
    "build_recommendations",
    "build_spindle",
    "settings_from_config",
    "sweep_settings",
    "unstable_loop_input_error",
]


def _grid(r: RangeConfig, unit: float) -> NDArray[np.float64]:
    return np.linspace(r.min, r.max, r.points) * unit


def unstable_loop_input_error(exc: UnstableLoopError) -> InputError:
    """The config field of an unstable controller: ``controllers.<name>``."""
    return InputError(f"controllers.{exc.controller}", str(exc))


def _modal(cfg: Config) -> ModalStructure:
    modes = cfg.structure.modes
    assert modes is not None
    return _modes_of(modes)


def _modes_of(modes: ModesConfig) -> ModalStructure:
    def conv(ms: list[ModeConfig]) -> tuple[Mode, ...]:
        return tuple(Mode(m.frequency_hz * HZ, m.damping_ratio, m.stiffness_n_per_m) for m in ms)

    return ModalStructure(conv(modes.x), conv(modes.y))


def _value_error(where: str, exc: ValueError) -> InputError:
    return InputError(where, str(exc))


DEFAULT_FLEXIBLE_BAND = 10e3 * HZ
"""The highest analysis frequency [rad/s] a flexible rotor is reduced for when the config
gives no ``sweep.chatter_freq_hz`` (bending modes are kept to 3× it, at least 30 kHz)."""


def analysis_band(cfg: Config) -> float:
    """The highest frequency [rad/s] any analysis of the config uses: the top of
    ``sweep.chatter_freq_hz``, else :data:`DEFAULT_FLEXIBLE_BAND`."""
    given = cfg.sweep.chatter_freq_hz
    return given.max * HZ if given is not None else DEFAULT_FLEXIBLE_BAND


def _stations(amb: AmbSpindleConfig) -> dict[str, float]:
    """Bearings, sensors (default: at the bearings) and tool, by name [m]."""
    b, s = amb.bearings, amb.sensors
    sa, sb = (s.a_position_m, s.b_position_m) if s is not None else (b.a_position_m, b.b_position_m)
    return {
        "bearing A": b.a_position_m,
        "bearing B": b.b_position_m,
        "sensor A": sa,
        "sensor B": sb,
        "tool": amb.tool_position_m,
    }


def build_flexible_rotor(
    amb: AmbSpindleConfig, max_frequency: float = 0.0
) -> tuple[FlexibleRotor, dict[str, float]]:
    """The flexible rotor of a config with ``rotor.shaft``, reduced with bending modes up to
    the cut-off for ``max_frequency`` [rad/s] and residual pairs at the bearings and the
    tool, and its stations by name (bearings, sensors, tool) along the shaft [m]."""
    where = "structure.amb_spindle.rotor"
    r = amb.rotor
    shaft = r.shaft
    if shaft is None:
        raise InputError(f"{where}.shaft", "needs a shaft")
    stations = _stations(amb)
    try:
        m = shaft.material
        model = build_shaft(
            Material(m.youngs_modulus_pa, m.density_kg_m3, m.poisson_ratio),
            [
                Section(c.z_start_m, c.z_end_m, c.outer_diameter_m, c.inner_diameter_m)
                for c in shaft.sections
            ],
            [
                Disk(d.position_m, d.mass_kg, d.transverse_inertia_kgm2, d.polar_inertia_kgm2)
                for d in r.disks or []
            ],
            list(stations.values()),
        )
        loads = [stations["bearing A"], stations["bearing B"], stations["tool"]]
        rotor = reduce(model, max_frequency, r.bending_damping_ratio, load_positions=loads)
    except ValueError as exc:
        raise _value_error(f"{where}.shaft", exc) from None
    return rotor, stations


def build_modal_rotor(amb: AmbSpindleConfig, base_dir: Path | None) -> ModalRotor:
    """The rotor of ``rotor.modal_file`` (relative to ``base_dir``, the config's folder),
    with every station the config uses (bearings, sensors, tool) checked to be one of the
    file's. ``base_dir`` None: refused (a route that has no config folder)."""
    from lobes.config.modal_file import read_modal_file

    where = "structure.amb_spindle.rotor.modal_file"
    label = amb.rotor.modal_file
    assert label is not None
    if base_dir is None:
        raise InputError(where, "this command does not read a modal rotor file")
    rotor = read_modal_file(base_dir / label, amb.rotor.bending_damping_ratio, label, where)
    fields = {
        "bearing A": "bearings.a_position_m",
        "bearing B": "bearings.b_position_m",
        "sensor A": "sensors.a_position_m" if amb.sensors is not None else "bearings.a_position_m",
        "sensor B": "sensors.b_position_m" if amb.sensors is not None else "bearings.b_position_m",
        "tool": "tool_position_m",
    }
    for name, z in _stations(amb).items():
        try:
            rotor.station_index(z)
        except ValueError as exc:
            raise InputError(
                f"structure.amb_spindle.{fields[name]}", f"{name}: {exc} in {label!r}"
            ) from None
    return rotor


def build_spindle(
    amb: AmbSpindleConfig,
    max_frequency: float = DEFAULT_FLEXIBLE_BAND,
    base_dir: Path | None = None,
) -> AmbSpindle:
    """The AMB spindle of a config, in SI; constructor checks become InputErrors. A
    flexible rotor (``rotor.shaft``) is reduced for analyses up to ``max_frequency``
    [rad/s] (:func:`build_flexible_rotor`), its positions along the shaft; a modal rotor
    file (``rotor.modal_file``) is read relative to ``base_dir`` (:func:`build_modal_rotor`)."""
    where = "structure.amb_spindle"
    r, b = amb.rotor, amb.bearings
    rotor: Rotor | FlexibleRotor | ModalRotor
    if r.shaft is not None:
        rotor, _ = build_flexible_rotor(amb, max_frequency)
    elif r.modal_file is not None:
        rotor = build_modal_rotor(amb, base_dir)
    else:
        assert r.mass_kg is not None
        assert r.transverse_inertia_kgm2 is not None
        assert r.polar_inertia_kgm2 is not None
        try:
            rotor = Rotor(r.mass_kg, r.transverse_inertia_kgm2, r.polar_inertia_kgm2)
        except ValueError as exc:
            raise _value_error(f"{where}.rotor", exc) from None
    try:
        if b.displacement_stiffness_n_per_m is not None and b.current_stiffness_n_per_a:
            bearings = Bearings(
                b.a_position_m,
                b.b_position_m,
                b.displacement_stiffness_n_per_m,
                b.current_stiffness_n_per_a,
            )
        else:
            assert b.air_gap_m is not None
            assert b.bias_current_a is not None
            assert b.turns is not None
            assert b.pole_area_m2 is not None
            bearings = Bearings.from_physical(
                b.a_position_m,
                b.b_position_m,
                b.air_gap_m,
                b.bias_current_a,
                b.turns,
                b.pole_area_m2,
                np.deg2rad(b.pole_angle_deg),
            )
    except ValueError as exc:
        raise _value_error(f"{where}.bearings", exc) from None
    sa, sb = (
        (amb.sensors.a_position_m, amb.sensors.b_position_m)
        if amb.sensors is not None
        else (b.a_position_m, b.b_position_m)
    )
    try:
        return AmbSpindle(
            rotor,
            bearings,
            sa,
            sb,
            amb.tool_position_m,
            None if amb.amplifier_bandwidth_hz is None else amb.amplifier_bandwidth_hz * HZ,
            None if amb.sensor_bandwidth_hz is None else amb.sensor_bandwidth_hz * HZ,
            amb.loop_delay_s,
            None if amb.tool_modes is None else _modes_of(amb.tool_modes),
        )
    except ValueError as exc:
        raise _value_error(where, exc) from None


def build_controller(c: ControllerConfig, spindle: AmbSpindle, index: int) -> Controller:
    """One named controller of a config, in SI, with its filters in series."""
    base = _base_controller(c, spindle, index)
    if not c.filters:
        return base
    return FilteredController(base, build_filters(c.filters, f"controllers[{index}].filters"))


def build_filters(filters: Sequence[FilterConfig], where: str) -> tuple[SisoDynamics, ...]:
    """The filters of a ``filters:`` list, in SI, in list order; ``where`` names the list."""
    out: list[SisoDynamics] = []
    for k, f in enumerate(filters):
        try:
            if f.notch is not None:
                n = f.notch
                out.append(Notch(n.frequency_hz * HZ, n.width_hz * HZ, n.depth_db))
            elif f.low_pass is not None:
                out.append(LowPass(f.low_pass.frequency_hz * HZ, f.low_pass.damping_ratio))
            else:
                assert f.lead_lag is not None
                out.append(LeadLag(f.lead_lag.zero_hz * HZ, f.lead_lag.pole_hz * HZ))
        except ValueError as exc:
            raise _value_error(f"{where}[{k}]", exc) from None
    return tuple(out)


def _base_controller(c: ControllerConfig, spindle: AmbSpindle, index: int) -> Controller:
    where = f"controllers[{index}]"
    try:
        if c.transfer_function is not None:
            tf = c.transfer_function
            return TransferFunctionController(
                RationalTransfer(np.array(tf.numerator), np.array(tf.denominator))
            )
        if c.decentralized is not None:
            d = c.decentralized
            filt = None if d.derivative_filter_hz is None else d.derivative_filter_hz * HZ
            if d.translation is not None:
                return DecentralizedPID.from_translation_target(
                    spindle.rigid_rotor,
                    spindle.rigid_bearings(),
                    d.translation.frequency_hz * HZ,
                    d.translation.damping_ratio,
                    d.ki_a_per_ms,
                    filt,
                )
            assert d.kp_a_per_m is not None
            assert d.kd_as_per_m is not None
            return DecentralizedPID(d.kp_a_per_m, d.kd_as_per_m, d.ki_a_per_ms, filt)
        if c.output_feedback_decoupling is not None:
            return build_output_feedback_controller(
                c.output_feedback_decoupling, spindle.rigid_rotor
            )
        assert c.modal is not None
        m = c.modal
        filt = None if m.derivative_filter_hz is None else m.derivative_filter_hz * HZ
        rotor = spindle.rigid_rotor

        def gains(g: TargetConfig | ModalGainsConfig, inertia: float) -> tuple[float, float]:
            if isinstance(g, TargetConfig):
                w = g.frequency_hz * HZ
                return inertia * w**2, 2 * g.damping_ratio * inertia * w
            return g.stiffness, g.damping

        pt, dt = gains(m.translation, rotor.mass)
        pr, dr = gains(m.tilt, rotor.transverse_inertia)
        return ModalDecoupling(pt, dt, pr, dr, filt)
    except ValueError as exc:
        raise _value_error(where, exc) from None


def _lobes_warning(cfg: Config, chatter: NDArray[np.float64], teeth: int, method: str) -> list[str]:
    # Lobe k reaches down to about Ω = ωc_max / (N (k + 1)); fewer lobes leave a gap at low speed.
    sweep = cfg.sweep
    lowest = sweep.spindle_speed_rpm.min * RPM
    needed = int(np.ceil(chatter[-1] / (teeth * lowest))) if method == "zoa" else 0
    if needed <= sweep.lobes:
        return []
    return [
        f"sweep.lobes: {sweep.lobes} lobes may not reach down to "
        f"{sweep.spindle_speed_rpm.min:g} rpm; about {needed} are needed"
    ]


def build_cutting(cfg: Config) -> Cutting:
    """The cutting of a config, in SI."""
    c = cfg.cutting
    if c.process_damping_n_per_m > 0 and c.tool_diameter_mm is None:
        raise InputError(
            "cutting.tool_diameter_mm",
            "required when cutting.process_damping_n_per_m is above 0 (V = π·D·n)",
        )
    diameter = None if c.tool_diameter_mm is None else c.tool_diameter_mm * MM
    pitches = None
    if c.pitch_angles_deg is not None:
        # Scaled so that they sum to 2π exactly: the config allows 1e-6 deg of rounding.
        p = np.radians(np.asarray(c.pitch_angles_deg, dtype=float))
        pitches = tuple(float(a) for a in p * (2 * np.pi / p.sum()))
    return Cutting(
        c.teeth,
        c.kt_n_per_mm2 * 1e6,
        c.kr,
        c.radial_immersion,
        c.milling,
        c.process_damping_n_per_m,
        diameter,
        helix_angle=float(np.radians(c.helix_angle_deg)),
        pitch_angles=pitches,
        runout=None if c.runout_um is None else tuple(r * 1e-6 for r in c.runout_um),
        feed_per_tooth=None if c.feed_per_tooth_mm is None else c.feed_per_tooth_mm * MM,
    )


def build_speed_variation(cfg: Config) -> SpeedVariation | None:
    """The spindle speed variation of a config (``sweep.spindle_speed_variation``)."""
    v = cfg.sweep.spindle_speed_variation
    if v is None:
        return None
    return SpeedVariation(v.amplitude_ratio, v.frequency_ratio, v.waveform)


def build_controllers(cfg: Config, spindle: AmbSpindle) -> tuple[tuple[str, Controller], ...]:
    """Every named controller of a config, in SI (their loops not yet checked)."""
    return tuple(
        (c.name, build_controller(c, spindle, i)) for i, c in enumerate(cfg.controllers or [])
    )


def amb_layout(cfg: Config) -> AmbLayout:
    """The rotor speeds and the chatter grid a sweep of the config's AMB spindle solves."""
    sweep = cfg.sweep
    return AmbLayout(
        rotor_speeds=tuple(
            None if s == "spindle" else float(s) * RPM for s in sweep.rotor_speeds_rpm
        ),
        labels=tuple("spindle" if s == "spindle" else f"{s:g}" for s in sweep.rotor_speeds_rpm),
        consistent_nodes=sweep.speed_consistent_nodes,
        chatter_freq=None if sweep.chatter_freq_hz is None else _grid(sweep.chatter_freq_hz, HZ),
    )


def sweep_settings(cfg: Config) -> SweepSettings:
    """The method settings of a config's sweep, in SI."""
    sweep = cfg.sweep
    return SweepSettings(
        sweep.method, sweep.lobes, sweep.sdm_steps, sweep.depth_max_mm * MM, sweep.harmonics
    )


@located
def build_problem(cfg: Config, base_dir: Path, command: str | None = None) -> Problem:
    """Resolve files, grids and defaults; raise InputError naming the field on bad values.
    ``sweep.method: auto`` is resolved here (:func:`lobes.stability.methods.choose_method`):
    the problem's ``settings.method`` is the method chosen, ``settings.method_note`` why.
    ``command`` (e.g. 'verify'): the problem is for that command, whose cut features are
    checked (:data:`CUT_FEATURE_COMMANDS`) in place of the sweep method's."""
    from lobes.stability.methods import choose_method

    read: list[str] = []  # what the readers of measured files found
    cutting = build_cutting(cfg)
    speed = _grid(cfg.sweep.spindle_speed_rpm, RPM)
    settings = sweep_settings(cfg)
    if cfg.structure.amb_spindle is not None:
        spindle = build_spindle(cfg.structure.amb_spindle, analysis_band(cfg), base_dir)
        controllers = build_controllers(cfg, spindle)
        try:
            problem = amb_problem(
                spindle, controllers, cutting, speed, amb_layout(cfg), settings, cfg.name
            )
        except UnstableLoopError as exc:
            raise unstable_loop_input_error(exc) from None
    else:
        nodes = None
        measured = False
        notes: tuple[str, ...] = ()
        if cfg.structure.modes is not None:
            modal = _modal(cfg)
            cases: tuple[Case, ...] = (Case("", "", None, structure=modal),)
            band = modal_band([modal])
        else:  # measured: frf_file, frf_files or frf_by_spindle_speed (range checked there)
            cases, band, nodes, notes = build_measured(cfg.structure, cfg.sweep, base_dir, read)
            measured = True  # band is the measured range
        given = None if cfg.sweep.chatter_freq_hz is None else _grid(cfg.sweep.chatter_freq_hz, HZ)
        chatter = chatter_grid(given, band, measured, cases, nodes)
        problem = Problem(
            cases, cutting, speed, chatter, nodes, settings, cfg.name, notes=tuple(notes)
        )
    method, why = cfg.sweep.method, ""
    if method == "auto":
        method, why = choose_method(problem)
    _check_process_damping(problem, method)
    problem = problem.with_(speed_variation=build_speed_variation(cfg))
    if command is None:
        check_cut_features(problem, method)
        if (
            method == "multi_frequency"
            and cutting.helix_angle > 0.0
            and problem.consistent_nodes is not None
        ):
            raise InputError(
                "cutting.helix_angle_deg",
                "the multi-frequency helix runs on fixed rotor speeds, not 'spindle' in "
                "sweep.rotor_speeds_rpm: use sweep.method sdm",
            )
        if method == "zoa" and not cutting.uniform_pitch and problem.consistent_nodes is not None:
            raise InputError(
                "cutting.pitch_angles_deg",
                "the zero-order variable-pitch solution runs on fixed rotor speeds, not 'spindle' "
                "in sweep.rotor_speeds_rpm: use sweep.method sdm",
            )
    else:
        check_command_features(problem, command)
    helix = (
        ["cutting.helix_angle_deg: the zero-order solution averages the directional matrix "
         "over the revolution, and a helix leaves that average unchanged; sweep.method sdm "
         "resolves it"]
        if method == "zoa" and cutting.helix_angle > 0.0
        else []
    )  # fmt: skip
    warnings = (
        helix
        + cfg.size_warnings(method)
        + unit_warnings(cfg)
        + read
        + _lobes_warning(cfg, problem.chatter_freq, cutting.teeth, method)
    )
    return problem.with_(
        settings=dataclasses.replace(settings, method=method, method_note=why),
        warnings=tuple(warnings),
    )


def build_recommendations(cfg: Config, result: SweepResult) -> Recommendations | None:
    """The recommended cuts of a sweep of the config, None without
    ``cutting.feed_per_tooth_mm`` and ``cutting.tool_diameter_mm``."""
    c, m = cfg.cutting, cfg.machine
    if c.feed_per_tooth_mm is None or c.tool_diameter_mm is None:
        return None
    try:
        machine = Machine(
            None if m is None or m.power_kw is None else m.power_kw * 1e3,
            None if m is None else m.torque_nm,
        )
    except ValueError as exc:
        raise InputError("machine", str(exc)) from None
    return recommend(
        result,
        build_cutting(cfg),
        c.feed_per_tooth_mm * MM,
        c.tool_diameter_mm * MM,
        cfg.sweep.depth_safety_factor,
        machine,
    )


def _check_process_damping(problem: Problem, method: str) -> None:
    # The zero-order solution and SDM on fixed structures carry the process-damping term.
    if problem.cutting.process_damping == 0.0:
        return
    if method not in ("zoa", "sdm"):
        raise InputError(
            "cutting.process_damping_n_per_m",
            f"process damping is solved by sweep.method zoa or sdm, not {method}",
        )
    if any(c.family is not None for c in problem.cases):
        raise InputError(
            "cutting.process_damping_n_per_m",
            "process damping is solved on fixed rotor speeds only, not 'spindle' in "
            "sweep.rotor_speeds_rpm",
        )
    features = [k for k in cut_features(problem) if k.startswith("cutting.")]
    if features and not (method == "zoa" and features == ["cutting.helix_angle_deg"]):
        raise InputError(
            "cutting.process_damping_n_per_m",
            f"process damping is not modelled together with {', '.join(features)}: set it to 0",
        )


# The methods that model each cut feature; the others refuse it, naming the method to use.
CUT_FEATURE_METHODS: dict[str, tuple[str, ...]] = {
    "cutting.helix_angle_deg": ("zoa", "sdm", "multi_frequency"),
    "cutting.pitch_angles_deg": ("zoa", "sdm"),
    "cutting.runout_um": ("sdm",),
    "sweep.spindle_speed_variation": ("sdm",),
}


def cut_features(problem: Problem) -> list[str]:
    """The config fields of the cut features a problem uses beyond straight, uniform teeth at
    constant speed."""
    cut = problem.cutting
    used = []
    if cut.helix_angle > 0.0:
        used.append("cutting.helix_angle_deg")
    if not cut.uniform_pitch:
        used.append("cutting.pitch_angles_deg")
    if cut.runout is not None and any(r != 0.0 for r in cut.runout):
        used.append("cutting.runout_um")
    if problem.speed_variation is not None:
        used.append("sweep.spindle_speed_variation")
    return used


# The commands beyond `lobes sweep` that model each cut feature.
CUT_FEATURE_COMMANDS: dict[str, tuple[str, ...]] = {
    "cutting.helix_angle_deg": ("verify",),
    "cutting.pitch_angles_deg": ("verify",),
    "cutting.runout_um": ("verify",),
    "sweep.spindle_speed_variation": ("verify",),
}


def check_cut_features(problem: Problem, method: str) -> None:
    """Refuse a cut feature that the sweep's ``method`` does not model, naming the field and
    the methods that do."""
    for key in cut_features(problem):
        able = CUT_FEATURE_METHODS[key]
        if method not in able:
            use = f"use sweep.method {' or '.join(able)}" if able else "no method models it yet"
            raise InputError(key, f"sweep.method {method} does not model it: {use}")


def check_command_features(problem: Problem, command: str) -> None:
    """Refuse a cut feature that `lobes <command>` does not model, naming the field."""
    for key in cut_features(problem):
        if command not in CUT_FEATURE_COMMANDS[key]:
            raise InputError(key, f"`lobes {command}` does not model it yet")


def settings_from_config(cfg: SimulationConfig) -> SimulationSettings:
    """The SI settings of a :class:`~lobes.config.simulation.SimulationConfig`; a value the
    core refuses becomes an InputError at ``simulation``."""
    try:
        return _settings(cfg)
    except ValueError as exc:
        raise InputError("simulation", str(exc)) from None


def _axial(cfg: SimulationConfig) -> AxialBearing | None:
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
    return axial


def _settings(cfg: SimulationConfig) -> SimulationSettings:
    try:
        axial = _axial(cfg)
    except ValueError as exc:
        raise InputError("simulation.axial_bearing", str(exc)) from None
    mm = MM
    return SimulationSettings(
        scenario=cfg.scenario,
        duration=cfg.duration_s,
        sample_rate=cfg.sample_rate_hz,
        rotor_speed=cfg.rotor_speed_rpm * RPM,
        nonlinear_bearing=cfg.nonlinear_bearing,
        current_limit=cfg.current_limit_a,
        axial_bearing=axial,
        axial_target=(HZ * cfg.axial_pd.frequency_hz, cfg.axial_pd.damping_ratio),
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
