"""Issue 17 item 9: the error of a plugin whose thread fails in init() says things once."""

from __future__ import annotations

import pytest

from fawkes import Application
from fawkes.config import Configuration
from fawkes.core import Thread
from fawkes.errors import PluginLoadError
from fawkes.plugin import Plugin


class _BrokenThread(Thread):
    def __init__(self) -> None:
        super().__init__(name="BrokenThread")

    def init(self) -> None:
        raise ValueError("no sensor on /dev/ttyUSB9")


class _BrokenPlugin(Plugin):
    description = "test: its thread fails in init()"

    def threads(self) -> list[Thread]:
        return [_BrokenThread()]


def test_init_failure_names_plugin_thread_and_cause_once() -> None:
    app = Application(Configuration())
    try:
        app.plugin_manager.register("broken", _BrokenPlugin)
        with pytest.raises(PluginLoadError) as info:
            app.plugin_manager.load("broken")
        text = str(info.value)
        assert text.startswith("plugin 'broken': thread 'BrokenThread'"), text
        assert text.count("BrokenThread") == 1, text
        assert text.endswith("init() failed: ValueError: no sensor on /dev/ttyUSB9"), text
        assert "failed to initialise" not in text
        assert app.plugin_manager.loaded() == []
    finally:
        app.stop()
