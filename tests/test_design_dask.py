"""`lobes design --scheduler`: the Dask route gives the same search as the local one for
the same seed (every candidate is evaluated on its own, wherever it runs)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lobes.config.design_build import build_design
from lobes.config.schema import parse_config
from lobes.design import run as design_run
from lobes.design.optimize import PopulationEvaluator, SearchSettings, search

pytest.importorskip("distributed")

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "qiao2020_design.yaml"


def test_dask_route_equals_local_route() -> None:
    from distributed import LocalCluster

    text = CONFIG.read_text(encoding="utf-8").replace("points: 1000}", "points: 80}")
    spec = build_design(parse_config(text), CONFIG.parent)
    problem, bounds = design_run.design_problem(spec, 5), spec.bounds
    names = tuple("abcde")
    tiny = SearchSettings(popsize=2, maxiter=2, polish_evaluations=3)
    with PopulationEvaluator(workers=1) as local:
        a = search(problem, bounds, names, 5, local, tiny)
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        PopulationEvaluator(scheduler=cluster.scheduler_address) as remote,
    ):
        assert remote.workers == 2
        b = search(problem, bounds, names, 5, remote, tiny)
    np.testing.assert_array_equal(a.parameters, b.parameters)
    np.testing.assert_array_equal(a.objective, b.objective)
    np.testing.assert_array_equal(a.feasible, b.feasible)


def test_cli_scheduler_option(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from distributed import LocalCluster
    from typer.testing import CliRunner

    from lobes.cli import app

    monkeypatch.setattr(design_run, "SETTINGS", SearchSettings(2, 1, 0.01, 0))
    cfg = tmp_path / "c.yaml"
    text = CONFIG.read_text(encoding="utf-8").replace("points: 1000}", "points: 80}")
    cfg.write_text(text.replace("points: 10000}", "points: 2000}"), encoding="utf-8")
    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        res = CliRunner().invoke(
            app,
            ["design", str(cfg), "--out", str(tmp_path), "--scheduler", cluster.scheduler_address],
        )
    assert res.exit_code == 0, res.output
    assert (tmp_path / "design.yaml").exists()
