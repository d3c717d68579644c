"""Tap-test FRF files of one or more terms: UFF 58/58b (``.uff``, ``.unv``), ``.frf`` text and
the one-term CSV (``structure.frf_files``; the all-terms CSV is :mod:`lobes.io.frf`).

Each reader returns :class:`FrfTerm` values in SI of the quantity the file holds (receptance
[m/N], mobility [m/(N s)] or accelerance [m/(N s²)]); :func:`to_receptance` converts exactly.
Errors are :class:`~lobes.errors.InputError` naming the file and the line or record.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from lobes.errors import InputError
from lobes.io.frf import check_frf_path
from lobes.units import HZ

__all__ = [
    "QUANTITIES",
    "FrfTerm",
    "Quantity",
    "read_frf_term_csv",
    "read_frf_text",
    "read_uff",
    "response_unit",
    "to_receptance",
]

Quantity = Literal["receptance", "mobility", "accelerance"]
QUANTITIES: tuple[Quantity, ...] = ("receptance", "mobility", "accelerance")
_G0 = 9.80665  # standard gravity [m/s²], for accelerometers calibrated in g

# Response units [SI of the quantity per unit] and the quantity they imply.
_RESPONSE_UNITS: dict[str, tuple[Quantity, float]] = {
    "m": ("receptance", 1.0),
    "mm": ("receptance", 1e-3),
    "um": ("receptance", 1e-6),
    "µm": ("receptance", 1e-6),
    "μm": ("receptance", 1e-6),
    "m/s": ("mobility", 1.0),
    "mm/s": ("mobility", 1e-3),
    "m/s^2": ("accelerance", 1.0),
    "m/s2": ("accelerance", 1.0),
    "m/s²": ("accelerance", 1.0),
    "m/s**2": ("accelerance", 1.0),
    "mm/s^2": ("accelerance", 1e-3),
    "mm/s2": ("accelerance", 1e-3),
    "mm/s²": ("accelerance", 1e-3),
    "g": ("accelerance", _G0),
}
_FORCE_UNITS = {"n": 1.0, "kn": 1e3}
_FREQ_UNITS = {"hz": HZ, "rad/s": 1.0}
# UFF record 8-10 "specific data type" codes.
_UFF_RESPONSE_TYPES: dict[int, Quantity] = {8: "receptance", 11: "mobility", 12: "accelerance"}
_UFF_FORCE_TYPES = (9, 13)
_UFF_UNKNOWN = (0, 1)
_UFF_FRF = 4


@dataclass(frozen=True)
class FrfTerm:
    """One measured FRF term (one response over one force direction).

    freq : ndarray, shape (n,), strictly increasing, ≥ 0 [rad/s]
    h : ndarray, shape (n,) complex, in SI of ``quantity`` ([m/N], [m/(N s)], [m/(N s²)])
    quantity : the quantity the file declares, or None when it does not say
    where : the file (and record) it came from, for messages
    points : ndarray of str, shape (n,), where each value came from (``tap.frf:12``)
    """

    freq: NDArray[np.float64]
    h: NDArray[np.complex128]
    quantity: Quantity | None
    where: str
    points: NDArray[np.str_]


def _check_values(freq: NDArray[np.float64], h: NDArray[np.complex128], points: Any) -> None:
    """NaN/inf, negative, repeated or decreasing frequencies: name the first bad point."""
    bad = ~(np.isfinite(freq))
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(str(points[i]), f"frequency is not finite ({freq[i]})")
    bad = ~(np.isfinite(h.real) & np.isfinite(h.imag))
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(str(points[i]), f"FRF value is not finite ({h[i]})")
    if freq[0] < 0:
        raise InputError(str(points[0]), f"frequency is negative ({freq[0] / HZ:g} Hz)")
    step = np.diff(freq)
    if (step == 0).any():
        i = int(np.argmax(step == 0)) + 1
        raise InputError(
            str(points[i]), f"duplicate frequency {freq[i] / HZ:g} Hz (also at {points[i - 1]})"
        )
    if (step < 0).any():
        i = int(np.argmax(step < 0)) + 1
        raise InputError(
            str(points[i]),
            f"frequencies must increase ({freq[i] / HZ:g} Hz after {freq[i - 1] / HZ:g} Hz)",
        )
    if freq.size < 2:
        raise InputError(str(points[0]), "an FRF needs at least two frequencies")


def to_receptance(term: FrfTerm, quantity: Quantity) -> FrfTerm:
    """Receptance [m/N] from ``quantity``: mobility ÷ iω, accelerance ÷ −ω² (exact).

    The DC point of a mobility or accelerance has no receptance: an error, not a division by
    zero.
    """
    if quantity == "receptance":
        return term
    if term.freq[0] == 0:
        raise InputError(
            str(term.points[0]),
            f"{'an' if quantity == 'accelerance' else 'a'} {quantity} at 0 Hz has no "
            "receptance; drop the DC point from the file",
        )
    w = term.freq
    h = term.h / (1j * w) if quantity == "mobility" else term.h / -(w**2)
    return FrfTerm(w, h, "receptance", term.where, term.points)


def response_unit(text: str) -> tuple[Quantity, float]:
    """``m/N``, ``(m/s)/N``, ``(m/s²)/N``, ``g/N`` (g = 9.80665 m/s²), ``mm/kN``, ...: the
    quantity they are a unit of and the factor to its SI unit. ValueError if unknown."""
    unit = text.strip().replace(" ", "")
    num, sep, den = unit.rpartition("/")
    if not sep or den.lower() not in _FORCE_UNITS:
        raise ValueError(f"unknown FRF units {text.strip()!r} (want e.g. m/N, (m/s^2)/N, g/N)")
    num = num.removeprefix("(").removesuffix(")")
    if num not in _RESPONSE_UNITS:
        raise ValueError(f"unknown response units {num!r} in {text.strip()!r}")
    quantity, factor = _RESPONSE_UNITS[num]
    return quantity, factor / _FORCE_UNITS[den.lower()]


def _response_unit(text: str, where: str) -> tuple[Quantity, float]:
    """:func:`response_unit`, its error naming ``where``."""
    try:
        return response_unit(text)
    except ValueError as exc:
        raise InputError(where, str(exc)) from None


# --- .frf text ----------------------------------------------------------------------------

_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eEdD][-+]?\d+)?$|^[-+]?(nan|inf)$", re.I)


def read_frf_text(path: Path, label: str | None = None) -> FrfTerm:
    """Read a three-column ``.frf`` file: frequency [Hz], real, imaginary [m/N].

    The first line is the header. CutPro files (as written by leekunhwee/Dynamics'
    ``Matlab2CutPro.m``) put the first data row in front of the labels on that line
    (``2.0e+02  1.2e-07  -3.4e-09  Freq Hz Real m/N Imag Real``); a line of labels alone is
    read too. Units in the labels (``Hz`` or ``rad/s``; ``m/N``, ``mm/N``, ``(m/s^2)/N``, ...)
    are honoured.
    """
    name = label or str(path)
    lines = _text_lines(path, name)
    head = lines[0].split()
    n_lead = 0
    while n_lead < len(head) and _NUMBER.match(head[n_lead]):
        n_lead += 1
    if n_lead not in (0, 3):
        raise InputError(f"{name}:1", f"header: expected 3 numbers then labels, got {n_lead}")
    freq_unit, quantity, factor = _header_units(head[n_lead:], name)
    # CutPro's first data row shares the header line.
    rows: list[tuple[int, list[str]]] = [(1, head[:3])] if n_lead == 3 else []
    rows += _data_rows(lines, name)
    values = _row_values(rows, name)
    if not rows:
        raise InputError(name, "no data rows")
    points = np.array([f"{name}:{n}" for n, _ in rows])
    freq = values[:, 0] * freq_unit
    h: NDArray[np.complex128] = ((values[:, 1] + 1j * values[:, 2]) * factor).astype(complex)
    _check_values(freq, h, points)
    return FrfTerm(freq, h, quantity, name, points)


def _text_lines(path: Path, name: str) -> list[str]:
    """The file's lines; the first (the header) is not blank."""
    check_frf_path(path, name, name)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(name, f"cannot read the FRF file: {exc}") from None
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise InputError(f"{name}:1", "empty FRF file: want a header line, then rows of 3 values")
    return lines


