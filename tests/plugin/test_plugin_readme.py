"""The README section "Write a plugin in 20 lines" is real: extracted and run as shown."""

from __future__ import annotations

import ast
import re
from pathlib import Path
from typing import Any

import pytest

from fawkes import Application
from fawkes.plugin import Plugin

from ._support import read_field

README = Path(__file__).resolve().parents[2] / "README.md"
START, END = "<!-- plugin-example:start -->", "<!-- plugin-example:end -->"


def _section() -> str:
    text = README.read_text(encoding="utf-8")
    assert text.count(START) == 1 and text.count(END) == 1
    return text[text.index(START) + len(START) : text.index(END)]


def _blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", _section(), flags=re.S)


def _plugin_namespace() -> dict[str, Any]:
    namespace: dict[str, Any] = {"__name__": "readme_counter"}
    exec(compile(_blocks()[0], "README.md", "exec"), namespace)
    return namespace


def test_the_section_has_its_title_and_a_plugin_of_at_most_20_lines() -> None:
    section = _section()
    assert "## Write a plugin in 20 lines" in section
    blocks = _blocks()
    assert len(blocks) >= 2
    assert len(blocks[0].rstrip("\n").splitlines()) <= 20


def test_the_example_uses_only_the_public_api() -> None:
    for block in _blocks():
        for node in ast.walk(ast.parse(block)):
            if isinstance(node, ast.ImportFrom):
                assert node.module is not None
                assert node.module.split(".")[0] == "fawkes"
                assert not any(p.startswith("_") for p in node.module.split("."))
                for alias in node.names:
                    assert not alias.name.startswith("_")
                    module = __import__(node.module, fromlist=["__all__"])
                    assert alias.name in getattr(module, "__all__", ()), alias.name
            elif isinstance(node, ast.Attribute):
                assert not node.attr.startswith("_"), node.attr


def test_the_plugin_block_defines_a_plugin_that_counts(make_app: Any) -> None:
    namespace = _plugin_namespace()
    cls = namespace["CounterPlugin"]
    assert issubclass(cls, Plugin)
    app: Application = make_app()
    app.plugin_manager.register("counter", cls)
    app.plugin_manager.load("counter")
    app.step(5)
    assert read_field(app, "Counter") == 5
    assert [t.name for t in app.plugin_manager.threads_of("counter")] == ["CounterThread"]
    app.plugin_manager.unload("counter")
    assert app.blackboard.list_all() == []


def test_the_run_block_prints_three(capsys: pytest.CaptureFixture[str]) -> None:
    namespace = _plugin_namespace()
    exec(compile(_blocks()[1], "README.md", "exec"), namespace)
    assert capsys.readouterr().out.strip() == "3"
    assert not namespace["app"].is_running()


def test_the_plugin_block_works_as_a_file_in_a_plugin_dir(
    dir_app: Application, plugin_dir: Path
) -> None:
    (plugin_dir / "counter.py").write_text(_blocks()[0], encoding="utf-8")
    dir_app.plugin_manager.load("counter")
    dir_app.step(2)
    assert read_field(dir_app, "Counter") == 2
