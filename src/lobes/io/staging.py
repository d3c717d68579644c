"""Atomic replacement of a command's set of output files, and clean-up after killed runs.

``--out DIR`` holds the files under their names (``DIR/boundary.csv``, ...), but each name
is a relative symlink into a hidden store, ``DIR/.lobes/``::

    DIR/boundary.csv -> .lobes/boundary/boundary.csv
    DIR/.lobes/boundary -> boundary-<pid>-<token>       (the current set)
    DIR/.lobes/boundary-<pid>-<token>/boundary.csv, lobes.csv, lobes.png, run.json

A run writes its whole set into a new folder ``<set>-<pid>-<token>`` and then switches the
set's link ``DIR/.lobes/<set>`` to it with one ``rename``: the one atomic step, after which
every file of the set is the new run's. Until then the previous set is untouched, so a
failure or a kill leaves the previous outputs byte-identical (and a reader never sees files
of two runs side by side). The links under the user's names are made once (and again only
when a name moves to another set, as ``run.json`` between ``sweep`` and ``simulate``); a
name the new set lacks (``lobes.csv`` after an SDM sweep) is removed. Where symlinks are
not available, the files are renamed into place one by one instead.

Every write first removes what killed runs left: store folders that no set points to and
whose process is gone, and the ``.lobes-*`` staging folders of earlier versions that are
older than this process.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from lobes.progress import Progress, report

__all__ = ["STORE", "clean_stale", "stage_and_switch"]

STORE = ".lobes"
_STARTED = time.time()  # the process's start, near enough: this module loads at start-up


@contextlib.contextmanager
def _naming(path: Path) -> Iterator[None]:
    """Re-raise an OSError as one about ``path``, the file the user asked for (not the
    hidden staged copy)."""
    try:
        yield
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def _pid_of(name: str) -> int | None:
    parts = name.split("-")
    if len(parts) >= 3 and parts[-2].isdigit():
        return int(parts[-2])
    return None


def clean_stale(out_dir: Path) -> None:
    """Remove what killed runs left in ``out_dir`` (see the module docstring)."""
    if not out_dir.is_dir():
        return
    for entry in out_dir.iterdir():
        if entry.name.startswith(".lobes-") and entry.is_dir() and not entry.is_symlink():
            # Staging and probe folders of earlier versions carry no pid: go by age.
            with contextlib.suppress(OSError):
                if entry.stat().st_mtime < _STARTED:
                    shutil.rmtree(entry, ignore_errors=True)
        elif _is_dead_temp_link(entry):
            entry.unlink()
    store = out_dir / STORE
    if not store.is_dir():
        return
    for entry in store.iterdir():
        if _is_dead_temp_link(entry):
            entry.unlink()
    current = {os.readlink(p) for p in store.iterdir() if p.is_symlink()}
    for entry in store.iterdir():
        if entry.is_symlink() or entry.name in current:
            continue
        pid = _pid_of(entry.name)
        if pid is not None and not _alive(pid):
            shutil.rmtree(entry, ignore_errors=True)


def _is_dead_temp_link(entry: Path) -> bool:
    """A link being made (``.<name>-<pid>-<token>.link``) when its run was killed."""
    if not (entry.name.startswith(".") and entry.name.endswith(".link") and entry.is_symlink()):
        return False
    pid = _pid_of(entry.name[: -len(".link")])
    return pid is not None and not _alive(pid)


def _can_link(store: Path) -> bool:
    probe = store / f".probe-{os.getpid()}-{secrets.token_hex(4)}"
    try:
        os.symlink("target", probe)
    except (OSError, NotImplementedError):
        return False
    probe.unlink()
    return True


def _point(link: Path, target: str, tag: str) -> None:
    """Make ``link`` a symlink to ``target`` in one rename (replacing what is there)."""
    if link.is_symlink() and os.readlink(link) == target:
        return
    tmp = link.with_name(f".{link.name}-{tag}.link")
    with contextlib.suppress(FileNotFoundError):
        tmp.unlink()
    os.symlink(target, tmp)
    try:
        os.replace(tmp, link)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def stage_and_switch(
    out_dir: Path,
    writers: dict[str, Callable[[Path], Any]],
    progress: Progress | None = None,
) -> list[Path]:
    """Run ``writers[name](path)`` for each file of one set, then make the set current in
    ``out_dir`` in one atomic step; returns the user-facing paths ``out_dir / name``.

    The set is named after its first file (``boundary``, ``frf``, ``campbell``, ``verify``,
    ``simulation``). On any failure the previous outputs are left as they were and the new
    folder is removed. ``progress`` receives the files written (:mod:`lobes.progress`).
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    clean_stale(out_dir)
    kind = Path(next(iter(writers))).stem
    store = out_dir / STORE
    store.mkdir(exist_ok=True)
    tag = f"{os.getpid()}-{secrets.token_hex(4)}"
    stage = store / f"{kind}-{tag}"
    stage.mkdir()
    try:
        report(progress, 0, len(writers), "writing files")
        for k, (name, write) in enumerate(writers.items(), start=1):
            with _naming(out_dir / name):
                write(stage / name)
            report(progress, k, len(writers), "writing files")
        if not _can_link(store):
            _move_each(stage, out_dir, writers)
            shutil.rmtree(stage, ignore_errors=True)
            return [out_dir / n for n in writers]
        link = store / kind
        previous = os.readlink(link) if link.is_symlink() else None
        with _naming(out_dir / next(iter(writers))):
            _point(link, stage.name, tag)  # the atomic switch of the whole set
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    for name in writers:
        with _naming(out_dir / name):
            _point(out_dir / name, f"{STORE}/{kind}/{name}", tag)
    if previous is not None and previous != stage.name:
        for old in (store / previous).iterdir() if (store / previous).is_dir() else ():
            user = out_dir / old.name
            ours = user.is_symlink() and os.readlink(user) == f"{STORE}/{kind}/{old.name}"
            if old.name not in writers and ours:
                user.unlink()
        shutil.rmtree(store / previous, ignore_errors=True)
    return [out_dir / n for n in writers]


def _move_each(stage: Path, out_dir: Path, writers: dict[str, Any]) -> None:
    """Without symlinks: rename the files into place one by one."""
    for name in writers:
        with _naming(out_dir / name):
            os.replace(stage / name, out_dir / name)
