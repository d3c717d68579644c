"""The chatter-frequency grid of a sweep: its default band, and points added where a lightly
damped mode would fall between grid points (docs/theory.md §5).

The bands: ½× the lowest to 2× the highest natural frequency of modal structures; for an AMB
spindle ¼× to 2× of the closed-loop modes at the rotor speeds used and of the tool's own
modes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from lobes.amb.controllers import Controller
from lobes.amb.spindle import AmbSpindle
from lobes.amb.tool_point import ControlledSpindle
from lobes.problem import Case
from lobes.structures import NoStateSpaceError, Structure

__all__ = [
    "DEFAULT_POINTS",
    "amb_band",
    "chatter_grid",
    "design_search_band",
    "known_poles",
    "modal_band",
    "refine_near_modes",
]

DEFAULT_POINTS = 20_000
"""Points of the default chatter grid, linearly spaced over the band."""


def modal_band(structures: list[Structure]) -> tuple[float, float]:
    """Default chatter band [rad/s] of modal structures: ½× the lowest to 2× the highest
    natural frequency."""
    fn = np.concatenate([s.natural_freqs() for s in structures])
    fn = fn[fn > 0]
    return 0.5 * float(fn.min()), 2.0 * float(fn.max())


# Chatter-grid refinement around lightly damped modes (docs/theory.md §5): the ZOA limit
# is set within a half-power bandwidth 2ζωn of a mode, which a uniform grid misses when
# it spans only a few steps (ζ = 1e-6 on the 1-DOF benchmark: 25× the closed form).
_RESOLVE_STEPS = 10  # a peak narrower than this many grid steps is refined
_PER_DECADE = 40  # refinement points per decade of relative offset from the mode


def known_poles(
    cases: tuple[Case, ...], nodes: NDArray[np.float64] | None
) -> list[NDArray[np.complex128]]:
    """The poles whose modes the chatter grid must resolve [rad/s]: every fixed case's, and
    the speed-consistent family's at each node (one batched call per family)."""
    out = [_poles(c.structure) for c in cases if c.structure is not None]
    for c in cases:
        if c.family is not None and nodes is not None:
            out += list(c.family.poles_over(nodes))
    return out


def _poles(structure: Structure) -> NDArray[np.complex128]:
    """Poles of a structure's state space [rad/s]; empty where it has none (measured)."""
    try:
        return np.asarray(np.linalg.eigvals(structure.state_space().a), dtype=complex)
    except NoStateSpaceError:
        return np.empty(0, dtype=complex)


def _modes(poles: NDArray[np.complex128]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(natural frequency [rad/s], damping ratio [-]) of the oscillatory poles."""
    lam = poles[poles.imag > 0]
    wn = np.abs(lam)
    return wn, -lam.real / wn


def refine_near_modes(
    chatter: NDArray[np.float64],
    structures: list[Structure],
    poles: list[NDArray[np.complex128]] | None = None,
) -> NDArray[np.float64]:
    """``chatter`` [rad/s] with points added around each mode inside it whose half-power
    bandwidth ``2ζωn`` spans fewer than ``_RESOLVE_STEPS`` grid steps: ``ωn(1 ± x)`` for
    log-spaced relative offsets x from ζ/30 up to a few grid steps, so the peak is resolved
    for any ζ > 0. Sorted and unique; unchanged where every peak is resolved. The modes are
    those of ``structures`` and of ``poles`` (arrays of poles [rad/s]) given directly."""
    extra = []
    lo, hi = float(chatter[0]), float(chatter[-1])
    for lam in [_poles(s) for s in structures] + list(poles or []):
        for wn, zeta in zip(*_modes(lam), strict=True):
            if not (lo < wn < hi) or not 0 < zeta < 1:
                continue
            i = int(np.clip(np.searchsorted(chatter, wn), 1, chatter.size - 1))
            step = float(chatter[i] - chatter[i - 1])
            if 2 * zeta * wn >= _RESOLVE_STEPS * step:
                continue
            a = np.log10(zeta / 30)
            b = max(np.log10(30 * zeta), np.log10(3 * step / wn))
            x = np.logspace(a, b, int(np.ceil((b - a) * _PER_DECADE)) + 1)
            extra.append(wn * np.concatenate((1 - x, 1 + x)))
    if not extra:
        return chatter
    merged = np.concatenate((chatter, *extra))
    return np.unique(merged[(merged >= lo) & (merged <= hi)])


def amb_band(
    spindle: AmbSpindle,
    cases: tuple[Case, ...],
    controllers: tuple[tuple[str, Controller], ...],
    nodes: NDArray[np.float64] | None,
) -> tuple[float, float]:
    """Default chatter band [rad/s]: the closed-loop modes at the lowest and highest rotor
    speed used, and the tool's own modes (which the closed-loop modes of the rotor leave
    out), from ¼× the lowest to 2× the highest."""
    used = [w for c in cases if (w := c.rotor_speed) is not None]
    used += [] if nodes is None else [float(nodes[0]), float(nodes[-1])]
    lo, hi = min(used), max(used)
    tools = [ControlledSpindle(spindle, c).at(w) for _, c in controllers for w in (lo, hi)]
    freqs = [t.natural_freqs() for t in tools]
    if spindle.tool_modes is not None:
        freqs.append(spindle.tool_modes.natural_freqs())
    fn = np.concatenate(freqs)
    fn = fn[fn > 0]
    return 0.25 * float(fn.min()), 2.0 * float(fn.max())


def design_search_band(
    spindle: AmbSpindle, given: NDArray[np.float64] | None
) -> tuple[float, float]:
    """The band a controller search judges its candidates on [rad/s]: that of the sweep's
    own grid where the config gives one; else 20 Hz to 2× the higher of the tool's highest
    mode and 1 kHz. It cannot follow the closed-loop modes as :func:`amb_band` does, since
    they move with every candidate; the design found is verified on the sweep's own grid."""
    if given is not None:
        return float(given[0]), float(given[-1])
    tool = spindle.tool_modes
    top = 0.0 if tool is None else float(tool.natural_freqs().max())
    return 20.0 * 2 * np.pi, 2.0 * max(top, 1000.0 * 2 * np.pi)


def chatter_grid(
    given: NDArray[np.float64] | None,
    band: tuple[float, float],
    measured: bool,
    cases: tuple[Case, ...],
    nodes: NDArray[np.float64] | None,
) -> NDArray[np.float64]:
    """The chatter-frequency grid [rad/s]: ``given``, else :data:`DEFAULT_POINTS` points over
    ``band`` [rad/s]; clipped to a measured range, else refined around modes it cannot
    resolve (:func:`refine_near_modes`)."""
    chatter = np.linspace(band[0], band[1], DEFAULT_POINTS) if given is None else given
    if measured:
        return np.clip(chatter, *band)
    return refine_near_modes(chatter, [], known_poles(cases, nodes))
