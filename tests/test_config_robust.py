"""The config layer under hostile and careless input (defects a fuzzing run found):
YAML bombs, duplicated keys, control characters, booleans and non-finite numbers, sizes that
cannot fit, misspelled keys, FRF files from spreadsheets. Every one ends in exit code 2 and
one line `error: where: what`, before anything is computed."""

from __future__ import annotations

import itertools
import math
import re
import types
import typing
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import BASE_CONFIG
from pydantic import BaseModel, ValidationError
from typer.testing import CliRunner

import lobes
from lobes.cli import app
from lobes.config import limits, schema, simulation
from lobes.config.base import ConfigModel
from lobes.config.load import field_location, parse_config
from lobes.errors import InputError
from lobes.io.frf import read_frf_csv

runner = CliRunner()
CONFIGS = Path(__file__).resolve().parents[1] / "configs"
AMB_SIM = (CONFIGS / "li2023_step.yaml").read_text()
COMMANDS: dict[str, list[str]] = {
    "sweep": [],
    "check": [],
    "frf": [],
    "campbell": [],
    "verify": ["--spindle-speed-rpm", "10000", "--depth-mm", "0.1"],
    "simulate": [],
}


def _write(tmp_path: Path, text: str, name: str = "c.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _fails(tmp_path: Path, text: str, command: str = "check", *extra: str) -> str:
    """Run ``command`` on ``text``; assert exit 2, one line, no output; return the line."""
    out = tmp_path / "res"
    args = [command, str(_write(tmp_path, text)), *extra]
    if command != "check":
        args += ["--out", str(out)]
    r = runner.invoke(app, args)
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("error: ")
    assert "Traceback" not in r.output
    assert not out.exists()
    return lines[0]


def _line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


# --- YAML safety -------------------------------------------------------------------------


def _alias_bomb(levels: int) -> str:
    text = "a: &a [x,x,x,x,x,x,x,x,x]\n"
    for prev, name in itertools.pairwise("abcdefghijk"[: levels + 1]):
        text += f"{name}: &{name} [{','.join(['*' + prev] * 9)}]\n"
    return text


def test_alias_bomb_is_refused_before_expansion(tmp_path: Path) -> None:
    # 9 levels expand to 9⁹ ≈ 3.9e8 scalars; refusing the first anchor keeps it linear.
    bomb = _alias_bomb(8)
    assert len(bomb) < 320
    line = _fails(tmp_path, bomb)
    assert line.endswith("c.yaml:1: YAML anchors (&name) are not supported")
    assert "anchors" in line


def test_aliases_are_refused_too() -> None:
    text = BASE_CONFIG.replace("lobes: 12", "lobes: 12\n  extra: *x")
    with pytest.raises(InputError, match="aliases"):
        parse_config(text, "c.yaml")


def test_deep_nesting_is_one_line(tmp_path: Path) -> None:
    line = _fails(tmp_path, "a: " + "[" * 5000 + "]" * 5000 + "\n")
    assert f"deeper than {limits.MAX_YAML_DEPTH}" in line


def test_duplicate_key_names_both_lines(tmp_path: Path) -> None:
    text = BASE_CONFIG.replace("  teeth: 2\n", "  teeth: 2\n  teeth: 3\n")
    first = _line_of(text, "teeth: 2")
    line = _fails(tmp_path, text)
    assert f"c.yaml:{first + 1}:" in line
    assert f"line {first}" in line
    assert "duplicate key 'teeth'" in line


@pytest.mark.parametrize("char", ["\x00", "\x07", "\x1b"])
def test_control_character_is_one_line(tmp_path: Path, char: str) -> None:
    text = BASE_CONFIG.replace("teeth: 2", f"teeth: 2{char}")
    line = _fails(tmp_path, text)
    assert f"c.yaml:{_line_of(text, 'teeth')}:" in line


@pytest.mark.parametrize(
    "text",
    [
        BASE_CONFIG.replace("teeth: 2", "teeth: [2"),
        BASE_CONFIG.replace("teeth: 2", "teeth: 2\n\tkr: 1"),
        BASE_CONFIG.replace("teeth: 2", 'teeth: "2'),
        BASE_CONFIG + "--- \nname: two documents\n",
        BASE_CONFIG.replace("teeth: 2", "teeth: !!python/object:os.system ls"),
    ],
    ids=["flow", "tab", "quote", "two documents", "python tag"],
)
def test_yaml_problems_are_one_line(tmp_path: Path, text: str) -> None:
    assert "c.yaml:" in _fails(tmp_path, text)


@pytest.mark.parametrize(
    ("value", "what"),
    [
        ("1:30", "base-60 (sexagesimal) number in YAML 1.1, read as 90"),
        ("0x2", "hexadecimal number in YAML 1.1, read as 2"),
        ("0b10", "binary number in YAML 1.1, read as 2"),
        ("010", "octal number (a leading 0) in YAML 1.1, read as 8"),
        ("1:30.5", "base-60 (sexagesimal) number"),
        ("0o2", "valid integer"),
    ],
)
def test_yaml_11_numbers_that_are_not_decimal(tmp_path: Path, value: str, what: str) -> None:
    # YAML 1.1 reads `teeth: 1:30` as 90 and 010 as 8: a reader of the config sees neither.
    text = BASE_CONFIG.replace("teeth: 2", f"teeth: {value}")
    line = _fails(tmp_path, text)
    assert f"c.yaml:{_line_of(text, 'teeth')}: cutting.teeth: " in line
    assert what in line
    # the same characters quoted are text, where text is wanted
    assert parse_config(BASE_CONFIG.replace("name: test", f"name: '{value}'")).name == value


def test_decimal_integers_with_signs_and_underscores_stay_numbers() -> None:
    text = BASE_CONFIG.replace("points: 400", "points: +1_000")
    assert parse_config(text).sweep.spindle_speed_rpm.points == 1000


def test_integer_of_thousands_of_digits_is_one_line(tmp_path: Path) -> None:
    # Python refuses to read an integer of more than 4300 digits with a ValueError.
    text = BASE_CONFIG.replace("teeth: 2", "teeth: " + "7" * 5000)
    line = _fails(tmp_path, text)
    assert f"c.yaml:{_line_of(text, 'teeth')}: cutting.teeth: " in line
    assert "5000 digits" in line
    data = parse_config(BASE_CONFIG).model_dump(mode="json", exclude_unset=True)
    data["cutting"]["teeth"] = 10**5000
    with pytest.raises(InputError, match=r"cutting\.teeth: .*about 5000 digits"):
        parse_config(data, "notebook")


def test_oversized_config_is_refused_unread(tmp_path: Path) -> None:
    text = BASE_CONFIG + "#" * (limits.MAX_CONFIG_BYTES + 1) + "\n"
    assert "too large" in _fails(tmp_path, text)


def test_bom_in_config_is_read(tmp_path: Path) -> None:
    p = tmp_path / "c.yaml"
    p.write_bytes(b"\xef\xbb\xbf" + BASE_CONFIG.encode())
    assert runner.invoke(app, ["check", str(p)]).exit_code == 0


# --- strict, finite, bounded numbers (items 14, 15) --------------------------------------


def _models() -> list[type[BaseModel]]:
    found: list[type[BaseModel]] = []
    todo: list[type[BaseModel]] = [ConfigModel]
    while todo:
        cls = todo.pop()
        for sub in cls.__subclasses__():
            # lobes.config.schema and its section modules (schema_amb, schema_sweep, ...)
            if sub.__module__.startswith(schema.__name__) or sub.__module__ == simulation.__name__:
                found.append(sub)
            todo.append(sub)
    return sorted(set(found), key=lambda c: c.__name__)


def _leaves(annotation: Any) -> list[Any]:
    """The scalar types inside an annotation, with the container depth: (type, in_seq)."""
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _leaves(typing.get_args(annotation)[0])
    if origin in (list, tuple):
        return [(t, True) for t, _ in _leaves_of_args(annotation)]
    if origin is typing.Union or isinstance(annotation, types.UnionType):
        return _leaves_of_args(annotation)
    return [(annotation, False)]


def _leaves_of_args(annotation: Any) -> list[Any]:
    out = []
    for arg in typing.get_args(annotation):
        if arg is not Ellipsis:
            out += _leaves(arg)
    return out


def _fields_of(kind: type) -> list[tuple[type[BaseModel], str, bool]]:
    out = []
    for model in _models():
        for name, info in model.model_fields.items():
            leaves = _leaves(info.annotation)
            for t, in_seq in leaves:
                if t is kind:
                    out.append((model, name, in_seq))
                    break
    return out


FLOAT_FIELDS = _fields_of(float)
INT_FIELDS = _fields_of(int)
BOOL_FIELDS = _fields_of(bool)


def _field_errors(model: type[BaseModel], name: str, value: Any) -> list[Any]:
    try:
        model.model_validate({name: value})
    except ValidationError as exc:
        return [e for e in exc.errors() if e["loc"][:1] == (name,)]
    return []


def test_the_walk_finds_the_schema() -> None:
    # Guards the property tests below against walking nothing.
    names = {(m.__name__, n) for m, n, _ in FLOAT_FIELDS}
    assert ("CuttingConfig", "kt_n_per_mm2") in names
    assert ("SweepConfig", "rotor_speeds_rpm") in names
    assert ("StartupConfig", "offset_mm") in names
    assert ("DisturbanceConfig", "time_s") in names
    assert ("CuttingConfig", "teeth") in {(m.__name__, n) for m, n, _ in INT_FIELDS}
    assert len(FLOAT_FIELDS) > 60


@pytest.mark.parametrize("bad", [math.inf, -math.inf, math.nan, True, False, "1.0"])
def test_every_float_field_rejects_non_finite_and_booleans(bad: Any) -> None:
    accepted = []
    for model, name, in_seq in FLOAT_FIELDS:
        value = [bad] * 4 if in_seq else bad
        if not _field_errors(model, name, value):
            accepted.append(f"{model.__name__}.{name}")
    assert accepted == []


def _constraints(annotation: Any) -> list[Any]:
    """Constraint objects (Ge, Le, ...) anywhere inside an annotation."""
    out: list[Any] = []
    if typing.get_origin(annotation) is typing.Annotated:
        for meta in typing.get_args(annotation)[1:]:
            out += list(getattr(meta, "metadata", [meta]))
    for arg in typing.get_args(annotation):
        if arg is not Ellipsis and not isinstance(arg, str):
            out += _constraints(arg)
    return out


def test_every_float_field_has_finite_bounds_in_its_description() -> None:
    unbounded = []
    for model, name, _ in FLOAT_FIELDS:
        info = model.model_fields[name]
        metas = list(info.metadata) + _constraints(info.annotation)
        lower = [getattr(m, k) for m in metas for k in ("ge", "gt") if hasattr(m, k)]
        upper = [getattr(m, k) for m in metas for k in ("le", "lt") if hasattr(m, k)]
        finite = lower and upper and all(math.isfinite(v) for v in lower + upper)
        if not finite or not info.description:
            unbounded.append(f"{model.__name__}.{name}")
    assert unbounded == []


def test_every_int_field_rejects_booleans_and_fractions_but_takes_exponents() -> None:
    bad = []
    for model, name, _ in INT_FIELDS:
        if not _field_errors(model, name, True) or not _field_errors(model, name, 2.5):
            bad.append(f"{model.__name__}.{name}")
        if any(
            e["type"] in ("int_type", "int_from_float") for e in _field_errors(model, name, 4e0)
        ):
            bad.append(f"{model.__name__}.{name} (4e0)")
    assert bad == []


def test_every_bool_field_rejects_numbers_and_words() -> None:
    lax = [
        f"{m.__name__}.{n}"
        for m, n, _ in BOOL_FIELDS
        if not _field_errors(m, n, 1) or not _field_errors(m, n, "yes")
    ]
    assert BOOL_FIELDS
    assert lax == []


BAD_VALUES = {
    # booleans as numbers, inf through gt=0, overflow
    "teeth: true": ("teeth: 2", "teeth: true", "cutting.teeth", "boolean"),
    "kt: true": ("kt_n_per_mm2: 600", "kt_n_per_mm2: true", "cutting.kt_n_per_mm2", "boolean"),
    "kt: .inf": ("kt_n_per_mm2: 600", "kt_n_per_mm2: .inf", "cutting.kt_n_per_mm2", "finite"),
    "kr: .inf": ("kr: 0.333333333333", "kr: .inf", "cutting.kr", "finite"),
    "kr: 1e300": ("kr: 0.333333333333", "kr: 1e300", "cutting.kr", "1000"),
    "k: 1e400": (
        "stiffness_n_per_m: 1.34005e6",
        "stiffness_n_per_m: 1e400",
        "x[0].stiffness_n_per_m",
        "finite",
    ),
    "k: 1e-300": (
        "stiffness_n_per_m: 1.34005e6",
        "stiffness_n_per_m: 1e-300",
        "x[0].stiffness_n_per_m",
        "0.001",
    ),
    # internal errors
    "max: .inf": ("max: 1600", "max: .inf", "sweep.chatter_freq_hz.max", "finite"),
}


@pytest.mark.parametrize("case", sorted(BAD_VALUES))
def test_bad_values_name_the_field(tmp_path: Path, case: str) -> None:
    old, new, field, what = BAD_VALUES[case]
    assert old in BASE_CONFIG
    text = BASE_CONFIG.replace(old, new)
    line = _fails(tmp_path, text, "sweep")
    assert f"c.yaml:{_line_of(text, new)}: " in line
    assert field in line
    assert what in line


AMB_BAD = {
    "rotor speed inf": (
        "rotor_speeds_rpm: [0]",
        "rotor_speeds_rpm: [.inf]",
        "sweep.rotor_speeds_rpm[0]",
    ),
    "rotor speed true": (
        "rotor_speeds_rpm: [0]",
        "rotor_speeds_rpm: [true]",
        "sweep.rotor_speeds_rpm[0]",
    ),
    "axial ki inf": (
        "current_stiffness_n_per_a: 748.3099",
        "current_stiffness_n_per_a: .inf",
        "simulation.axial_bearing.current_stiffness_n_per_a",
    ),
    "sim rotor speed -1": (
        "  rotor_speed_rpm: 0",
        "  rotor_speed_rpm: -1",
        "simulation.rotor_speed_rpm",
    ),
    "sim rotor speed -inf": (
        "  rotor_speed_rpm: 0",
        "  rotor_speed_rpm: -.inf",
        "simulation.rotor_speed_rpm",
    ),
    "sim rotor speed 1e400": (
        "  rotor_speed_rpm: 0",
        "  rotor_speed_rpm: 1e400",
        "simulation.rotor_speed_rpm",
    ),
    "bearing ki 1e300": (
        "current_stiffness_n_per_a: 43.7931",
        "current_stiffness_n_per_a: 1e300",
        "structure.amb_spindle.bearings.current_stiffness_n_per_a",
    ),
    "disturbance time 1e400": (
        "  step: {x_a_mm: 0.125}",
        "  disturbance: {time_s: 1e400}",
        "simulation.disturbance.time_s",
    ),
    "disturbance after the end": (
        "  scenario: step\n",
        "  scenario: disturbance\n  disturbance: {time_s: 5}\n",
        "simulation.disturbance.time_s",
    ),
}


@pytest.mark.parametrize("case", sorted(AMB_BAD))
def test_bad_amb_values_name_the_field(tmp_path: Path, case: str) -> None:
    old, new, field = AMB_BAD[case]
    assert old in AMB_SIM
    line = _fails(tmp_path, AMB_SIM.replace(old, new), "simulate")
    assert f": {field}: " in line


def test_pole_area_1e300_names_the_field(tmp_path: Path) -> None:
    text = (CONFIGS / "qiao2020_startup.yaml").read_text()
    assert "pole_area_m2: 1.0e-3" in text
    line = _fails(tmp_path, text.replace("pole_area_m2: 1.0e-3", "pole_area_m2: 1e300"))
    assert "structure.amb_spindle.bearings.pole_area_m2" in line


def test_ints_for_floats_and_exponents_for_ints_still_work(tmp_path: Path) -> None:
    text = (
        BASE_CONFIG.replace("kt_n_per_mm2: 600", "kt_n_per_mm2: 6e2")
        .replace("points: 400}", "points: 4e2}")
        .replace("lobes: 12", "lobes: 1.2e1")
    )
    cfg = parse_config(text)
    assert cfg.cutting.kt_n_per_mm2 == 600.0
    assert cfg.sweep.spindle_speed_rpm.points == 400
    assert isinstance(cfg.sweep.lobes, int)


def test_every_bundled_config_is_still_valid() -> None:
    for path in sorted(CONFIGS.glob("*.yaml")):
        lobes.load_config(path)


# --- sizes that cannot fit ----------------------------------------------------------------


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("points: 400}", "points: 1e9}", "sweep.spindle_speed_rpm.points"),
        ("points: 4000}", "points: 1e9}", "sweep.chatter_freq_hz.points"),
    ],
    ids=["speed grid", "chatter grid"],
)
def test_grids_that_cannot_fit_are_refused_by_every_command(
    tmp_path: Path, command: str, old: str, new: str, field: str
) -> None:
    line = _fails(tmp_path, BASE_CONFIG.replace(old, new), command, *COMMANDS[command])
    assert f": {field}: " in line
    assert "GB" in line
    assert f"at most {limits.MAX_GRID_POINTS:g}" in line


