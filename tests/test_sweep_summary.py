"""The sweep's summary: the best pocket is the highest interior local maximum of the
boundary, never an end of the range."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import BASE_CONFIG, CONFIGS, ROOT
from conftest import run_cli as _run
from conftest import write_config as _write

from lobes.stability.results import Boundary, interior_maxima


def test_interior_maxima_exclude_the_ends_and_non_finite_neighbours() -> None:
    v = np.array([5.0, 1.0, 3.0, 2.0, 4.0, 4.0, 4.0, 1.0, np.inf, 2.0, 1.0, 9.0])
    # 5 at the start and 9 at the end are not interior; the plateau 4,4,4 gives its middle;
    # 2.0 at index 9 has an infinite (no limit) neighbour, so it is not a maximum.
    assert interior_maxima(v).tolist() == [2, 5]
    assert interior_maxima(np.linspace(1, 2, 10)).size == 0


def _boundary(depth: np.ndarray) -> Boundary:
    n = depth.size
    return Boundary(np.linspace(100, 200, n), depth, np.full(n, 1.0), np.zeros(n, dtype=int))


def test_pocket_is_not_the_end_of_the_range() -> None:
    depth = np.array([1.0, 2.0, 1.5, 1.0, 3.0, 4.0])  # rises to the top end
    assert _boundary(depth).pocket() == 1
    assert _boundary(np.array([3.0, 2.0, 1.0])).pocket() is None


def test_summary_says_when_there_is_no_pocket() -> None:
    from lobes.stability.results import CaseResult, SweepResult

    case = CaseResult("", None, "", _boundary(np.array([3.0, 2.0, 1.0, 0.5]) * 1e-3))
    (line,) = SweepResult("t", "zoa", (case,)).summary()
    assert "no pocket inside the speed range" in line
    # The lowest limit lies on the top end of the range: said so, and not called absolute.
    assert "lowest limit in 955–1910 rpm 0.5 mm at 1910 rpm, the range's upper edge" in line
    assert "absolute limit 0.5" not in line


@pytest.mark.slow
def test_sweep_prints_the_interior_pocket_of_the_qiao2020_spindle(tmp_path: Path) -> None:
    # The README table and docs/lobe_shift.py: decentralized PID at 6000 rpm has its dominant
    # pocket at 2523 rpm, 0.689 mm; before the fix the sweep printed the top of the range
    # (16000 rpm, 1.284 mm).
    out = tmp_path / "o"
    r = _run("sweep", str(CONFIGS / "qiao2020_amb_spindle.yaml"), "--out", str(out), "-q")
    assert r.exit_code == 0, r.output
    line = next(x for x in r.stdout.splitlines() if x.startswith("decentralized PID, 6000 rpm"))
    assert "best pocket 0.6888 mm at 2523 rpm" in line
    assert not re.search(r"best pocket [0-9.]+ mm at 16000 rpm", r.stdout)
    run = json.loads((out / "run.json").read_text())
    assert run["summary"] == [x for x in r.stdout.splitlines() if not x.startswith("wrote ")]


@pytest.mark.slow
def test_lobe_shift_script_gives_the_readme_pocket(capsys: pytest.CaptureFixture[str]) -> None:
    import runpy

    runpy.run_path(str(ROOT / "docs" / "lobe_shift.py"), run_name="__main__")
    rows = [r.split(" | ") for r in capsys.readouterr().out.splitlines()[1:]]
    pockets = {(r[0], r[1]): r[3] for r in rows}
    assert pockets[("decentralized PID", "6000")] == "2523, 0.689"
    assert pockets[("modal decoupling", "15000")] == "3836, 1.909"


@pytest.mark.parametrize("n", [0, 1, 2])
def test_interior_maxima_of_short_arrays(n: int) -> None:
    assert interior_maxima(np.ones(n)).size == 0


def test_base_config_pocket_is_interior(tmp_path: Path) -> None:
    out = tmp_path / "o"
    r = _run("sweep", str(_write(tmp_path, BASE_CONFIG)), "--out", str(out), "-q")
    assert r.exit_code == 0, r.output
    data = np.genfromtxt(out / "boundary.csv", delimiter=",", skip_header=1)
    rpm, depth = data[:, 2], data[:, 3]
    peaks = interior_maxima(depth)
    top = peaks[np.argmax(depth[peaks])]
    assert f"best pocket {depth[top]:.4g} mm at {rpm[top]:.0f} rpm" in r.stdout
