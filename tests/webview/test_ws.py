"""The WebSocket /api/ws: interface data, log records, statistics and lists, streamed live."""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from starlette.testclient import TestClient

from fawkes.testing import wait_until

from .conftest import Running

POSE = "Position3DInterface::Pose"


@pytest.fixture
def client(running: Running) -> Iterator[TestClient]:
    with TestClient(running.thread.server.app, base_url=running.url) as c:
        yield c


def ws_url(client: TestClient) -> str:
    """The WebSocket's URL at the client's base URL (the Host the web view answers)."""
    return str(client.base_url).rstrip("/").replace("http", "ws", 1) + "/api/ws"


def receive_until(
    ws: Any, pred: Callable[[dict[str, Any]], bool], limit: int = 200
) -> dict[str, Any]:
    """The first message that satisfies ``pred`` (at most ``limit`` messages are read)."""
    for _ in range(limit):
        msg = json.loads(ws.receive_text())
        if pred(msg):
            return msg
    raise AssertionError("no such message")


def test_subscribed_interface_data_streams(client: TestClient, running: Running) -> None:
    hub = running.thread.server.app.state.hub
    bb = running.app.blackboard
    readers_before = bb.statistics().readers
    with client.websocket_connect(ws_url(client)) as ws:
        ws.send_text(json.dumps({"op": "subscribe", "uids": [POSE]}))
        first = receive_until(ws, lambda m: m["type"] == "data")
        assert first["uid"] == POSE and len(first["data"]["translation"]) == 3
        later = receive_until(
            ws,
            lambda m: (
                m["type"] == "data" and m["data"]["translation"] != first["data"]["translation"]
            ),
        )
        assert later["timestamp"] >= first["timestamp"]
        assert hub.open_readers() == 1
        assert bb.statistics().readers == readers_before + 1
        ws.send_text(json.dumps({"op": "unsubscribe", "uids": [POSE]}))
        assert wait_until(lambda: hub.open_readers() == 0, 5.0)
    assert wait_until(lambda: hub.clients() == 0, 5.0)
    assert bb.statistics().readers == readers_before


def test_updates_are_paced(client: TestClient) -> None:
    """The fake demo writes every main-loop iteration (30 Hz); clients get at most ~10 Hz."""
    with client.websocket_connect(ws_url(client)) as ws:
        ws.send_text(json.dumps({"op": "subscribe", "uids": [POSE]}))
        receive_until(ws, lambda m: m["type"] == "data")
        start = time.monotonic()
        for _ in range(10):
            receive_until(ws, lambda m: m["type"] == "data")
        assert time.monotonic() - start >= 0.5


def test_missing_interface_and_bad_requests(client: TestClient) -> None:
    with client.websocket_connect(ws_url(client)) as ws:
        ws.send_text(json.dumps({"op": "subscribe", "uids": ["NavigatorInterface::Nope"]}))
        assert (
            receive_until(ws, lambda m: m["type"] == "missing")["uid"] == "NavigatorInterface::Nope"
        )
        for bad in (
            "{nope",
            "[1]",
            json.dumps({"op": "dance"}),
            json.dumps({"op": "subscribe"}),
            json.dumps({"op": "log", "level": "loud"}),
            json.dumps({"op": "subscribe", "uids": ["x"]}),
        ):
            ws.send_text(bad)
            assert receive_until(ws, lambda m: m["type"] == "error")["error"]
        # still serving
        ws.send_text(json.dumps({"op": "subscribe", "uids": [POSE]}))
        assert receive_until(ws, lambda m: m["type"] == "data")["uid"] == POSE