def test_too_many_lobes_are_refused_with_the_reason(tmp_path: Path) -> None:
    line = _fails(tmp_path, BASE_CONFIG.replace("lobes: 12", "lobes: 1e6"))
    assert ": sweep.lobes: " in line
    assert f"at most {limits.MAX_LOBES}" in line
    assert "30 lobes" in line
    assert "GB" in line


def test_too_many_sdm_steps_are_refused_with_the_time(tmp_path: Path) -> None:
    text = BASE_CONFIG.replace("lobes: 12", "lobes: 12\n  method: sdm\n  sdm_steps: 1e4")
    line = _fails(tmp_path, text)
    assert ": sweep.sdm_steps: " in line
    assert "days" in line or " h " in line


def test_long_sdm_runs_are_warned(tmp_path: Path) -> None:
    text = BASE_CONFIG.replace("lobes: 12", "lobes: 12\n  method: sdm\n  sdm_steps: 800")
    text = text.replace("points: 400}", "points: 2000}")
    r = runner.invoke(app, ["check", str(_write(tmp_path, text))])
    assert r.exit_code == 0, r.output
    assert "warning: sweep.sdm_steps:" in r.stderr
    hours = limits.sdm_hours(2000, 800, 1)
    assert hours > limits.SDM_WARN_HOURS
    assert f"{hours:.3g} h" in r.stderr


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("sample_rate_hz: 10000", "sample_rate_hz: 1e9"),
        ("duration_s: 1.0", "duration_s: 1e6"),
        ("duration_s: 1.0\n  sample_rate_hz: 10000", "duration_s: 1.9\n  sample_rate_hz: 1e6"),
    ],
    ids=["rate", "duration", "three controllers"],
)
def test_simulations_that_cannot_fit_are_refused(tmp_path: Path, old: str, new: str) -> None:
    assert old in AMB_SIM
    line = _fails(tmp_path, AMB_SIM.replace(old, new), "simulate")
    assert ": simulation.sample_rate_hz: " in line
    assert re.search(r"about [0-9.]+ [GT]B", line)


