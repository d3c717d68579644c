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
    from lobes.design.run import design_controller
    from lobes.stability.sweep import run_sweep

    assert lobes.design_controller is design_controller
    assert lobes.run_sweep is run_sweep

