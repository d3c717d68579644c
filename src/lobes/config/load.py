"""Safe YAML loading of a config, and errors that name ``file:line: field``.

The YAML is read by a safe loader that refuses what a config never needs and an attacker
could use: anchors and aliases (an alias bomb of 272 bytes expands to gigabytes), nesting
deeper than :data:`~lobes.config.limits.MAX_YAML_DEPTH`, duplicated keys (the second would
silently win) and files above :data:`~lobes.config.limits.MAX_CONFIG_BYTES`. All of it is
refused while the text is parsed, before anything is expanded or walked. Every error is one
line.
"""

from __future__ import annotations

import difflib
import functools
import re
import types
import typing
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError
from yaml.reader import ReaderError

from lobes.config.base import FieldError
from lobes.config.limits import MAX_CONFIG_BYTES, MAX_YAML_DEPTH
from lobes.errors import InputError

if TYPE_CHECKING:
    from lobes.config.schema import Config

__all__ = [
    "field_location",
    "format_path",
    "load_config",
    "locate",
    "located",
    "parse_config",
    "parse_yaml_model",
]

M = typing.TypeVar("M", bound=BaseModel)

Path_ = tuple[Any, ...]
"""A field path: keys and list indices, e.g. ``("sweep", "chatter_freq_hz")``."""


class _Refused(Exception):
    def __init__(self, mark: Any, what: str) -> None:
        super().__init__(what)
        self.line = mark.line + 1 if mark is not None else 1
        self.what = what


