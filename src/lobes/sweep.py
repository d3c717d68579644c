"""The sweep: model → FRF → stability solution → result, one case at a time."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from lobes.amb import AmbSpindle
from lobes.controllers import Controller
from lobes.model import Model
from lobes.results import CaseResult, SweepResult
from lobes.zoa import lobe_boundary, speed_consistent_boundary, zoa_lobes

__all__ = ["ZeroOrder", "run_sweep"]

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


def run_sweep(model: Model, progress: Progress | None = None) -> SweepResult:
    """Compute every case of ``model``; ``progress`` receives a short label per stage."""
    cfg = model.config
    t0 = time.perf_counter()
    method = ZeroOrder(cfg.sweep.lobes)
    cases = method.solve(model, progress)
    timings = {"solve": time.perf_counter() - t0}
    return SweepResult(
        name=cfg.name,
        method=cfg.sweep.method,
        cases=tuple(cases),
        warnings=model.warnings,
        timings=timings,
        config=cfg.model_dump(mode="json"),
    )