def test_sweep_memory_over_the_budget_is_refused(tmp_path: Path) -> None:
    text = BASE_CONFIG.replace("points: 4000}", "points: 1e6}").replace("lobes: 12", "lobes: 100")
    need = limits.sweep_bytes(1, 400, 1_000_000, 100)
    assert need > limits.MEMORY_BUDGET_BYTES
    line = _fails(tmp_path, text)
    assert ": sweep: " in line
    assert f"{need / 1e9:.3g} GB" in line


# --- friendly errors ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("old", "new", "field", "suggestion"),
    [
        ("kt_n_per_mm2: 600", "kt_n_per_mm: 600", "cutting.kt_n_per_mm", "kt_n_per_mm2"),
        ("lobes: 12", "lobs: 12", "sweep.lobs", "lobes"),
        ("points: 4000}", "pionts: 4000}", "sweep.chatter_freq_hz.pionts", "points"),
        ("name: test", "nmae: test", "nmae", "name"),
    ],
)
def test_misspelled_key_suggests_the_closest(
    tmp_path: Path, old: str, new: str, field: str, suggestion: str
) -> None:
    text = BASE_CONFIG.replace(old, new)
    line = _fails(tmp_path, text)
    assert f"c.yaml:{_line_of(text, new)}: {field}: unknown key" in line
    assert f"did you mean `{suggestion}`?" in line


