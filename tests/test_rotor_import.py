"""Rotors designed in another FE code: the modal rotor file and the ROSS route.

References: lobes's own FE model of configs/qiao2020_flexible.yaml, exported to the modal file
and read back (the same loop to round-off), and the same rotor built in ROSS (Timoshenko
elements of its own) where the `ross` extra is installed.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from lobes.amb.flexible import reduce
from lobes.amb.modal_rotor import ModalRotor, modal_rotor_from
from lobes.amb.ross import (
    free_free_whirl,
    from_ross,
    ross_free_free_whirl,
    shaft_from_matrices,
    to_ross,
)
from lobes.amb.shaft import Disk, Material, Section, build_shaft
from lobes.cli import app
from lobes.config.build import analysis_band, build_flexible_rotor, build_problem
from lobes.config.load import load_config, parse_config
from lobes.io.files import write_modal_file
from lobes.sim.amb_loop import SimulationSettings, run_simulation
from lobes.stability.sweep import run_sweep

FLEXIBLE = Path(__file__).resolve().parents[1] / "configs" / "qiao2020_flexible.yaml"
RPM = 2 * np.pi / 60
NAMES = {
    "bearing A": "bearing_a",
    "bearing B": "bearing_b",
    "sensor A": "sensor_a",
    "sensor B": "sensor_b",
    "tool": "tool",
}
runner = CliRunner()


def _modal_config_text() -> str:
    """configs/qiao2020_flexible.yaml with its rotor given as `modal_file: rotor.yaml`."""
    text = FLEXIBLE.read_text()
    new, n = re.subn(
        r"    rotor:\n(?:      .*\n)+", "    rotor:\n      modal_file: rotor.yaml\n", text
    )
    assert n == 1
    return new


def _export(tmp_path: Path, gyroscopics: bool = True) -> tuple[ModalRotor, Path]:
    cfg, _ = load_config(FLEXIBLE)
    assert cfg.structure.amb_spindle is not None
    rotor, stations = build_flexible_rotor(cfg.structure.amb_spindle, analysis_band(cfg))
    modal = modal_rotor_from(rotor, {NAMES[k]: v for k, v in stations.items()}, gyroscopics)
    write_modal_file(modal, tmp_path / "rotor.yaml")
    config = tmp_path / "modal.yaml"
    config.write_text(_modal_config_text())
    return modal, config


@pytest.fixture(scope="module")
def problems(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("modal")
    _, config = _export(tmp)
    fe = build_problem(load_config(FLEXIBLE)[0], FLEXIBLE.parent)
    cfg, _ = load_config(config)
    return fe, build_problem(cfg, config.parent)


@pytest.mark.slow
def test_modal_file_round_trip_gives_the_fe_loop(problems) -> None:
    fe, modal = problems
    a, b = fe.spindle, modal.spindle
    assert b.rotor.n_coordinates == a.rotor.n_coordinates
    ctrl_a, ctrl_b = fe.controllers[0][1], modal.controllers[0][1]
    w = 2 * np.pi * np.linspace(5.0, 5000.0, 400)
    speeds = np.array([0.0, 15000 * RPM])
    ga, gb = a.tool_frf(ctrl_a, w, speeds), b.tool_frf(ctrl_b, w, speeds)
    assert np.abs(gb - ga).max() <= 1e-9 * np.abs(ga).max()
    for spin in speeds:
        la = np.sort_complex(a.poles(ctrl_a, spin)[0])
        lb = np.sort_complex(b.poles(ctrl_b, spin)[0])
        assert np.abs(lb - la).max() <= 1e-9 * np.abs(la).max()
        ma, mb = a.closed_loop_modes(ctrl_a, spin), b.closed_loop_modes(ctrl_b, spin)
        assert list(mb.whirl) == list(ma.whirl)  # the angular momentum of the modal data
    assert np.allclose(b.rotor.angular_momentum(), a.rotor.angular_momentum(), rtol=0, atol=1e-9)


def test_modal_file_round_trip_simulates_like_the_fe_rotor(problems) -> None:
    fe, modal = problems
    sim = SimulationSettings(
        "startup", 0.01, sample_rate=200e3, rotor_speed=15000 * RPM, switch_on_time=0.0
    )
    a = run_simulation(fe.spindle, dict(fe.controllers), sim)
    b = run_simulation(modal.spindle, dict(modal.controllers), sim)
    for got, want in ((b.displacement, a.displacement), (b.tool, a.tool), (b.current, a.current)):
        assert np.abs(got - want).max() <= 1e-9 * np.abs(want).max()


@pytest.mark.slow
def test_modal_file_round_trip_gives_the_fe_zoa_limit(problems) -> None:
    fe, modal = problems
    ra, rb = run_sweep(fe), run_sweep(modal)
    for ca, cb in zip(ra.cases, rb.cases, strict=True):
        assert ca.absolute is not None
        assert cb.absolute is not None
        assert cb.absolute.depth == pytest.approx(ca.absolute.depth, rel=1e-9)
        finite = np.isfinite(ca.boundary.depth_limit)
        assert np.allclose(
            cb.boundary.depth_limit[finite], ca.boundary.depth_limit[finite], rtol=1e-9, atol=0
        )


@pytest.mark.slow
def test_check_prints_the_modal_rotor(tmp_path) -> None:
    modal, config = _export(tmp_path)
    r = runner.invoke(app, ["check", str(config)])
    assert r.exit_code == 0, r.output
    assert "flexible rotor from rotor.yaml: mass 25.8 kg" in r.output
    assert "with its gyroscopic matrix" in r.output
    rows = r.output.splitlines()
    head = next(k for k, row in enumerate(rows) if "frequency_hz  damping" in row)
    first = rows[head + 1].split()
    assert float(first[1]) == pytest.approx(modal.frequency[0] / HZ, abs=0.06)
    assert "closed loop" in r.output or "rotor modes" in r.output


@pytest.mark.slow
def test_without_gyroscopics_only_the_rigid_rotor_spins(tmp_path) -> None:
    with_g, _ = _export(tmp_path)
    _, config = _export(tmp_path, gyroscopics=False)
    cfg, _ = load_config(config)
    rotor = build_problem(cfg, config.parent).spindle.rotor
    # the rigid block is the rigid rotor's Jz; the bending modes are left without any
    fe = with_g.rigid_rotor()
    assert rotor.rigid_rotor() == fe
    g = rotor.gyroscopic(1.0)
    assert np.array_equal(g[:4, :4], fe.gyroscopic(1.0))
    assert not np.any(g[4:])
    assert not np.any(g[:, 4:])
    assert np.allclose(rotor.stiffness_matrix(), with_g.stiffness_matrix(), rtol=1e-14, atol=0)


@pytest.mark.slow
def test_shapes_given_for_a_modal_mass_are_mass_normalised(tmp_path) -> None:
    modal, config = _export(tmp_path)
    path = tmp_path / "rotor.yaml"
    text = path.read_text()
    # the first mode, scaled by 3 with a modal mass of 9 (and its gyroscopic row and column
    # by 3): the same rotor
    data = yaml.safe_load(text)
    mode = data["modes"][0]
    mode["modal_mass_kg"] = 9.0
    mode["shape"] = {k: 3.0 * v for k, v in mode["shape"].items()}
    g = np.array(data["gyroscopic"])
    g[4:6, :] *= 3.0
    g[:, 4:6] *= 3.0
    data["gyroscopic"] = g.tolist()
    path.write_text(yaml.safe_dump(data))
    cfg, _ = load_config(config)
    rotor = build_problem(cfg, config.parent).spindle.rotor
    assert isinstance(rotor, ModalRotor)
    assert np.allclose(rotor.shape, modal.shape, rtol=1e-14, atol=0)
    assert np.allclose(rotor.gyroscopic(1.0), modal.gyroscopic(1.0), rtol=1e-14, atol=1e-18)


@pytest.mark.parametrize(
    ("edit", "what"),
    [
        (("  mass_kg:", "  mass_kgs:"), r"rigid_body\.mass_kgs: unknown key \(did you mean `mass"),
        (("    tool: 1.69", "    tol: 1.69"), r"modes\[0\]\.shape\.tol: is not one of the stat"),
        (("- frequency_hz: 777", "- frequency_hz: -777"), r"modes\[0\]\.frequency_hz: Input"),
        (("  damping_ratio: 0.005\n", "  damping_ratio: 1.5\n"), r"modes\[0\]\.damping_ratio: Inp"),
        (("format: lobes modal rotor 1", "format: other"), r"format: Input should be 'lobes modal"),
    ],
)  # fmt: skip
def test_bad_modal_file_is_one_line_naming_file_line_and_field(tmp_path, edit, what) -> None:
    _export(tmp_path)
    path = tmp_path / "rotor.yaml"
    text = path.read_text()
    old, new = edit
    assert old in text
    text = text.replace(old, new, 1)
    path.write_text(text)
    r = runner.invoke(app, ["sweep", str(tmp_path / "modal.yaml"), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2
    assert r.output.count("\n") == 1, r.output
    line = next(k for k, row in enumerate(text.splitlines(), 1) if new.strip() in row)
    assert re.search(rf"rotor\.yaml:{line}: {what}", r.output), (line, r.output)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("edit", "where", "what"),
    [
        (
            ("    tool: 1.695430213917211\n", ""),
            r"rotor\.yaml:\d+: modes\[0\]\.shape",
            "has no value at station 'tool'",
        ),
        (
            "gyroscopic",
            r"rotor\.yaml:\d+: gyroscopic\[5\]\[38\]",
            "must be −gyroscopic[38][5] (the matrix is skew-symmetric)",
        ),
        (
            ("  tool: 0.3\n", "  tool: 0.31\n"),
            r"structure\.amb_spindle\.tool_position_m",
            "tool: position 0.3 m is not a station",
        ),
    ],
)
def test_inconsistent_modal_file_is_refused(tmp_path, edit, where, what) -> None:
    _export(tmp_path)
    path = tmp_path / "rotor.yaml"
    text = path.read_text()
    if edit == "gyroscopic":  # one entry made symmetric with its mirror
        data = yaml.safe_load(text)
        data["gyroscopic"][5][38] = data["gyroscopic"][38][5] = 1.0
        path.write_text(yaml.safe_dump(data))
    else:
        old, new = edit
        assert old in text
        path.write_text(text.replace(old, new, 1))
    r = runner.invoke(app, ["check", str(tmp_path / "modal.yaml")])
    assert r.exit_code == 2
    assert r.output.count("\n") == 1, r.output
    assert re.search(where, r.output), r.output
    assert what in r.output


def test_modal_file_missing_or_beside_a_rigid_rotor_is_refused(tmp_path) -> None:
    config = tmp_path / "modal.yaml"
    config.write_text(_modal_config_text())
    r = runner.invoke(app, ["check", str(config)])
    assert r.exit_code == 2
    assert "structure.amb_spindle.rotor.modal_file" in r.output
    assert "modal rotor file 'rotor.yaml' not found" in r.output
    text = _modal_config_text().replace(
        "      modal_file: rotor.yaml\n", "      modal_file: rotor.yaml\n      mass_kg: 25.8\n"
    )
    with pytest.raises(Exception, match=r"rotor\.modal_file: give one of"):
        parse_config(text)


# ------------------------------------------------------------------ FE matrices and ROSS

HZ = 2 * np.pi
SECTIONS = [
    Section(-0.16, -0.05, 0.050, 0.042),
    Section(-0.05, 0.05, 0.090, 0.040),
    Section(0.05, 0.30, 0.050, 0.042),
]
DISKS = [Disk(-0.0072, 20.159, 0.1712, 0.3331)]
STEEL = Material(2.1e11, 7850.0, 0.3)
STATIONS = [-0.15, 0.15, 0.30]  # bearings (sensors there too) and tool
SPIN = 15000 * RPM


class _SixDof:
    """A rotor object as ROSS gives one: 6 DOFs per node ``[x, y, z, α, β, θ]``, first node
    at 0, axial and torsional DOFs of their own (uncoupled), bearings of zero stiffness."""

    def __init__(self, shaft) -> None:
        n = shaft.nodes.size
        self.nodes_pos = list(shaft.nodes - shaft.nodes[0])
        lateral = (6 * np.arange(n)[:, None] + np.array([0, 1, 3, 4])[None, :]).ravel()
        other = np.setdiff1d(np.arange(6 * n), lateral)
        self._m, self._k, self._g = (np.zeros((6 * n, 6 * n)) for _ in range(3))
        for big, small in ((self._m, shaft.mass), (self._k, shaft.stiffness)):
            big[np.ix_(lateral, lateral)] = small
            big[other, other] = 1.0  # axial and torsional: any positive diagonal
        self._g[np.ix_(lateral, lateral)] = shaft.gyroscopic

    def M(self):  # ROSS's names
        return self._m

    def K(self, frequency):
        return self._k

    def G(self):
        return self._g


def test_rotor_from_fe_matrices_is_the_fe_rotor() -> None:
    fe = build_shaft(STEEL, SECTIONS, DISKS, STATIONS)
    own = reduce(fe, HZ * 5000, 0.005, load_positions=STATIONS)
    shaft = from_ross(_SixDof(fe), HZ * 5000, 0.005, STATIONS, offset=float(fe.nodes[0])).shaft
    got = reduce(shaft, HZ * 5000, 0.005, load_positions=STATIONS)
    for a, b in zip(
        (got.properties.mass, got.properties.centre_of_mass, got.properties.transverse_inertia,
         got.properties.polar_inertia),
        (own.properties.mass, own.properties.centre_of_mass, own.properties.transverse_inertia,
         own.properties.polar_inertia),
        strict=True,
    ):  # fmt: skip
        assert a == pytest.approx(b, rel=1e-12, abs=1e-15)
    for spin in (0.0, SPIN):
        fa, sa = free_free_whirl(got, spin)
        fb, sb = free_free_whirl(own, spin)
        assert np.allclose(fa, fb, rtol=1e-9, atol=0)
        if spin:  # at rest each pair is one double root, its two whirls in either order
            assert np.array_equal(np.sign(sa), np.sign(sb))
    h = got.receptance(HZ * np.array([100.0, 2000.0]), STATIONS, spin=SPIN)
    h0 = own.receptance(HZ * np.array([100.0, 2000.0]), STATIONS, spin=SPIN)
    assert np.abs(h - h0).max() <= 1e-9 * np.abs(h0).max()


def test_supported_or_inconsistent_matrices_are_refused() -> None:
    fe = build_shaft(STEEL, SECTIONS, DISKS, STATIONS)
    k = fe.stiffness.copy()
    k[0, 0] += 1e6  # a spring to ground at the first node
    with pytest.raises(ValueError, match="not free-free"):
        shaft_from_matrices(fe.nodes, fe.mass, k, fe.gyroscopic)
    with pytest.raises(ValueError, match="gyroscopic matrix must be skew"):
        shaft_from_matrices(fe.nodes, fe.mass, fe.stiffness, np.abs(fe.gyroscopic))
    with pytest.raises(ValueError, match="must be 172×172"):
        shaft_from_matrices(fe.nodes, fe.mass[:-4, :-4], fe.stiffness, fe.gyroscopic)
    shaft = shaft_from_matrices(fe.nodes, fe.mass, fe.stiffness, fe.gyroscopic)
    with pytest.raises(ValueError, match="no node at"):
        shaft.displacement_map(0.1234)


def _paired(f: np.ndarray, s: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The first ``n`` forward and first ``n`` backward frequencies of ``f`` by sense ``s``."""
    return f[s > 0][:n], f[s < 0][:n]


