"""From a validated config to library objects in SI: structure, cutting, grids, cases."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from lobes.amb.bearings import Bearings
from lobes.amb.controllers import Controller, DecentralizedPID, ModalDecoupling
from lobes.amb.rotor import Rotor
from lobes.amb.spindle import AmbSpindle
from lobes.config.schema import (
    AmbSpindleConfig,
    Config,
    ControllerConfig,
    ModalGainsConfig,
    ModeConfig,
    ModesConfig,
    RangeConfig,
    TargetConfig,
)
from lobes.config.simulation import build_output_feedback_controller
from lobes.cutting import Cutting
from lobes.errors import InputError
from lobes.io.files import read_frf_csv
from lobes.structures import MeasuredFRF, ModalStructure, Mode, StateSpace

__all__ = [
    "Model",
    "build_model",
    "dominant_frequency",
    "state_space_of",
]

RPM = 2 * np.pi / 60  # rad/s per rpm
HZ = 2 * np.pi  # rad/s per Hz


def _grid(r: RangeConfig, unit: float) -> NDArray[np.float64]:
    return np.linspace(r.min, r.max, r.points) * unit


@dataclass(frozen=True)
class Model:
    """Everything a sweep needs, in SI.

    structure : ModalStructure | MeasuredFRF | AmbSpindle
    spindle_speed : ndarray, shape (n_speed,) [rad/s]
    chatter_freq : ndarray, shape (n_freq,) [rad/s]
    warnings : tuple of str, things the user should know (also written to run.json)
    controllers : tuple of (name, Controller), AMB only
    rotor_speeds : tuple of (label, rotor speed [rad/s] or None for 'spindle'), AMB only
    consistent_nodes : ndarray, shape (n_node,) [rad/s], rotor speeds at which the
        speed-consistent boundary is computed and interpolated (AMB with 'spindle' only)
    """

    config: Config
    structure: ModalStructure | MeasuredFRF | AmbSpindle
    cutting: Cutting
    spindle_speed: NDArray[np.float64]
    chatter_freq: NDArray[np.float64]
    warnings: tuple[str, ...]
    controllers: tuple[tuple[str, Controller], ...] = ()
    rotor_speeds: tuple[tuple[str, float | None], ...] = ()
    consistent_nodes: NDArray[np.float64] | None = None

    @property
    def is_amb(self) -> bool:
        return isinstance(self.structure, AmbSpindle)

    def amb_speeds(self) -> NDArray[np.float64]:
        """Every rotor speed the sweep uses [rad/s]: fixed ones and consistent nodes."""
        fixed = [w for _, w in self.rotor_speeds if w is not None]
        nodes = [] if self.consistent_nodes is None else list(self.consistent_nodes)
        return np.array(sorted(set(fixed + nodes)))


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


def build_spindle(amb: AmbSpindleConfig) -> AmbSpindle:
    """The AMB spindle of a config, in SI; constructor checks become InputErrors."""
    where = "structure.amb_spindle"
    r, b = amb.rotor, amb.bearings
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
    """One named controller of a config, in SI."""
    where = f"controllers[{index}]"
    try:
        if c.decentralized is not None:
            d = c.decentralized
            filt = None if d.derivative_filter_hz is None else d.derivative_filter_hz * HZ
            if d.translation is not None:
                return DecentralizedPID.from_translation_target(
                    spindle.rotor,
                    spindle.bearings,
                    d.translation.frequency_hz * HZ,
                    d.translation.damping_ratio,
                    d.ki_a_per_ms,
                    filt,
                )
            assert d.kp_a_per_m is not None
            assert d.kd_as_per_m is not None
            return DecentralizedPID(d.kp_a_per_m, d.kd_as_per_m, d.ki_a_per_ms, filt)
        if c.output_feedback_decoupling is not None:
            return build_output_feedback_controller(c.output_feedback_decoupling, spindle.rotor)
        assert c.modal is not None
        m = c.modal
        filt = None if m.derivative_filter_hz is None else m.derivative_filter_hz * HZ
        rotor = spindle.rotor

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


def build_model(cfg: Config, base_dir: Path) -> Model:
    """Resolve files, grids and defaults; raise InputError naming the field on bad values."""
    warnings: list[str] = []
    cutting = Cutting(
        teeth=cfg.cutting.teeth,
        kt=cfg.cutting.kt_n_per_mm2 * 1e6,
        kr=cfg.cutting.kr,
        radial_immersion=cfg.cutting.radial_immersion,
        milling=cfg.cutting.milling,
    )
    structure: ModalStructure | MeasuredFRF | AmbSpindle
    controllers: tuple[tuple[str, Controller], ...] = ()
    rotor_speeds: tuple[tuple[str, float | None], ...] = ()
    nodes = None
    speed = _grid(cfg.sweep.spindle_speed_rpm, RPM)
    if cfg.structure.amb_spindle is not None:
        structure = build_spindle(cfg.structure.amb_spindle)
        assert cfg.controllers is not None
        controllers = tuple(
            (c.name, build_controller(c, structure, i)) for i, c in enumerate(cfg.controllers)
        )
        rotor_speeds = tuple(
            ("spindle", None) if s == "spindle" else (f"{s:g}", float(s) * RPM)
            for s in cfg.sweep.rotor_speeds_rpm
        )
        if any(w is None for _, w in rotor_speeds):
            nodes = np.linspace(speed[0], speed[-1], cfg.sweep.speed_consistent_nodes)
        used = sorted(
            {w for _, w in rotor_speeds if w is not None} | set(nodes if nodes is not None else [])
        )
        for name, ctrl in controllers:
            structure.check_stable(ctrl, np.array(used), name)
        freqs = [
            structure.closed_loop_modes(ctrl, w).natural_frequency
            for _, ctrl in controllers
            for w in (used[0], used[-1])
        ]
        if structure.tool_modes is not None:
            freqs.append(structure.tool_modes.natural_freqs())
        fn = np.concatenate(freqs)
        fn = fn[fn > 0]
        band = (0.25 * fn.min(), 2.0 * fn.max())
    elif cfg.structure.modes is not None:
        structure = _modal(cfg)
        fn = structure.natural_freqs()
        band = (0.5 * fn.min(), 2.0 * fn.max())
    elif cfg.structure.frf_file is not None:
        path = base_dir / cfg.structure.frf_file
        structure = read_frf_csv(path, label=cfg.structure.frf_file)
        band = (float(structure.freq[0]), float(structure.freq[-1]))
    else:  # pragma: no cover - the config validator admits exactly one structure
        raise AssertionError("no structure")

    sweep = cfg.sweep
    if sweep.chatter_freq_hz is not None:
        chatter = _grid(sweep.chatter_freq_hz, HZ)
        if isinstance(structure, MeasuredFRF) and (
            chatter[0] < structure.freq[0] * (1 - 1e-12)
            or chatter[-1] > structure.freq[-1] * (1 + 1e-12)
        ):
            raise InputError(
                "sweep.chatter_freq_hz",
                f"{sweep.chatter_freq_hz.min:g}–{sweep.chatter_freq_hz.max:g} Hz lies outside "
                f"the measured range {structure.freq[0] / HZ:g}–{structure.freq[-1] / HZ:g} Hz "
                f"of {cfg.structure.frf_file}",
            )
    else:
        chatter = np.linspace(band[0], band[1], 20_000)
    if isinstance(structure, MeasuredFRF):
        chatter = np.clip(chatter, structure.freq[0], structure.freq[-1])

    # Lobe k reaches down to about Ω = ωc_max / (N (k + 1)); fewer lobes leave a gap at low speed.
    needed = int(np.ceil(chatter[-1] / (cutting.teeth * speed[0]))) if sweep.method == "zoa" else 0
    if needed > sweep.lobes:
        warnings.append(
            f"sweep.lobes: {sweep.lobes} lobes may not reach down to "
            f"{sweep.spindle_speed_rpm.min:g} rpm; about {needed} are needed"
        )
    return Model(
        cfg, structure, cutting, speed, chatter, tuple(warnings), controllers, rotor_speeds, nodes
    )


def state_space_of(
    model: Model, controller: Controller | None = None, rotor_speed: float = 0.0
) -> StateSpace:
    """The structure as ``ẋ = Ax + Bf, u = Cx`` (milling frame) for SDM and simulation;
    ``rotor_speed`` [rad/s] and ``controller`` for an AMB spindle."""
    s = model.structure
    if isinstance(s, MeasuredFRF):
        raise InputError(
            "structure.frf_file",
            "a measured FRF has no state-space model, so it cannot be semi-discretized or "
            "simulated: use sweep.method zoa, or fit modes and give structure.modes",
        )
    if isinstance(s, ModalStructure):
        return s.state_space()
    assert controller is not None
    return s.state_space(controller, rotor_speed)


def dominant_frequency(model: Model, frf: NDArray[np.complex128]) -> float:
    """Chatter-grid frequency [rad/s] of the largest direct compliance |Gxx| + |Gyy|."""
    mag = np.abs(frf[..., 0, 0]) + np.abs(frf[..., 1, 1])
    return float(model.chatter_freq[int(np.argmax(mag))])
