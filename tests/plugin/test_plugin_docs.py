"""The first example of docs/plugins.md is a working plugin."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from fawkes import Application, interfaces
from fawkes.config import Configuration

DOC = Path(__file__).resolve().parents[2] / "docs" / "plugins.md"


def test_the_greeter_example_runs(make_app: Any) -> None:
    block = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)[0]
    namespace: dict[str, Any] = {"__name__": "docs_greeter"}
    exec(compile(block, str(DOC), "exec"), namespace)
    config = Configuration()
    config.set_string("/greeter/greeting", "good morning")
    app: Application = make_app(config)
    app.plugin_manager.register("greeter", namespace["GreeterPlugin"])
    app.plugin_manager.load("greeter")
    app.step(2)
    reader = app.blackboard.open_for_reading(interfaces.TestInterface, "Greeter")
    reader.read()
    assert (reader.test_string, reader.test_uint) == ("good morning", 2)
    reader.msgq_enqueue(interfaces.TestInterface.SetTestStringMessage(test_string="hi"))
    app.step(1)
    reader.read()
    assert (reader.test_string, reader.test_uint) == ("hi", 3)
    app.blackboard.close(reader)