def _header_units(labels: list[str], name: str) -> tuple[float, Quantity | None, float]:
    """From the header's labels: rad/s per frequency unit, the quantity (None when no
    response unit is named) and SI per unit of the values."""
    freq_unit = HZ
    quantity: Quantity | None = None
    factor = 1.0
    freq_labels = [t for t in labels if t.lower() in _FREQ_UNITS]
    resp_labels = [t for t in labels if "/" in t and t.lower() not in _FREQ_UNITS]
    if len({t.lower() for t in freq_labels}) > 1 or len(set(resp_labels)) > 1:
        raise InputError(f"{name}:1", f"mixed units in the header ({' '.join(labels)})")
    if freq_labels:
        freq_unit = _FREQ_UNITS[freq_labels[0].lower()]
    if resp_labels:
        quantity, factor = _response_unit(resp_labels[0], f"{name}:1")
    return freq_unit, quantity, factor


def _data_rows(lines: list[str], name: str) -> list[tuple[int, list[str]]]:
    """(line number, its 3 cells) of every non-blank line after the header."""
    rows: list[tuple[int, list[str]]] = []
    for line_no, line in enumerate(lines[1:], start=2):
        cells = line.replace(",", " , ").split()
        if not cells:
            continue
        if "," in cells:
            raise InputError(f"{name}:{line_no}", "values are separated by commas; want tabs")
        if len(cells) != 3:
            raise InputError(f"{name}:{line_no}", f"expected 3 values, got {len(cells)}")
        rows.append((line_no, cells))
    return rows


