"""A fitted modal model of a measured FRF: vector fitting (Gustavsen & Semlyen
(1999)) recovers known poles, its state space is its FRF, and on a tap test with 1% noise its
SDM boundary is that of the true modes within 3%."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_measured_formats import EX, MEASURED
from typer.testing import CliRunner

from lobes.cli import app
from lobes.cutting import Cutting
from lobes.errors import InputError
from lobes.fit import fit_structure, vector_fit
from lobes.stability.sdm import Discretization, sdm_boundary
from lobes.structures import MeasuredFRF, ModalStructure, Mode, StateSpace
from lobes.units import HZ, RPM

F = np.arange(200.0, 3200.0 + 1e-9, 2.0)
W = HZ * F


def _true_state_space() -> StateSpace:
    """The example tool point exactly: modal state space turned by the 5° of its axes."""
    modal = ModalStructure(
        tuple(Mode(fn * HZ, z, k) for fn, z, k in EX.MODES_X),
        tuple(Mode(fn * HZ, z, k) for fn, z, k in EX.MODES_Y),
    ).state_space()
    t = np.deg2rad(EX.TILT_DEG)
    rot = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    return StateSpace(modal.a, modal.b @ rot.T, rot @ modal.c)


def test_true_state_space_is_the_example_frf() -> None:
    np.testing.assert_allclose(_true_state_space().frf(W), EX.tool_frf(F), rtol=1e-10)


def test_vector_fit_recovers_known_poles_and_residues() -> None:
    # Closed form: 1/(k(1 − r² + 2iζr)) has poles −ζωn ± iωn√(1−ζ²), residue ωn²/(k·2iωd).
    modes = [(610.0, 0.035, 3.2e7), (1420.0, 0.018, 1.1e7)]
    g = sum(Mode(fn * HZ, z, k).receptance(W) for fn, z, k in modes)
    poles, res = vector_fit(W, g, 2)
    order = np.argsort(poles.imag)
    for (fn, z, k), p, r in zip(modes, poles[order], res[order], strict=True):
        wn = fn * HZ
        wd = wn * np.sqrt(1 - z**2)
        assert p == pytest.approx(-z * wn + 1j * wd, rel=1e-10)
        assert r == pytest.approx(wn**2 / (k * 2j * wd), rel=1e-9)


def test_fitted_state_space_is_the_fitted_frf() -> None:
    frf = MeasuredFRF(W, EX.tool_frf(F))
    fitted = fit_structure(frf, "auto", 0.1, "structure.fit")
    assert len(fitted.terms) == 4
    np.testing.assert_allclose(fitted.state_space().frf(W), fitted.frf(W), rtol=1e-9)
    # Noise-free modal data: 4 pole pairs (2 modes per axis, mixed by the tilt), to rounding.
    np.testing.assert_allclose(np.sort(fitted.natural_freqs()) / HZ, [610, 650, 1420, 1510],
                               rtol=1e-8)  # fmt: skip
    assert max(t.misfit_band for t in fitted.terms) < 1e-9


def _noisy(seed: int) -> MeasuredFRF:
    rng = np.random.default_rng(seed)
    g = EX.tool_frf(F)
    g = g * (1 + 0.01 * (rng.standard_normal(g.shape) + 1j * rng.standard_normal(g.shape)))
    return MeasuredFRF(W, g)


@pytest.mark.slow
def test_fit_of_noisy_tap_test_gives_the_true_sdm_boundary() -> None:
    fitted = fit_structure(_noisy(20261215), "auto", 0.1, "structure.fit")
    for t in fitted.terms:
        # Direct terms: the 1% noise, not more, not less; cross terms are judged on the
        # direct terms' scale, so their (relative) 1% noise counts less.
        assert (0.005 if t.term in ("xx", "yy") else 0.0) < t.misfit < 0.05
        assert 0.005 < t.misfit_band < 0.03
    cut = Cutting(teeth=3, kt=796e6, kr=0.212, radial_immersion=0.5, milling="down")
    speeds = np.linspace(9000, 27000, 7) * RPM
    sdm = Discretization(steps=30)
    true = sdm_boundary(_true_state_space(), cut, speeds, 30e-3, sdm).depth_limit
    fit = sdm_boundary(fitted.state_space(), cut, speeds, 30e-3, sdm).depth_limit
    assert np.isfinite(true).all()
    np.testing.assert_allclose(fit, true, rtol=0.03)


def test_too_few_modes_is_refused() -> None:
    with pytest.raises(InputError, match=r"xx: the fit misses the measured FRF by .* tolerance"):
        fit_structure(_noisy(1), 1, 0.1, "structure.fit")


def test_fitted_config_reports_and_refuses_through_the_cli(tmp_path: Path) -> None:
    text = (MEASURED / "fit.yaml").read_text()
    cfg = tmp_path / "fit.yaml"
    cfg.write_text(text.replace("path: tool_accel", f"path: {MEASURED}/tool_accel"))
    r = CliRunner().invoke(app, ["check", str(cfg)])
    assert r.exit_code == 0, r.output
    for term in ("xx", "yy", "xy", "yx"):
        assert f"structure.fit: {term}: 4 mode(s)" in r.output
    bad = tmp_path / "bad.yaml"
    bad.write_text(cfg.read_text().replace("fit: {modes: auto}", "fit: {modes: 1}"))
    r = CliRunner().invoke(app, ["check", str(bad)])
    assert r.exit_code == 2
    assert r.output.startswith("error: ")
    assert ": structure.fit: xx: the fit misses" in r.output


@pytest.mark.slow
def test_verify_runs_on_the_fitted_model(tmp_path: Path) -> None:
    r = CliRunner().invoke(app, ["verify", str(MEASURED / "fit.yaml"), "--spindle-speed-rpm",
                                 "20000", "--depth-mm", "0.5", "--revolutions", "12",
                                 "--out", str(tmp_path)])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "verdict: stable" in r.output
    assert (tmp_path / "verify.csv").exists()


@pytest.mark.slow
def test_frf_command_overlays_measured_and_fitted(tmp_path: Path) -> None:
    r = CliRunner().invoke(app, ["frf", str(MEASURED / "fit.yaml"), "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    rows = (tmp_path / "frf.csv").read_text().splitlines()[1:]
    kinds = [row.split(",")[0] for row in rows]
    assert kinds.count("measured") == kinds.count("fitted") == len(rows) // 2
    # Noise-free data: the fitted model is the exact FRF, the measured one its linear
    # interpolation between 2 Hz points (1.5e-3 of the largest value apart, at the peaks).
    a = np.array([[float(v) for v in row.split(",")[3:]] for row in rows])
    half = len(rows) // 2
    np.testing.assert_allclose(a[half:], a[:half], rtol=0, atol=3e-3 * np.abs(a).max())


@pytest.mark.slow
def test_fit_error_per_term_goes_to_stdout_and_run_json(tmp_path: Path) -> None:
    import json

    r = CliRunner().invoke(
        app, ["sweep", str(MEASURED / "fit_tap_test.yaml"), "--out", str(tmp_path), "--quiet"]
    )
    assert r.exit_code == 0, r.output
    for term in ("xx", "yy", "xy", "yx"):
        assert f"structure.fit: {term}: " in r.stdout
        assert f"structure.fit: {term}: " not in r.stderr
    notes = json.loads((tmp_path / "run.json").read_text())["notes"]
    assert [n.split(":")[1].strip() for n in notes] == ["xx", "yy", "xy", "yx"]
    assert all("misfit" in n for n in notes)


def test_a_zero_term_is_not_fitted_and_says_so(tmp_path: Path) -> None:
    # A rigid direction (xx all zero): its misfit was 0/0, `modes: auto` then found no count
    # within the noise floor (StopIteration) and a given count reported "nan%".
    g = EX.tool_frf(F[::5])
    rows = "".join(
        f"{f:g},0,0,{v.real:.9g},{v.imag:.9g}\n" for f, v in zip(F[::5], g[:, 1, 1], strict=True)
    )
    (tmp_path / "t.csv").write_text("frequency_hz,xx_re,xx_im,yy_re,yy_im\n" + rows)
    for modes in ("auto", "4"):
        cfg = tmp_path / "c.yaml"
        cfg.write_text(
            f"structure: {{frf_file: t.csv, fit: {{modes: {modes}}}}}\n"
            "cutting: {teeth: 3, kt_n_per_mm2: 796, kr: 0.212, radial_immersion: 0.5}\n"
            "sweep: {spindle_speed_rpm: {min: 4000, max: 30000, points: 50}}\n"
        )
        r = CliRunner().invoke(app, ["check", str(cfg)])
        assert r.exit_code == 0, r.output
        assert "structure.fit: xx: the measured term is zero: nothing to fit" in r.stdout
        assert "structure.fit: yy: " in r.stdout
        assert "nan%" not in r.output
    frf = MeasuredFRF(W, np.zeros((W.size, 2, 2), dtype=complex))
    with pytest.raises(InputError, match=r"structure\.fit: every measured term is zero"):
        fit_structure(frf, "auto", 0.1, "structure.fit")
    fitted = fit_structure(MeasuredFRF(HZ * F[::5], g * [[0, 0], [0, 1]]), "auto", 0.1, "fit")
    assert not np.any(fitted.frf(W)[:, 0, 0])