def test_misspelled_key_in_a_union_member(tmp_path: Path) -> None:
    text = (CONFIGS / "qiao2020_amb_spindle.yaml").read_text()
    old = "tilt: {frequency_hz: 400, damping_ratio: 0.1}"
    assert old in text
    line = _fails(tmp_path, text.replace(old, "tilt: {frequency_hz: 400, damping_ration: 0.1}"))
    assert "controllers[1].modal.tilt.damping_ration: unknown key" in line
    assert "did you mean `damping_ratio`?" in line


def test_union_member_value_error_is_not_reported_as_unknown_key(tmp_path: Path) -> None:
    text = (CONFIGS / "qiao2020_amb_spindle.yaml").read_text()
    old = "tilt: {frequency_hz: 400, damping_ratio: 0.1}"
    line = _fails(tmp_path, text.replace(old, "tilt: {frequency_hz: .inf, damping_ratio: 0.1}"))
    assert "controllers[1].modal.tilt.frequency_hz: Input should be a finite number" in line


def test_chatter_grid_outside_the_frf_names_the_config_line(tmp_path: Path) -> None:
    (tmp_path / "tap.csv").write_text((CONFIGS / "tap_test.csv").read_text())
    text = (
        (CONFIGS / "two_direction_frf.yaml")
        .read_text()
        .replace("frf_file: tap_test.csv", "frf_file: tap.csv")
    )
    text = text.replace(
        "  lobes: 40", "  chatter_freq_hz: {min: 1, max: 5000, points: 100}\n  lobes: 40"
    )
    line = _fails(tmp_path, text, "sweep")
    assert f"c.yaml:{_line_of(text, 'chatter_freq_hz')}: sweep.chatter_freq_hz: " in line
    assert "measured range" in line


