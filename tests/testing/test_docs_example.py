"""The complete example of docs/testing.md runs as written."""

from __future__ import annotations

import re
import sys
import types
from collections.abc import Iterator
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[2] / "docs" / "testing.md"


@pytest.fixture
def example_modules() -> Iterator[list[str]]:
    """The doc's python blocks: the plugin module (importable as my_robot.controller), the test."""
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)
    assert len(blocks) == 2
    package = types.ModuleType("my_robot")
    package.__path__ = []
    module = types.ModuleType("my_robot.controller")
    sys.modules["my_robot"] = package
    sys.modules["my_robot.controller"] = module
    try:
        exec(compile(blocks[0], f"{DOC}:plugin", "exec"), module.__dict__)
        yield blocks
    finally:
        del sys.modules["my_robot.controller"]
        del sys.modules["my_robot"]


def test_the_documented_tests_pass(example_modules: list[str]) -> None:
    namespace: dict[str, object] = {"__name__": "doc_example_tests"}
    exec(compile(example_modules[1], f"{DOC}:tests", "exec"), namespace)
    tests = [f for name, f in namespace.items() if name.startswith("test_") and callable(f)]
    assert len(tests) == 2
    for test in tests:
        test()
