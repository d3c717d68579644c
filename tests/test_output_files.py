"""Output files in `--out DIR`: plain files put in place as a set (lobes.io.output_set), a
record that lists them, the conversion of folders written by the old symlink store, and
nothing written or removed outside DIR whatever links it holds."""

from __future__ import annotations

import hashlib
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import BASE_CONFIG
from typer.testing import CliRunner

from lobes.cli import app
from lobes.io import output_set

runner = CliRunner()
CONFIGS = Path(__file__).resolve().parents[1] / "configs"
SWEEP_SET = ("boundary.csv", "lobes.csv", "lobes.png", "run.json")


def _sweep(tmp_path: Path, out: Path, text: str = BASE_CONFIG, name: str = "c.yaml"):  # type: ignore[no-untyped-def]
    cfg = tmp_path / name
    cfg.write_text(text)
    return runner.invoke(app, ["sweep", str(cfg), "--out", str(out), "-q"])


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _tree(root: Path) -> dict[str, bytes | str]:
    """Every entry under ``root`` without following links: file bytes, link targets."""
    out: dict[str, bytes | str] = {}
    for folder, dirs, files in os.walk(root, followlinks=False):
        for name in (*dirs, *files):
            p = Path(folder) / name
            key = str(p.relative_to(root))
            if p.is_symlink():
                out[key] = "-> " + os.readlink(p)
            elif p.is_file():
                out[key] = p.read_bytes()
            else:
                out[key] = "dir"
    return out


def _victim(tmp_path: Path) -> Path:
    """A folder outside the output folder, with entries named like old store sets."""
    victim = tmp_path / "victim"
    (victim / "boundary-1-x").mkdir(parents=True)
    (victim / "boundary-1-x" / "boundary.csv").write_text("precious")
    (victim / f"frf-{_dead_pid()}-x").mkdir()
    (victim / "thesis.tex").write_text("do not delete")
    return victim


def _dead_pid() -> int:
    """The pid of a process that has ended (a child that has been waited for)."""
    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    return int(done.stdout)


def _old_store(out: Path, sets: dict[str, dict[str, bytes]]) -> None:
    """A folder as the symlink store of earlier versions left it: per set, a folder
    ``.lobes/<set>-<pid>-<token>/`` with the files, the link ``.lobes/<set>`` to it, and
    ``out/<name> -> .lobes/<set>/<name>``."""
    store = out / ".lobes"
    store.mkdir(parents=True)
    for kind, files in sets.items():
        folder = store / f"{kind}-{_dead_pid()}-0123abcd"
        folder.mkdir()
        for name, data in files.items():
            (folder / name).write_bytes(data)
            os.symlink(f".lobes/{kind}/{name}", out / name)
        os.symlink(folder.name, store / kind)


OLD_SETS = {
    "boundary": {"boundary.csv": b"controller,old\n", "run.json": b'{"old": 1}\n'},
    "frf": {"frf.csv": b"frequency_hz,old\n", "frf.png": b"\x89PNG old"},
}


# --- plain files and their record -----------------------------------------------------------


def test_outputs_are_plain_files_listed_in_run_json(tmp_path: Path) -> None:
    out = tmp_path / "o"
    for _ in range(2):  # a second run into the folder leaves the same kind of folder
        r = _sweep(tmp_path, out)
        assert r.exit_code == 0, r.output
        assert sorted(p.name for p in out.iterdir()) == sorted(SWEEP_SET)
    for name in SWEEP_SET:
        assert (out / name).is_file()
        assert not (out / name).is_symlink()
    run = json.loads((out / "run.json").read_text())
    assert run["command"] == "sweep"
    assert set(run["files"]) == {"boundary.csv", "lobes.csv", "lobes.png"}
    for name, listed in run["files"].items():
        assert listed == {"sha256": _sha256(out / name), "bytes": (out / name).stat().st_size}
    # The sweep's own keys are all still there.
    assert {"version", "name", "method", "config", "warnings", "wall_time_s", "summary"} <= set(run)