@pytest.mark.slow
def test_bending_modes_agree_with_ross() -> None:
    pytest.importorskip("ross")
    fe = build_shaft(STEEL, SECTIONS, DISKS, STATIONS)
    own = reduce(fe, HZ * 5000, 0.0, load_positions=STATIONS)
    built = to_ross(STEEL, SECTIONS, DISKS, STATIONS)
    # at rest: the first four bending pairs (each frequency twice, both planes)
    f_own, _ = free_free_whirl(own, 0.0)
    f_ross, _ = ross_free_free_whirl(built, 0.0)
    assert np.allclose(f_ross[:8], f_own[:8], rtol=5e-3, atol=0)
    # at speed: forward and backward whirl apart, the free-free nutation (forward, from 0 at
    # rest) first among the forward ones
    f_own, s_own = free_free_whirl(own, SPIN)
    f_ross, s_ross = ross_free_free_whirl(built, SPIN)
    fw_own, bw_own = _paired(f_own, s_own, 5)
    fw_ross, bw_ross = _paired(f_ross, s_ross, 5)
    assert np.allclose(fw_ross, fw_own, rtol=5e-3, atol=0)
    assert np.allclose(bw_ross[:4], bw_own[:4], rtol=5e-3, atol=0)
    # ROSS's matrices through from_ross and lobes's reduction: ROSS's roots but for the
    # gyroscopic coupling to the modes above the 30 kHz cut-off (4e-6 at the 7.5 kHz pair)
    via = from_ross(built, HZ * 5000, 0.0, STATIONS, offset=SECTIONS[0].start)
    f_via, s_via = free_free_whirl(via, SPIN)
    assert np.allclose(_paired(f_via, s_via, 5)[0], fw_ross, rtol=1e-5, atol=0)
    assert np.allclose(_paired(f_via, s_via, 5)[1][:4], bw_ross[:4], rtol=1e-5, atol=0)


