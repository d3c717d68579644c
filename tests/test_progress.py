"""Progress: monotone counts from every long computation, a bar on a terminal only, never
when piped."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import BASE_CONFIG, CONFIGS, SLOT
from conftest import run_cli as _run
from conftest import write_config as _write

import lobes


class _Recorder:
    def __init__(self) -> None:
        self.calls: list[tuple[int, int, str]] = []

    def __call__(self, done: int, total: int, label: str) -> None:
        self.calls.append((done, total, label))

    def check_monotone(self) -> set[str]:
        """Per label: done never decreases, never exceeds total, ends at total."""
        labels = list(dict.fromkeys(label for _, _, label in self.calls))
        for label in labels:
            seq = [(d, t) for d, t, lab in self.calls if lab == label]
            done = [d for d, _ in seq]
            assert done == sorted(done), label
            assert all(0 <= d <= t for d, t in seq), label
            assert seq[-1][0] == seq[-1][1], label
        return set(labels)


@pytest.mark.slow
def test_progress_receives_monotone_counts_for_the_consistent_boundary() -> None:

    c, base = lobes.load_config(CONFIGS / "qiao2020_amb_spindle.yaml")
    problem = lobes.build_problem(c, base)
    rec = _Recorder()
    lobes.run_sweep(problem, progress=rec)
    labels = rec.check_monotone()
    assert "zero-order cases" in labels
    assert "zero-order nodes" in labels
    # The two controllers' consistent boundaries are one stage, whose
    # total counts the nodes of both solved so far and still to solve (it changes while
    # refinement adds nodes), never more than every node of both.
    nodes = [t for _, t, lab in rec.calls if lab == "zero-order nodes"]
    assert max(nodes) <= 2 * c.sweep.speed_consistent_nodes
    assert nodes[-1] < 2 * c.sweep.speed_consistent_nodes  # refinement solved fewer
    assert len(nodes) > 2  # updated per batch, not once per case
    done = [d for d, _, lab in rec.calls if lab == "zero-order nodes"]
    assert done[-1] == nodes[-1]


@pytest.mark.slow
def test_progress_of_sdm_verify_frf_and_simulate() -> None:
    from lobes.config.build import settings_from_config
    from lobes.reports import frf_data
    from lobes.sim.amb_loop import run_simulation
    from lobes.sim.verify import verify_point
    from lobes.units import MM, RPM

    text = SLOT.replace("method: zoa", "method: sdm").replace("points: 2000}", "points: 6}")
    problem = lobes.build_problem(lobes.parse_config(text), CONFIGS)
    rec = _Recorder()
    lobes.run_sweep(problem, progress=rec)
    assert rec.check_monotone() == {"semi-discretization tasks"}

    rec = _Recorder()
    verify_point(problem, 10000 * RPM, 0.1 * MM, revolutions=8, progress=rec)
    assert rec.check_monotone() == {"milling simulation: steps"}
    assert len(rec.calls) >= 8  # once per revolution

    c, base = lobes.load_config(CONFIGS / "li2023_step.yaml")
    amb = lobes.build_problem(c, base)
    rec = _Recorder()
    frf_data(amb, progress=rec)
    assert rec.check_monotone() == {"tool FRF: controllers"}
    rec = _Recorder()
    assert c.simulation is not None
    assert amb.spindle is not None
    run_simulation(amb.spindle, dict(amb.controllers), settings_from_config(c.simulation), rec)
    assert rec.check_monotone() == {"AMB simulation: controllers"}
    assert [d for d, _, _ in rec.calls] == [1, 2, 3]


def test_no_progress_on_a_non_terminal(tmp_path: Path) -> None:
    # CliRunner's streams are not terminals: stderr stays empty (no warnings either).
    r = _run("sweep", str(_write(tmp_path, BASE_CONFIG)), "--out", str(tmp_path / "o"))
    assert r.exit_code == 0
    assert r.stderr == ""


@pytest.mark.parametrize("quiet", [False, True])
def test_progress_bar_on_a_fake_terminal(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, quiet: bool
) -> None:
    import lobes.cli.progress as cli_progress

    monkeypatch.setattr(cli_progress, "_is_terminal", lambda: True)
    args = ["sweep", str(_write(tmp_path, BASE_CONFIG)), "--out", str(tmp_path / "o")]
    r = _run(*args, *(["--quiet"] if quiet else []))
    assert r.exit_code == 0
    if quiet:
        assert r.stderr == ""
    else:
        assert "zero-order cases" in r.stderr
        assert "1/1" in r.stderr


@pytest.mark.slow
def test_progress_of_sdm_on_the_process_pool() -> None:
    from lobes.stability.pool import _PARALLEL_MIN_SPEEDS, _workers

    if _workers() < 2:
        pytest.skip("the pool needs two cores")
    text = SLOT.replace("method: zoa", "method: sdm\n  sdm_steps: 20").replace(
        "points: 2000}", f"points: {_PARALLEL_MIN_SPEEDS}}}"
    )
    problem = lobes.build_problem(lobes.parse_config(text), CONFIGS)
    rec = _Recorder()
    lobes.run_sweep(problem, progress=rec)
    assert rec.check_monotone() == {"semi-discretization tasks"}
    assert len(rec.calls) == rec.calls[-1][1] > 1  # one call per completed task


@pytest.mark.slow
def test_progress_of_writing_the_files(tmp_path: Path) -> None:
    from lobes.io.files import write_frf
    from lobes.reports import frf_data

    problem = lobes.build_problem(lobes.parse_config(BASE_CONFIG), tmp_path)
    rec = _Recorder()
    lobes.write_sweep(lobes.run_sweep(problem), tmp_path / "s", progress=rec)
    assert rec.check_monotone() == {"writing files"}
    assert [d for d, _, _ in rec.calls] == [0, 1, 2, 3, 4]  # boundary, lobes.csv, png, json
    rec = _Recorder()
    write_frf(frf_data(problem), tmp_path / "f", rec)
    assert [(d, t) for d, t, _ in rec.calls] == [(0, 2), (1, 2), (2, 2)]
