"""Bad measured-FRF input: exit 2, one line naming the file, record or line and
the field, nothing written."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from test_measured_formats import EX, write_records
from typer.testing import CliRunner

from lobes.cli import app
from lobes.errors import InputError
from lobes.units import HZ

runner = CliRunner()
F = np.arange(200.0, 3200.0 + 1e-9, 10.0)
G = EX.tool_frf(F)

TAIL = """\
cutting: {teeth: 3, kt_n_per_mm2: 796, kr: 0.212, radial_immersion: 0.5}
sweep:
  spindle_speed_rpm: {min: 4000, max: 30000, points: 50}
  lobes: 40
"""


def _config(tmp_path: Path, structure: str, tail: str = TAIL) -> Path:
    cfg = tmp_path / "c.yaml"
    cfg.write_text(f"structure:\n{structure}\n{tail}")
    return cfg


def _fails(cfg: Path, *expected: str, command: str = "sweep") -> str:
    out = cfg.parent / "out"
    r = runner.invoke(app, [command, str(cfg), "--out", str(out)])
    assert r.exit_code == 2, r.output
    lines = r.output.strip().splitlines()
    assert len(lines) == 1, r.output
    assert lines[0].startswith("error: ")
    for text in expected:
        assert text in lines[0], lines[0]
    assert not out.exists()
    return lines[0]


def _uff(tmp_path: Path, records: list[dict], name: str = "t.uff", binary: bool = True) -> Path:
    path = tmp_path / name
    write_records(path, F, records, binary)
    return path


def _all_terms(**override: object) -> list[dict]:
    recs = [
        {"rsp_dir": 1, "ref_dir": 1, "data": G[:, 0, 0]},
        {"rsp_dir": 2, "ref_dir": 2, "data": G[:, 1, 1]},
    ]
    recs[1] |= override
    return recs


def test_uff_without_dataset_58(tmp_path: Path) -> None:
    import pyuff

    path = tmp_path / "nodes.uff"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResourceWarning)
        pyuff.UFF(str(path)).write_sets(
            pyuff.prepare_15(node_nums=[1, 2], def_cs=[0, 0], disp_cs=[0, 0], color=[1, 1],
                             x=[0.0, 1.0], y=[0.0, 0.0], z=[0.0, 0.0]),
            mode="add",
        )  # fmt: skip
    _fails(_config(tmp_path, "  frf_file: nodes.uff"), "nodes.uff", "no dataset 58", "15")


def test_uff_non_frf_function_type(tmp_path: Path) -> None:
    _uff(tmp_path, _all_terms(func_type=1))
    _fails(_config(tmp_path, "  frf_file: t.uff"), "t.uff: record 2", "function type 1")


def test_uff_abscissa_not_frequency(tmp_path: Path) -> None:
    _uff(tmp_path, _all_terms(abscissa_spec_data_type=17, abscissa_axis_units_lab="s"))
    _fails(_config(tmp_path, "  frf_file: t.uff"), "record 2", "abscissa", "17")


def test_uff_mixed_units_across_records(tmp_path: Path) -> None:
    _uff(tmp_path, _all_terms(ordinate_axis_units_lab="mm", data=G[:, 1, 1] * 1e3))
    _fails(_config(tmp_path, "  frf_file: t.uff"), "record 2", "mixed units", "mm")


def test_uff_mixed_units_within_a_record(tmp_path: Path) -> None:
    # Specific data type 12 (acceleration) but units of displacement.
    _uff(tmp_path, _all_terms(ordinate_spec_data_type=12))
    _fails(_config(tmp_path, "  frf_file: t.uff"), "record 2", "mixed units", "accelerance")


def test_uff_units_honoured_mm_per_kn_and_g(tmp_path: Path) -> None:
    from lobes.io.measured import read_measured_file

    w = HZ * F
    _uff(tmp_path, [
        {"rsp_dir": 1, "ref_dir": 1, "data": G[:, 0, 0] * 1e6, "ordinate_axis_units_lab": "mm",
         "orddenom_axis_units_lab": "kN"},
        {"rsp_dir": 2, "ref_dir": 2, "data": -(w**2) * G[:, 1, 1] / 9.80665,
         "ordinate_spec_data_type": 12, "ordinate_axis_units_lab": "g"},
    ])  # fmt: skip
    # Different units per record are "mixed" in one file; per term they are fine.
    with pytest.raises(InputError, match="mixed units"):
        read_measured_file(tmp_path / "t.uff", "t.uff")
    from lobes.io.measured import TermSource, read_measured_terms

    src = TermSource(tmp_path / "t.uff", "t.uff")
    frf = read_measured_terms({"xx": src, "yy": src}, "structure.frf_files")
    np.testing.assert_allclose(frf.h[:, 0, 0], G[:, 0, 0], rtol=1e-14)
    np.testing.assert_allclose(frf.h[:, 1, 1], G[:, 1, 1], rtol=1e-14)


def test_uff_nan_value(tmp_path: Path) -> None:
    path = _uff(tmp_path, _all_terms(), binary=False)
    text = path.read_text().splitlines(keepends=True)
    # Record 2's data start 13 lines after its "58" line; put a NaN in the 5th point's real part.
    start = [i for i, line in enumerate(text) if line.strip() == "58"][1] + 12
    row = text[start + 4]
    text[start + 4] = row[:13] + f"{'nan':>20}" + row[33:]
    path.write_text("".join(text))
    _fails(_config(tmp_path, "  frf_file: t.uff"), "t.uff: record 2, point 5", "not finite")


def test_uff_decreasing_and_duplicate_frequencies(tmp_path: Path) -> None:
    f = F.copy()
    f[7], f[8] = f[8], f[7]
    write_records(tmp_path / "t.uff", f, _all_terms())
    _fails(_config(tmp_path, "  frf_file: t.uff"), "record 1, point 9", "must increase")
    f = F.copy()
    f[8] = f[7]
    write_records(tmp_path / "t.uff", f, _all_terms())
    _fails(_config(tmp_path, "  frf_file: t.uff"), "record 1, point 9", "duplicate frequency")


def test_uff_cross_term_without_partner(tmp_path: Path) -> None:
    _uff(tmp_path, [*_all_terms(), {"rsp_dir": 1, "ref_dir": 2, "data": G[:, 0, 1]}])
    _fails(_config(tmp_path, "  frf_file: t.uff"), "t.uff", "xy but no yx")


def test_frf_files_cross_term_without_partner(tmp_path: Path) -> None:
    structure = "  frf_files:\n    xx: {path: a.frf}\n    yy: {path: a.frf}\n    xy: {path: a.frf}"
    _fails(_config(tmp_path, structure), "structure.frf_files", "xy is given without yx")


def test_quantity_contradicts_the_file(tmp_path: Path) -> None:
    _uff(tmp_path, _all_terms())
    structure = "  frf_files:\n    xx: {path: t.uff, quantity: mobility}\n    yy: {path: t.uff}"
    _fails(_config(tmp_path, structure), "structure.frf_files.xx.quantity", "receptance")


@pytest.mark.parametrize(
    ("row", "expected"),
    [
        ("  2.000000e+03\tnan\t1e-9\t", ("a.frf:5", "real part is not finite")),
        ("  2.000000e+03\t1e-9\t", ("a.frf:5", "expected 3 values, got 2")),
        ("  2.000000e+03,1e-9,1e-9", ("a.frf:5", "commas")),
        ("  2.000000e+03\tabc\t1e-9", ("a.frf:5", "real part is not a number")),
        ("  1.000000e+01\t1e-9\t1e-9", ("a.frf:5", "must increase")),
        ("  2.060000e+02\t1e-9\t1e-9", ("a.frf:5", "duplicate frequency 206 Hz")),
    ],
)
def test_frf_text_bad_rows(tmp_path: Path, row: str, expected: tuple[str, ...]) -> None:
    EX.write_frf(tmp_path / "a.frf", F[:10] - 2 * np.arange(10) * 4, G[:10, 0, 0])
    lines = (tmp_path / "a.frf").read_text().splitlines()
    lines.insert(4, row)
    (tmp_path / "a.frf").write_text("\n".join(lines) + "\n")
    _fails(_config(tmp_path, "  frf_files:\n    xx: {path: a.frf}\n    yy: {path: a.frf}"),
           *expected)  # fmt: skip


def test_frf_text_mixed_units_in_header(tmp_path: Path) -> None:
    (tmp_path / "a.frf").write_text("Freq Hz Real m/N Imag mm/N\n1 2 3\n2 3 4\n")
    _fails(_config(tmp_path, "  frf_files:\n    xx: {path: a.frf}\n    yy: {path: a.frf}"),
           "a.frf:1", "mixed units")  # fmt: skip


def test_frf_text_as_whole_structure(tmp_path: Path) -> None:
    EX.write_frf(tmp_path / "a.frf", F, G[:, 0, 0])
    _fails(_config(tmp_path, "  frf_file: a.frf"), "a.frf", "one term", "frf_files")


def test_missing_and_unknown_files(tmp_path: Path) -> None:
    _fails(_config(tmp_path, "  frf_file: none.uff"), "none.uff", "not found")
    (tmp_path / "a.txt").write_text("1 2 3\n")
    _fails(_config(tmp_path, "  frf_files:\n    xx: {path: a.txt}\n    yy: {path: a.txt}"),
           "a.txt", "unknown FRF file type")  # fmt: skip


def test_chatter_range_outside_a_term(tmp_path: Path) -> None:
    EX.write_frf(tmp_path / "x.frf", F, G[:, 0, 0])
    EX.write_frf(tmp_path / "y.frf", F[F <= 2000], G[F <= 2000, 1, 1])
    tail = TAIL + "  chatter_freq_hz: {min: 300, max: 2500, points: 100}\n"
    structure = "  frf_files:\n    xx: {path: x.frf}\n    yy: {path: y.frf}"
    _fails(_config(tmp_path, structure, tail), "sweep.chatter_freq_hz", "200–2000 Hz", "y.frf")


def test_measured_sdm_without_fit_names_the_fit(tmp_path: Path) -> None:
    _uff(tmp_path, _all_terms())
    cfg = _config(tmp_path, "  frf_file: t.uff", TAIL + "  method: sdm\n")
    _fails(cfg, "structure.frf_file", "no state-space model")


def test_fit_without_measured_data(tmp_path: Path) -> None:
    structure = (
        "  modes: {x: [{frequency_hz: 600, damping_ratio: 0.03, stiffness_n_per_m: 3e7}]}\n"
        "  fit: {modes: auto}"
    )
    _fails(_config(tmp_path, structure), "structure", "fit needs a measured FRF")


@pytest.mark.parametrize("term", [False, True])
def test_frf_path_that_is_no_file(tmp_path: Path, term: bool) -> None:
    """A FIFO would block the read forever and /dev/zero fill the memory: both are refused
    unread, named for what they are, at the config's line and field."""
    import os

    os.mkfifo(tmp_path / "pipe.csv")
    (tmp_path / "dir.csv").mkdir()
    (tmp_path / "zero.csv").symlink_to("/dev/zero")
    field, line = ("structure.frf_files.xx.path", 3) if term else ("structure.frf_file", 2)
    for name, what in [
        ("pipe.csv", "is not a regular file but a named pipe (FIFO)"),
        ("dir.csv", "is a directory"),
        ("zero.csv", "(a link to /dev/zero) is not a regular file but a character device"),
        ("none.csv", "FRF file 'none.csv' not found"),
        ("", "is empty"),
    ]:
        if term:
            structure = f"  frf_files:\n    xx: {{path: '{name}'}}\n    yy: {{path: t.uff}}"
            _uff(tmp_path, _all_terms())
        else:
            structure = f"  frf_file: '{name}'"
        if term and not name:
            continue  # the schema refuses an empty per-term path
        _fails(_config(tmp_path, structure), f"c.yaml:{line}: {field}: ", what)


