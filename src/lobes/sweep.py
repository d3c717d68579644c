"""The sweep: model → FRF → stability solution → result, one case at a time."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from lobes.amb import AmbSpindle
from lobes.controllers import Controller
from lobes.model import Model, dominant_frequency, state_space_of
from lobes.results import CaseResult, SweepResult
from lobes.structures import StateSpace
from lobes.zoa import Boundary, lobe_boundary, speed_consistent_boundary, zoa_lobes

__all__ = ["SemiDiscretized", "ZeroOrder", "method_of", "run_sweep"]

Progress = Callable[[str], None]


@dataclass(frozen=True)
class ZeroOrder:
    """Altintas–Budak zero-order solution with ``lobes`` lobe numbers."""

    lobes: int = 30

    def solve(self, model: Model, progress: Progress | None = None) -> list[CaseResult]:
        w, cut, grid = model.chatter_freq, model.cutting, model.spindle_speed
        if not isinstance(model.structure, AmbSpindle):
            lobes = zoa_lobes(model.structure.frf(w)[0], w, cut, self.lobes)
            return [CaseResult("", None, "", lobe_boundary(lobes, grid), lobes)]
        spindle = model.structure
        cases = []
        for name, ctrl in model.controllers:
            fixed = [(label, s) for label, s in model.rotor_speeds if s is not None]
            frf = spindle.tool_frf(ctrl, w, np.array([s for _, s in fixed])) if fixed else None
            for label, speed in model.rotor_speeds:
                if progress:
                    progress(f"{name}, rotor speed {label}")
                if speed is None:
                    assert model.consistent_nodes is not None

                    def frf_at(speed: float, ctrl: Controller = ctrl) -> NDArray[np.complex128]:
                        return spindle.tool_frf(ctrl, w, speed)[0]

                    boundary = speed_consistent_boundary(
                        frf_at,
                        model.consistent_nodes,
                        w,
                        cut,
                        self.lobes,
                        grid,
                    )
                    cases.append(CaseResult(name, None, label, boundary))
                    continue
                assert frf is not None
                g = frf[[s for _, s in fixed].index(speed)]
                lobes = zoa_lobes(g, w, cut, self.lobes)
                cases.append(CaseResult(name, speed, label, lobe_boundary(lobes, grid), lobes))
        return cases


@dataclass(frozen=True)
class SemiDiscretized:
    """Semi-discretization reference (full discretization, :mod:`lobes.sdm`): the critical
    depth per spindle speed up to ``depth_max`` [m], ``steps`` steps per tooth period."""

    steps: int = 160
    depth_max: float = 10e-3

    def _boundary(
        self, model: Model, ss: StateSpace, speeds: NDArray[np.float64], near: float
    ) -> tuple[Boundary, NDArray[np.str_]]:
        # Imported here: scipy.optimize and scipy.linalg cost 0.3 s of every CLI start.
        from lobes.sdm import SemiDiscretization, sdm_boundary, unfold_chatter_freq

        b = sdm_boundary(ss, model.cutting, speeds, self.depth_max, SemiDiscretization(self.steps))
        freq = unfold_chatter_freq(b.chatter_freq, speeds, model.cutting.teeth, near)
        lobe = np.full(speeds.size, -1, dtype=int)
        return Boundary(speeds, b.depth_limit, np.where(b.kind != "", freq, np.nan), lobe), b.kind

    def solve(self, model: Model, progress: Progress | None = None) -> list[CaseResult]:
        grid, w = model.spindle_speed, model.chatter_freq
        if not isinstance(model.structure, AmbSpindle):
            ss = state_space_of(model)
            near = dominant_frequency(model, model.structure.frf(w)[0])
            boundary, kind = self._boundary(model, ss, grid, near)
            return [CaseResult("", None, "", boundary, kind=kind)]
        spindle = model.structure
        cases = []
        for name, ctrl in model.controllers:
            for label, speed in model.rotor_speeds:
                if progress:
                    progress(f"{name}, rotor speed {label}")
                if speed is not None:
                    ss = state_space_of(model, ctrl, speed)
                    near = dominant_frequency(model, spindle.tool_frf(ctrl, w, speed)[0])
                    boundary, kind = self._boundary(model, ss, grid, near)
                    cases.append(CaseResult(name, speed, label, boundary, kind=kind))
                    continue
                # Speed-consistent: the structure at each spindle speed is its own.
                parts = [
                    self._boundary(
                        model,
                        state_space_of(model, ctrl, float(s)),
                        np.array([s]),
                        dominant_frequency(model, spindle.tool_frf(ctrl, w, float(s))[0]),
                    )
                    for s in grid
                ]
                boundary = Boundary(
                    grid,
                    np.concatenate([p[0].depth_limit for p in parts]),
                    np.concatenate([p[0].chatter_freq for p in parts]),
                    np.full(grid.size, -1, dtype=int),
                )
                kind = np.concatenate([p[1] for p in parts])
                cases.append(CaseResult(name, None, label, boundary, kind=kind))
        return cases


def method_of(model: Model) -> ZeroOrder | SemiDiscretized:
    """The solver the config asks for, as a value."""
    sweep = model.config.sweep
    if sweep.method == "sdm":
        return SemiDiscretized(sweep.sdm_steps, sweep.depth_max_mm * 1e-3)
    return ZeroOrder(sweep.lobes)


def run_sweep(
    model: Model,
    progress: Progress | None = None,
    method: ZeroOrder | SemiDiscretized | None = None,
) -> SweepResult:
    """Compute every case of ``model`` with ``method`` (default: the config's);
    ``progress`` receives a short label per case."""
    cfg = model.config
    t0 = time.perf_counter()
    method = method or method_of(model)
    cases = method.solve(model, progress)
    timings = {"solve": time.perf_counter() - t0}
    return SweepResult(
        name=cfg.name,
        method="sdm" if isinstance(method, SemiDiscretized) else "zoa",
        cases=tuple(cases),
        warnings=model.warnings,
        timings=timings,
        config=cfg.model_dump(mode="json"),
    )
