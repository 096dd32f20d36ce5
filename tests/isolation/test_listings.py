"""Isolated plugins in the listings: ``plugin.list`` (what ``fawkes plugin list`` shows),
``stats`` (``fawkes stats``), the web view's plugin list, and ``fawkes run --isolate``."""

import os
import signal
from typing import Any

import pytest

from fawkes.cli.run import _isolated
from fawkes.control.handlers import handle_request
from fawkes.errors import PluginNotFoundError
from fawkes.testing import wait_until
from fawkes.webview.api_system import plugin_list

pytestmark = pytest.mark.multiprocess


def _call(app: Any, op: str) -> Any:
    reply = handle_request(app, {"op": op, "args": {}})
    assert reply.get("ok", True) is not False, reply
    return reply["result"]


def test_plugin_list_and_stats_show_the_worker(iso_app: Any) -> None:
    app = iso_app(("iso_counter",))
    app.plugin_manager.load("iso_counter")
    pid = app.plugin_manager.isolation_info("iso_counter")["pid"]
    rows = {r["name"]: r for r in _call(app, "plugin.list")}
    assert rows["iso_counter"]["isolated"]["pid"] == pid
    assert rows["iso_counter"]["threads"] == ["CounterThread"]
    assert rows["iso_producer"]["isolated"] is None
    workers = _call(app, "stats")["workers"]
    assert workers[0]["plugin"] == "iso_counter" and workers[0]["pid"] == pid
    assert workers[0]["rss_bytes"] > 0
    os.kill(pid, signal.SIGKILL)
    assert wait_until(lambda: not app.plugin_manager.is_loaded("iso_counter"), 10)
    rows = {r["name"]: r for r in _call(app, "plugin.list")}
    assert not rows["iso_counter"]["loaded"]
    assert "SIGKILL" in rows["iso_counter"]["last_failure"]
    assert _call(app, "stats")["workers"] == []


def test_web_view_plugin_list_marks_isolated_plugins(iso_app: Any) -> None:
    app = iso_app(("iso_counter",))
    app.plugin_manager.load("iso_counter")

    class Services:
        plugin_manager = app.plugin_manager
        config = app.config

        def protected_plugins(self) -> set[str]:
            return set()

    rows = {r["name"]: r for r in plugin_list(Services())}  # type: ignore[arg-type]
    assert (
        rows["iso_counter"]["isolated"]["pid"]
        == app.plugin_manager.isolation_info("iso_counter")["pid"]
    )


def test_isolate_option_takes_names_and_lists() -> None:
    assert _isolated(["navigator", "a,b.c"]) == ["navigator", "a", "b.c"]
    with pytest.raises(PluginNotFoundError, match="dotted Python identifier"):
        _isolated(["../evil"])