def test_moved_output_is_a_real_file(tmp_path: Path) -> None:
    out, keep = tmp_path / "o", tmp_path / "keep"
    assert _sweep(tmp_path, out).exit_code == 0
    data = (out / "boundary.csv").read_bytes()
    keep.mkdir()
    (out / "boundary.csv").rename(keep / "boundary.csv")  # what `mv` does in one file system
    assert not (keep / "boundary.csv").is_symlink()
    assert (keep / "boundary.csv").read_bytes() == data
    assert _sweep(tmp_path, out).exit_code == 0
    assert (keep / "boundary.csv").read_bytes() == data


def test_other_files_in_the_folder_are_untouched(tmp_path: Path) -> None:
    out = tmp_path / "o"
    out.mkdir()
    own = {
        "notes.txt": b"mine",
        "boundary.csv.bak": b"an old copy",
        ".boundary.csv.tmp": b"not our pattern",
        ".notes.txt.1-deadbeef.tmp": b"our pattern, but not a name lobes writes",
    }
    for name, data in own.items():
        (out / name).write_bytes(data)
    (out / ".lobes-backup").mkdir()  # a user's folder that looks like an old staging folder
    (out / ".lobes-backup" / "boundary.csv").write_text("backup")
    before = _tree(out)
    assert _sweep(tmp_path, out).exit_code == 0
    after = _tree(out)
    assert {k: after[k] for k in before} == before


@pytest.mark.slow
def test_a_second_command_leaves_a_record_of_its_own_files(tmp_path: Path) -> None:
    out = tmp_path / "o"
    assert _sweep(tmp_path, out).exit_code == 0
    boundary = (out / "boundary.csv").read_bytes()
    text = (CONFIGS / "li2023_step.yaml").read_text().replace("duration_s: 1.0", "duration_s: 0.6")
    (tmp_path / "sim.yaml").write_text(text)
    r = runner.invoke(app, ["simulate", str(tmp_path / "sim.yaml"), "--out", str(out), "-q"])
    assert r.exit_code == 0, r.output
    run = json.loads((out / "run.json").read_text())
    # run.json now describes the simulation, and only its files; the sweep's stay as they were.
    assert run["command"] == "simulate"
    assert set(run["files"]) == {"simulation.csv", "simulation.png"}
    for name, listed in run["files"].items():
        assert listed["sha256"] == _sha256(out / name)
    assert "metrics" in run
    assert (out / "boundary.csv").read_bytes() == boundary
    # A command without a record (frf) leaves the simulation's record as it is.
    slot = CONFIGS / "benchmark_1dof_slot.yaml"
    assert runner.invoke(app, ["frf", str(slot), "--out", str(out), "-q"]).exit_code == 0
    assert json.loads((out / "run.json").read_text()) == run


@pytest.mark.slow
def test_sdm_sweep_removes_the_zoa_lobes_csv_only_if_it_is_unchanged(tmp_path: Path) -> None:
    sdm = BASE_CONFIG.replace("lobes: 12", "method: sdm\n  sdm_steps: 20").replace(
        "points: 400}", "points: 4}"
    )
    out = tmp_path / "o"
    assert _sweep(tmp_path, out).exit_code == 0
    assert _sweep(tmp_path, out, sdm, "sdm.yaml").exit_code == 0
    assert not (out / "lobes.csv").exists()
    assert set(json.loads((out / "run.json").read_text())["files"]) == {"boundary.csv", "lobes.png"}
    # An edited lobes.csv is the user's now: it stays.
    assert _sweep(tmp_path, out).exit_code == 0
    with (out / "lobes.csv").open("a") as fh:
        fh.write("# checked by hand\n")
    edited = (out / "lobes.csv").read_bytes()
    assert _sweep(tmp_path, out, sdm, "sdm.yaml").exit_code == 0
    assert (out / "lobes.csv").read_bytes() == edited


