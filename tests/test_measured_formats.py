"""Measured FRFs in every format: the same tool point gives the same boundary.

The bundled files in configs/measured are written by configs/make_measured_examples.py from
known modes. Full-precision files (CSV, UFF 58b, accelerance UFF 58b, CutPro .frf) agree
with the CSV to 1e-9; the ASCII UFF 58 is single precision (E13.5: 6 digits), 1e-4.
"""

from __future__ import annotations

import importlib.util
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from lobes.config.build import build_problem
from lobes.config.schema import load_config
from lobes.io.frf_formats import FrfTerm, read_frf_text, read_uff, to_receptance
from lobes.io.measured import merge_terms
from lobes.stability.sweep import run_sweep
from lobes.structures import MeasuredFRF
from lobes.units import HZ

ROOT = Path(__file__).resolve().parents[1]
MEASURED = ROOT / "configs" / "measured"


def _examples():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("make_measured_examples", ROOT / "configs" /
                                                  "make_measured_examples.py")  # fmt: skip
    assert spec is not None
    assert spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["make_measured_examples"] = mod
    spec.loader.exec_module(mod)
    return mod


EX = _examples()


def _boundary(config: Path) -> tuple[np.ndarray, np.ndarray]:
    cfg, base = load_config(config)
    b = run_sweep(build_problem(cfg, base), "zoa").cases[0].boundary
    return b.depth_limit, b.chatter_freq


def test_bundled_examples_are_what_the_script_writes(tmp_path: Path) -> None:
    # The committed files are reproducible: regenerate them and compare byte for byte.
    saved = EX.OUT
    EX.OUT = tmp_path
    try:
        EX.main()
    finally:
        EX.OUT = saved
    for f in sorted(tmp_path.iterdir()):
        if f.suffix != ".uff" or ("58b" not in f.name and "accel" not in f.name):
            assert f.read_bytes() == (MEASURED / f.name).read_bytes(), f.name
        else:  # binary records are written in the machine's byte order
            assert read_uff(f)[0].term.h.tolist() == read_uff(MEASURED / f.name)[0].term.h.tolist()


@pytest.mark.parametrize(
    ("config", "rtol"),
    [("uff58b", 1e-9), ("accelerance", 1e-9), ("frf", 1e-9), ("uff", 1e-4)],
)
def test_same_tool_point_same_boundary(config: str, rtol: float) -> None:
    ref_b, ref_w = _boundary(MEASURED / "csv.yaml")
    b, w = _boundary(MEASURED / f"{config}.yaml")
    assert np.isfinite(ref_b).all()
    np.testing.assert_allclose(b, ref_b, rtol=rtol, atol=0)
    np.testing.assert_allclose(w, ref_w, rtol=max(rtol, 1e-9), atol=0)


def test_ascii_uff_is_not_bit_identical() -> None:
    # The 1e-4 tolerance is needed, and met: single-precision fields do move the boundary.
    ref_b, _ = _boundary(MEASURED / "csv.yaml")
    b, _ = _boundary(MEASURED / "uff.yaml")
    err = np.max(np.abs(b / ref_b - 1))
    assert 1e-9 < err < 1e-4


def test_csv_example_is_the_known_tool_point() -> None:
    cfg, base = load_config(MEASURED / "csv.yaml")
    s = build_problem(cfg, base).cases[0].structure
    assert isinstance(s, MeasuredFRF)
    np.testing.assert_allclose(s.h, EX.tool_frf(s.freq / HZ), rtol=1e-15)


def write_records(path: Path, f_hz: np.ndarray, records: list[dict], binary: bool = True) -> None:
    """UFF 58 records by pyuff: each dict holds rsp_dir, ref_dir, data and any overrides."""
    import pyuff

    path.unlink(missing_ok=True)
    uff = pyuff.UFF(str(path))
    for rec in records:
        fields = {
            "func_type": 4, "rsp_node": 1, "ref_node": 1, "abscissa_spacing": 0,
            "abscissa_spec_data_type": 18, "abscissa_axis_units_lab": "Hz",
            "ordinate_spec_data_type": 8, "ordinate_axis_units_lab": "m",
            "orddenom_spec_data_type": 13, "orddenom_axis_units_lab": "N", "x": f_hz,
        } | rec  # fmt: skip
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ResourceWarning)  # pyuff's binary writer leaks
            uff.write_sets(pyuff.prepare_58(binary=int(binary), **fields), mode="add")