def test_frf_file_type_errors_name_the_field(tmp_path: Path) -> None:
    (tmp_path / "noext").write_text("frequency_hz,xx_re,xx_im,yy_re,yy_im\n")
    _fails(_config(tmp_path, "  frf_file: noext"),
           "c.yaml:2: structure.frf_file: ", "unknown FRF file type '' ('noext')")  # fmt: skip
    (tmp_path / "a.txt").write_text("1 2 3\n")
    _fails(_config(tmp_path, "  frf_files:\n    xx: {path: a.txt}\n    yy: {path: a.txt}"),
           "c.yaml:3: structure.frf_files.xx.path: ", "'.txt'")  # fmt: skip
    by_speed = (
        "  frf_by_spindle_speed:\n"
        "    - {spindle_speed_rpm: 0, frf_file: a.txt}\n"
        "    - {spindle_speed_rpm: 30000, frf_file: a.txt}"
    )
    _fails(_config(tmp_path, by_speed),
           "c.yaml:3: structure.frf_by_spindle_speed[0].frf_file: ", "'.txt'")  # fmt: skip


def test_frf_file_above_the_size_cap(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from lobes.config import measured

    _uff(tmp_path, _all_terms())
    size = (tmp_path / "t.uff").stat().st_size
    monkeypatch.setattr(measured, "MAX_FRF_BYTES", size - 1)
    _fails(_config(tmp_path, "  frf_file: t.uff"),
           "c.yaml:2: structure.frf_file: ", f"{size:,} bytes", f"({size - 1:,})")  # fmt: skip


def test_magnitudes_no_tool_point_has(tmp_path: Path) -> None:
    """|G| of 1e293 m/N overflowed the stability arithmetic into "no limit"; 1e-17 m/N is a
    unit mistake as well: both are refused where they are read."""
    header = "frequency_hz,xx_re,xx_im,yy_re,yy_im\n"
    rows = [f"{f:g},{g.real:.9g},{g.imag:.9g},{g.real:.9g},{g.imag:.9g}\n"
            for f, g in zip(F, G[:, 0, 0], strict=True)]  # fmt: skip
    (tmp_path / "huge.csv").write_text(header + "".join(rows[:3]) + "5000,1e293,0,1e-7,0\n")
    _fails(_config(tmp_path, "  frf_file: huge.csv"), "huge.csv:5", "xx", "1e+293 m/N")
    tiny = [f"{f:g},{1e-10 * g.real:.9g},{1e-10 * g.imag:.9g},{g.real:.9g},{g.imag:.9g}\n"
            for f, g in zip(F, G[:, 0, 0], strict=True)]  # fmt: skip
    (tmp_path / "tiny.csv").write_text(header + "".join(tiny))
    _fails(_config(tmp_path, "  frf_file: tiny.csv"), "tiny.csv: xx: the largest |G|", "1e-15")
    # an accelerance is judged as the receptance it gives
    w = HZ * F
    acc = {"ordinate_spec_data_type": 12, "ordinate_axis_units_lab": "m/s^2"}
    _uff(tmp_path, [{"rsp_dir": 1, "ref_dir": 1, "data": -(w**2) * G[:, 0, 0] * 1e9, **acc},
                    {"rsp_dir": 2, "ref_dir": 2, "data": -(w**2) * G[:, 1, 1], **acc}])  # fmt: skip
    _fails(_config(tmp_path, "  frf_file: t.uff"), "t.uff: record 1, point", "xx", "m/N")


def test_an_all_zero_frf_is_refused(tmp_path: Path) -> None:
    # It gave "no stability limit" and a warning to raise sweep.lobes.
    rows = "".join(f"{f:g},0,0,0,0\n" for f in F)
    (tmp_path / "z.csv").write_text("frequency_hz,xx_re,xx_im,yy_re,yy_im\n" + rows)
    _fails(_config(tmp_path, "  frf_file: z.csv"), "z.csv: every FRF value is zero")
    _uff(tmp_path, [{"rsp_dir": d, "ref_dir": d, "data": 0 * G[:, 0, 0]} for d in (1, 2)])
    _fails(_config(tmp_path, "  frf_file: t.uff"), "t.uff: every FRF value is zero")


@pytest.mark.parametrize(
    ("spec", "expected"),
    [("quantity: mobility, unit: g/N", "unit g/N is an accelerance unit, but quantity is mobility"),
     ("quantity: receptance, unit: '(m/s)/N'", "is a mobility unit, but quantity is receptance"),
     ("unit: furlong/N", "unknown response units 'furlong'"),
     ("unit: m", "unknown FRF units 'm'")],
)  # fmt: skip
def test_unit_that_does_not_fit_the_quantity(tmp_path: Path, spec: str, expected: str) -> None:
    (tmp_path / "x.csv").write_text("frequency_hz,re,im\n200,1e-7,0\n300,1e-7,0\n")
    structure = f"  frf_files:\n    xx: {{path: x.csv, {spec}}}\n    yy: {{path: x.csv}}"
    line = _fails(_config(tmp_path, structure), "structure.frf_files.xx", expected)
    assert "unit" in line


def test_unit_on_a_file_that_declares_its_own(tmp_path: Path) -> None:
    _uff(tmp_path, _all_terms())
    structure = "  frf_files:\n    xx: {path: t.uff, unit: g/N}\n    yy: {path: t.uff}"
    _fails(_config(tmp_path, structure), "structure.frf_files.xx.unit", "declares its own units")


def test_per_term_csv_without_its_columns(tmp_path: Path) -> None:
    (tmp_path / "x.csv").write_text("frequency_hz,xx_re,yy_im\n200,1e-7,0\n300,1e-7,0\n")
    structure = "  frf_files:\n    xx: {path: x.csv}\n    yy: {path: x.csv}"
    _fails(_config(tmp_path, structure), "x.csv:1", "frequency_hz, re, im")
