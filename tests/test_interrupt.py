"""Ctrl-C at any moment of start-up ends `lobes` with one line and exit code 130: the console
entry (``_lobes_entry``, outside the package) imports ``lobes`` inside its handler."""

from __future__ import annotations

import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# Minutes of work: the run cannot end before the interrupt arrives.
LONG_SWEEP = (
    (ROOT / "configs" / "benchmark_1dof_slot.yaml")
    .read_text()
    .replace("method: zoa", "method: sdm\n  sdm_steps: 320")
)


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
    cfg = tmp_path / "c.yaml"
    cfg.write_text(LONG_SWEEP)
    proc = subprocess.Popen(
        [exe, "sweep", str(cfg), "--out", str(tmp_path / "o")],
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
    try:
        _out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