def test_uff_records_placed_by_direction_with_sign(tmp_path: Path) -> None:
    from lobes.io.measured import read_measured_file

    f = np.arange(100.0, 400.0, 5.0)
    g = EX.tool_frf(f)
    path = tmp_path / "t.uff"
    # Out of order, and the xy record measured towards −X: its sign is flipped back.
    write_records(path, f, [
        {"rsp_dir": 2, "ref_dir": 1, "data": g[:, 1, 0]},
        {"rsp_dir": -1, "ref_dir": 2, "data": -g[:, 0, 1]},
        {"rsp_dir": 2, "ref_dir": 2, "data": g[:, 1, 1]},
        {"rsp_dir": 1, "ref_dir": 1, "data": g[:, 0, 0]},
        {"rsp_dir": 3, "ref_dir": 3, "data": g[:, 0, 0]},  # z: not a milling-plane term
    ])  # fmt: skip
    frf = read_measured_file(path, "t.uff")
    np.testing.assert_allclose(frf.freq, HZ * f, rtol=1e-15)
    np.testing.assert_array_equal(frf.h, g)


def test_mobility_and_accelerance_to_receptance_exactly() -> None:
    w = np.array([10.0, 20.0, 40.0])
    g = np.array([1 + 2j, -3 + 0.5j, 0.25 - 1j])
    pts = np.array(["a:1", "a:2", "a:3"])
    mob = to_receptance(FrfTerm(w, 1j * w * g, None, "a", pts), "mobility")
    acc = to_receptance(FrfTerm(w, -(w**2) * g, None, "a", pts), "accelerance")
    np.testing.assert_allclose(mob.h, g, rtol=1e-15)
    np.testing.assert_allclose(acc.h, g, rtol=1e-15)


def test_frf_text_cutpro_and_plain_header_and_units(tmp_path: Path) -> None:
    f = np.array([100.0, 150.0, 225.0])
    h = np.array([1e-7 - 2e-8j, 3e-7 - 1e-7j, -2e-7 - 4e-7j])
    cut = tmp_path / "a.frf"
    EX.write_frf(cut, f, h)
    t = read_frf_text(cut)
    np.testing.assert_allclose(t.freq, HZ * f, rtol=1e-15)
    np.testing.assert_allclose(t.h, h, rtol=1e-12)
    assert t.quantity == "receptance"
    plain = tmp_path / "b.frf"
    rows = "\n".join(
        f"{float(HZ * fi)!r}\t{float(v.real * 1e3)!r}\t{float(v.imag * 1e3)!r}"
        for fi, v in zip(f, h, strict=True)
    )
    plain.write_text(f"frequency rad/s real mm/N imag\n{rows}\n")
    u = read_frf_text(plain)
    np.testing.assert_allclose(u.freq, HZ * f, rtol=1e-15)
    np.testing.assert_allclose(u.h, h, rtol=1e-14)


def test_terms_on_different_grids_merge_exactly() -> None:
    # The union grid reproduces each term's own linear interpolation at any frequency.
    rng = np.random.default_rng(3)
    fx = np.sort(rng.uniform(100, 1000, 40))
    fy = np.sort(rng.uniform(50, 900, 55))

    def term(f: np.ndarray) -> FrfTerm:
        h = rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)
        return FrfTerm(f, h, None, "t", np.array([f"t:{i}" for i in range(f.size)]))

    tx, ty = term(fx), term(fy)
    frf = merge_terms({"xx": tx, "yy": ty}, "structure.frf_files")
    assert frf.freq[0] == fx[0]
    assert frf.freq[-1] == fy[-1]
    probe = np.linspace(fx[0], fy[-1], 997)
    g = frf.frf(probe)
    for t, (i, j) in ((tx, (0, 0)), (ty, (1, 1))):
        want = np.interp(probe, t.freq, t.h.real) + 1j * np.interp(probe, t.freq, t.h.imag)
        np.testing.assert_allclose(g[:, i, j], want, rtol=1e-12, atol=1e-14)
    assert not g[:, 0, 1].any()


