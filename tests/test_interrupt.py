"""Ctrl-C at any moment of start-up ends `lobes` with one line and exit code 130 (issue 10,
item 17): the console entry imports the command line itself, inside its handler."""

from __future__ import annotations

import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "qiao2020_amb_spindle.yaml"


def _loaded(pid: int, library: str) -> bool:
    try:
        return library in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


# Interrupt while a heavy dependency is being loaded: numpy (first), then pydantic's core.
@pytest.mark.parametrize("library", ["_multiarray_umath", "pydantic_core"])
@pytest.mark.skipif(shutil.which("lobes") is None, reason="console script not installed")
@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc")
def test_sigint_during_start_up_is_one_line_and_130(tmp_path: Path, library: str) -> None:
    exe = shutil.which("lobes")
    assert exe is not None
    proc = subprocess.Popen(
        [exe, "check", str(CONFIG)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    deadline = time.monotonic() + 20
    while not _loaded(proc.pid, library) and proc.poll() is None:
        assert time.monotonic() < deadline, "start-up never reached " + library
        time.sleep(0.002)
    proc.send_signal(signal.SIGINT)
    _out, err = proc.communicate(timeout=30)
    if proc.returncode == 0:  # finished before the signal arrived: nothing to judge
        pytest.skip("the command finished before the interrupt")
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err


def test_console_script_points_at_the_entry() -> None:
    text = (Path(__file__).resolve().parents[1] / "pyproject.toml").read_text()
    assert 'lobes = "lobes.cli._entry:main"' in text
