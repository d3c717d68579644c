"""From a validated config to library objects in SI: structure, cutting, grids, cases."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from lobes.config import Config, ModeConfig, RangeConfig
from lobes.cutting import Cutting
from lobes.errors import InputError
from lobes.io import read_frf_csv
from lobes.structures import MeasuredFRF, ModalStructure, Mode

__all__ = ["Model", "build_model", "rpm_to_rad_s"]

RPM = 2 * np.pi / 60  # rad/s per rpm
HZ = 2 * np.pi  # rad/s per Hz


def rpm_to_rad_s(rpm: float | NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(rpm, dtype=float) * RPM


def _grid(r: RangeConfig, unit: float) -> NDArray[np.float64]:
    return np.linspace(r.min, r.max, r.points) * unit


@dataclass(frozen=True)
class Model:
    """Everything a sweep needs, in SI.

    structure : ModalStructure | MeasuredFRF | AMB structure (see lobes.amb_model)
    spindle_speed : ndarray, shape (n_speed,) [rad/s]
    chatter_freq : ndarray, shape (n_freq,) [rad/s]
    warnings : tuple of str, things the user should know (also written to run.json)
    """

    config: Config
    structure: ModalStructure | MeasuredFRF
    cutting: Cutting
    spindle_speed: NDArray[np.float64]
    chatter_freq: NDArray[np.float64]
    warnings: tuple[str, ...]


def _modal(cfg: Config) -> ModalStructure:
    modes = cfg.structure.modes
    assert modes is not None

    def conv(ms: list[ModeConfig]) -> tuple[Mode, ...]:
        return tuple(Mode(m.frequency_hz * HZ, m.damping_ratio, m.stiffness_n_per_m) for m in ms)

    return ModalStructure(conv(modes.x), conv(modes.y))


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
    structure: ModalStructure | MeasuredFRF
    if cfg.structure.modes is not None:
        structure = _modal(cfg)
        fn = structure.natural_freqs()
        band = (0.5 * fn.min(), 2.0 * fn.max())
    elif cfg.structure.frf_file is not None:
        path = base_dir / cfg.structure.frf_file
        structure = read_frf_csv(path, label=cfg.structure.frf_file)
        band = (float(structure.freq[0]), float(structure.freq[-1]))
    else:
        raise InputError("structure.amb_spindle", "AMB spindles are not wired in yet")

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

    speed = _grid(sweep.spindle_speed_rpm, RPM)
    # Lobe k reaches down to about Ω = ωc_max / (N (k + 1)); fewer lobes leave a gap at low speed.
    needed = int(np.ceil(chatter[-1] / (cutting.teeth * speed[0]))) if sweep.method == "zoa" else 0
    if needed > sweep.lobes:
        warnings.append(
            f"sweep.lobes: {sweep.lobes} lobes may not reach down to "
            f"{sweep.spindle_speed_rpm.min:g} rpm; about {needed} are needed"
        )
    return Model(cfg, structure, cutting, speed, chatter, tuple(warnings))