def test_data_file_error_names_the_path_as_given(tmp_path: Path, monkeypatch) -> None:
    sub = tmp_path / "cfgs"
    (sub / "data").mkdir(parents=True)
    text = (CONFIGS / "two_direction_frf.yaml").read_text()
    text = text.replace("frf_file: tap_test.csv", "frf_file: data/tap.csv")
    cfg = _write(sub, text)
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["check", str(cfg.relative_to(tmp_path))])
    assert r.exit_code == 2
    line = _line_of(text, "frf_file")
    assert r.stderr.startswith(
        f"error: cfgs/c.yaml:{line}: structure.frf_file: FRF file 'data/tap.csv' not found"
    )
    assert str(sub / "data" / "tap.csv") in r.stderr


def test_field_location_maps_a_path_to_its_line() -> None:
    lines = {("sweep",): 3, ("sweep", "chatter_freq_hz"): 5, ("controllers", 1, "name"): 9}
    assert field_location(lines, "c.yaml", "sweep.chatter_freq_hz") == (
        "c.yaml:5: sweep.chatter_freq_hz"
    )
    assert field_location(lines, "c.yaml", "sweep.lobes") == "c.yaml:3: sweep.lobes"
    assert field_location(lines, "c.yaml", "controllers[1].name") == "c.yaml:9: controllers[1].name"
    assert field_location(lines, "c.yaml", "cutting") == "c.yaml: cutting"


