"""One command's set of output files, put in place of the previous set as plain files.

``--out DIR`` holds plain files under their own names (``DIR/boundary.csv``, ...). A command
writes its set in two phases:

1. every file is rendered to a temporary name in the same folder,
   ``.<name>.<pid>-<8 hex digits>.tmp`` (created exclusively, so no existing file or link
   is ever written through), synced to disk and hashed; the run record (``run.json``),
   which lists every file of the set with its SHA-256 and size, is rendered last;
2. only when all are written, each is renamed over its name with ``os.replace``, the record
   last, with Ctrl-C held back for these few renames.

A failure or Ctrl-C in phase 1 removes this run's temporaries and leaves the previous files
byte-identical. ``os.replace`` on a name that is a symlink replaces the link, never its
target, so nothing outside ``DIR`` is written or removed, whatever links ``DIR`` holds. Only
a hard kill during phase 2 can leave files of two runs side by side, and then the record's
hashes do not match them: a reader checks a set against ``run.json["files"]``.

``run.json`` always describes the last command that wrote one (``sweep``, ``simulate``,
``design``), names it (``"command"``), and lists exactly that command's files. A command
whose set varies (an SDM sweep has no ``lobes.csv``) removes the files its own previous
record listed and the new set lacks, if they still hold the recorded bytes.

Before writing, each run removes what killed runs left: regular files (not links, not
folders) directly in ``DIR`` whose name matches the temporary pattern above for a file this
package writes, and whose process has ended. It also converts a folder written by earlier
versions of ``lobes``, where each name was a symlink into a hidden store ``DIR/.lobes/``:
the links become plain files with the same bytes and the store is removed, but only when
``.lobes`` is a real folder and every link into it and everything under it resolves inside
``DIR``. Otherwise nothing is converted or removed and one warning says why. No other
hidden file or folder (``.lobes-backup``, ...) is ever looked at.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import re
import secrets
import shutil
import signal
import stat
import threading
import warnings
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

from lobes.progress import Progress, report

__all__ = [
    "OLD_STORE",
    "OUTPUT_NAMES",
    "RECORD",
    "Warn",
    "migrate_old_store",
    "remove_dead_temporaries",
    "run_record",
    "temporary_name",
    "write_set",
]

RECORD = "run.json"
OLD_STORE = ".lobes"
# Every file name a command writes: only temporaries of these are ever removed.
OUTPUT_NAMES = frozenset(
    {
        "boundary.csv", "lobes.csv", "lobes.png", RECORD,
        "frf.csv", "frf.png", "campbell.csv", "campbell.png",
        "simulation.csv", "simulation.png", "verify.csv", "verify.png",
        "design.yaml", "design.csv", "design.png", "check.png", "recommendations.csv",
    }
)  # fmt: skip
_TEMPORARY = re.compile(r"\.(?P<name>.+)\.(?P<pid>[0-9]+)-[0-9a-f]{8}\.tmp")

Warn = Callable[[str], None]
Writer = Callable[[Path], Any]


def run_record(
    name: str,
    config: dict[str, Any],
    warnings: tuple[str, ...] | list[str],
    wall_time: dict[str, float],
    **extra: Any,
) -> dict[str, Any]:
    """The content of run.json, for every command that writes one: the package version,
    the name, the resolved config (provenance), warnings, wall time per stage [s], and
    the command's own ``extra`` entries. The writer adds ``command`` and ``files``."""
    from lobes import __version__

    return {
        "version": __version__,
        "name": name,
        **{k: v for k, v in extra.items() if k in ("method", "method_note")},
        "config": config,
        "warnings": list(warnings),
        "wall_time_s": wall_time,
        **{k: v for k, v in extra.items() if k not in ("method", "method_note")},
    }


