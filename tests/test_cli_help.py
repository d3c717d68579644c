"""The command line's own text: --version, help without bool metavars, every command listed,
metrics in the README's units."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import CONFIGS
from conftest import run_cli as _run
from typer.testing import CliRunner

from lobes.cli import app


def test_version() -> None:
    from lobes import __version__

    r = _run("--version")
    assert r.exit_code == 0
    assert r.stdout.strip() == f"lobes {__version__}"


@pytest.mark.parametrize("command", ["sweep", "check", "frf", "campbell", "verify", "simulate"])
def test_help_shows_no_bool_metavars_and_whole_sentences(command: str) -> None:
    r = CliRunner().invoke(app, [command, "--help"], terminal_width=100)
    assert r.exit_code == 0
    assert "<bool>" not in r.stdout
    assert "╭" not in r.stdout  # plain click help: paragraphs are rewrapped, never cut
    # The first paragraph of the docstring comes out as one rewrapped paragraph.
    para = r.stdout.split("\n\n")[1]
    assert all(line.startswith("  ") for line in para.splitlines())


def test_top_level_help_lists_every_command_without_truncation() -> None:
    r = CliRunner().invoke(app, ["--help"], terminal_width=100)
    assert "..." not in r.stdout.split("Commands:")[1]
    for c in ("sweep", "check", "frf", "campbell", "verify", "simulate"):
        assert f"  {c} " in r.stdout


@pytest.mark.slow
def test_simulate_prints_metrics_in_readme_units(tmp_path: Path) -> None:
    # README: "Under the disturbance sliding mode deviates 2 µm against PD's 129 µm".
    r = _run("simulate", str(CONFIGS / "li2023_disturbance.yaml"), "--out", str(tmp_path / "s"))
    assert r.exit_code == 0, r.output
    rows = {line.split(" [")[0]: line for line in r.stdout.splitlines() if " [" in line}
    run = json.loads((tmp_path / "s" / "run.json").read_text())
    pd = run["metrics"]["PD"]["peak_deviation_m"]
    assert rows["peak_deviation"].startswith("peak_deviation [µm]")
    assert f"{pd * 1e6:.4g}" in rows["peak_deviation"]
    assert f"{pd * 1e6:.4g}" == "129"
    assert rows["recovery_time"].startswith("recovery_time [s]")
