"""The output folder under faults: every --out is checked before computing, an OSError at
write time is exit 2 naming the file, the "wrote" line lists every file, and a failed or
killed run leaves the previous files."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from conftest import BASE_CONFIG, CONFIGS, SLOT
from conftest import file_bytes as _bytes
from conftest import run_cli as _run
from conftest import write_config as _write

OUT_COMMANDS = {
    "sweep": ["sweep", str(CONFIGS / "benchmark_1dof_slot.yaml")],
    "frf": ["frf", str(CONFIGS / "benchmark_1dof_slot.yaml")],
    "campbell": ["campbell", str(CONFIGS / "qiao2020_amb_spindle.yaml")],
    "verify": [
        "verify",
        str(CONFIGS / "benchmark_1dof_slot.yaml"),
        "--spindle-speed-rpm",
        "10000",
        "--depth-mm",
        "0.1",
    ],
    "simulate": ["simulate", str(CONFIGS / "qiao2020_startup.yaml")],
}


@pytest.mark.parametrize("command", sorted(OUT_COMMANDS))
def test_unwritable_out_is_refused_before_computing(command: str) -> None:
    # /proc is a folder that even root cannot make a folder in; os.access says it can.
    r = _run(*OUT_COMMANDS[command], "--out", "/proc/lobes_out")
    assert r.exit_code == 2, r.output
    assert r.stdout == ""  # nothing computed, nothing printed
    assert r.stderr.startswith("error: --out: cannot write to /proc/lobes_out")
    assert len(r.stderr.splitlines()) == 1


@pytest.mark.skipif(not Path("/sys/kernel").is_dir(), reason="needs a Linux /sys")
def test_sys_is_refused_before_computing() -> None:
    r = _run("sweep", str(CONFIGS / "benchmark_1dof_slot.yaml"), "--out", "/sys/lobes_out")
    assert r.exit_code == 2, r.output
    assert r.stderr.startswith("error: --out: cannot write to /sys/lobes_out")
    assert len(r.stderr.splitlines()) == 1


def test_oserror_at_write_time_is_one_line_naming_the_file(tmp_path: Path) -> None:
    out = tmp_path / "o"
    (out / "boundary.csv").mkdir(parents=True)  # a folder where a file must go
    r = _run("sweep", str(_write(tmp_path, BASE_CONFIG)), "--out", str(out), "-q")
    assert r.exit_code == 2, r.output
    assert r.exception is None or isinstance(r.exception, SystemExit)
    assert r.stderr.splitlines() == [f"error: {out / 'boundary.csv'}: cannot write: Is a directory"]


def test_disk_full_while_writing_is_exit_2(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import errno

    import lobes.io.files as files

    def full(*_args: object, **_kw: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(files, "write_json", full)
    out = tmp_path / "o"
    r = _run("sweep", str(_write(tmp_path, BASE_CONFIG)), "--out", str(out), "-q")
    assert r.exit_code == 2, r.output
    assert r.stderr.splitlines() == [
        f"error: {out / 'run.json'}: cannot write: No space left on device"
    ]
    assert not (out / "boundary.csv").exists()


@pytest.mark.slow
@pytest.mark.parametrize("command", sorted(OUT_COMMANDS))
def test_wrote_line_lists_every_file(tmp_path: Path, command: str) -> None:
    out = tmp_path / "o"
    r = _run(*OUT_COMMANDS[command], "--out", str(out))
    assert r.exit_code == 0, r.output
    wrote = next(x for x in r.stdout.splitlines() if x.startswith("wrote "))
    assert wrote.startswith(f"wrote {out}/: ")
    listed = wrote.split(": ", 1)[1].split(", ")
    written = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    assert sorted(listed) == written
    if command == "sweep":
        assert "lobes.csv" in listed


def test_failed_run_leaves_previous_outputs_byte_identical(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import lobes.io.files as files

    cfg = _write(tmp_path, BASE_CONFIG)
    out = tmp_path / "o"
    assert _run("sweep", str(cfg), "--out", str(out), "-q").exit_code == 0
    before = _bytes(out)
    other = _write(tmp_path, BASE_CONFIG.replace("teeth: 2", "teeth: 3"), "b.yaml")

    def broken(path: Path, data: object) -> None:  # run.json is written last
        raise RuntimeError("killed")

    monkeypatch.setattr(files, "write_json", broken)
    r = _run("sweep", str(other), "--out", str(out), "-q")
    assert isinstance(r.exception, RuntimeError)
    assert _bytes(out) == before  # every file as it was, and no temporary left


def test_a_kill_during_the_renames_shows_in_the_record(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # A hard kill between two renames (simulated: the second rename fails) can leave files
    # of two runs side by side; the previous run.json's hashes then do not match them.
    import hashlib

    import lobes.io.output_set as output_set

    out = tmp_path / "o"
    assert _run("sweep", str(_write(tmp_path, BASE_CONFIG)), "--out", str(out), "-q").exit_code == 0
    real_replace = os.replace
    done = []

    def killed(src: Path, dst: Path) -> None:
        if done:
            raise OSError(5, "Input/output error")
        done.append(dst)
        real_replace(src, dst)

    monkeypatch.setattr(output_set.os, "replace", killed)
    other = _write(tmp_path, BASE_CONFIG.replace("teeth: 2", "teeth: 3"), "b.yaml")
    r = _run("sweep", str(other), "--out", str(out), "-q")
    monkeypatch.undo()
    assert r.exit_code == 2
    assert done == [out / "boundary.csv"]
    listed = json.loads((out / "run.json").read_text())["files"]
    digest = {n: hashlib.sha256((out / n).read_bytes()).hexdigest() for n in listed}
    assert digest["boundary.csv"] != listed["boundary.csv"]["sha256"]  # the new one
    assert digest["lobes.csv"] == listed["lobes.csv"]["sha256"]  # still the old one
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


@pytest.mark.slow
def test_outputs_of_other_commands_and_methods_in_one_folder(tmp_path: Path) -> None:
    out = tmp_path / "o"
    slot = CONFIGS / "benchmark_1dof_slot.yaml"
    assert _run("sweep", str(slot), "--out", str(out), "-q").exit_code == 0
    assert _run("frf", str(slot), "--out", str(out), "-q").exit_code == 0
    names = set(_bytes(out))
    assert names == {"boundary.csv", "lobes.csv", "lobes.png", "run.json", "frf.csv", "frf.png"}
    # An SDM sweep has no lobes.csv: the ZOA sweep's one goes (unchanged since, it is that
    # sweep's output); the frf set stays.
    sdm = SLOT.replace("method: zoa", "method: sdm").replace("points: 2000}", "points: 4}")
    assert _run("sweep", str(_write(tmp_path, sdm)), "--out", str(out), "-q").exit_code == 0
    assert not os.path.lexists(out / "lobes.csv")
    assert (out / "frf.csv").exists()
    assert set(json.loads((out / "run.json").read_text())["files"]) == {
        "boundary.csv",
        "lobes.png",
    }
