"""Size limits of a run, checked when the config is validated, and the estimates behind them.

A grid, a count or a simulation that cannot fit is refused before anything is computed, for
every command, with an estimate of the memory or time it would need. The costs below were
measured on a 2-core development machine (peak RSS from ``/usr/bin/time -f %M``, wall time);
they are estimates to size a run, not promises:

- ``lobes sweep configs/benchmark_1dof_slot.yaml`` with ``spindle_speed_rpm.points`` 2000 and
  200 000: 117 MB and 199 MB, so about 420 B per spindle speed and case;
- the same with ``lobes: 30`` and ``300``: 117 MB and 364 MB for 270 × 20 000 × 2 more lobe
  points, so about 23 B per lobe point (lobe × chatter frequency × branch) and case;
- ``lobes simulate configs/li2023_step.yaml`` (3 controllers, 1 s) at 40 kHz and 100 kHz:
  235 MB and 474 MB, 5.8 s and 13.0 s, so about 1.3 kB and 40 µs per sample and controller;
- the SDM of the 1-DOF benchmark (2 states, a_e/D 0.05) at 40, 80, 160 and 320 steps:
  0.015, 0.038, 0.135 and 0.51 s per spindle speed, close to steps²; structures with more
  states take longer, so the SDM estimate is a lower bound.
"""

from __future__ import annotations

from lobes.chatter_grid import DEFAULT_POINTS
from lobes.config.base import FieldError
from lobes.stability import multi_frequency

__all__ = [
    "DEFAULT_CHATTER_POINTS",
    "MAX_CONFIG_BYTES",
    "MAX_CONSISTENT_NODES",
    "MAX_FRF_BYTES",
    "MAX_GRID_POINTS",
    "MAX_HARMONICS",
    "MAX_LOBES",
    "MAX_SDM_STEPS",
    "MAX_SIM_SAMPLES",
    "MAX_YAML_DEPTH",
    "MEMORY_BUDGET_BYTES",
    "SDM_WARN_HOURS",
    "check_consistent_nodes",
    "check_grid_points",
    "check_harmonics",
    "check_lobes",
    "check_sdm_steps",
    "check_simulation_memory",
    "check_simulation_samples",
    "check_sweep_memory",
    "multi_frequency_minutes",
    "sdm_hours",
    "sweep_bytes",
]

MAX_CONFIG_BYTES = 1_000_000
"""A config file larger than this (1 MB) is refused unread; the bundled ones are under 2 kB."""

MAX_FRF_BYTES = 200_000_000
"""An FRF file larger than this (200 MB) is refused unread. A tap test has a few thousand
lines of about 110 bytes (the bundled tap_test.csv: 1502 lines, 170 kB); 200 MB holds
nearly 2 million lines, more than any analyser records in one FRF. The cap keeps a
file that never ends (``/dev/zero`` behind a ``.csv`` name, which the path check refuses as
a device) or a wrongly chosen data dump from filling the memory."""

MAX_YAML_DEPTH = 32
"""Deepest nesting of YAML mappings and lists; a config needs 6."""

MAX_GRID_POINTS = 1_000_000
"""Points of ``spindle_speed_rpm`` or ``chatter_freq_hz``; the bundled configs use ≤ 20 000."""

MAX_LOBES = 1000
"""ZOA lobe numbers k = 0 .. lobes − 1. Lobe k lies near 60 f / (N (k + 1)) rpm for a chatter
frequency f [Hz] and N teeth, so lobes beyond the speed range change nothing: 30 lobes give
the whole boundary of the bundled benchmarks (5000–25 000 rpm); ``lobes: 1e4`` gives the
same answer with 9.2 GB."""

MAX_CONSISTENT_NODES = 2000
"""Rotor speeds of the speed-consistent AMB boundary (each costs one FRF, about 7 ms per
controller on the Qiao & Tang (2020) spindle); 81 is the default."""

MAX_SDM_STEPS = 1000
"""SDM steps per tooth period; 160 is within 0.5% of the converged 1-DOF boundary."""

MAX_HARMONICS = multi_frequency.MAX_HARMONICS
"""Multi-frequency harmonics H, given as ``sweep.harmonics`` or raised to by the convergence
check: the Hill matrices are 2(2H + 1) square, 162 at the cap (0.4 MB each, eig time ∝ H³)."""

MAX_SIM_SAMPLES = 2_000_000
"""``simulation.sample_rate_hz × duration_s``: about 2.6 GB and 80 s per controller."""

MEMORY_BUDGET_BYTES = 4 * 10**9
"""Estimated memory of a sweep or a simulation above this (4 GB) is refused."""

DEFAULT_CHATTER_POINTS = DEFAULT_POINTS
"""Points of the chatter grid when a config gives none (:mod:`lobes.chatter_grid`)."""

SDM_WARN_HOURS = 1.0
"""An SDM sweep estimated to run longer than this gets a warning."""

SPEED_BYTES = 420.0  # per spindle speed and case
LOBE_BYTES = 23.0  # per lobe × chatter frequency × branch, and case
FRF_BYTES = 64.0  # per chatter frequency and case: one 2×2 complex128 FRF
SIM_BYTES = 1300.0  # per sample and controller
SIM_SECONDS = 40e-6  # per sample and controller
SDM_SECONDS = 0.135  # per spindle speed and case at 160 steps; ∝ steps²
# multi-frequency: per spindle speed and case at 10 harmonics, ∝ harmonics³. It depends on
# the structure and on the chatter band over the tooth frequency, so a range: 0.011–0.015 s
# on the 1-DOF benchmark (python benchmarks/multi_frequency.py: 2.2–2.9 s for 200 speeds),
# 0.105–0.13 s on the Qiao & Tang (2020) spindle at 1500–16000 rpm (4.2–5.1 s for 20 speeds
# × 2 controllers).
MF_SECONDS = (0.011, 0.13)
MF_WARN_MINUTES = 10.0


