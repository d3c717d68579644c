"""Physical ranges of the values users type, with the reasons for them.

Two kinds of range live here. A measured FRF beyond :data:`FRF_MAX_M_PER_N` or with a peak
below :data:`FRF_PEAK_MIN_M_PER_N` is no tool point at all and is refused when it is read
(the arithmetic would also run out of float range near 1e±300). A value inside its config
range but outside its :data:`PLAUSIBLE` range is probably in the wrong unit (a mode at
0.8 Hz meant as 0.8 kHz, a depth of 0.0003 mm meant as 0.3 mm): it gets a warning, since a
rare machine may really be there, and the run goes on.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["FRF_MAX_M_PER_N", "FRF_PEAK_MIN_M_PER_N", "PLAUSIBLE", "Plausible", "implausible"]

FRF_MAX_M_PER_N = 1.0
"""Largest |G| [m/N] of a measured receptance: a static stiffness of 1 N/m. The most
flexible tool points, long slender end mills and thin walls, are about 1e4 N/m with a
dynamic amplification below 100, so |G| below 1e-2 m/N."""

FRF_PEAK_MIN_M_PER_N = 1e-15
"""Smallest largest-|G| [m/N] of a measured receptance term that is not all zero: a
stiffness of 1e15 N/m, 10⁵ times stiffer than the stiffest spindle and tool (1e9–1e10 N/m)."""


@dataclass(frozen=True)
class Plausible:
    """Where the values of one kind lie on real milling machines.

    low, high : the range, in ``unit``; reason : where it comes from
    below, above : the likely mistake of a value beyond each end
    """

    what: str
    unit: str
    low: float
    high: float
    reason: str
    below: str
    above: str


PLAUSIBLE: dict[str, Plausible] = {
    "tool_mode_hz": Plausible(
        "any tool-point mode",
        "Hz",
        50.0,
        50e3,
        "machine-tool modes that chatter lie from the column and head (≈ 50–300 Hz) to short "
        "stiff tools (≈ 10–20 kHz); slower modes are the foundation, faster ones never couple "
        "with a cut",
        "a frequency in kHz typed as Hz?",
        "a frequency in rad/s or rpm typed as Hz?",
    ),
    "tool_stiffness_n_per_m": Plausible(
        "any tool-point modal stiffness",
        "N/m",
        1e4,
        1e10,
        "slender end mills and thin walls are ≈ 1e5 N/m, stiff spindles ≈ 1e8 N/m",
        "a stiffness in N/mm or N/µm typed as N/m?",
        "a stiffness converted from N/mm or N/µm twice?",
    ),
    "depth_mm": Plausible(
        "any axial depth of cut",
        "mm",
        1e-3,
        100.0,
        "micro-milling finishes at ≈ 10 µm, heavy roughing reaches ≈ 50 mm",
        "a depth in metres typed as mm?",
        "a depth in µm typed as mm?",
    ),
    "kt_n_per_mm2": Plausible(
        "any tangential cutting coefficient",
        "N/mm²",
        100.0,
        10_000.0,
        "Altintas (2000) lists ≈ 600–800 N/mm² for aluminium, ≈ 2000 for steel and titanium, "
        "≈ 3000–4000 for nickel alloys",
        "a coefficient in kN/mm² typed as N/mm²?",
        "a coefficient in another unit than N/mm²?",
    ),
}
"""The plausible range of each kind of value a config or an option gives."""


def implausible(kind: str, value: float) -> str | None:
    """A warning's text when ``value`` (in the unit of ``PLAUSIBLE[kind]``) lies outside the
    plausible range of its kind, else None."""
    p = PLAUSIBLE[kind]
    if p.low <= value <= p.high:
        return None
    side, hint = ("below", p.below) if value < p.low else ("above", p.above)
    return f"{value:g} {p.unit} is far {side} {p.what} ({p.low:g}–{p.high:g} {p.unit}); {hint}"
