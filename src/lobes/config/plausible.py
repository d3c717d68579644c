"""Warnings on config values inside their range but far from any milling machine: most
likely a unit typed wrongly (a mode at 0.8 Hz meant as 0.8 kHz). The ranges and their
reasons are in :mod:`lobes.ranges`; the run goes on."""

from __future__ import annotations

from typing import TYPE_CHECKING

from lobes.config.load import field_location, format_path
from lobes.ranges import implausible

if TYPE_CHECKING:
    from lobes.config.load import Path_
    from lobes.config.schema import Config
    from lobes.config.schema_modes import ModesConfig

__all__ = ["unit_warnings"]


def unit_warnings(cfg: Config) -> list[str]:
    """One warning per tool mode, modal stiffness or cutting coefficient outside its
    plausible range, naming ``file:line: field`` (the field alone for a config that was not
    read from YAML)."""
    out: list[str] = []

    def check(kind: str, value: float, path: Path_) -> None:
        what = implausible(kind, value)
        if what is None:
            return
        origin = cfg._origin
        where = format_path(path) if origin is None else field_location(origin[1], origin[0], path)
        out.append(f"{where}: {what}")

    s = cfg.structure
    groups: list[tuple[Path_, ModesConfig]] = []
    if s.modes is not None:
        groups.append((("structure", "modes"), s.modes))
    if s.amb_spindle is not None and s.amb_spindle.tool_modes is not None:
        groups.append((("structure", "amb_spindle", "tool_modes"), s.amb_spindle.tool_modes))
    for base, modes in groups:
        for axis in ("x", "y"):
            for i, m in enumerate(getattr(modes, axis)):
                check("tool_mode_hz", m.frequency_hz, (*base, axis, i, "frequency_hz"))
                check(
                    "tool_stiffness_n_per_m",
                    m.stiffness_n_per_m,
                    (*base, axis, i, "stiffness_n_per_m"),
                )
    check("kt_n_per_mm2", cfg.cutting.kt_n_per_mm2, ("cutting", "kt_n_per_mm2"))
    return out
