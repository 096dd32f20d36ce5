"""Bundled plugins resolve interface types through the registry (issue 16, item 3).

The rule (docs/interop.md): a type in ``/fawkes/interfaces/paths`` takes precedence over the
bundled Python definition — also for the interfaces bundled plugins open, so a C++ reader of
``TestInterface::Example`` gets the hash it knows instead of "Hash mismatch".
"""

from __future__ import annotations

import ast
from pathlib import Path

from fawkes.app import Application
from fawkes.config import Configuration
from fawkes.interface import registry

from ._recordings import require_recordings

require_recordings()

PLUGINS = Path(__file__).resolve().parents[2] / "src" / "fawkes" / "plugins"
CPP_TEST_HASH = bytes.fromhex("e4e201a9c8878d3da3abc9cdf30f5a33")


def test_examples_writes_the_type_from_the_interface_paths() -> None:
    assert registry.get("TestInterface").hash() == CPP_TEST_HASH  # the corpus XML
    app = Application(Configuration())
    try:
        app.plugin_manager.load("examples")
        (info,) = app.blackboard.list("TestInterface", "Example")
        assert info.hash == CPP_TEST_HASH
        assert {i.hash for i in app.blackboard.list("TestInterface", "*")} == {CPP_TEST_HASH}
    finally:
        app.stop()


def test_no_bundled_plugin_uses_a_bundled_interface_class_directly() -> None:
    # Importing a class from fawkes.interfaces would bypass the paths: every bundled plugin
    # names its types (registry.get / a type name), so the rule holds for all of them.
    offenders = []
    for path in sorted(PLUGINS.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(
                "fawkes.interfaces"
            ):
                offenders.append(f"{path.relative_to(PLUGINS)}:{node.lineno}")
            if isinstance(node, ast.Import) and any(
                a.name.startswith("fawkes.interfaces") for a in node.names
            ):
                offenders.append(f"{path.relative_to(PLUGINS)}:{node.lineno}")
    assert offenders == []
