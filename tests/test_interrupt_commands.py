"""Ctrl-C during a command, even during its imports: one line, exit 130, the previous files
kept."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from conftest import BASE_CONFIG, CONFIGS, ROOT
from conftest import file_bytes as _bytes
from conftest import run_cli as _run
from conftest import write_config as _write

_CHILD = """
import builtins, os, signal, sys
from _lobes_entry import main
real = builtins.__import__
def interrupting(name, *args, **kwargs):
    if name.split(".")[0] == {module!r}:
        builtins.__import__ = real
        os.kill(os.getpid(), signal.SIGINT)
    return real(name, *args, **kwargs)
builtins.__import__ = interrupting
sys.argv = ["lobes", *{argv!r}]
main()
"""


@pytest.mark.parametrize("module", ["numpy", "pydantic", "typer"])
def test_sigint_during_import_is_one_line_and_exit_130(tmp_path: Path, module: str) -> None:
    import subprocess
    import sys

    argv = ["sweep", str(CONFIGS / "benchmark_1dof_slot.yaml"), "--out", str(tmp_path / "o")]
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    r = subprocess.run(
        [sys.executable, "-c", _CHILD.format(module=module, argv=argv)],
        capture_output=True, text=True, env=env, timeout=120,
    )  # fmt: skip
    assert r.returncode == 130, r.stderr
    assert r.stderr == "interrupted\n"
    assert not (tmp_path / "o").exists()


def test_ctrl_c_during_the_computation_is_exit_130(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import lobes.stability.sweep as sweep_module

    cfg = _write(tmp_path, BASE_CONFIG)
    out = tmp_path / "o"
    assert _run("sweep", str(cfg), "--out", str(out), "-q").exit_code == 0
    before = _bytes(out)

    def interrupted(*_args: object, **_kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep_module, "run_sweep", interrupted)
    r = _run("sweep", str(cfg), "--out", str(out), "-q")
    assert r.exit_code == 130
    assert r.stderr == "interrupted\n"
    assert _bytes(out) == before
