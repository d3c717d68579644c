"""Measured tap-test FRF from CSV, the columns of the README; errors name ``file:line``.

Spreadsheet exports are read as they come: a UTF-8 byte-order mark is skipped, and a file
separated by semicolons or tabs (as some locales write it) gets an error that says so
instead of a list of missing columns.
"""

from __future__ import annotations

import csv
import io
import math
import os
import stat
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from lobes.errors import InputError
from lobes.ranges import FRF_MAX_M_PER_N, FRF_PEAK_MIN_M_PER_N
from lobes.structures import MeasuredFRF
from lobes.units import HZ

__all__ = ["FRF_CROSS", "FRF_REQUIRED", "check_frf_path", "check_receptance", "read_frf_csv"]

FRF_REQUIRED = ("frequency_hz", "xx_re", "xx_im", "yy_re", "yy_im")
FRF_CROSS = ("xy_re", "xy_im", "yx_re", "yx_im")


_KINDS = (
    (stat.S_ISFIFO, "a named pipe (FIFO)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def check_frf_path(path: Path, label: str, where: str, max_bytes: int | None = None) -> None:
    """Refuse, before anything is read, a path that is no FRF file: missing, a directory,
    not a regular file (a FIFO would block the read forever, ``/dev/zero`` would fill the
    memory) or larger than ``max_bytes``. A symbolic link is judged by its target.

    ``label`` names the file as the user wrote it, ``where`` the config field (or the file).
    """
    if not label:
        raise InputError(where, "is empty: give the path of the FRF file")
    try:
        st = os.stat(path)  # follows symbolic links
    except (FileNotFoundError, NotADirectoryError):
        raise InputError(where, f"FRF file {label!r} not found (looked for {path})") from None
    except OSError as exc:
        raise InputError(where, f"cannot read the FRF file {label!r}: {exc.strerror}") from None
    target = f" (a link to {os.path.realpath(path)})" if os.path.islink(path) else ""
    if stat.S_ISDIR(st.st_mode):
        raise InputError(where, f"{label!r}{target} is a directory, not an FRF file")
    if not stat.S_ISREG(st.st_mode):
        kind = next((name for test, name in _KINDS if test(st.st_mode)), "a special file")
        raise InputError(
            where, f"{label!r}{target} is not a regular file but {kind}: give an FRF file"
        )
    if max_bytes is not None and st.st_size > max_bytes:
        raise InputError(
            where,
            f"{label!r} is {st.st_size:,} bytes, more than an FRF file may have ({max_bytes:,})",
        )


def check_receptance(
    h: NDArray[np.complex128], where_of: Callable[[int], str], term: str, whole: str
) -> None:
    """Refuse a receptance term [m/N] that no tool point has (:mod:`lobes.ranges`): a value
    above ``FRF_MAX_M_PER_N`` (named by ``where_of(index)``), or a term whose largest value
    is below ``FRF_PEAK_MIN_M_PER_N`` but not zero (named by ``whole``). Such magnitudes are
    a unit mistake, and near 1e±300 the stability arithmetic would leave the float range."""
    with np.errstate(over="ignore"):
        mag = np.abs(h)
    over = mag > FRF_MAX_M_PER_N
    if over.any():
        i = int(np.argmax(over))
        raise InputError(
            where_of(i),
            f"{term}: |G| = {mag[i]:.3g} m/N is beyond any tool point (at most "
            f"{FRF_MAX_M_PER_N:g} m/N, a stiffness of 1 N/m); check the units",
        )
    peak = float(mag.max()) if mag.size else 0.0
    if 0 < peak < FRF_PEAK_MIN_M_PER_N:
        raise InputError(
            whole,
            f"{term}: the largest |G| is {peak:.3g} m/N, below any tool point (at least "
            f"{FRF_PEAK_MIN_M_PER_N:g} m/N at its peak, a stiffness of 1e15 N/m); check the "
            "units",
        )


def _columns(header: list[str], name: str) -> list[int]:
    """Indices of the columns to read, in the order of FRF_REQUIRED (+ FRF_CROSS)."""
    where = f"{name}:1"
    if len(header) == 1:
        for sep, word in ((";", "semicolons"), ("\t", "tabs")):
            if sep in header[0]:
                raise InputError(where, f"columns are separated by {word}: use commas")
    seen: set[str] = set()
    for h in header:
        if h in seen and h:
            raise InputError(where, f"column {h!r} appears twice")
        seen.add(h)
    missing = [c for c in FRF_REQUIRED if c not in header]
    if missing:
        raise InputError(where, f"missing column(s) {', '.join(missing)}")
    cross = [c in header for c in FRF_CROSS]
    if any(cross) and not all(cross):
        raise InputError(where, "give all of xy_re, xy_im, yx_re, yx_im or none")
    return [header.index(c) for c in FRF_REQUIRED + (FRF_CROSS if all(cross) else ())]


def read_frf_csv(
    path: Path, label: str | None = None, notes: list[str] | None = None
) -> MeasuredFRF:
    """Read a tap-test FRF [m/N]; ``label`` names the file in errors (the path as the config
    gives it), by default ``path``. A first row at 0 Hz (analysers export the static point)
    is dropped, with a line in ``notes``."""
    name = label or str(path)
    check_frf_path(path, name, name)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        what = " ".join(f"cannot read the FRF file: {exc}".split())
        raise InputError(name, what) from None
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None:
        raise InputError(f"{name}:1", "empty FRF file")
    header = [h.strip() for h in header]
    cols = _columns(header, name)
    rows: list[list[float]] = []
    line_nos: list[int] = []
    dropped = False  # the 0 Hz row
    for line_no, row in enumerate(reader, start=2):
        if not row or all(not cell.strip() for cell in row):
            continue
        if len(row) != len(header):
            raise InputError(f"{name}:{line_no}", f"expected {len(header)} values, got {len(row)}")
        values = []
        for c in cols:
            try:
                v = float(row[c])
            except ValueError:
                raise InputError(
                    f"{name}:{line_no}", f"{header[c]} is not a number ({row[c].strip()!r})"
                ) from None
            if not math.isfinite(v):
                raise InputError(f"{name}:{line_no}", f"{header[c]} is not finite ({v})")
            values.append(v)
        if values[0] == 0 and not rows and not dropped:
            dropped = True
            if notes is not None:
                notes.append(
                    f"{name}:{line_no}: the 0 Hz row is dropped (no chatter frequency is static)"
                )
            continue
        if values[0] <= 0:
            raise InputError(f"{name}:{line_no}", "frequency_hz must be positive")
        if rows and values[0] <= rows[-1][0]:
            raise InputError(
                f"{name}:{line_no}",
                f"frequency_hz must be strictly increasing ({values[0]:g} after {rows[-1][0]:g})",
            )
        rows.append(values)
        line_nos.append(line_no)
    if len(rows) < 2:
        raise InputError(name, "an FRF file needs at least two rows of data")
    a = np.array(rows)
    h = np.zeros((a.shape[0], 2, 2), dtype=complex)
    h[:, 0, 0] = a[:, 1] + 1j * a[:, 2]
    h[:, 1, 1] = a[:, 3] + 1j * a[:, 4]
    if len(cols) == len(FRF_REQUIRED) + len(FRF_CROSS):
        h[:, 0, 1] = a[:, 5] + 1j * a[:, 6]
        h[:, 1, 0] = a[:, 7] + 1j * a[:, 8]
    for term, (i, j) in (("xx", (0, 0)), ("yy", (1, 1)), ("xy", (0, 1)), ("yx", (1, 0))):
        check_receptance(h[:, i, j], lambda k: f"{name}:{line_nos[k]}", term, name)
    if not np.any(h):
        raise InputError(
            name,
            "every FRF value is zero (a rigid tool point, which cannot chatter): check the file",
        )
    return MeasuredFRF(HZ * a[:, 0], h)
