"""The Python API as documented: run_sweep takes a method by name, and the notebook's
examples run."""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import CONFIGS, ROOT, SLOT

import lobes


def test_run_sweep_takes_the_method_by_name() -> None:

    text = SLOT.replace("points: 2000}", "points: 5}")
    problem = lobes.build_problem(lobes.parse_config(text), CONFIGS)
    sdm = lobes.run_sweep(problem, method="sdm")
    zoa = lobes.run_sweep(problem, method="zoa")
    assert sdm.method == "sdm"
    assert zoa.method == "zoa"
    b = sdm.cases[0].boundary
    assert b.kind is not None
    assert set(b.kind.tolist()) <= {"hopf", "flip", ""}
    # SDM and ZOA agree roughly on the slotting benchmark (SDM is the reference).
    finite = np.isfinite(b.depth_limit)
    ratio = zoa.cases[0].boundary.depth_limit[finite] / b.depth_limit[finite]
    assert np.all((ratio > 0.5) & (ratio < 2.0))
    with pytest.raises(ValueError, match="unknown method"):
        lobes.run_sweep(problem, method="fdm")


@pytest.mark.slow
def test_notebook_example_runs(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:

    text = (ROOT / "docs" / "notebook.md").read_text()
    code, design_code = re.findall(r"```python\n(.*?)```", text, re.S)
    monkeypatch.chdir(ROOT)
    namespace: dict[str, object] = {}
    exec(compile(code, "docs/notebook.md", "exec"), namespace)
    out = capsys.readouterr().out
    # The zero-order limit scales exactly as 1/Kt (docs/theory.md §5).
    assert "(ratio 0.8333)" in out
    assert "the same from the config: True" in out
    assert namespace["sdm"].method == "sdm"  # type: ignore[attr-defined]
    assert out.count("zeta 0.") == 2
    # The design block: the plain sweep of design.yaml reproduces the designed limit.
    designed: dict[str, object] = {}
    exec(compile(design_code, "docs/notebook.md", "exec"), designed)
    limit = designed["result"].designed.limit  # type: ignore[attr-defined]
    boundary = designed["designed"].boundary  # type: ignore[attr-defined]
    assert boundary.depth_limit.min() == pytest.approx(limit, rel=1e-12)
    assert "designed limit" in capsys.readouterr().out