def test_uff_units_of_dataset_164_when_records_name_none(tmp_path: Path) -> None:
    import pyuff

    from lobes.io.measured import read_measured_file

    f = np.arange(100.0, 400.0, 5.0)
    g = EX.tool_frf(f)
    length, force = 39.37007874015748, 0.22480894309971047  # inch, lbf per m, N
    path = tmp_path / "in.uff"
    units = pyuff.prepare_164(units_code=7, units_description="inch lbf", temp_mode=1,
                              length=length, force=force, temp=1.8, temp_offset=459.67)  # fmt: skip
    pyuff.UFF(str(path)).write_sets(units, mode="add")
    write_records(tmp_path / "rec.uff", f, [
        {"rsp_dir": 1, "ref_dir": 1, "data": g[:, 0, 0] * length / force,
         "ordinate_axis_units_lab": "NONE", "orddenom_axis_units_lab": "NONE"},
        {"rsp_dir": 2, "ref_dir": 2, "data": g[:, 1, 1] * length / force,
         "ordinate_axis_units_lab": "NONE", "orddenom_axis_units_lab": "NONE"},
    ])  # fmt: skip
    path.write_bytes(path.read_bytes() + (tmp_path / "rec.uff").read_bytes())
    frf = read_measured_file(path, "in.uff")
    np.testing.assert_allclose(frf.h[:, 0, 0], g[:, 0, 0], rtol=1e-14)
    np.testing.assert_allclose(frf.h[:, 1, 1], g[:, 1, 1], rtol=1e-14)


@pytest.mark.slow
def test_uff_record_that_does_not_say_what_it_holds_is_warned(tmp_path: Path) -> None:
    """Data type 0 and no unit labels: read as receptance (an accelerance would be wrong by
    ω², silently) with a warning on stderr and in run.json; a quantity given in the config
    or a record that says it is displacement (8) is not warned about."""
    import json

    from typer.testing import CliRunner

    from lobes.cli import app

    f = np.arange(200.0, 3200.0 + 1e-9, 10.0)
    g = EX.tool_frf(f) * 1e-3
    w = HZ * f
    unknown = {"ordinate_spec_data_type": 0, "ordinate_axis_units_lab": "NONE",
               "orddenom_spec_data_type": 0, "orddenom_axis_units_lab": "NONE"}  # fmt: skip
    recs = [{"rsp_dir": d, "ref_dir": d, "data": -(w**2) * g[:, i, i], **unknown}
            for i, d in enumerate((1, 2))]  # fmt: skip
    write_records(tmp_path / "a.uff", f, recs)
    write_records(tmp_path / "g.uff", f, [{"rsp_dir": d, "ref_dir": d, "data": g[:, i, i]}
                                          for i, d in enumerate((1, 2))])  # fmt: skip
    tail = (
        "cutting: {teeth: 3, kt_n_per_mm2: 796, kr: 0.212, radial_immersion: 0.5}\n"
        "sweep: {spindle_speed_rpm: {min: 4000, max: 30000, points: 50}}\n"
    )
    runs = {}
    for name, structure in [
        ("unsaid", "{frf_file: a.uff}"),
        ("said", "{frf_files: {xx: {path: a.uff, quantity: accelerance}, "
                 "yy: {path: a.uff, quantity: accelerance}}}"),
        ("receptance", "{frf_file: g.uff}"),
    ]:  # fmt: skip
        cfg = tmp_path / f"{name}.yaml"
        cfg.write_text(f"structure: {structure}\n{tail}")
        out = tmp_path / name
        r = CliRunner().invoke(app, ["sweep", str(cfg), "--out", str(out), "--quiet"])
        assert r.exit_code == 0, r.output
        runs[name] = (r, json.loads((out / "run.json").read_text())["warnings"])
    r, warned = runs["unsaid"]
    assert len(warned) == 1
    assert warned[0].startswith("a.uff: record 1: the record says neither what it holds")
    assert f"warning: {warned[0]}" in r.stderr
    for name in ("said", "receptance"):
        assert runs[name][1] == []
        assert "says neither" not in runs[name][0].stderr


def _tool_config(tmp_path: Path, structure: str) -> Path:
    text = (MEASURED / "csv.yaml").read_text().replace("  frf_file: tool.csv\n", structure)
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    return cfg


def test_csv_starting_at_0_hz_drops_that_row_with_a_note(tmp_path: Path) -> None:
    """Analyser exports start at 0 Hz: that row goes, the rest gives the boundary of the file
    without it, and the note is printed (problem notes, stdout)."""
    from typer.testing import CliRunner

    from lobes.cli import app

    lines = (MEASURED / "tool.csv").read_text().splitlines()
    dc = "0.0," + ",".join(["1e-7", "0.0"] * 4)
    (tmp_path / "tool.csv").write_text("\n".join([lines[0], dc, *lines[1:]]) + "\n")
    cfg = _tool_config(tmp_path, "  frf_file: tool.csv\n")
    b, w = _boundary(cfg)
    ref_b, ref_w = _boundary(MEASURED / "csv.yaml")
    np.testing.assert_array_equal(b, ref_b)
    np.testing.assert_array_equal(w, ref_w)
    c, base = load_config(cfg)
    (note,) = build_problem(c, base).notes
    assert "tool.csv:2: the 0 Hz row is dropped" in note
    r = CliRunner().invoke(app, ["sweep", str(cfg), "--out", str(tmp_path / "o"), "-q"])
    assert r.exit_code == 0, r.output
    assert "tool.csv:2: the 0 Hz row is dropped" in r.output