def write_set(
    out_dir: Path,
    command: str,
    writers: Mapping[str, Writer],
    record: dict[str, Any] | None = None,
    progress: Progress | None = None,
    warn: Warn | None = None,
) -> list[Path]:
    """Write one command's set into ``out_dir`` (see the module docstring); returns the
    paths ``out_dir / name``, the record last.

    ``writers[name](path)`` writes the file ``name`` at ``path`` (a fresh empty file).
    ``record``, if given, is written as ``run.json`` with ``"command": command`` and
    ``"files": {name: {"sha256", "bytes"}}`` added. ``progress`` receives each file written
    (:mod:`lobes.progress`); ``warn`` one line per warning (default :func:`warnings.warn`).
    An OSError names the file the user asked for, not its temporary.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    remove_dead_temporaries(out_dir)
    migrate_old_store(out_dir, warn)
    names = [*writers, *([RECORD] if record is not None else [])]
    for name in names:
        _refuse_folder(out_dir / name)
    temporaries: dict[str, Path] = {}
    files: dict[str, dict[str, Any]] = {}
    try:
        report(progress, 0, len(names), "writing files")
        for k, (name, write) in enumerate(writers.items(), start=1):
            with _naming(out_dir / name):
                temporaries[name] = temporary_name(out_dir, name)
                write(temporaries[name])
                files[name] = _seal(temporaries[name])
            report(progress, k, len(names), "writing files")
        previous: dict[str, Any] = {}
        if record is not None:
            previous = _previous_files(out_dir, command)
            first = {k: record[k] for k in ("version",) if k in record}
            full = {**first, "command": command, **record, "files": files}
            with _naming(out_dir / RECORD):
                temporaries[RECORD] = temporary_name(out_dir, RECORD)
                _write_json(temporaries[RECORD], full)
                _seal(temporaries[RECORD])
            report(progress, len(names), len(names), "writing files")
        with _interrupts_held():
            for name in names:  # the record last: it describes the files before it
                with _naming(out_dir / name):
                    os.replace(temporaries[name], out_dir / name)
                del temporaries[name]
    except BaseException:
        for tmp in temporaries.values():
            with contextlib.suppress(OSError):
                tmp.unlink()
        raise
    _sync_folder(out_dir)
    _remove_superseded(out_dir, previous, names)
    return [out_dir / n for n in names]


def _write_json(path: Path, data: Any) -> None:
    # Through lobes.io.files.write_json, the one JSON writer (and the one tests replace).
    from lobes.io.files import write_json

    write_json(path, data)


@contextlib.contextmanager
def _naming(path: Path) -> Iterator[None]:
    """Re-raise an OSError as one about ``path``, the file the user asked for (not its
    temporary)."""
    try:
        yield
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None


def _refuse_folder(path: Path) -> None:
    """Fail before writing anything if a name of the set is a folder (not a link to one)."""
    with contextlib.suppress(FileNotFoundError):
        if stat.S_ISDIR(os.lstat(path).st_mode):
            raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))


def temporary_name(out_dir: Path, name: str) -> Path:
    """A new empty file ``.<name>.<pid>-<token>.tmp`` in ``out_dir``, made by this call
    (``O_EXCL``: never an existing file or a link); permissions as a plain open() gives."""
    while True:
        path = out_dir / f".{name}.{os.getpid()}-{secrets.token_hex(4)}.tmp"
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return path


def _seal(path: Path) -> dict[str, Any]:
    """Flush ``path`` to disk; its SHA-256 (hex) and size [bytes]."""
    digest = hashlib.sha256()
    size = 0
    with path.open("rb+") as fh:  # writable: fsync needs that on Windows
        while chunk := fh.read(1 << 20):
            digest.update(chunk)
            size += len(chunk)
        os.fsync(fh.fileno())
    return {"sha256": digest.hexdigest(), "bytes": size}


def _sync_folder(out_dir: Path) -> None:
    """Make the renames durable (POSIX; Windows cannot open a folder, and needs not)."""
    with contextlib.suppress(OSError):
        fd = os.open(out_dir, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def _interrupts_held() -> Iterator[None]:
    """Hold Ctrl-C back until the block ends (then raise it), so that the renames of a set
    are not cut in the middle. Only the main thread can take signals."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, _frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler if previous is None else previous)
    if caught:
        raise KeyboardInterrupt


def _alive(pid: int) -> bool:
    # On Windows os.kill(pid, 0) sends CTRL_C_EVENT instead of probing: never remove there.
    if pid == os.getpid() or os.name == "nt":
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):  # someone else's process, or no way to tell
        return True
    return True


def remove_dead_temporaries(out_dir: Path) -> list[Path]:
    """Remove the temporaries of killed runs directly in ``out_dir``; returns them.

    Only regular files (not links, not folders) named ``.<name>.<pid>-<token>.tmp`` for a
    ``name`` in :data:`OUTPUT_NAMES`, whose process ``pid`` has ended.
    """
    removed = []
    with os.scandir(out_dir) as entries:
        for entry in entries:
            m = _TEMPORARY.fullmatch(entry.name)
            if m is None or m["name"] not in OUTPUT_NAMES:
                continue
            if entry.is_file(follow_symlinks=False) and not _alive(int(m["pid"])):
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(entry.path)
                    removed.append(Path(entry.path))
    return removed