# --- the Python API -----------------------------------------------------------------------


def test_parse_config_takes_a_mapping() -> None:
    data = yaml.safe_load(BASE_CONFIG)
    data["structure"]["modes"]["x"][0]["stiffness_n_per_m"] = 1.34005e6  # YAML 1.1: a string
    assert parse_config(data) == parse_config(BASE_CONFIG)
    data["cutting"]["teeth"] = True
    with pytest.raises(InputError, match=r"^config: cutting.teeth: a boolean is not a number"):
        lobes.parse_config(data)


def test_parse_config_takes_numpy_numbers() -> None:
    np = pytest.importorskip("numpy")
    data = yaml.safe_load(BASE_CONFIG)
    data["structure"]["modes"]["x"][0]["stiffness_n_per_m"] = 1.34005e6
    data["cutting"]["teeth"] = np.int64(3)
    data["cutting"]["kt_n_per_mm2"] = np.float32(600)
    cfg = parse_config(data)
    assert cfg.cutting.teeth == 3
    assert cfg.cutting.kt_n_per_mm2 == 600.0


def test_schema_module_reexports_loading() -> None:
    from lobes.config.schema import Config, load_config
    from lobes.config.schema import parse_config as schema_parse

    assert schema_parse is parse_config
    assert isinstance(load_config(CONFIGS / "benchmark_1dof_slot.yaml")[0], Config)