G0 = 9.80665  # standard gravity [m/s²]


@pytest.mark.parametrize(
    ("quantity", "unit"),
    [("receptance", "m/N"), ("mobility", "(m/s)/N"), ("accelerance", "(m/s²)/N"),
     ("accelerance", "g/N"), (None, "g/N"), ("accelerance", None)],
)  # fmt: skip
def test_per_term_csv_in_any_quantity_and_unit(
    tmp_path: Path, quantity: str | None, unit: str | None
) -> None:
    """Each term as its own CSV (frequency_hz, re, im), from 0 Hz as an analyser exports it,
    as receptance, mobility iωG or accelerance −ω²G in m/s² or g per newton: the same
    receptance as the all-terms CSV (exact division by iω, −ω²; g = 9.80665 m/s²)."""
    f = np.concatenate([[0.0], np.arange(200.0, 3200.0 + 1e-9, 10.0)])
    w = HZ * f
    g = EX.tool_frf(np.maximum(f, 1.0))
    kind = quantity or "accelerance"
    scale = {"receptance": 1 + 0j * w, "mobility": 1j * w, "accelerance": -(w**2) + 0j}[kind]
    if unit == "g/N":
        scale = scale / G0
    structure = "  frf_files:\n"
    for term, (i, j) in {"xx": (0, 0), "yy": (1, 1), "xy": (0, 1), "yx": (1, 0)}.items():
        v = g[:, i, j] * scale
        rows = "".join(f"{a:.17g},{b.real:.17g},{b.imag:.17g}\n" for a, b in zip(f, v, strict=True))
        (tmp_path / f"{term}.csv").write_text("frequency_hz,re,im\n" + rows)
        spec = [f"path: {term}.csv"]
        spec += [f"quantity: {quantity}"] if quantity else []
        spec += [f"unit: '{unit}'"] if unit else []
        structure += f"    {term}: {{{', '.join(spec)}}}\n"
    cfg = _tool_config(tmp_path, structure)
    c, base = load_config(cfg)
    problem = build_problem(c, base)
    s = problem.cases[0].structure
    assert isinstance(s, MeasuredFRF)
    assert s.freq[0] == 200 * HZ  # the 0 Hz point is dropped
    np.testing.assert_allclose(s.h, EX.tool_frf(s.freq / HZ), rtol=1e-12)
    assert len(problem.notes) == 4
    assert all("0 Hz point is dropped" in n for n in problem.notes)


def test_accelerance_uff_from_0_hz_drops_that_point(tmp_path: Path) -> None:
    """A UFF accelerance from 0 Hz (where it has no receptance): the point goes with a note,
    the rest is divided by −ω² exactly."""
    f = np.concatenate([[0.0], np.arange(200.0, 3200.0 + 1e-9, 10.0)])
    w = HZ * f
    g = EX.tool_frf(np.maximum(f, 1.0))
    acc = {"ordinate_spec_data_type": 12, "ordinate_axis_units_lab": "m/s^2"}
    write_records(tmp_path / "a.uff", f, [
        {"rsp_dir": 1, "ref_dir": 1, "data": -(w**2) * g[:, 0, 0], **acc},
        {"rsp_dir": 2, "ref_dir": 2, "data": -(w**2) * g[:, 1, 1], **acc},
    ])  # fmt: skip
    cfg = _tool_config(tmp_path, "  frf_file: a.uff\n")
    c, base = load_config(cfg)
    problem = build_problem(c, base)
    s = problem.cases[0].structure
    assert isinstance(s, MeasuredFRF)
    assert s.freq[0] == 200 * HZ
    np.testing.assert_allclose(s.h[:, 0, 0], g[1:, 0, 0], rtol=1e-12)
    assert len(problem.notes) == 2
    assert "a.uff: record 1" in problem.notes[0]
    assert "0 Hz point is dropped" in problem.notes[0]
