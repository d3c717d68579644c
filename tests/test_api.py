"""The public API: one list in ``lobes/__init__.py``, every name and subpackage importable."""

from __future__ import annotations

import pkgutil

import lobes


def test_every_public_name_resolves() -> None:
    missing = [name for name in lobes.__all__ if not hasattr(lobes, name)]
    assert missing == []


def test_every_subpackage_and_top_level_module_is_an_attribute() -> None:
    names = {m.name for m in pkgutil.iter_modules(lobes.__path__) if not m.name.startswith("_")}
    assert names  # the package has modules to check
    assert sorted(n for n in names if not hasattr(lobes, n)) == []


def test_public_names_are_the_defining_objects() -> None:
    from lobes.config.design_build import design_controller
    from lobes.stability.sweep import run_sweep

    assert lobes.design_controller is design_controller
    assert lobes.run_sweep is run_sweep


def test_the_core_imports_no_config_cli_or_io() -> None:
    """The layer rule, read from the modules' own imports: the core (amb/, stability/,
    sim/, design/ and the top-level modules) never imports the config, CLI or file layers."""
    import ast
    from pathlib import Path

    root = Path(lobes.__file__).parent
    outer = ("lobes.config", "lobes.cli", "lobes.io")
    core = [
        *(p for d in ("amb", "stability", "sim", "design") for p in (root / d).rglob("*.py")),
        *(p for p in root.glob("*.py") if p.name != "__init__.py"),
    ]
    assert len(core) > 20
    found = []
    for path in core:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom)
                else []
            )
            found += [f"{path.relative_to(root)}: {n}" for n in names if n.startswith(outer)]
    assert found == []


def test_a_config_round_trips_through_the_keys_it_sets() -> None:
    """design.yaml is written from ``model_dump(exclude_unset=True)``: for every bundled
    config that mapping parses back to the same config."""
    from pathlib import Path

    configs = sorted((Path(__file__).resolve().parents[1] / "configs").glob("*.yaml"))
    assert len(configs) >= 8
    for path in configs:
        cfg, _ = lobes.load_config(path)
        again = lobes.parse_config(cfg.model_dump(mode="json", exclude_unset=True))
        assert again == cfg, path.name


def test_modules_use_only_each_others_public_names() -> None:
    """What one module takes from another has a public name: no ``from lobes.x import _y``."""
    import ast
    from pathlib import Path

    root = Path(lobes.__file__).parent
    private = [
        f"{path.relative_to(root)}: {node.module}.{alias.name}"
        for path in root.rglob("*.py")
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("lobes")
        for alias in node.names
        if alias.name.startswith("_") and not alias.name.startswith("__")
    ]
    assert private == []
