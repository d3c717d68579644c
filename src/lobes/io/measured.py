"""Measured tool-point FRFs from files chosen by suffix, merged into one 2×2 MeasuredFRF.

``.csv`` (all terms, the README's columns; or one term per file, ``frequency_hz,re,im``),
``.uff``/``.unv`` (UFF 58/58b: every FRF record, placed by its response and reference
directions) and ``.frf`` (one term, CutPro text). A 0 Hz point is dropped with a note
(analysers export it; a mobility or accelerance there has no receptance).
Per-term files may lie on different frequency grids: they are merged on the union of their
grids over the range they share, which reproduces each term's own linear interpolation
exactly (every breakpoint of every term is a point of the union).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lobes.errors import InputError
from lobes.io.frf import check_receptance
from lobes.io.frf_formats import (
    FrfTerm,
    Quantity,
    UffRecord,
    read_frf_term_csv,
    read_frf_text,
    read_uff,
    response_unit,
    to_receptance,
)
from lobes.structures import MeasuredFRF
from lobes.units import HZ

__all__ = ["TERMS", "TermSource", "merge_terms", "read_measured_file", "read_measured_terms"]

TERMS = ("xx", "yy", "xy", "yx")
_INDEX = {"xx": (0, 0), "yy": (1, 1), "xy": (0, 1), "yx": (1, 0)}
_UFF = (".uff", ".unv")
_AXIS = {1: "x", 2: "y"}


@dataclass(frozen=True)
class TermSource:
    """Where one term comes from.

    path : the file; label : how messages name it (as written in the config)
    quantity : receptance | mobility | accelerance, or None (what the file says, else what
        ``unit`` is a unit of, else receptance)
    where : the config field, for a contradicted ``quantity``
    unit : the unit of values the file does not label (``m/N``, ``(m/s)/N``, ``(m/s²)/N``,
        ``g/N``, ...; :func:`~lobes.io.frf_formats.response_unit`), or None (SI)
    """

    path: Path
    label: str
    quantity: Quantity | None = None
    where: str = "structure.frf_files"
    unit: str | None = None


def _uff_term(rec: UffRecord) -> tuple[str | None, float]:
    """The term ``xy`` (response x over force y) of a record and its sign, or None."""
    r, f = _AXIS.get(abs(rec.response_dir)), _AXIS.get(abs(rec.reference_dir))
    if r is None or f is None:
        return None, 1.0
    return r + f, float(np.sign(rec.response_dir) * np.sign(rec.reference_dir))


def _signed(term: FrfTerm, sign: float) -> FrfTerm:
    return term if sign > 0 else FrfTerm(term.freq, -term.h, term.quantity, term.where, term.points)


def _check_units(records: list[UffRecord], name: str) -> None:
    first = records[0]
    for rec in records[1:]:
        if rec.units != first.units or rec.term.quantity != first.term.quantity:
            raise InputError(
                rec.term.where,
                f"mixed units in {name}: {rec.units!r} here, {first.units!r} in "
                f"{first.term.where.rpartition(': ')[2]}",
            )


Warn = Callable[[str], None]
"""Where a reader's warnings go: one line each (default: :func:`warnings.warn`)."""


def _warn(message: str) -> None:
    warnings.warn(message, stacklevel=4)


def _note(notes: list[str] | None, text: str) -> None:
    if notes is not None:
        notes.append(text)


def _resolve(
    term: FrfTerm,
    quantity: Quantity | None,
    where: str,
    name: str,
    warn: Warn | None = None,
    notes: list[str] | None = None,
) -> FrfTerm:
    """``term`` (the FRF term ``name``, e.g. xx) as receptance, its magnitudes checked; a
    0 Hz point dropped with a note. ``warn`` (UFF records only) is told when neither the
    file nor the config says what the term holds; a ``.frf`` text file is receptance by its
    format."""
    if quantity is not None and term.quantity is not None and quantity != term.quantity:
        article = "an" if term.quantity == "accelerance" else "a"
        raise InputError(where, f"is {quantity}, but {term.where} holds {article} {term.quantity}")
    if quantity is None and term.quantity is None and warn is not None:
        # A mobility or accelerance read as receptance is wrong by ω or ω², silently.
        warn(
            f"{term.where}: the record says neither what it holds (ordinate specific data "
            "type 0 or 1, no ordinate units): read as receptance [m/N]; if it is mobility or "
            f"accelerance, say so in structure.frf_files.{name}.quantity"
        )
    if term.freq[0] == 0 and term.freq.size > 2:
        term = FrfTerm(term.freq[1:], term.h[1:], term.quantity, term.where, term.points[1:])
        _note(notes, f"{term.where}: its 0 Hz point is dropped (no chatter frequency is static)")
    out = to_receptance(term, quantity or term.quantity or "receptance")
    check_receptance(out.h, lambda i: str(out.points[i]), name, out.where)
    return out


def _with_unit(raw: FrfTerm, src: TermSource, where: str) -> FrfTerm:
    """``raw`` in SI of the quantity of ``src.unit`` (the file's own units stand alone)."""
    if src.unit is None:
        return raw
    if raw.quantity is not None:
        raise InputError(
            where, f"{raw.where} declares its own units ({raw.quantity}): leave unit out"
        )
    quantity, factor = response_unit(src.unit)
    return FrfTerm(raw.freq, raw.h * factor, quantity, raw.where, raw.points)