def _row_values(rows: list[tuple[int, list[str]]], name: str) -> NDArray[np.float64]:
    """The rows' numbers (n, 3), Fortran ``D`` exponents read; the first bad cell named."""
    fields = ("frequency", "real part", "imaginary part")
    values = np.empty((len(rows), 3))
    for k, (line_no, cells) in enumerate(rows):
        for j, cell in enumerate(cells):
            try:
                values[k, j] = float(cell.replace("D", "E").replace("d", "e"))
            except ValueError:
                raise InputError(
                    f"{name}:{line_no}", f"{fields[j]} is not a number ({cell!r})"
                ) from None
            if not math.isfinite(values[k, j]):
                raise InputError(f"{name}:{line_no}", f"{fields[j]} is not finite ({cell})")
    return values


# --- one-term CSV -------------------------------------------------------------------------


def read_frf_term_csv(path: Path, term: str, label: str | None = None) -> FrfTerm:
    """One term from a CSV with a header: ``frequency_hz`` and ``re``, ``im`` (or
    ``{term}_re``, ``{term}_im``, as in the all-terms CSV), other columns ignored. The values
    carry no unit (``quantity`` None): the config's ``unit`` and ``quantity`` say what they are.
    """
    name = label or str(path)
    lines = _text_lines(path, name)
    header = [h.strip() for h in lines[0].lstrip("\ufeff").split(",")]
    where = f"{name}:1"
    if len(header) == 1 and (";" in header[0] or "\t" in header[0]):
        raise InputError(where, "columns are separated by semicolons or tabs: use commas")
    pairs = [("re", "im"), (f"{term}_re", f"{term}_im")]
    cols = next(((a, b) for a, b in pairs if a in header and b in header), None)
    if "frequency_hz" not in header or cols is None:
        raise InputError(where, f"want the columns frequency_hz, re, im (or {term}_re, {term}_im)")
    idx = [header.index(c) for c in ("frequency_hz", *cols)]
    rows = []
    for line_no, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        if not line.strip():
            continue
        if len(cells) != len(header):
            raise InputError(
                f"{name}:{line_no}", f"expected {len(header)} values, got {len(cells)}"
            )
        rows.append((line_no, [cells[i].strip() for i in idx]))
    if not rows:
        raise InputError(name, "no data rows")
    values = _row_values(rows, name)
    points = np.array([f"{name}:{n}" for n, _ in rows])
    freq = values[:, 0] * HZ
    h: NDArray[np.complex128] = (values[:, 1] + 1j * values[:, 2]).astype(complex)
    _check_values(freq, h, points)
    return FrfTerm(freq, h, None, name, points)


# --- UFF 58 / 58b -------------------------------------------------------------------------


@dataclass(frozen=True)
class UffRecord:
    """One dataset-58 FRF record: its term, as read.

    response_dir, reference_dir : UFF direction codes (1 = +X, 2 = +Y, −1 = −X, ...)
    units : the abscissa and ordinate unit labels as written, to detect mixed units
    """

    term: FrfTerm
    response_dir: int
    reference_dir: int
    units: str


def _label(value: Any) -> str:
    text = str(value).strip()
    return "" if text.upper() == "NONE" else text


def _uff_record(d: dict[str, Any], where: str, file_units: float = 1.0) -> UffRecord:
    """``file_units``: SI per file unit of the ordinate from dataset 164 (force/length factor),
    used when the record names no ordinate units."""
    if d.get("func_type") != _UFF_FRF:
        raise InputError(
            where,
            f"function type {d.get('func_type')} is not a frequency response function (4)",
        )
    unit, freq_unit = _uff_abscissa(d, where)
    quantity, factor, num_unit, den_unit = _uff_ordinate(d, where, file_units)
    x = np.asarray(d["x"], dtype=float)
    data = np.asarray(d["data"])
    if not np.iscomplexobj(data):
        raise InputError(where, "ordinate data are real; an FRF needs complex values (type 5/6)")
    points = np.array([f"{where}, point {i + 1}" for i in range(x.size)])
    freq = x * freq_unit
    h: NDArray[np.complex128] = (data * factor).astype(complex)
    if x.size == 0:
        raise InputError(where, "no data values")
    _check_values(freq, h, points)
    term = FrfTerm(freq, h, quantity, where, points)
    units = f"{unit or 'Hz'}; {num_unit or '-'}/{den_unit or '-'}"
    return UffRecord(term, int(d.get("rsp_dir", 0)), int(d.get("ref_dir", 0)), units)


