"""Multi-frequency lobes (Budak & Altintas 1998; Merdol & Altintas 2004), docs/theory.md §5–§6.

References: the converged SDM depths of ``benchmarks/results/accuracy_reference.json``
(written by ``benchmarks/accuracy.py --update-reference``: SemiDiscretization(320) with
Richardson, brentq 1e-7), and SDM computed here with :func:`lobes.stability.sdm.sdm_boundary`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import BASE_CONFIG
from typer.testing import CliRunner

import lobes
from lobes.cli import app
from lobes.cutting import Cutting, time_varying_directional_matrix
from lobes.stability.methods import MultiFrequency, SemiDiscretization, ZeroOrder, method_named
from lobes.stability.multi_frequency import (
    HARMONICS_TOLERANCE,
    FrfTable,
    directional_harmonics,
    multi_frequency_boundary,
    speed_consistent_multi_frequency,
)
from lobes.stability.sdm import Discretization, sdm_boundary
from lobes.stability.zoa import lobe_boundary, zoa_lobes
from lobes.structures import ModalStructure, Mode
from lobes.units import HZ, RPM

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = json.loads((ROOT / "benchmarks/results/accuracy_reference.json").read_text())


@pytest.mark.parametrize(
    ("teeth", "immersion", "kr", "milling"),
    [(2, 0.05, 1 / 3, "down"), (3, 0.5, 0.3, "up"), (4, 1.0, 0.212, "down"), (5, 0.23, 0.6, "up")],
)
def test_harmonics_are_the_fourier_coefficients_of_a_t(
    teeth: int, immersion: float, kr: float, milling: str
) -> None:
    cut = Cutting(teeth, 6e8, kr, immersion, milling)  # type: ignore[arg-type]
    a = directional_harmonics(cut, 4)
    # A_0 is the Altintas–Budak average (N/2π)[α].
    np.testing.assert_allclose(a[4], teeth / (2 * np.pi) * cut.alpha, atol=1e-14)
    # Every harmonic against the FFT of the summed A(t) over one tooth period (midpoint
    # samples: the jumps at entry and exit cost O(1/M) in the FFT's coefficients).
    m = 1 << 15
    psi = (np.arange(m) + 0.5) / m * 2 * np.pi / teeth
    phi = psi[:, None] + 2 * np.pi * np.arange(teeth) / teeth
    a_t = time_varying_directional_matrix(phi, *cut.angles, cut.kr).sum(axis=1)
    fft = np.fft.fft(a_t, axis=0) / m
    for r in range(-4, 5):
        shift = np.exp(-1j * np.pi * r / m)  # the half-sample offset
        np.testing.assert_allclose(a[r + 4], fft[r % m] * shift, atol=2e-4)
    # A(t) is real: A_{−r} = conj(A_r).
    np.testing.assert_allclose(a[::-1], a.conj(), atol=1e-14)


def test_no_harmonics_is_the_zero_order_solution(one_dof: ModalStructure) -> None:
    """H = 0 leaves M = (N/2π)[α]G: ZOA's roots, found per speed instead of per lobe."""
    cut = Cutting(2, 6e8, 1 / 3, 0.05, "down")
    w = np.linspace(600, 1600, 20000) * HZ
    speeds = np.linspace(5000, 25000, 41) * RPM
    zoa = lobe_boundary(zoa_lobes(one_dof.frf(w), w, cut, 30), speeds)
    mf = multi_frequency_boundary(FrfTable.of(one_dof.frf, w, w[-1]), cut, speeds, (w[0], w[-1]), 0)
    assert mf.kind is not None
    assert set(mf.kind) == {"hopf"}
    # ZOA interpolates 1/b along each lobe between grid frequencies; that is the difference.
    np.testing.assert_allclose(mf.depth_limit, zoa.depth_limit, rtol=1e-3)
    np.testing.assert_allclose(mf.chatter_freq, zoa.chatter_freq, rtol=1e-4)


def test_inverse_iteration_finds_the_eigenvector_of_each_root() -> None:
    from lobes.stability.multi_frequency_scan import _eigenvector

    rng = np.random.default_rng(3)
    blk = rng.standard_normal((40, 21, 21)) + 1j * rng.standard_normal((40, 21, 21))
    val, vec = np.linalg.eig(blk)
    pick = rng.integers(0, 21, 40)
    mu = val[np.arange(40), pick]
    got = _eigenvector(blk, mu)
    ref = vec[np.arange(40), :, pick]
    # the same direction: |<ref, got>| = 1 for unit vectors, and blk·v = μ v
    overlap = np.abs(np.einsum("ni,ni->n", ref.conj(), got))
    np.testing.assert_allclose(overlap, 1.0, atol=1e-8)
    residual = np.einsum("nij,nj->ni", blk, got) - mu[:, None] * got
    assert np.abs(residual).max() < 1e-9 * np.abs(blk).max()


