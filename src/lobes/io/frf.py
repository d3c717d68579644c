"""Measured tap-test FRF from CSV, the columns of the README; errors name ``file:line``.

Spreadsheet exports are read as they come: a UTF-8 byte-order mark is skipped, and a file
separated by semicolons or tabs (as some locales write it) gets an error that says so
instead of a list of missing columns.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from lobes.errors import InputError
from lobes.structures import MeasuredFRF
from lobes.units import HZ

__all__ = ["FRF_CROSS", "FRF_REQUIRED", "read_frf_csv"]

FRF_REQUIRED = ("frequency_hz", "xx_re", "xx_im", "yy_re", "yy_im")
FRF_CROSS = ("xy_re", "xy_im", "yx_re", "yx_im")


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
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(name, f"FRF file not found (looked for {path})") from None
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
    if len(rows) < 2:
        raise InputError(name, "an FRF file needs at least two rows of data")
    a = np.array(rows)
    h = np.zeros((a.shape[0], 2, 2), dtype=complex)
    h[:, 0, 0] = a[:, 1] + 1j * a[:, 2]
    h[:, 1, 1] = a[:, 3] + 1j * a[:, 4]
    if len(cols) == len(FRF_REQUIRED) + len(FRF_CROSS):
        h[:, 0, 1] = a[:, 5] + 1j * a[:, 6]
        h[:, 1, 0] = a[:, 7] + 1j * a[:, 8]
    return MeasuredFRF(HZ * a[:, 0], h)
