"""The sweep: model → FRF → stability solution → result, one case at a time."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from lobes.model import Model
from lobes.results import CaseResult, SweepResult
from lobes.zoa import lobe_boundary, zoa_lobes

__all__ = ["ZeroOrder", "run_sweep"]

Progress = Callable[[str], None]


@dataclass(frozen=True)
class ZeroOrder:
    """Altintas–Budak zero-order solution with ``lobes`` lobe numbers."""

    lobes: int = 30

    def solve(self, model: Model) -> list[CaseResult]:
        frf = model.structure.frf(model.chatter_freq)[0]
        lobes = zoa_lobes(frf, model.chatter_freq, model.cutting, self.lobes)
        boundary = lobe_boundary(lobes, model.spindle_speed)
        return [CaseResult("", None, "", boundary, lobes)]


def run_sweep(model: Model, progress: Progress | None = None) -> SweepResult:
    """Compute every case of ``model``; ``progress`` receives a short label per stage."""
    cfg = model.config
    t0 = time.perf_counter()
    if progress:
        progress("zoa")
    method = ZeroOrder(cfg.sweep.lobes)
    cases = method.solve(model)
    timings = {"solve": time.perf_counter() - t0}
    return SweepResult(
        name=cfg.name,
        method=cfg.sweep.method,
        cases=tuple(cases),
        warnings=model.warnings,
        timings=timings,
        config=cfg.model_dump(mode="json"),
    )
