"""Plain files, one at a time: a CSV table, a JSON document, a PNG of a figure, a file put
in place whole (:func:`atomic_write`), and the check that an output folder can be written.
The command writers (:mod:`lobes.io.files`) render their sets through these into the
temporary names :mod:`lobes.io.output_set` gives them."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from lobes.errors import InputError

__all__ = [
    "atomic_write",
    "check_writable",
    "save_figure",
    "write_json",
    "write_table",
]


@contextlib.contextmanager
def atomic_write(path: Path, mode: str = "w") -> Iterator[Any]:
    """One file on its own: write to a temporary file beside ``path``, then rename it into
    place (the command writers put whole sets in place instead, :mod:`lobes.io.output_set`)."""
    from lobes.io.output_set import temporary_name

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_name(path.parent, path.name)
    try:
        with tmp.open(mode, newline="" if "b" not in mode else None) as fh:
            yield fh
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def _column_text(col: Any, n: int) -> np.ndarray:
    a = np.asarray(col)
    if a.ndim == 0:
        a = np.full(n, a.item(), dtype=object)
    if a.dtype.kind in "fc":
        text = np.char.mod("%.10g", a.real.astype(float))
        return np.where(np.isfinite(a.real), text, "")
    if a.dtype.kind in "iub":
        return np.char.mod("%d", a)
    if not a.size:
        return a.astype(str)
    # Text columns repeat a few values (controller names, labels): quote each value once.
    values, inverse = np.unique(a.astype(str), return_inverse=True)
    return np.array([_quote(v) for v in values.tolist()], dtype=str)[inverse.ravel()]


def _quote(text: str) -> str:
    if any(ch in text for ch in ',"\n\r'):
        return '"' + text.replace('"', '""') + '"'
    return text


def write_table(path: Path, header: Sequence[str], columns: Sequence[Any]) -> None:
    """Write equal-length columns (arrays or scalars) as CSV at ``path``; non-finite numbers
    are empty. The file is written where it is named (the set writers name a temporary).

    Each row is one ``%`` format of native Python values (4× faster than formatting every
    cell on its own); only columns that need it (text, non-finite numbers) are
    pre-formatted per cell.
    """
    n = max((np.size(c) for c in columns if np.ndim(c) > 0), default=0)
    formats, values = [], []
    for c in columns:
        fmt, val = _column_values(c, n)
        formats.append(fmt)
        values.append(val)
    with path.open("w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(_quote(h) for h in header) + "\n")
        if n:
            row = ",".join(formats)
            fh.write("\n".join([row % r for r in zip(*values, strict=True)]))
            fh.write("\n")


def _column_values(col: Any, n: int) -> tuple[str, list[Any]]:
    """A column's ``%`` format and its n values as Python objects."""
    a = np.asarray(col)
    if a.ndim == 0:
        a = np.full(n, a.item())
    if a.dtype.kind in "fc" and np.isfinite(a.real).all():
        return "%.10g", a.real.astype(float).tolist()
    if a.dtype.kind in "iub":
        return "%d", a.astype(np.int64).tolist()
    return "%s", _column_text(a, n).tolist()


def write_json(path: Path, data: Any) -> None:
    """``data`` as indented JSON at ``path`` (non-JSON values as their str())."""
    with path.open("w", encoding="utf-8") as fh:
        json.dump(data, fh, indent=2, default=str)
        fh.write("\n")


def check_writable(out_dir: Path, where: str) -> None:
    """Fail early, before anything is computed, if ``out_dir`` cannot be written.

    Leaves nothing behind: the nearest existing ancestor must be a folder in which a probe
    folder can really be made (and is removed at once). ``os.access`` alone is not enough:
    root passes it on read-only file systems such as /sys and /proc.
    """
    probe = out_dir.absolute()
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise InputError(where, f"cannot write to {out_dir}: {probe} is not a folder")
    try:
        os.rmdir(tempfile.mkdtemp(dir=probe, prefix=".lobes-probe-"))
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise InputError(where, f"cannot write to {out_dir}: {reason} in {probe}") from None


def save_figure(fig: Any, path: Path) -> None:
    """Save a figure made for this file, then close it (saved or not)."""
    try:
        with path.open("wb") as fh:
            fig.savefig(fh, format="png", dpi=130)
    finally:
        # lobes.plot makes bare Figures, which nothing else holds; one that pyplot
        # registered is released from pyplot too.
        if getattr(fig.canvas, "manager", None) is not None:
            import matplotlib.pyplot as plt

            plt.close(fig)