class _Loader(yaml.SafeLoader):
    """Safe loader that reads ``2.5e5`` and ``1e-3`` as floats (YAML 1.1 wants a dot) and
    refuses anchors, aliases, deep nesting and duplicated keys as it parses."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node | None:
        peek: Callable[[], Any] = self.peek_event  # PyYAML's own methods are untyped
        event = peek()
        if isinstance(event, yaml.AliasEvent):
            raise _Refused(event.start_mark, "YAML aliases (*name) are not supported")
        if getattr(event, "anchor", None) is not None:
            raise _Refused(event.start_mark, "YAML anchors (&name) are not supported")
        if self._depth >= MAX_YAML_DEPTH:
            raise _Refused(event.start_mark, f"nested deeper than {MAX_YAML_DEPTH} levels")
        self._depth += 1
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        first: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                line = first.get(key)
            except TypeError:
                raise _Refused(key_node.start_mark, "a key must be a plain value") from None
            if line is not None:
                raise _Refused(
                    key_node.start_mark, f"duplicate key {key!r} (first given at line {line})"
                )
            first[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep)


_FLOAT = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)
_Loader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:float"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))


def _one_line(text: str) -> str:
    """Whitespace runs (newlines of YAML's problem marks) become one space; control
    characters are shown escaped."""
    text = " ".join(text.split())
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)


def _node_lines(node: yaml.Node, path: Path_, out: dict[Path_, int]) -> None:
    """Record the 1-based line of every mapping key and sequence item under ``node``.

    The tree has no aliases (the loader refuses them), so this walk is linear in the text.
    """
    out[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            sub = (*path, key.value)
            _node_lines(value, sub, out)
            out[sub] = key.start_mark.line + 1
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _node_lines(item, (*path, i), out)


_INT_TAG = "tag:yaml.org,2002:int"
_DECIMAL = re.compile(r"[-+]?(?:0|[1-9][0-9_]*)")
_SEXAGESIMAL_FLOAT = re.compile(r"[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*")
_MAX_DIGITS = 30
"""Digits of the longest integer a config may write: far beyond every count's limit and
exact floats (16 digits); a number of thousands of digits is refused before Python's
int-to-string limit (4300 digits) turns it into a traceback."""


def _number_problem(text: str, tag: str) -> str | None:
    """What is wrong with a plain scalar that YAML 1.1 reads as a number a reader of the
    config would not see (base 60, hex, octal, binary), or that is too long; else None."""
    if tag == _INT_TAG:
        digits = sum(ch.isdigit() for ch in text)
        if _DECIMAL.fullmatch(text):
            if digits > _MAX_DIGITS:
                return f"an integer of {digits} digits is no value of a config"
            return None
        value = yaml.SafeLoader("").construct_yaml_int(yaml.ScalarNode(tag, text))
        if ":" in text:
            kind = "a base-60 (sexagesimal) number"
        elif text.lstrip("+-")[:2].lower() in ("0x", "0b"):
            kind = "a hexadecimal" if "x" in text.lower() else "a binary"
            kind += " number"
        else:
            kind = "an octal number (a leading 0)"
        return (
            f"{text} is {kind} in YAML 1.1, read as {value}: write numbers in decimal "
            f"(or quote it if it is text)"
        )
    if _SEXAGESIMAL_FLOAT.fullmatch(text):
        return (
            f"{text} is a base-60 (sexagesimal) number in YAML 1.1: write numbers in decimal "
            "(or quote it if it is text)"
        )
    return None


def _check_numbers(node: yaml.Node, path: Path_, lines: Mapping[Path_, int], source: str) -> None:
    """Refuse the plain scalars under ``node`` that :func:`_number_problem` finds, naming
    ``file:line: field``."""
    if isinstance(node, yaml.ScalarNode):
        if node.style is None and (what := _number_problem(node.value, node.tag)):
            raise InputError(_one_line(field_location(lines, source, path)), _one_line(what))
    elif isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            _check_numbers(value, (*path, key.value), lines, source)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _check_numbers(item, (*path, i), lines, source)


def _read_yaml(text: str, source: str) -> tuple[Any, dict[Path_, int]]:
    """The data of YAML ``text`` and the line of every field path in it."""
    lines: dict[Path_, int] = {}
    try:
        loader = _Loader(text)
        try:
            node = loader.get_single_node()
            if node is not None:
                _node_lines(node, (), lines)
                _check_numbers(node, (), lines, source)
            data = loader.construct_document(node) if node is not None else None
        finally:
            loader.dispose()
    except _Refused as exc:
        raise InputError(f"{source}:{exc.line}", _one_line(exc.what)) from None
    except ReaderError as exc:
        line = text.count("\n", 0, max(exc.position, 0)) + 1
        raise InputError(
            f"{source}:{line}",
            f"YAML: character #x{exc.character:04x} is not allowed (control characters "
            "cannot appear in a config)",
        ) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{source}:{mark.line + 1}" if mark is not None else source
        what = exc.problem or "invalid YAML"
        if exc.context:
            what = f"{what} ({exc.context})"
        raise InputError(where, _one_line(f"YAML syntax: {what}")) from None
    except yaml.YAMLError as exc:
        raise InputError(source, _one_line(f"YAML: {exc}")) from None
    return data, lines


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """The config models inside a field's annotation (through unions, lists, tuples)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    out: list[type[BaseModel]] = []
    if typing.get_origin(annotation) is not None or isinstance(annotation, types.UnionType):
        for arg in typing.get_args(annotation):
            out += _models_in(arg)
    return out


def _keys_at(root: type[BaseModel], loc: Path_) -> list[str]:
    """Valid keys of the model(s) that an error location (with pydantic's union tags)
    points into; ``loc`` ends with the offending key."""
    models: list[type[BaseModel]] = [root]
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        tagged = [m for m in models if m.__name__ == part]
        if tagged:
            models = tagged
            continue
        nxt: list[type[BaseModel]] = []
        for m in models:
            if part in m.model_fields:
                nxt += _models_in(m.model_fields[part].annotation)
        models = nxt
    return sorted({k for m in models for k in m.model_fields})


def _clean_loc(loc: Path_, data: Any) -> tuple[Path_, tuple[str, ...]]:
    """Split an error location into the field path and pydantic's union-member tags
    (``TargetConfig``, ``float``, ``literal['spindle']``)."""
    out: list[Any] = []
    tags: list[str] = []
    node: Any = data
    resolved = True  # ``node`` is the value at ``out``
    for part in loc:
        in_dict = isinstance(node, dict) and part in node
        in_list = isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node)
        if resolved and (in_dict or in_list):
            out.append(part)
            node = node[part]
        elif (
            resolved
            and isinstance(part, str)
            and (not isinstance(node, dict | list) or part[:1].isupper())
        ):
            tags.append(part)  # a union member's name, not a key of the data
        else:
            out.append(part)
            resolved = False
    return tuple(out), tuple(tags)