@pytest.mark.slow
def test_design_on_a_modal_file_judges_candidates_as_on_the_fe_rotor(tmp_path) -> None:
    # The bundled flexible design config with its rotor exported to a modal file: the design
    # kernel sees the same loop, so a feasible and an unstable candidate get the same figures.
    import dataclasses

    import lobes.design.run as design_run
    from lobes.config.design_build import build_design
    from lobes.design.evaluate import evaluate
    from lobes.units import HZ

    design_cfg = FLEXIBLE.parent / "qiao2020_flexible_design.yaml"
    cfg, _ = load_config(design_cfg)
    assert cfg.structure.amb_spindle is not None
    rotor, stations = build_flexible_rotor(cfg.structure.amb_spindle, analysis_band(cfg))
    modal = modal_rotor_from(rotor, {NAMES[k]: v for k, v in stations.items()}, True)
    write_modal_file(modal, tmp_path / "rotor.yaml")
    text = design_cfg.read_text(encoding="utf-8")
    text = text.replace("points: 1000}", "points: 60}").replace("points: 10000}", "points: 800}")
    modal_text, n = re.subn(
        r"    rotor:\n(?:      .*\n)+", "    rotor:\n      modal_file: rotor.yaml\n", text
    )
    assert n == 1
    x = np.array(
        [
            [55.566, 0.435434, 110.954, 0.724783, 8638.46, 4060.07, 194.922, 20.531, 1261.71,
             0.161404],
            [150, 0.3, 150, 0.3, 3000, 3000, 800, 10, 1500, 0.5],
        ]
    )  # fmt: skip
    out = []
    for body, base in ((text, design_cfg.parent), (modal_text, tmp_path)):
        p = design_run.design_problem(build_design(parse_config(body), base))
        top = float(p.rotor_speeds[-1])
        p = dataclasses.replace(
            p,
            sensitivity_freq=np.geomspace(5.0, 1e4, 120) * HZ,
            chatter_freq=np.geomspace(10.0, 5000.0, 300) * HZ,
            rotor_speeds=np.linspace(0.0, top, 3),
            root_speeds=np.linspace(0.0, top, 2),
        )
        out.append(evaluate(p, x))
    fe, file = out
    np.testing.assert_array_equal(fe.feasible, file.feasible)
    assert fe.feasible[0]
    for name in ("min_damping_ratio", "min_bending_damping_ratio", "sensitivity_peak"):
        np.testing.assert_allclose(getattr(file, name)[0], getattr(fe, name)[0], rtol=1e-7)
    np.testing.assert_allclose(file.boundary[0], fe.boundary[0], rtol=1e-7)