def test_log_stream(client: TestClient, running: Running) -> None:
    with client.websocket_connect(ws_url(client)) as ws:
        ws.send_text(json.dumps({"op": "log", "level": "warn"}))
        ws.send_text(json.dumps({"op": "stats", "enable": True}))
        receive_until(ws, lambda m: m["type"] == "stats")  # the log stream is set up by now
        running.app.logger.log_info("tester", "not shown at warn")
        running.app.logger.log_warn("tester", f"watch out {running.token}")
        msg = receive_until(ws, lambda m: m["type"] == "log")
        texts = [r["message"] for r in msg["records"]]
        assert "watch out (token)" in texts
        assert "not shown at warn" not in texts


def test_log_backlog_then_live_without_duplicates(client: TestClient, running: Running) -> None:
    running.app.logger.log_warn("tester", "before the stream")
    with client.websocket_connect(ws_url(client)) as ws:
        ws.send_text(json.dumps({"op": "log", "level": "info", "backlog": 50}))
        backlog = receive_until(ws, lambda m: m["type"] == "log")
        assert backlog["backlog"] is True
        assert backlog["records"][0]["message"] == "before the stream"  # newest first
        running.app.logger.log_warn("tester", "after the stream started")
        live = receive_until(ws, lambda m: m["type"] == "log")
        assert not live.get("backlog")
        texts = [r["message"] for r in live["records"]]
        assert "after the stream started" in texts and "before the stream" not in texts


def test_stats_interfaces_and_plugins_streams(client: TestClient, running: Running) -> None:
    with client.websocket_connect(ws_url(client)) as ws:
        ws.send_text(json.dumps({"op": "stats", "enable": True}))
        stats = receive_until(ws, lambda m: m["type"] == "stats")
        assert stats["stats"]["mainloop"]["iterations"] >= 0
        ws.send_text(json.dumps({"op": "interfaces", "enable": True}))
        listed = receive_until(ws, lambda m: m["type"] == "interfaces")
        assert POSE in {i["uid"] for i in listed["interfaces"]}
        ws.send_text(json.dumps({"op": "plugins", "enable": True}))
        plugins = receive_until(ws, lambda m: m["type"] == "plugins")
        assert {"fakedemo", "webview"} <= {p["name"] for p in plugins["plugins"] if p["loaded"]}
        running.app.plugin_manager.load("quiet")
        again = receive_until(ws, lambda m: m["type"] == "plugins")
        assert "quiet" in {p["name"] for p in again["plugins"] if p["loaded"]}


def test_reader_is_let_go_when_the_writer_leaves(client: TestClient, running: Running) -> None:
    hub = running.thread.server.app.state.hub
    bb = running.app.blackboard
    with client.websocket_connect(ws_url(client)) as ws:
        ws.send_text(json.dumps({"op": "subscribe", "uids": [POSE]}))
        receive_until(ws, lambda m: m["type"] == "data")
        running.app.plugin_manager.unload("fakedemo")
        # the web view's reader alone must not keep the interface alive
        assert wait_until(lambda: not bb.list("Position3DInterface", "Pose"), 5.0)
        assert hub.open_readers() == 0
        running.app.plugin_manager.load("fakedemo")
        assert receive_until(ws, lambda m: m["type"] == "data")["uid"] == POSE


def test_unload_with_a_browser_connected_is_clean(running: Running) -> None:
    """A live WebSocket over real loopback does not hold up the unload; the client sees it close."""
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect

    url = running.url.replace("http://", "ws://") + "/api/ws"
    bb = running.app.blackboard
    with connect(url, open_timeout=10) as ws:
        ws.send(json.dumps({"op": "subscribe", "uids": [POSE]}))
        ws.send(json.dumps({"op": "log", "level": "debug"}))
        for _ in range(50):
            if json.loads(ws.recv(timeout=10))["type"] == "data":
                break
        start = time.monotonic()
        running.app.plugin_manager.unload("webview")
        assert time.monotonic() - start < 8.0
        with pytest.raises(ConnectionClosed):
            for _ in range(1000):
                ws.recv(timeout=10)
    assert all("webview" not in i.readers for i in bb.list_all())
    logger = running.app.logger
    target = logger.network_target
    assert target is None or not target.listeners()