def format_path(loc: Path_) -> str:
    """``("controllers", 0, "name")`` → ``controllers[0].name``."""
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            name = str(part) if re.fullmatch(r"[\w-]+", str(part)) else repr(part)
            text += ("." if text else "") + name
    return text or "config"


_PATH = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*|\[\d+\])*")


def _parse_path(field: str) -> Path_ | None:
    """``controllers[0].name`` → ``("controllers", 0, "name")``; None if not a path."""
    if not _PATH.fullmatch(field):
        return None
    return tuple(
        int(p[1:-1]) if p.startswith("[") else p for p in re.findall(r"\[\d+\]|[^.\[\]]+", field)
    )


def field_location(lines: Mapping[Path_, int], source: str, field: str | Path_) -> str:
    """``file:line: field`` for a field path, at the line of its deepest part in the file
    (``file: field`` when no part of it is there)."""
    loc = _parse_path(field) if isinstance(field, str) else field
    text = field if isinstance(field, str) else format_path(field)
    if loc is None:
        return f"{source}: {text}"
    probe = loc
    while probe and probe not in lines:
        probe = probe[:-1]
    return f"{source}:{lines[probe]}: {text}" if probe in lines else f"{source}: {text}"


def _message(
    err: Any, loc: Path_, raw: Path_, lines: Mapping[Path_, int], root: type[BaseModel] | None
) -> str:
    """What is wrong; ``loc`` is the field path, ``raw`` pydantic's (with union tags),
    ``root`` the model validated (None: :class:`lobes.config.schema.Config`)."""
    from lobes.config.schema import Config

    msg = str(err["msg"]).removeprefix("Value error, ")
    value = err.get("input")
    if err["type"] == "extra_forbidden":
        keys = _keys_at(Config if root is None else root, raw)
        near = difflib.get_close_matches(str(loc[-1]), keys, n=1)
        return "unknown key" + (f" (did you mean `{near[0]}`?)" if near else "")
    if isinstance(value, bool) and err["type"] in ("float_type", "int_type", "literal_error"):
        return f"a boolean is not a number (got {str(value).lower()})"
    if "input" in err and err["type"] != "missing" and not isinstance(value, dict | list):
        return f"{msg} (got {_shown(value)})"
    return msg


def _shown(value: Any) -> str:
    """``repr(value)``; an integer too long for it (Python's limit: 4300 digits) by its size."""
    try:
        return repr(value)
    except ValueError:
        return f"an integer of about {int(value.bit_length() * 0.30103)} digits"


def _validation_error(
    exc: ValidationError,
    data: Any,
    lines: Mapping[Path_, int],
    root: type[BaseModel] | None = None,
) -> tuple[Path_, str]:
    """The one error to report of many: its field path and what is wrong (``root``: the
    model validated, default the config's)."""
    errors = []
    for err in exc.errors():
        loc, tags = _clean_loc(tuple(err["loc"]), data)
        error = err.get("ctx", {}).get("error")
        if isinstance(error, FieldError) and error.field:
            loc = (*loc, *(_parse_path(error.field) or ()))
        errors.append((err, loc, tags, tuple(err["loc"])))
    # A union member that has keys the data lacks is the wrong member: report the member
    # with the fewest unknown keys, and in it an unknown key first (a misspelled key also
    # makes its correct spelling "missing": report the spelling).
    extras: dict[tuple[str, ...], int] = {}
    for err, _, tags, _ in errors:
        extras[tags] = extras.get(tags, 0) + (err["type"] == "extra_forbidden")
    err, loc, _, raw = min(errors, key=lambda e: (extras[e[2]], e[0]["type"] != "extra_forbidden"))
    return loc, _message(err, loc, raw, lines, root)


