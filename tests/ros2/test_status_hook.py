"""Topics with rates in ``fawkes plugin list``: the ``plugin_status()`` hook, no DDS needed."""

from __future__ import annotations

import io
import time
from typing import Any

from rich.console import Console

from fawkes import Application
from fawkes.cli.plugin import _print_topics
from fawkes.config import Configuration
from fawkes.control import ControlHandlers
from fawkes.core import Thread
from fawkes.plugin import Plugin
from fawkes.plugins.ros2 import TopicStats


class _Reporting(Thread):
    def __init__(self) -> None:
        super().__init__(name="ReportingThread")
        self.stats = TopicStats("/scan", "sensor_msgs/msg/LaserScan", "out", "Laser360Interface::L")

    def plugin_status(self) -> dict[str, Any]:
        return {"node": "/fawkes", "topics": [self.stats.as_dict()]}


class _Broken(Thread):
    def plugin_status(self) -> dict[str, Any]:
        raise RuntimeError("boom")


class _Plugin(Plugin):
    description = "reports topics"

    def threads(self) -> list[Thread]:
        return [_Reporting(), _Broken(name="BrokenThread")]


def test_topic_rates_reach_plugin_list_and_its_table() -> None:
    app = Application(Configuration())
    try:
        app.plugin_manager.register("reporter", _Plugin)
        h = ControlHandlers(app, "unit")
        rows = {r["name"]: r for r in h.handle({"op": "plugin.list", "args": {}})["result"]}
        assert rows["reporter"]["status"] == []  # not loaded
        app.plugin_manager.load("reporter")
        thread = app.plugin_manager.threads_of("reporter")[0]
        assert isinstance(thread, _Reporting)
        for _ in range(5):
            thread.stats.tick()
            time.sleep(0.01)
        assert 0.0 < thread.stats.rate() <= 101.0  # 5 ticks at least 10 ms apart
        rows = {r["name"]: r for r in h.handle({"op": "plugin.list", "args": {}})["result"]}
        (status,) = rows["reporter"]["status"]  # the broken thread is skipped
        (topic,) = status["topics"]
        assert topic["topic"] == "/scan" and topic["count"] == 5 and "rate_hz" in topic
        buf = io.StringIO()
        _print_topics(Console(file=buf, width=200), rows["reporter"])
        text = buf.getvalue()
        assert (
            "/scan" in text and "sensor_msgs/msg/LaserScan" in text and "reporter: /fawkes" in text
        )
    finally:
        app.stop()


def test_rate_is_zero_without_recent_messages() -> None:
    st = TopicStats("/x", "std_msgs/msg/String", "in", "")
    assert st.rate() == 0.0
    st.tick()
    assert st.rate() == 0.0 and st.as_dict()["count"] == 1