# --- FRF CSV ------------------------------------------------------------------------------

FRF_OK = (
    "frequency_hz,xx_re,xx_im,yy_re,yy_im\n500,1e-7,-1e-8,1e-7,-1e-8\n900,1e-7,-2e-7,1e-7,-2e-7\n"
)


def test_frf_with_a_bom_is_read(tmp_path: Path) -> None:
    p = tmp_path / "tap.csv"
    p.write_bytes(b"\xef\xbb\xbf" + FRF_OK.encode())
    frf = read_frf_csv(p)
    assert frf.freq.size == 2
    assert frf.h[1, 0, 0] == pytest.approx(1e-7 - 2e-7j)


@pytest.mark.parametrize(
    ("content", "where", "what"),
    [
        (
            FRF_OK.replace("yy_im\n", "yy_im,xx_re\n").replace("-1e-8\n", "-1e-8,0\n"),
            ":1",
            "'xx_re' appears twice",
        ),
        (FRF_OK.replace(",", ";"), ":1", "semicolons"),
        (FRF_OK.replace(",", "\t"), ":1", "tabs"),
        (FRF_OK.replace("900,1e-7", "900,inf"), ":3", "not finite"),
        (FRF_OK.replace("900,1e-7", "900,nan"), ":3", "not finite"),
        (FRF_OK.replace("900,", "400,"), ":3", "strictly increasing (400 after 500)"),
    ],
    ids=["duplicate column", "semicolons", "tabs", "inf", "nan", "decreasing"],
)
def test_bad_frf_names_file_and_line(tmp_path: Path, content: str, where: str, what: str) -> None:
    p = tmp_path / "tap.csv"
    p.write_text(content)
    with pytest.raises(InputError) as info:
        read_frf_csv(p, label="data/tap.csv")
    assert info.value.where == f"data/tap.csv{where}"
    assert what in info.value.what