def parse_config(text: str | Mapping[str, Any], source: str = "config") -> Config:
    """Validate a config given as YAML ``text`` or as a mapping of keys to values (as
    ``yaml.safe_load`` or a notebook would give).

    Parameters
    ----------
    text : str or mapping
        The config: YAML text, or its keys and values.
    source : str
        The name errors give for it (a file name).

    Returns
    -------
    Config
        The validated config (:func:`lobes.build_problem` turns it into SI objects).

    Raises
    ------
    lobes.InputError
        One line naming ``source``, the line (YAML only) and the field path.

    Examples
    --------
    >>> import lobes
    >>> cfg = lobes.parse_config('''
    ... structure:
    ...   modes: {x: [{frequency_hz: 922, damping_ratio: 0.011, stiffness_n_per_m: 1.34e6}]}
    ... cutting: {teeth: 2, kt_n_per_mm2: 600, kr: 0.3333, radial_immersion: 1.0}
    ... sweep: {spindle_speed_rpm: {min: 5000, max: 25000, points: 200}}
    ... ''')
    >>> result = lobes.run_sweep(lobes.build_problem(cfg, Path(".")))
    >>> result.method, round(result.cases[0].absolute.depth * 1e3, 4)
    ('zoa', 0.2981)
    >>> lobes.parse_config({"structure": {"modes": {"x": []}}, "cuttin": {}}, "notebook")
    Traceback (most recent call last):
    lobes.errors.InputError: notebook: cuttin: unknown key (did you mean `cutting`?)
    """
    from lobes.config.schema import Config

    if isinstance(text, Mapping):
        data: Any = dict(text)
        lines: dict[Path_, int] = {}
    elif isinstance(text, str):
        data, lines = _read_yaml(text, source)
    else:
        raise TypeError(f"parse_config takes YAML text or a mapping, not {type(text).__name__}")
    if not isinstance(data, dict):
        raise InputError(source, "the config must be a YAML mapping of keys to values")
    try:
        cfg = Config.model_validate(data)
    except ValidationError as exc:
        loc, what = _validation_error(exc, data, lines)
        raise InputError(_one_line(field_location(lines, source, loc)), _one_line(what)) from None
    cfg._origin = (source, lines)
    return cfg


def locate(cfg: Config, exc: InputError) -> InputError:
    """``exc`` on one line, with its ``where`` as ``file:line: field`` when it names a field
    of ``cfg`` (a config from :func:`parse_config`); ``exc`` itself if nothing changes."""
    from lobes.config.schema import Config

    where, what = _one_line(exc.where), _one_line(exc.what)
    known = cfg._origin
    loc = _parse_path(where)
    if known is not None and loc is not None and loc[0] in Config.model_fields:
        source, lines = known
        where = field_location(lines, source, where)
    if (where, what) == (exc.where, exc.what):
        return exc
    return InputError(where, what)


F = TypeVar("F", bound=Callable[..., Any])


def located(func: F) -> F:
    """Decorate a function whose first argument is a Config: its InputErrors that name a
    field path come out as ``file:line: field``."""

    @functools.wraps(func)
    def wrapper(cfg: Config, *args: Any, **kwargs: Any) -> Any:
        try:
            return func(cfg, *args, **kwargs)
        except InputError as exc:
            new = locate(cfg, exc)
            if new is exc:
                raise
            raise new from None

    return wrapper  # type: ignore[return-value]


def parse_yaml_model(text: str, source: str, model: type[M], what: str) -> M:
    """Validate YAML ``text`` (a file other than a config, named ``source`` in errors) as
    ``model``; ``what`` says what the mapping holds, for a file that is no mapping.
    Raises :class:`InputError`: one line, ``source:line: field: what is wrong``."""
    data, lines = _read_yaml(text, source)
    if not isinstance(data, dict):
        raise InputError(source, f"must be a YAML mapping ({what})")
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        loc, why = _validation_error(exc, data, lines, model)
        raise InputError(_one_line(field_location(lines, source, loc)), _one_line(why)) from None


def load_config(path: str | Path) -> tuple[Config, Path]:
    """Read and validate a config file; returns the config and its folder."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > MAX_CONFIG_BYTES:
            raise InputError(
                str(p), f"{size:,} bytes is too large for a config (at most {MAX_CONFIG_BYTES:,})"
            )
        text = p.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(str(p), "config file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(str(p), _one_line(f"cannot read the config: {exc}")) from None
    return parse_config(text, str(p)), p.resolve().parent