def _uff_abscissa(d: dict[str, Any], where: str) -> tuple[str, float]:
    """The abscissa's unit label as written and rad/s per unit: frequency in Hz (or rad/s
    when the label says so)."""
    spec = int(d.get("abscissa_spec_data_type", 0))
    if spec not in (*_UFF_UNKNOWN, 18):
        raise InputError(where, f"abscissa specific data type {spec} is not frequency (18)")
    unit = _label(d.get("abscissa_axis_units_lab", ""))
    if unit and unit.lower() not in _FREQ_UNITS:
        raise InputError(where, f"abscissa units {unit!r}: want Hz or rad/s")
    return unit, _FREQ_UNITS.get(unit.lower(), HZ)


def _uff_ordinate(
    d: dict[str, Any], where: str, file_units: float
) -> tuple[Quantity | None, float, str, str]:
    """The ordinate, response over force: the quantity (from the specific data type and the
    labels), SI per unit, and the numerator and denominator unit labels as written."""
    num_spec = int(d.get("ordinate_spec_data_type", 0))
    den_spec = int(d.get("orddenom_spec_data_type", 0))
    if num_spec not in (*_UFF_UNKNOWN, *_UFF_RESPONSE_TYPES):
        raise InputError(
            where,
            f"ordinate specific data type {num_spec}: want displacement (8), velocity (11) "
            "or acceleration (12)",
        )
    if den_spec not in (*_UFF_UNKNOWN, *_UFF_FORCE_TYPES):
        raise InputError(where, f"ordinate denominator type {den_spec} is not a force (13)")
    num_unit = _label(d.get("ordinate_axis_units_lab", ""))
    den_unit = _label(d.get("orddenom_axis_units_lab", ""))
    by_type = _UFF_RESPONSE_TYPES.get(num_spec)
    quantity: Quantity | None = by_type
    factor = 1.0
    if num_unit:
        per_force = num_unit.rpartition("/")[2].lower() in _FORCE_UNITS
        if per_force and den_unit and den_unit.lower() != num_unit.rpartition("/")[2].lower():
            raise InputError(
                where, f"mixed units: ordinate {num_unit!r} over denominator {den_unit!r}"
            )
        text = num_unit if per_force else f"({num_unit})/{den_unit or 'N'}"
        quantity, factor = _response_unit(text, where)
        if by_type is not None and quantity != by_type:
            raise InputError(
                where,
                f"mixed units: ordinate units {num_unit!r} ({quantity}) but specific data type "
                f"{num_spec} ({by_type})",
            )
    elif den_unit:
        if den_unit.lower() not in _FORCE_UNITS:
            raise InputError(where, f"ordinate denominator units {den_unit!r}: want N or kN")
        factor = 1.0 / _FORCE_UNITS[den_unit.lower()]
    else:
        factor = file_units
    return quantity, factor, num_unit, den_unit


def read_uff(path: Path, label: str | None = None) -> list[UffRecord]:
    """Every dataset-58 FRF record of a UFF file (ASCII 58 or binary 58b), read by ``pyuff``.

    The file's abscissa units, ordinate units and specific data types are honoured; a record
    that names no ordinate units is in the units of the file's dataset 164 (SI without one).
    Records are named ``file: record k`` (k counts all datasets in the file from 1).
    """
    name = label or str(path)
    check_frf_path(path, name, name)
    import pyuff  # lazily: only UFF users pay for it

    try:
        uff = pyuff.UFF(str(path))
        types = [int(t) for t in uff.get_set_types()]
    except Exception as exc:  # pyuff raises bare Exception on malformed files
        raise InputError(name, f"not a readable universal file: {exc}") from None
    where58 = [i for i, t in enumerate(types) if t == 58]
    if not where58:
        found = ", ".join(str(t) for t in sorted(set(types))) or "none"
        raise InputError(name, f"no dataset 58 (function at nodal DOF); datasets found: {found}")
    file_units = 1.0
    if 164 in types:
        # Dataset 164: divide by its factors to get SI; an FRF is length over force.
        i164 = types.index(164)
        try:
            units = uff.read_sets(i164)
            file_units = float(units["force"]) / float(units["length"])
        except Exception as exc:
            where164 = f"{name}: record {i164 + 1}"
            raise InputError(where164, f"cannot read dataset 164: {exc}") from None
        if not (math.isfinite(file_units) and file_units > 0):
            raise InputError(f"{name}: record {i164 + 1}", "dataset 164 unit factors must be > 0")
    records = []
    for i in where58:
        where = f"{name}: record {i + 1}"
        try:
            d = uff.read_sets(i)
        except Exception as exc:
            raise InputError(where, f"cannot read dataset 58: {exc}") from None
        records.append(_uff_record(d, where, file_units))
    return records