def test_frf_reader_is_reexported() -> None:
    from lobes.io.files import read_frf_csv as old

    assert old is read_frf_csv


# --- Ctrl-C during start-up ---------------------------------------------------------------


def test_interrupt_during_import_is_one_line_exit_130(monkeypatch, capsys) -> None:
    import sys
    import types

    import _lobes_entry

    def interrupted() -> None:
        raise KeyboardInterrupt

    commands = types.ModuleType("lobes.cli.commands")
    commands.app = interrupted  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "lobes.cli.commands", commands)
    with pytest.raises(SystemExit) as info:
        _lobes_entry.main()
    assert info.value.code == 130
    assert capsys.readouterr().err == "interrupted\n"


def test_locate_maps_build_errors_and_keeps_them_one_line() -> None:
    from lobes.config.load import locate

    text = BASE_CONFIG
    cfg = parse_config(text, "c.yaml")
    line = _line_of(text, "chatter_freq_hz")
    moved = locate(cfg, InputError("sweep.chatter_freq_hz", "outside\nthe range"))
    assert (moved.where, moved.what) == (
        f"c.yaml:{line}: sweep.chatter_freq_hz",
        "outside the range",
    )
    other = InputError("tap.csv:3", "not finite")
    assert locate(cfg, other) is other
    from_dict = parse_config(yaml.safe_load(BASE_CONFIG.replace("1.34005e6", "1.34005e+6")))
    assert locate(from_dict, InputError("cutting", "x")).where == "config: cutting"


# --- values in range but in the wrong unit -----------------------------------------------


def test_values_far_from_any_machine_are_warned_not_refused(tmp_path: Path) -> None:
    """A mode at 0.8 Hz (kHz typed as Hz) ran silently: it is warned about on stderr and in
    run.json, at its line and field, and the sweep runs."""
    import json

    from lobes.config.plausible import unit_warnings

    text = BASE_CONFIG.replace("frequency_hz: 922", "frequency_hz: 0.8")
    cfg = _write(tmp_path, text)
    r = runner.invoke(app, ["sweep", str(cfg), "--out", str(tmp_path / "o"), "--quiet"])
    assert r.exit_code == 0, r.output
    line = _line_of(text, "frequency_hz: 0.8")
    expected = (
        f"{cfg}:{line}: structure.modes.x[0].frequency_hz: 0.8 Hz is far below any tool-point "
        "mode (50–50000 Hz); a frequency in kHz typed as Hz?"
    )
    assert f"warning: {expected}" in r.stderr.splitlines()
    assert expected in json.loads((tmp_path / "o" / "run.json").read_text())["warnings"]
    odd = BASE_CONFIG.replace("stiffness_n_per_m: 1.34005e6", "stiffness_n_per_m: 1340").replace(
        "kt_n_per_mm2: 600", "kt_n_per_mm2: 0.6"
    )
    found = unit_warnings(parse_config(odd, "c.yaml"))
    assert [w.split(": ")[1] for w in found] == [
        "structure.modes.x[0].stiffness_n_per_m",
        "cutting.kt_n_per_mm2",
    ]
    assert "N/mm or N/µm typed as N/m" in found[0]
    assert "kN/mm² typed as N/mm²" in found[1]
    assert unit_warnings(parse_config(BASE_CONFIG)) == []
    for path in sorted(CONFIGS.glob("**/*.yaml")):  # every bundled config is plausible
        assert unit_warnings(lobes.load_config(path)[0]) == [], path.name