def _previous_files(out_dir: Path, command: str) -> dict[str, Any]:
    """The files the current ``run.json`` lists, if it is a plain file written by
    ``command`` (else none)."""
    path = out_dir / RECORD
    try:
        if not stat.S_ISREG(os.lstat(path).st_mode):
            return {}
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict) or data.get("command") != command:
        return {}
    files = data.get("files")
    if not isinstance(files, dict):
        return {}
    return {n: f for n, f in files.items() if n in OUTPUT_NAMES and isinstance(f, dict)}


def _remove_superseded(out_dir: Path, previous: dict[str, Any], names: list[str]) -> None:
    """Remove the files of the command's previous set that the new set lacks, if each is
    still a plain file holding the bytes its record listed (so it is that run's output)."""
    for name, listed in previous.items():
        path = out_dir / name
        if name in names:
            continue
        try:
            st = os.lstat(path)
            if not stat.S_ISREG(st.st_mode) or st.st_size != listed.get("bytes"):
                continue
            if _seal(path)["sha256"] == listed.get("sha256"):
                path.unlink()
        except OSError:
            continue


def _inside(path: Path, root: Path) -> bool:
    return Path(os.path.realpath(path)).is_relative_to(root)


def _links_into_store(out_dir: Path) -> list[Path]:
    """Links directly in ``out_dir`` whose target is written as a path into ``.lobes/``."""
    links = []
    with os.scandir(out_dir) as entries:
        for entry in entries:
            if entry.is_symlink():
                parts = Path(os.readlink(entry.path)).parts
                if parts and parts[0] == OLD_STORE:
                    links.append(Path(entry.path))
    return links


def _outside(out_dir: Path, store: Path, links: list[Path]) -> str | None:
    """Why the old store cannot be converted safely: a link or an entry that resolves
    outside ``out_dir`` (or a part of it that cannot be read); None if every one is inside."""
    root = Path(os.path.realpath(out_dir))
    for link in links:
        if not _inside(link, root):
            return f"{link.name} leads to {os.path.realpath(link)}, outside {out_dir}"
    unreadable: list[OSError] = []
    for folder, dirs, files in os.walk(store, onerror=unreadable.append, followlinks=False):
        for name in (*dirs, *files):
            entry = Path(folder) / name
            if not _inside(entry, root):
                where = entry.relative_to(out_dir)
                return f"{where} leads to {os.path.realpath(entry)}, outside {out_dir}"
    if unreadable:
        return f"{unreadable[0].filename} cannot be read"
    return None


def migrate_old_store(out_dir: Path, warn: Warn | None = None) -> bool:
    """Turn a folder written by the symlink store of earlier versions into plain files
    (see the module docstring); True if it was converted.

    Every link in ``out_dir`` into ``.lobes/`` becomes a plain file with its target's bytes
    (a link to nothing, left by a killed run, is removed: the link, not a target), then
    ``.lobes/`` is removed. If ``.lobes`` is a link, or anything resolves outside
    ``out_dir``, nothing is changed and ``warn`` gets one line.
    """
    store = out_dir / OLD_STORE
    try:
        mode = os.lstat(store).st_mode
    except FileNotFoundError:
        return False
    links = _links_into_store(out_dir)
    if stat.S_ISLNK(mode):
        reason: str | None = f"it is a link to {os.path.realpath(store)}, not a folder"
    elif not stat.S_ISDIR(mode):
        return False  # a file of the user's that happens to have this name
    else:
        reason = _outside(out_dir, store, links)
    if reason is not None:
        _warn(
            warn,
            f"{store}: the output store of an earlier lobes version is not converted to plain "
            f"files: {reason}; left as it is, nothing deleted",
        )
        return False
    for link in links:
        target = Path(os.path.realpath(link))
        if not link.name.startswith(".") and target.is_file():
            with _naming(link):
                tmp = temporary_name(out_dir, link.name)
                try:
                    shutil.copyfile(target, tmp)
                    _seal(tmp)
                    os.replace(tmp, link)  # replaces the link itself
                except BaseException:
                    with contextlib.suppress(OSError):
                        tmp.unlink()
                    raise
        else:
            link.unlink()
    shutil.rmtree(store)  # a real folder whose every entry resolves inside out_dir
    _sync_folder(out_dir)
    return True


def _warn(warn: Warn | None, message: str) -> None:
    if warn is not None:
        warn(message)
    else:
        warnings.warn(message, UserWarning, stacklevel=4)