def test_one_flexible_direction_gives_the_full_solution(
    one_dof: ModalStructure, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A tool flexible in x only is solved on the x rows alone (half the matrix); forcing
    both directions gives the same limits, kinds and chatter frequencies."""
    import lobes.stability.multi_frequency_scan as mf

    cut = Cutting(2, 6e8, 1 / 3, 0.05, "down")
    w = np.linspace(600, 1600, 4000) * HZ
    speeds = np.linspace(5000, 25000, 23) * RPM
    table = FrfTable.of(one_dof.frf, w, 3 * w[-1])
    assert mf._flexible(table).tolist() == [0]
    reduced = multi_frequency_boundary(table, cut, speeds, (w[0], w[-1]), 4)
    monkeypatch.setattr(mf, "_flexible", lambda t: np.array([0, 1]))
    full = multi_frequency_boundary(table, cut, speeds, (w[0], w[-1]), 4)
    np.testing.assert_allclose(reduced.depth_limit, full.depth_limit, rtol=1e-9)
    np.testing.assert_allclose(reduced.chatter_freq, full.chatter_freq, rtol=1e-9)
    assert reduced.kind is not None
    assert full.kind is not None
    assert reduced.kind.tolist() == full.kind.tolist()
    assert {"hopf", "flip"} <= set(full.kind.tolist())


@pytest.mark.slow
def test_speed_consistent_boundary_follows_a_moving_mode() -> None:
    """A tool whose mode moves with rotor speed (922 Hz at rest, −8% at 25000 rpm, as a
    spindle's would): the speed-consistent boundary from refined nodes against the
    per-speed solution at rotor speed = spindle speed, and refinement with tolerance 0
    against every node (docs/theory.md §5)."""
    cut = Cutting(2, 6e8, 1 / 3, 0.05, "down")
    w = np.linspace(600, 1600, 3000) * HZ
    grid = np.linspace(5000, 25000, 61) * RPM
    nodes = np.linspace(grid[0], grid[-1], 33)
    top = 3 * w[-1]

    def tool(speed: float) -> ModalStructure:
        fn = 922 * (1 - 0.08 * speed / (25000 * RPM))
        return ModalStructure(modes_x=(Mode(fn * HZ, 0.011, 1.34005e6),))

    solved: list[int] = []

    def tables(speeds: np.ndarray, harmonics: int = 4) -> list[FrfTable]:
        solved.extend([1] * speeds.size)
        return [FrfTable.of(tool(float(v)).frf, w, top) for v in speeds]

    args = (nodes, cut, grid, (w[0], w[-1]), 4)
    every, _ = speed_consistent_multi_frequency(tables, *args, tolerance=None)
    assert len(solved) == nodes.size
    zero, _ = speed_consistent_multi_frequency(tables, *args, refine=0.0, tolerance=None)
    np.testing.assert_array_equal(zero.depth_limit, every.depth_limit)
    solved.clear()
    refined, _ = speed_consistent_multi_frequency(tables, *args, refine=0.02, tolerance=None)
    assert len(solved) < nodes.size
    assert refined.kind is not None
    for i in (0, 13, 30, 47, 60):
        (exact,) = tables(grid[i : i + 1])
        b = multi_frequency_boundary(exact, cut, grid[i : i + 1], (w[0], w[-1]), 4)
        assert refined.depth_limit[i] == pytest.approx(b.depth_limit[0], rel=1e-2)
        assert b.kind is not None
        assert refined.kind[i] == b.kind[0]


@pytest.mark.parametrize(
    ("rpm", "kind"),
    [(6000, "hopf"), (9000, "hopf"), (12000, "hopf"), (15000, "flip"), (18000, "flip"),
     (21000, "hopf"), (24000, "hopf")],
)  # fmt: skip
def test_low_immersion_within_3_percent_of_converged_sdm(rpm: int, kind: str) -> None:
    """benchmarks/ACCURACY.md's a_e/D = 0.05 points, where ZOA is off by 1.4–283%."""
    cfg, folder = lobes.load_config(ROOT / "configs/benchmark_1dof_ae005.yaml")
    problem = lobes.build_problem(cfg, folder)
    problem = problem.with_(spindle_speed=np.array([rpm * RPM]))
    (case,) = MultiFrequency().solve(problem)
    b = case.boundary
    ref = REFERENCE["depth_m"][f"1dof_ae005@{rpm}rpm"]
    assert abs(b.depth_limit[0] / ref - 1) < 0.03
    assert b.kind is not None
    assert b.kind[0] == kind
    if kind == "flip":  # period doubling: chatter at half a tooth frequency (mod ωT)
        wt = 2 * rpm * RPM
        assert (b.chatter_freq[0] / wt) % 1 == pytest.approx(0.5, abs=1e-9)


def test_pruned_refinement_gives_the_boundary_of_every_crossing(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Only the crossings whose bracket ends could beat the best root at their speed are
    refined (multi_frequency_scan._PRUNE): on the Qiao & Tang (2020) spindle, where a speed
    has ~180 crossings, the boundary equals the one from refining them all, bit for bit."""
    import lobes.stability.multi_frequency_scan as mf

    cfg, folder = lobes.load_config(ROOT / "configs/qiao2020_amb_spindle.yaml")
    problem = lobes.build_problem(cfg, folder)
    spindle = problem.spindle
    assert spindle is not None
    w = problem.chatter_freq
    speeds = np.array([1500.0, 4000.0, 9000.0]) * RPM
    cut = Cutting(4, problem.cutting.kt, problem.cutting.kr, 0.3, "down")
    (_, ctrl), *_ = problem.controllers
    table = FrfTable.of(
        lambda om: spindle.tool_frf(ctrl, om, 0.0)[0], w, w[-1] + 4 * 4 * speeds[-1]
    )
    refined: list[int] = []
    refine = mf._refine

    def counted(eigs: object, tooth: np.ndarray, *bracket: np.ndarray) -> object:
        refined.append(tooth.size)
        return refine(eigs, tooth, *bracket)

    monkeypatch.setattr(mf, "_refine", counted)
    pruned = multi_frequency_boundary(table, cut, speeds, (w[0], w[-1]), 4)
    n_pruned = sum(refined)
    monkeypatch.setattr(mf, "_PRUNE", 0.0)
    every = multi_frequency_boundary(table, cut, speeds, (w[0], w[-1]), 4)
    assert n_pruned < (sum(refined) - n_pruned) / 3  # most crossings were never refined
    np.testing.assert_array_equal(pruned.depth_limit, every.depth_limit)
    np.testing.assert_array_equal(pruned.chatter_freq, every.chatter_freq)
    assert pruned.kind is not None
    assert every.kind is not None
    assert pruned.kind.tolist() == every.kind.tolist()
    assert np.isfinite(every.depth_limit).all()


@pytest.mark.slow
def test_amb_spindle_within_1_percent_of_sdm() -> None:
    """Qiao & Tang (2020) spindle, rotor at rest: the config's slotting (where A(t) of four
    teeth is constant, so every harmonic but A_0 vanishes) against the converged SDM of
    accuracy_reference.json, and 30% immersion against SDM computed here."""
    cfg, folder = lobes.load_config(ROOT / "configs/qiao2020_amb_spindle.yaml")
    problem = lobes.build_problem(cfg, folder)
    spindle = problem.spindle
    assert spindle is not None
    w = problem.chatter_freq
    speeds = np.array([2000.0, 6000.0, 12000.0])
    for name, ctrl in problem.controllers:
        table = FrfTable.of(
            lambda om, c=ctrl: spindle.tool_frf(c, om, 0.0)[0], w, w[-1] + 3 * 4 * 12000 * RPM
        )
        slot = multi_frequency_boundary(table, problem.cutting, speeds * RPM, (w[0], w[-1]), 2)
        key = "amb_" + name.replace(" ", "_")
        ref = [REFERENCE["depth_m"][f"{key}@{s:g}rpm"] for s in speeds]
        np.testing.assert_allclose(slot.depth_limit, ref, rtol=0.01)
        cut = Cutting(4, problem.cutting.kt, problem.cutting.kr, 0.3, "down")
        part = multi_frequency_boundary(table, cut, speeds * RPM, (w[0], w[-1]), 3)
        sdm = sdm_boundary(spindle.state_space(ctrl, 0.0), cut, speeds * RPM, 20e-3,
                           Discretization(160))  # fmt: skip
        np.testing.assert_allclose(part.depth_limit, sdm.depth_limit, rtol=0.01)
        assert part.kind is not None
        assert list(part.kind) == list(sdm.kind)


def test_measured_frf_runs_where_sdm_cannot() -> None:
    cfg, folder = lobes.load_config(ROOT / "configs/two_direction_frf.yaml")
    problem = lobes.build_problem(cfg, folder)
    problem = problem.with_(spindle_speed=np.linspace(8000, 30000, 12) * RPM)
    result = lobes.run_sweep(problem, method=MultiFrequency(harmonics=2))
    b = result.cases[0].boundary
    assert result.method == "multi_frequency"
    assert np.isfinite(b.depth_limit).all()
    assert (b.depth_limit > 0).all()
    assert b.kind is not None
    assert set(b.kind) <= {"hopf", "flip"}
    # Half immersion, three teeth: the harmonics move the limit, but not far from ZOA's.
    zoa = lobes.run_sweep(problem, method=ZeroOrder(40)).cases[0].boundary
    assert np.all(np.abs(b.depth_limit / zoa.depth_limit - 1) < 0.5)


@pytest.mark.slow
def test_harmonics_are_raised_until_the_limit_is_within_tolerance_of_sdm() -> None:
    """At 5000 rpm ten harmonics fall short of the mirror −ωc (2·922 Hz/167 Hz ≈ 11) and the
    limit is 4% off the converged SDM (320 steps, Richardson: Insperger & Stépán 2004); the
    convergence check raises H there and wherever H and 1.5 H differ by more than the 0.5%
    tolerance, which brings 5000 rpm within it, and every other speed of the grid, checked
    or not, within the error that difference allows (up to 1.3×, converged_boundary)."""
    cfg, folder = lobes.load_config(ROOT / "configs/benchmark_1dof_ae005.yaml")
    problem = lobes.build_problem(cfg, folder)
    problem = problem.with_(spindle_speed=np.linspace(5000, 9000, 21) * RPM)
    fixed = MultiFrequency(tolerance=None).solve(problem)[0]
    (case,) = MultiFrequency().solve(problem)
    (sdm,) = SemiDiscretization(320).solve(problem)
    ref = sdm.boundary.depth_limit
    assert abs(fixed.boundary.depth_limit[0] / ref[0] - 1) > 0.03  # H = 10 alone: 4% off
    b, check = case.boundary, case.harmonics
    assert b.harmonics is not None
    assert check is not None
    assert b.harmonics[0] > 10  # raised where the harmonics missed the mirror
    assert (b.harmonics == 10).sum() > b.harmonics.size / 3  # and only where needed
    assert check.checked.sum() < b.harmonics.size  # the check ran on a subset
    assert not check.unconverged.any()
    assert abs(b.depth_limit[0] / ref[0] - 1) < HARMONICS_TOLERANCE
    np.testing.assert_allclose(b.depth_limit, ref, rtol=1.3 * HARMONICS_TOLERANCE)
    assert case.warnings == ()
    line = lobes.run_sweep(problem, method=MultiFrequency()).summary()[0]
    assert "harmonics 15 at 5000" in line
    assert "checked against 1.5×" in line


def test_warns_where_the_check_fails_at_the_cap() -> None:
    """Capped at 6 harmonics (from 4), 5000 rpm cannot converge: the limit is the one with
    6 and the warning says it is not confirmed."""
    cfg, folder = lobes.load_config(ROOT / "configs/benchmark_1dof_ae005.yaml")
    problem = lobes.build_problem(cfg, folder)
    low = problem.with_(spindle_speed=np.array([5000.0, 5100.0]) * RPM)
    (case,) = MultiFrequency(4, max_harmonics=6).solve(low)
    assert case.harmonics is not None
    assert case.harmonics.unconverged.all()
    assert case.boundary.harmonics is not None
    assert case.boundary.harmonics.tolist() == [6, 6]
    (warning,) = case.warnings
    assert "have not converged at 6 harmonics" in warning
    assert "5000–5100 rpm" in warning


def test_method_named_and_settings() -> None:
    m = method_named("multi_frequency", lobes.SweepSettings(harmonics=7))
    assert isinstance(m, MultiFrequency)
    assert m.harmonics == 7
    assert m.name == "multi_frequency"


def _config(tmp_path: Path, extra: str) -> Path:
    text = BASE_CONFIG.replace("  lobes: 12\n", "  lobes: 12\n" + extra)
    text = text.replace("points: 400}", "points: 40}")
    path = tmp_path / "c.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("harmonics", ["0", "-1", "41", "1000000", "2.5"])
def test_bad_harmonics_exit_2_one_line(tmp_path: Path, harmonics: str) -> None:
    cfg = _config(tmp_path, f"  method: multi_frequency\n  harmonics: {harmonics}\n")
    r = CliRunner().invoke(app, ["sweep", str(cfg), "--out", str(tmp_path / "o"), "-q"])
    assert r.exit_code == 2, r.output
    lines = r.output.strip().splitlines()
    assert len(lines) == 1
    assert "harmonics" in lines[0], r.output
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_sweep_writes_hopf_flip_labels(tmp_path: Path) -> None:
    cfg = _config(tmp_path, "  method: multi_frequency\n  harmonics: 3\n")
    r = CliRunner().invoke(app, ["sweep", str(cfg), "--out", str(tmp_path / "o"), "-q"])
    assert r.exit_code == 0, r.output
    rows = (tmp_path / "o" / "boundary.csv").read_text().splitlines()
    labels = {row.rsplit(",", 1)[1] for row in rows[1:]}
    assert labels <= {"hopf", "flip", ""}
    assert "hopf" in labels


def test_a_long_multi_frequency_sweep_is_announced() -> None:
    # The cost per speed is measured (config/limits.py MF_SECONDS); a sweep that may run
    # past ten minutes says so before it starts, a small one does not.
    from lobes.config.schema import parse_config

    root = Path(__file__).resolve().parents[1]
    text = (root / "configs" / "qiao2020_amb_spindle.yaml").read_text()
    text = text.replace("method: zoa", "method: multi_frequency")
    big = parse_config(text).size_warnings()
    assert len(big) == 1
    assert "may take" in big[0]
    assert "min" in big[0]
    small = parse_config(text.replace("points: 2000}", "points: 20}")).size_warnings()
    assert small == []


@pytest.mark.parametrize(("teeth", "immersion", "milling"), [(2, 1.0, "down"), (3, 0.4, "up")])
def test_helix_harmonics_are_the_fourier_coefficients_of_the_depth_average(
    teeth: int, immersion: float, milling: str
) -> None:
    # The depth-averaged matrix of the SDM's helix (lobes.engagement), sampled over a tooth
    # period and transformed, against the closed-form factor on each harmonic.
    from lobes.engagement import tooth_matrices

    beta, depth, dia = 0.6, 3e-3, 0.012
    cut = Cutting(teeth, 6e8, 0.3, immersion, milling, tool_diameter=dia, helix_angle=beta)  # type: ignore[arg-type]
    psi_b = 2 * depth * np.tan(beta) / dia
    a = directional_harmonics(cut, 4, depth)
    m = 1 << 14
    theta = (np.arange(m) + 0.5) / m * 2 * np.pi / teeth
    phi = theta[:, None] + 2 * np.pi * np.arange(teeth) / teeth
    a_t = tooth_matrices(phi, *cut.angles, cut.kr, psi_b).sum(axis=1)
    fft = np.fft.fft(a_t, axis=0) / m
    for r in range(-4, 5):
        shift = np.exp(-1j * np.pi * r / m)
        np.testing.assert_allclose(a[r + 4], fft[r % m] * shift, atol=1e-6)


@pytest.mark.slow
def test_helix_multi_frequency_agrees_with_the_helix_sdm() -> None:
    # Two independent routes to the helix: harmonics scaled by the closed-form depth
    # average and a fixed point in the depth, against the time-varying matrix integrated
    # over the depth in the SDM's steps. The helix moves these limits by up to 1.5%.
    tool = ModalStructure(modes_x=(Mode(922 * HZ, 0.011, 1.34005e6),))
    speeds = np.array([5200.0, 9000.0, 13500.0, 21000.0]) * RPM
    w = np.linspace(600, 1600, 4000) * HZ
    cut = Cutting(2, 6e8, 1 / 3, 1.0, "down", tool_diameter=0.016, helix_angle=0.5)
    problem = lobes.Problem.single(tool, cut, speeds, w)
    mf = lobes.run_sweep(problem, method="multi_frequency").cases[0].boundary
    sdm = sdm_boundary(tool.state_space(), cut, speeds, 10e-3, Discretization(160))
    np.testing.assert_allclose(mf.depth_limit, sdm.depth_limit, rtol=1e-3)
    assert list(mf.kind) == list(sdm.kind)
    straight = (
        lobes.run_sweep(
            lobes.Problem.single(tool, Cutting(2, 6e8, 1 / 3, 1.0, "down"), speeds, w),
            method="multi_frequency",
        )
        .cases[0]
        .boundary
    )
    assert np.max(np.abs(mf.depth_limit / straight.depth_limit - 1)) > 0.01
