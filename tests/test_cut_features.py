"""The cut beyond straight, uniform teeth at constant speed: helix, variable pitch, runout and
spindle speed variation. Their inputs are validated where they are read, and a method or
command that does not model a feature refuses it, naming the field."""

from __future__ import annotations

import numpy as np
import pytest

import lobes
from lobes.cutting import SpeedVariation
from tests.conftest import BASE_CONFIG, run_cli, write_config

KT, KR = 6e8, 0.3


def test_default_cut_is_straight_and_uniform():
    cut = lobes.Cutting(4, KT, KR, 0.5)
    assert cut.straight
    assert cut.uniform_pitch
    np.testing.assert_allclose(cut.pitches, np.full(4, np.pi / 2), rtol=0, atol=0)


def test_equal_given_pitches_are_uniform_and_unequal_ones_are_not():
    equal = lobes.Cutting(4, KT, KR, 0.5, pitch_angles=(np.pi / 2,) * 4)
    assert equal.uniform_pitch
    assert equal.straight
    p = np.radians([80.0, 100.0, 80.0, 100.0])
    variable = lobes.Cutting(4, KT, KR, 0.5, pitch_angles=tuple(p))
    assert not variable.uniform_pitch
    assert not variable.straight


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"helix_angle": np.radians(60.0), "tool_diameter": 0.016}, "helix_angle"),
        ({"helix_angle": -0.1, "tool_diameter": 0.016}, "helix_angle"),
        ({"helix_angle": 0.5}, "tool_diameter"),
        ({"pitch_angles": (np.pi, np.pi / 2, np.pi / 2)}, "pitch_angles must be 4"),
        ({"pitch_angles": (np.pi / 2,) * 3 + (np.pi / 3,)}, "sum to 2π"),
        ({"runout": (0.0, 1e-6)}, "runout must be 4"),
        ({"runout": (0.0, 1e-6, 0.0, 0.0)}, "tool_diameter"),
        ({"runout": (0.0, 1e-6, 0.0, 0.0), "tool_diameter": 0.016}, "feed_per_tooth"),
    ],
)
def test_cutting_refuses_inconsistent_features(kwargs, match):
    with pytest.raises(ValueError, match=match):
        lobes.Cutting(4, KT, KR, 0.5, **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"amplitude_ratio": 1.0, "frequency_ratio": 0.02}, "amplitude_ratio"),
        ({"amplitude_ratio": -0.1, "frequency_ratio": 0.02}, "amplitude_ratio"),
        ({"amplitude_ratio": 0.1, "frequency_ratio": 0.0}, "frequency_ratio"),
        ({"amplitude_ratio": 0.1, "frequency_ratio": 0.02, "waveform": "square"}, "waveform"),
    ],
)
def test_speed_variation_refuses_out_of_range_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SpeedVariation(**kwargs)


CUT = "  milling: down\n"


@pytest.mark.parametrize(
    ("cutting", "sweep", "field"),
    [
        ("  helix_angle_deg: 30\n", "", "cutting.tool_diameter_mm"),
        ("  helix_angle_deg: 60\n  tool_diameter_mm: 16\n", "", "cutting.helix_angle_deg"),
        ("  pitch_angles_deg: [170, 180]\n", "", "cutting.pitch_angles_deg"),
        ("  pitch_angles_deg: [120, 120, 120]\n", "", "cutting.pitch_angles_deg"),
        ("  pitch_angles_deg: [0, 360]\n", "", "cutting.pitch_angles_deg"),
        ("  runout_um: [0, 5, 1]\n  tool_diameter_mm: 16\n  feed_per_tooth_mm: 0.1\n", "",
         "cutting.runout_um"),
        ("  runout_um: [0, 5]\n  tool_diameter_mm: 16\n", "", "cutting.feed_per_tooth_mm"),
        ("  tool_diameter_mm: -16\n", "", "cutting.tool_diameter_mm"),
        ("", "  spindle_speed_variation: {amplitude_ratio: 1, frequency_ratio: 0.02}\n",
         "sweep.spindle_speed_variation.amplitude_ratio"),
        ("", "  spindle_speed_variation: {amplitude_ratio: 0.1, frequency_ratio: 0.02, "
         "waveform: square}\n", "sweep.spindle_speed_variation.waveform"),
    ],
)  # fmt: skip
def test_bad_cut_feature_is_one_line_naming_the_field(tmp_path, cutting, sweep, field):
    text = BASE_CONFIG.replace(CUT, CUT + cutting, 1)
    text = text.replace("sweep:\n", "sweep:\n" + sweep, 1)
    out = tmp_path / "out"
    text = text.replace("output:\n  dir: out", f"output:\n  dir: {out}")
    res = run_cli("sweep", str(write_config(tmp_path, text)), "-q")
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert field in lines[0], res.stderr
    assert not out.exists()


def test_zoa_takes_a_helix_and_says_that_its_average_is_unchanged(tmp_path):
    text = BASE_CONFIG.replace(CUT, CUT + "  helix_angle_deg: 30\n  tool_diameter_mm: 16\n", 1)
    straight = BASE_CONFIG
    outs = []
    for name, t in (("h", text), ("s", straight)):
        out = tmp_path / name
        t = t.replace("sweep:\n", "sweep:\n  method: zoa\n", 1)
        res = run_cli("sweep", str(write_config(tmp_path, t, f"{name}.yaml")), "--out", str(out))
        assert res.exit_code == 0, res.output
        outs.append((out / "boundary.csv").read_bytes())
        if name == "h":
            assert "helix leaves that average unchanged" in res.stderr
    assert outs[0] == outs[1]


