"""The modal rotor file (``structure.amb_spindle.rotor.modal_file``): schema and reader.

A YAML file (README "Modal rotor file", docs/theory.md §9) read into a
:class:`lobes.amb.modal_rotor.ModalRotor`. Every error is one line naming the file, the line
and the field.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from lobes.amb.modal_rotor import ModalRotor, default_band
from lobes.amb.shaft import MassProperties
from lobes.config.base import ConfigModel, FieldError, Real, bounded
from lobes.errors import InputError
from lobes.units import HZ

__all__ = ["MAX_MODAL_FILE_BYTES", "ModalFileConfig", "read_modal_file"]

MAX_MODAL_FILE_BYTES = 50_000_000
"""A modal rotor file larger than this (50 MB) is refused unread: 100 modes with their full
gyroscopic matrix take about 1 MB."""


class RigidBodyConfig(ConfigModel):
    mass_kg: Real = bounded(1e-6, 1e6, "rotor mass m [kg]", open_lo=True)
    centre_of_mass_m: Real = bounded(-10, 10, "centre of mass along the axis the stations use [m]")
    transverse_inertia_kgm2: Real = bounded(
        1e-9, 1e5, "transverse moment of inertia about the centre of mass J [kg m²]"
    )
    polar_inertia_kgm2: Real = bounded(1e-9, 1e5, "polar moment of inertia Jz [kg m²]")


class ModeConfig(ConfigModel):
    frequency_hz: Real = bounded(1e-3, 1e7, "free-free natural frequency [Hz]")
    modal_mass_kg: Real = bounded(
        0, 1e9, "modal mass of the shape as given [kg]; 1: mass-normalised", default=1.0,
        open_lo=True,
    )  # fmt: skip
    damping_ratio: Real | None = bounded(
        0, 1, "modal damping ratio [-]; default rotor.modal_damping_ratio", default=None,
        open_hi=True,
    )  # fmt: skip
    residual: bool = Field(
        default=False,
        description="a static-flexibility pseudo-mode of the modes left out (not printed as a "
        "bending mode)",
    )
    shape: dict[str, Real] = Field(
        description="x displacement of the xz-plane mode at every station, for the modal mass "
        "given [m per unit modal coordinate]; the yz-plane copy has the same y"
    )


class ModalFileConfig(ConfigModel):
    format: Literal["lobes modal rotor 1"] = Field(description="the format and its version")
    rigid_body: RigidBodyConfig
    stations: dict[str, Real] = Field(
        min_length=2, description="station name → position along the rotor's axis [m]"
    )
    max_frequency_hz: Real | None = bounded(
        0, 1e7, "highest frequency the data are meant for [Hz]; default a third of the highest "
        "bending mode", default=None, open_lo=True,
    )  # fmt: skip
    modes: list[ModeConfig] = Field(default_factory=list, description="bending modes")
    gyroscopic: list[list[Real]] | None = Field(
        default=None,
        description="G per unit speed, (4 + 2 n_modes)², skew-symmetric, coordinates "
        "[x, y, θx, θy, mode 1 xz, mode 1 yz, …] as scaled by the modal masses given",
    )

    @model_validator(mode="after")
    def _consistent(self) -> ModalFileConfig:
        names = set(self.stations)
        for k, m in enumerate(self.modes):
            for name in m.shape:
                if name not in names:
                    raise FieldError(f"modes[{k}].shape.{name}", "is not one of the stations")
            missing = [n for n in self.stations if n not in m.shape]
            if missing:
                raise FieldError(f"modes[{k}].shape", f"has no value at station {missing[0]!r}")
        g = self.gyroscopic
        n = 4 + 2 * len(self.modes)
        if g is not None:
            if len(g) != n:
                raise FieldError("gyroscopic", f"must have {n} rows (4 + 2 per mode), got {len(g)}")
            for i, row in enumerate(g):
                if len(row) != n:
                    raise FieldError(f"gyroscopic[{i}]", f"must have {n} values, got {len(row)}")
            a = np.array(g, dtype=float)
            scale = max(float(np.abs(a).max()), 1e-300)
            r, c = (int(v) for v in np.unravel_index(int(np.argmax(np.abs(a + a.T))), a.shape))
            if abs(a[r, c] + a[c, r]) > 1e-9 * scale:
                raise FieldError(
                    f"gyroscopic[{r}][{c}]",
                    f"must be −gyroscopic[{c}][{r}] (the matrix is skew-symmetric)",
                )
        return self

    def rotor(self, damping_ratio: float) -> ModalRotor:
        """The :class:`ModalRotor`; modes without a damping ratio get ``damping_ratio``."""
        names = tuple(self.stations)
        rb = self.rigid_body
        freq = np.array([m.frequency_hz * HZ for m in self.modes])
        scale = np.array([1.0 / np.sqrt(m.modal_mass_kg) for m in self.modes])
        shape = np.array([[m.shape[n] for n in names] for m in self.modes]).reshape(
            len(self.modes), len(names)
        )
        residual = np.array([m.residual for m in self.modes], dtype=bool)
        gyro = None
        if self.gyroscopic is not None:
            d = np.concatenate([np.ones(4), np.repeat(scale, 2)])
            gyro = d[:, None] * np.array(self.gyroscopic, dtype=float) * d[None, :]
        band = (
            self.max_frequency_hz * HZ
            if self.max_frequency_hz is not None
            else default_band(freq, residual)
        )
        return ModalRotor(
            properties=MassProperties(
                rb.mass_kg, rb.centre_of_mass_m, rb.transverse_inertia_kgm2, rb.polar_inertia_kgm2
            ),
            stations=names,
            positions=np.array([self.stations[n] for n in names], dtype=float),
            frequency=freq,
            damping=np.array(
                [damping_ratio if m.damping_ratio is None else m.damping_ratio for m in self.modes]
            ),
            shape=shape * scale[:, None] if self.modes else shape,
            residual=residual,
            modal_gyroscopic=gyro,
            band=band,
        )


def _check_path(path: Path, label: str, where: str) -> None:
    try:
        st = os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        raise InputError(
            where, f"modal rotor file {label!r} not found (looked for {path})"
        ) from None
    except OSError as exc:
        raise InputError(
            where, f"cannot read the modal rotor file {label!r}: {exc.strerror}"
        ) from None
    if not stat.S_ISREG(st.st_mode):
        raise InputError(where, f"{label!r} is not a regular file: give a modal rotor file")
    if st.st_size > MAX_MODAL_FILE_BYTES:
        raise InputError(where, f"{label!r} is larger than {MAX_MODAL_FILE_BYTES // 1_000_000} MB")


def read_modal_file(
    path: Path, damping_ratio: float, label: str | None = None, where: str = "modal_file"
) -> ModalRotor:
    """Read and validate a modal rotor file; modes without a damping ratio get
    ``damping_ratio`` [-]. ``label`` names the file in errors (default: ``path``), ``where``
    the config field that gives it. Raises :class:`InputError`: one line, ``file:line: field``."""
    from lobes.config.load import parse_yaml_model

    label = str(path) if label is None else label
    _check_path(path, label, where)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InputError(label, "is not UTF-8 text (a modal rotor file is YAML)") from None
    except OSError as exc:
        raise InputError(
            where, f"cannot read the modal rotor file {label!r}: {exc.strerror}"
        ) from None
    cfg = parse_yaml_model(text, label, ModalFileConfig, "format, rigid_body, stations, modes")
    try:
        return cfg.rotor(damping_ratio)
    except ValueError as exc:
        raise InputError(label, str(exc)) from None