def read_term(
    src: TermSource, term: str, warn: Warn | None = None, notes: list[str] | None = None
) -> FrfTerm:
    """One term [m/N] from a ``.uff``/``.unv``, ``.frf`` or one-term ``.csv`` file; ``warn``
    gets the reader's warnings (default: :func:`warnings.warn`), ``notes`` what the reading
    did (a dropped 0 Hz point)."""
    suffix = src.path.suffix.lower()
    uff_warn = None
    if suffix == ".csv":
        raw = read_frf_term_csv(src.path, term, src.label)
    elif suffix == ".frf":
        raw = read_frf_text(src.path, src.label)
    elif suffix in _UFF:
        records = read_uff(src.path, src.label)
        uff_warn = warn or _warn
        if len(records) == 1:
            placed, sign = _uff_term(records[0])
            raw = _signed(records[0].term, sign if placed == term else 1.0)
        else:
            match = [(r, s) for r in records for t, s in [_uff_term(r)] if t == term]
            if len(match) != 1:
                raise InputError(
                    src.label,
                    f"{len(records)} FRF records and {len(match)} with the directions of "
                    f"{term}: give one record per file, or one per term in one file "
                    "(structure.frf_file)",
                )
            raw = _signed(match[0][0].term, match[0][1])
    else:
        raise InputError(
            f"{src.where}.{term}.path",
            f"unknown FRF file type {suffix!r} ({src.label!r}): want .uff, .unv, .frf or .csv",
        )
    raw = _with_unit(raw, src, f"{src.where}.{term}.unit")
    return _resolve(raw, src.quantity, f"{src.where}.{term}.quantity", term, uff_warn, notes)


def merge_terms(terms: Mapping[str, FrfTerm], where: str) -> MeasuredFRF:
    """One MeasuredFRF on the union of the terms' grids over their shared positive range.

    ``terms`` holds xx and yy, and xy with yx or neither; missing cross terms are zero.
    """
    lo = max(float(t.freq[t.freq > 0][0]) if (t.freq > 0).any() else np.inf for t in terms.values())
    hi = min(float(t.freq[-1]) for t in terms.values())
    if not lo < hi:
        spans = ", ".join(
            f"{k} {t.freq[0] / HZ:g}–{t.freq[-1] / HZ:g} Hz" for k, t in terms.items()
        )
        raise InputError(where, f"the terms share no frequency range ({spans})")
    if not any(np.any(t.h) for t in terms.values()):
        raise InputError(
            where,
            "every FRF value is zero (a rigid tool point, which cannot chatter): check the file",
        )
    grid = np.unique(np.concatenate([t.freq for t in terms.values()]))
    grid = grid[(grid >= lo) & (grid <= hi)]
    h = np.zeros((grid.size, 2, 2), dtype=complex)
    for k, t in terms.items():
        i, j = _INDEX[k]
        h[:, i, j] = np.interp(grid, t.freq, t.h.real) + 1j * np.interp(grid, t.freq, t.h.imag)
    return MeasuredFRF(grid, h)


def read_measured_terms(
    sources: Mapping[str, TermSource],
    where: str,
    warn: Warn | None = None,
    notes: list[str] | None = None,
) -> MeasuredFRF:
    """``structure.frf_files``: one file per term, each converted to receptance and merged;
    ``warn`` gets the readers' warnings (default: :func:`warnings.warn`), ``notes`` what the
    reading did (a dropped 0 Hz point)."""
    return merge_terms({k: read_term(s, k, warn, notes) for k, s in sources.items()}, where)


def read_measured_file(
    path: Path,
    label: str,
    where: str = "structure.frf_file",
    warn: Warn | None = None,
    notes: list[str] | None = None,
) -> MeasuredFRF:
    """``structure.frf_file`` by suffix: ``.csv`` or a UFF file with one record per term;
    ``warn`` gets the reader's warnings (default: :func:`warnings.warn`), ``notes`` what the
    reading did (a dropped 0 Hz point)."""
    suffix = path.suffix.lower()
    if suffix == ".csv":
        from lobes.io.frf import read_frf_csv

        return read_frf_csv(path, label=label, notes=notes)
    if suffix == ".frf":
        raise InputError(
            where,
            f"{label!r}: a .frf file holds one term: give the x and y files as "
            "structure.frf_files {xx: {path: ...}, yy: {path: ...}}",
        )
    if suffix not in _UFF:
        raise InputError(
            where, f"unknown FRF file type {suffix!r} ({label!r}): want .csv, .uff, .unv"
        )
    records = read_uff(path, label)
    _check_units(records, label)
    terms: dict[str, FrfTerm] = {}
    once: Warn | None = warn or _warn  # the records' units are alike (checked above): one warning
    for rec in records:
        term, sign = _uff_term(rec)
        if term is None:
            continue  # z or rotational records: not a milling-plane term
        if term in terms:
            raise InputError(rec.term.where, f"a second record for {term} ({terms[term].where})")
        terms[term] = _resolve(_signed(rec.term, sign), None, where, term, once, notes)
        if rec.term.quantity is None:
            once = None
    missing = [t for t in ("xx", "yy") if t not in terms]
    if missing:
        raise InputError(
            label, f"no FRF record for {' and '.join(missing)} (response/reference direction 1/2)"
        )
    if ("xy" in terms) != ("yx" in terms):
        have, lack = ("xy", "yx") if "xy" in terms else ("yx", "xy")
        raise InputError(label, f"has {have} but no {lack}: give both cross terms or neither")
    return merge_terms(terms, label)