SDM_GRID = "  method: sdm\n  sdm_steps: 16\n"


@pytest.mark.parametrize(
    "feature",
    [
        "  helix_angle_deg: 30\n  tool_diameter_mm: 16\n",
        "  pitch_angles_deg: [160, 200]\n",
        "  runout_um: [3, 0]\n  tool_diameter_mm: 16\n  feed_per_tooth_mm: 0.01\n",
    ],
)
@pytest.mark.slow
def test_sdm_sweep_with_each_cut_feature_writes_its_files(tmp_path, feature):
    text = BASE_CONFIG.replace(CUT, CUT + feature, 1).replace("points: 400", "points: 6")
    text = text.replace("sweep:\n", "sweep:\n" + SDM_GRID, 1)
    out = tmp_path / "out"
    res = run_cli("sweep", str(write_config(tmp_path, text)), "--out", str(out), "-q")
    assert res.exit_code == 0, res.output
    for name in ("boundary.csv", "lobes.png", "run.json"):
        assert (out / name).is_file()
    rows = (out / "boundary.csv").read_text().splitlines()[1:]
    assert len(rows) == 6
    assert all(r.split(",")[3] for r in rows)  # a limit at every speed
    if "runout" in feature:
        import json

        notes = json.loads((out / "run.json").read_text())["notes"]
        assert any("cutting.runout_um" in n and "moves by at most" in n for n in notes)
        assert "note: cutting.runout_um" in res.stdout


@pytest.mark.slow
def test_zoa_takes_variable_pitch_and_refuses_runout(tmp_path):
    pitch = BASE_CONFIG.replace(CUT, CUT + "  pitch_angles_deg: [160, 200]\n", 1)
    pitch = pitch.replace("sweep:\n", "sweep:\n  method: zoa\n", 1)
    out = tmp_path / "p"
    res = run_cli("sweep", str(write_config(tmp_path, pitch, "p.yaml")), "--out", str(out), "-q")
    assert res.exit_code == 0, res.output
    assert (out / "boundary.csv").is_file()
    runout = BASE_CONFIG.replace(
        CUT, CUT + "  runout_um: [3, 0]\n  tool_diameter_mm: 16\n  feed_per_tooth_mm: 0.01\n", 1
    ).replace("sweep:\n", "sweep:\n  method: zoa\n", 1)
    out = tmp_path / "r"
    res = run_cli("sweep", str(write_config(tmp_path, runout, "r.yaml")), "--out", str(out))
    assert res.exit_code == 2
    assert "cutting.runout_um" in res.stderr
    assert "sdm" in res.stderr
    assert not out.exists()


def test_process_damping_with_a_cut_feature_is_refused(tmp_path):
    feature = "  pitch_angles_deg: [160, 200]\n  process_damping_n_per_m: 1e5\n"
    feature += "  tool_diameter_mm: 16\n"
    text = BASE_CONFIG.replace(CUT, CUT + feature, 1).replace("sweep:\n", "sweep:\n" + SDM_GRID)
    res = run_cli("sweep", str(write_config(tmp_path, text)), "--out", str(tmp_path / "o"))
    assert res.exit_code == 2
    assert "cutting.process_damping_n_per_m" in res.stderr


@pytest.mark.slow
def test_neutral_values_of_the_cut_keys_reproduce_the_boundary(tmp_path):
    neutral = (
        "  helix_angle_deg: 0\n  pitch_angles_deg: [180, 180]\n  runout_um: [0, 0]\n"
        "  tool_diameter_mm: 16\n  feed_per_tooth_mm: 0.05\n"
    )
    got = []
    for name, extra in (("plain", ""), ("neutral", neutral)):
        text = BASE_CONFIG.replace(CUT, CUT + extra, 1).replace("points: 400", "points: 6")
        text = text.replace("sweep:\n", "sweep:\n" + SDM_GRID, 1)
        out = tmp_path / name
        res = run_cli("sweep", str(write_config(tmp_path, text, f"{name}.yaml")), "--out",
                      str(out), "-q")  # fmt: skip
        assert res.exit_code == 0, res.output
        got.append((out / "boundary.csv").read_bytes())
    assert got[0] == got[1]


@pytest.mark.slow
def test_multi_frequency_takes_a_helix_and_refuses_pitch(tmp_path):
    helix = "  helix_angle_deg: 30\n  tool_diameter_mm: 16\n"
    for name, extra, code in (("h", helix, 0), ("p", "  pitch_angles_deg: [160, 200]\n", 2)):
        text = BASE_CONFIG.replace(CUT, CUT + extra, 1).replace("points: 400", "points: 4")
        text = text.replace("sweep:\n", "sweep:\n  method: multi_frequency\n", 1)
        out = tmp_path / name
        res = run_cli("sweep", str(write_config(tmp_path, text, f"{name}.yaml")), "--out",
                      str(out), "-q")  # fmt: skip
        assert res.exit_code == code, res.output
        if code:
            assert "cutting.pitch_angles_deg" in res.stderr
        else:
            assert (out / "boundary.csv").is_file()
