"""The CSV writer every output goes through: values as the csv module reads them back,
non-finite numbers empty, text quoted where it must be, scalars broadcast."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from lobes.io.files import write_table


def _read(path: Path) -> list[list[str]]:
    with path.open(newline="") as fh:
        return list(csv.reader(fh))


def test_columns_round_trip_through_the_csv_module(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    speed = np.array([1500.0, 1e-7, 123456.789012345])
    write_table(
        path,
        ["name", "speed", "lobe", "ok", "label, with comma"],
        ["PID", speed, np.array([0, 7, 42]), np.array([True, False, True]), 'say "hi"\nthere'],
    )
    rows = _read(path)
    assert rows[0] == ["name", "speed", "lobe", "ok", "label, with comma"]
    assert [r[0] for r in rows[1:]] == ["PID"] * 3
    np.testing.assert_array_equal(
        [float(r[1]) for r in rows[1:]], [float(f"{v:.10g}") for v in speed]
    )
    assert [r[2] for r in rows[1:]] == ["0", "7", "42"]
    assert [r[3] for r in rows[1:]] == ["1", "0", "1"]
    assert {r[4] for r in rows[1:]} == {'say "hi"\nthere'}


def test_non_finite_numbers_are_empty_in_any_row(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    depth = np.array([0.5, np.inf, np.nan, -np.inf, 2.0])
    write_table(path, ["i", "depth"], [np.arange(5), depth])
    assert [r[1] for r in _read(path)[1:]] == ["0.5", "", "", "", "2"]


def test_complex_columns_write_their_real_part(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    write_table(path, ["z"], [np.array([1.5 + 2j, -3.0 - 1j])])
    assert [r[0] for r in _read(path)[1:]] == ["1.5", "-3"]


@pytest.mark.parametrize("scalar", [3.25, np.nan])
def test_a_scalar_column_fills_every_row(tmp_path: Path, scalar: float) -> None:
    path = tmp_path / "t.csv"
    write_table(path, ["a", "b"], [np.array([1.0, 2.0]), scalar])
    want = "" if np.isnan(scalar) else "3.25"
    assert [r[1] for r in _read(path)[1:]] == [want, want]


def test_an_empty_table_is_its_header(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    write_table(path, ["a", "b"], [np.array([]), np.array([])])
    assert path.read_text() == "a,b\n"