def _size(n_bytes: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.3g} {unit}"
    return f"{n_bytes / 1e3:.3g} kB"


def _duration(seconds: float) -> str:
    if seconds >= 86400 * 2:
        return f"{seconds / 86400:.3g} days"
    if seconds >= 3600:
        return f"{seconds / 3600:.3g} h"
    if seconds >= 60:
        return f"{seconds / 60:.3g} min"
    return f"{seconds:.2g} s"


def check_grid_points(field: str, points: int, bytes_per_point: float) -> None:
    """Refuse a grid of more than :data:`MAX_GRID_POINTS` (``field`` names it)."""
    if points > MAX_GRID_POINTS:
        raise FieldError(
            field,
            f"{points:g} points would need about {_size(points * bytes_per_point)} per case; "
            f"at most {MAX_GRID_POINTS:g}",
        )


def check_lobes(lobes: int, chatter_points: int) -> None:
    """Refuse more than :data:`MAX_LOBES` lobes."""
    if lobes > MAX_LOBES:
        need = _size(lobes * chatter_points * 2 * LOBE_BYTES)
        raise FieldError(
            "lobes",
            f"at most {MAX_LOBES} (got {lobes:g}, about {need} per case): lobe k lies near "
            "60·f/(N·(k+1)) rpm, so lobes below the speed range change nothing; 30 lobes give "
            "the whole boundary of the bundled benchmarks",
        )


def multi_frequency_minutes(points: int, harmonics: int, cases: int) -> tuple[float, float]:
    """Estimated multi-frequency wall time [min] of ``points`` speeds × ``cases``: the range
    of the measured structures (:data:`MF_SECONDS`)."""
    scale = (harmonics / 10) ** 3 * points * cases / 60
    return MF_SECONDS[0] * scale, MF_SECONDS[1] * scale


def sdm_hours(points: int, steps: int, cases: int) -> float:
    """Estimated SDM wall time [h], single process, of ``points`` speeds × ``cases``."""
    return SDM_SECONDS * (steps / 160) ** 2 * points * cases / 3600


def check_sdm_steps(steps: int, points: int) -> None:
    """Refuse more than :data:`MAX_SDM_STEPS` SDM steps, with the time they would take."""
    if steps > MAX_SDM_STEPS:
        hours = sdm_hours(points, steps, 1)
        raise FieldError(
            "sdm_steps",
            f"at most {MAX_SDM_STEPS} (got {steps:g}: about {_duration(hours * 3600)} for "
            f"{points} spindle speeds per case); 160 is within 0.5% of the converged boundary",
        )


def check_harmonics(harmonics: int) -> None:
    """Refuse more than :data:`MAX_HARMONICS` multi-frequency harmonics."""
    if harmonics > MAX_HARMONICS:
        size = 2 * (2 * harmonics + 1)
        raise FieldError(
            "harmonics",
            f"at most {MAX_HARMONICS} (got {harmonics:g}: {size}×{size} complex matrices per "
            "chatter frequency and spindle speed, eig time ∝ size³); it is the starting "
            "value, which the convergence check raises where needed",
        )


def check_consistent_nodes(nodes: int) -> None:
    """Refuse more than :data:`MAX_CONSISTENT_NODES` speed-consistent nodes."""
    if nodes > MAX_CONSISTENT_NODES:
        raise FieldError(
            "speed_consistent_nodes",
            f"at most {MAX_CONSISTENT_NODES} (got {nodes:g}: one FRF each); the boundary is "
            "interpolated between them, 81 is the default",
        )


def sweep_bytes(cases: int, speed_points: int, chatter_points: int, lobes: int) -> float:
    """Estimated peak memory of a ZOA sweep [B]."""
    per_case = speed_points * SPEED_BYTES + chatter_points * (FRF_BYTES + lobes * 2 * LOBE_BYTES)
    return cases * per_case


def check_sweep_memory(cases: int, speed_points: int, chatter_points: int, lobes: int) -> None:
    """Refuse a sweep whose estimated memory exceeds :data:`MEMORY_BUDGET_BYTES`."""
    need = sweep_bytes(cases, speed_points, chatter_points, lobes)
    if need > MEMORY_BUDGET_BYTES:
        raise FieldError(
            "",
            f"this sweep would need about {_size(need)} ({cases} case(s) × ({speed_points} "
            f"spindle speeds + {chatter_points} chatter frequencies × {lobes} lobes)), more "
            f"than the {_size(MEMORY_BUDGET_BYTES)} limit: use fewer points, lobes, "
            "controllers or rotor speeds",
        )


def check_simulation_samples(samples: float) -> None:
    """Refuse a simulation of more than :data:`MAX_SIM_SAMPLES` samples per controller."""
    if samples > MAX_SIM_SAMPLES:
        raise FieldError(
            "sample_rate_hz",
            f"sample_rate_hz × duration_s = {samples:.3g} samples would need about "
            f"{_size(samples * SIM_BYTES)} and {_duration(samples * SIM_SECONDS)} per "
            f"controller; at most {MAX_SIM_SAMPLES:g}",
        )


def check_simulation_memory(samples: float, controllers: int) -> None:
    """Refuse a simulation whose estimated memory over all controllers exceeds the budget."""
    need = samples * controllers * SIM_BYTES
    if need > MEMORY_BUDGET_BYTES:
        raise FieldError(
            "sample_rate_hz",
            f"{samples:.3g} samples × {controllers} controllers would need about "
            f"{_size(need)} and {_duration(samples * controllers * SIM_SECONDS)}, more than "
            f"the {_size(MEMORY_BUDGET_BYTES)} limit",
        )