# --- failures and interrupts --------------------------------------------------------------


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_interrupted_write_leaves_previous_files_and_no_temporaries(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, error: type[BaseException]
) -> None:
    import lobes.plot

    out = tmp_path / "o"
    assert _sweep(tmp_path, out).exit_code == 0
    before = _tree(out)

    def broken(*_args: object, **_kw: object) -> None:  # lobes.png, after two CSVs
        raise error("stop")

    monkeypatch.setattr(lobes.plot, "lobes_figure", broken)
    r = _sweep(tmp_path, out, BASE_CONFIG.replace("teeth: 2", "teeth: 3"), "b.yaml")
    if error is KeyboardInterrupt:
        assert r.exit_code == 130
        assert r.stderr == "interrupted\n"
    else:
        assert isinstance(r.exception, RuntimeError)
    assert _tree(out) == before  # byte-identical, and no temporary left


def test_ctrl_c_during_the_renames_is_held_until_the_set_is_in_place(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import signal

    out = tmp_path / "o"
    assert _sweep(tmp_path, out).exit_code == 0
    real_replace = os.replace
    calls = []

    def replace_then_ctrl_c(src: Path, dst: Path) -> None:
        if Path(dst).parent == out:
            calls.append(Path(dst).name)
            if len(calls) == 1:
                os.kill(os.getpid(), signal.SIGINT)
        real_replace(src, dst)

    monkeypatch.setattr(output_set.os, "replace", replace_then_ctrl_c)
    r = _sweep(tmp_path, out, BASE_CONFIG.replace("teeth: 2", "teeth: 3"), "b.yaml")
    monkeypatch.undo()
    assert r.exit_code == 130
    assert calls == list(SWEEP_SET)  # every rename done, the record last
    run = json.loads((out / "run.json").read_text())
    assert run["config"]["cutting"]["teeth"] == 3
    for name, listed in run["files"].items():
        assert listed["sha256"] == _sha256(out / name)
    assert sorted(p.name for p in out.iterdir()) == sorted(SWEEP_SET)


def test_temporaries_of_killed_runs_are_removed_and_nothing_else(tmp_path: Path) -> None:
    out = tmp_path / "o"
    out.mkdir()
    dead, live = _dead_pid(), os.getppid()
    stale = out / f".boundary.csv.{dead}-deadbeef.tmp"
    stale.write_text("half")
    running = out / f".frf.csv.{live}-cafecafe.tmp"  # a process still writing
    running.write_text("being written")
    outside = tmp_path / "elsewhere.txt"
    outside.write_text("keep")
    link = out / f".lobes.png.{dead}-0badf00d.tmp"  # the pattern, but a link
    os.symlink(outside, link)
    folder = out / f".run.json.{dead}-abad1dea.tmp"  # the pattern, but a folder
    folder.mkdir()
    assert _sweep(tmp_path, out).exit_code == 0
    assert not stale.exists()
    assert running.read_text() == "being written"
    assert link.is_symlink()
    assert outside.read_text() == "keep"
    assert folder.is_dir()
    pattern = re.compile(r"\..+\.[0-9]+-[0-9a-f]{8}\.tmp")
    left = {p.name for p in out.iterdir() if pattern.fullmatch(p.name)}
    assert left == {running.name, link.name, folder.name}


# --- links in the folder: nothing outside is ever written or removed -----------------------


def test_an_output_name_that_is_a_link_outside_is_replaced_not_its_target(
    tmp_path: Path,
) -> None:
    out = tmp_path / "o"
    out.mkdir()
    target = tmp_path / "elsewhere.csv"
    target.write_text("someone else's data")
    os.symlink(target, out / "boundary.csv")
    os.symlink(tmp_path / "no-such-file", out / "lobes.png")
    r = _sweep(tmp_path, out)
    assert r.exit_code == 0, r.output
    assert target.read_text() == "someone else's data"
    assert not (tmp_path / "no-such-file").exists()
    for name in ("boundary.csv", "lobes.png"):
        assert (out / name).is_file()
        assert not (out / name).is_symlink()
    assert (out / "boundary.csv").read_text().startswith("controller,")


def _tampered_set_link(out: Path, victim: Path) -> None:
    os.remove(out / ".lobes" / "boundary")
    os.symlink(victim, out / ".lobes" / "boundary")  # ln -sfn /tmp/victim OUT/.lobes/boundary


def _escaping_set_link(out: Path, victim: Path) -> None:
    os.remove(out / ".lobes" / "boundary")
    os.symlink(os.path.relpath(victim, out / ".lobes"), out / ".lobes" / "boundary")  # ../..


def _store_is_a_link(out: Path, victim: Path) -> None:
    os.rename(out / ".lobes", out.parent / "store-moved")
    os.symlink(victim, out / ".lobes")


def _link_inside_a_set(out: Path, victim: Path) -> None:
    folder = next(p for p in (out / ".lobes").iterdir() if p.name.startswith("frf-"))
    os.symlink(victim / "thesis.tex", folder / "notes.tex")


@pytest.mark.parametrize(
    "tamper", [_tampered_set_link, _escaping_set_link, _store_is_a_link, _link_inside_a_set]
)
def test_old_store_leading_outside_is_left_and_the_victim_intact(
    tmp_path: Path, tamper: object
) -> None:
    out = tmp_path / "o"
    _old_store(out, OLD_SETS)
    victim = _victim(tmp_path)
    tamper(out, victim)  # type: ignore[operator]
    store_before, victim_before = _tree(out / ".lobes"), _tree(victim)
    r = _sweep(tmp_path, out)
    assert r.exit_code == 0, r.output
    assert _tree(victim) == victim_before
    assert _tree(out / ".lobes") == store_before  # nothing converted or removed
    assert (out / "frf.csv").is_symlink()  # a name of another set: left as it was
    # This run's names are plain files; the links they replaced are gone, not their targets.
    for name in SWEEP_SET:
        assert (out / name).is_file()
        assert not (out / name).is_symlink()
    warning = [line for line in r.stderr.splitlines() if line.startswith("warning:")]
    assert len(warning) == 1
    assert "nothing deleted" in warning[0]
    assert ".lobes" in warning[0]


# --- folders written by the old symlink store --------------------------------------------


def test_old_store_becomes_plain_files(tmp_path: Path) -> None:
    out = tmp_path / "o"
    _old_store(out, OLD_SETS)
    os.symlink(".lobes/boundary/boundary.csv", out / f".boundary.csv-{_dead_pid()}-ab12cd34.link")
    (out / ".lobes-backup").mkdir()  # the user's own: never touched
    (out / "notes.txt").write_text("mine")
    assert output_set.migrate_old_store(out)
    assert not os.path.lexists(out / ".lobes")
    for files in OLD_SETS.values():
        for name, data in files.items():
            assert not (out / name).is_symlink()
            assert (out / name).read_bytes() == data
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [*OLD_SETS["boundary"], *OLD_SETS["frf"], ".lobes-backup", "notes.txt"]
    )


def test_a_command_converts_an_old_store_and_keeps_the_other_sets_bytes(tmp_path: Path) -> None:
    out = tmp_path / "o"
    _old_store(out, OLD_SETS)
    r = _sweep(tmp_path, out)
    assert r.exit_code == 0, r.output
    assert "warning" not in r.stderr
    assert not os.path.lexists(out / ".lobes")
    for name, data in OLD_SETS["frf"].items():
        assert not (out / name).is_symlink()
        assert (out / name).read_bytes() == data
    assert sorted(p.name for p in out.iterdir()) == sorted([*SWEEP_SET, *OLD_SETS["frf"]])


def test_old_store_conversion_refused_deletes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "o"
    _old_store(out, OLD_SETS)
    victim = _victim(tmp_path)
    _tampered_set_link(out, victim)
    before, victim_before = _tree(out), _tree(victim)
    messages: list[str] = []
    assert not output_set.migrate_old_store(out, messages.append)
    assert _tree(out) == before
    assert _tree(victim) == victim_before
    assert len(messages) == 1
    assert f"leads to {victim}" in messages[0]
    # Without a callback the warning goes through Python's warnings.
    with pytest.warns(UserWarning, match="nothing deleted"):
        output_set.migrate_old_store(out)
