"""What the pages are built from: meta plugin state, reader counts, the API docs page.

Issue 17 items 7 (a meta plugin's state is derived from its members), 8 (the interface list
and an interface's detail count readers the same way) and 15 (``/docs``, offline).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any

import httpx2 as httpx
import pytest
from starlette.testclient import TestClient

from fawkes.interfaces import Position3DInterface
from fawkes.testing import wait_until

from .conftest import TOKEN, Running, start_app
from .test_ws import receive_until, ws_url

AUTH = {"Authorization": f"Bearer {TOKEN}"}
POSE = "Position3DInterface::Pose"


@pytest.fixture
def meta() -> Iterator[Running]:
    """The web view and a meta plugin ``pair`` of two test plugins."""
    r = start_app("webview", settings={"/fawkes/meta_plugins/pair": ("quiet,page", "string")})
    try:
        yield r
    finally:
        r.app.stop()


def plugin(c: TestClient, name: str) -> dict[str, Any]:
    rows = [p for p in c.get("/api/plugins").json() if p["name"] == name]
    assert len(rows) == 1, rows
    return rows[0]


def test_meta_plugin_state_is_derived_from_its_members(meta: Running) -> None:
    pm = meta.app.plugin_manager
    with TestClient(meta.thread.server.app, base_url=meta.url) as c:
        assert plugin(c, "pair")["state"] == "unloaded" and plugin(c, "pair")["meta"]
        r = c.put("/api/plugins/pair", json={"desired_state": "loaded"}, headers=AUTH)
        assert r.status_code == 200 and r.json()["state"] == "loaded", r.text
        # a member unloaded: partial, naming which one
        pm.unload("quiet")
        row = plugin(c, "pair")
        assert row["state"] == "partial" and not row["loaded"]
        assert row["members"] == [
            {"name": "quiet", "loaded": False},
            {"name": "page", "loaded": True},
        ]
        # loaded again by itself (the manager forgot the meta plugin): loaded, not "unloaded"
        pm.load("quiet")
        assert not pm.is_loaded("pair")
        assert plugin(c, "pair")["state"] == "loaded"
        # a member reloaded through the web view
        r = c.post("/api/plugins/page/reload", headers=AUTH)
        assert r.status_code == 200, r.text
        assert plugin(c, "pair")["state"] == "loaded"
        # unloading a meta plugin the manager no longer counts unloads its members
        pm.unload("quiet")
        pm.load("quiet")
        r = c.put("/api/plugins/pair", json={"desired_state": "unloaded"}, headers=AUTH)
        assert r.status_code == 200 and r.json()["state"] == "unloaded", r.text
        assert not pm.is_loaded("quiet") and not pm.is_loaded("page")


def test_a_meta_plugin_of_the_web_view_stays_protected(meta: Running) -> None:
    meta.app.config.set_value("/fawkes/meta_plugins/mine", "quiet,webview", "string")
    with TestClient(meta.thread.server.app, base_url=meta.url) as c:
        row = plugin(c, "mine")
        assert row["protected"] and row["state"] == "partial"
        r = c.put("/api/plugins/mine", json={"desired_state": "unloaded"}, headers=AUTH)
        assert r.status_code == 409 and "stop the web view itself" in r.json()["error"]
    assert meta.app.plugin_manager.is_loaded("webview")


def test_list_and_detail_count_readers_alike(running: Running) -> None:
    """The web view's own readers (its hub, the request's) are hidden in both places."""
    bb = running.app.blackboard
    other = bb.open_for_reading(Position3DInterface, "Pose", "tester")
    try:
        with TestClient(running.thread.server.app, base_url=running.url) as c:
            with c.websocket_connect(ws_url(c)) as ws:
                ws.send_text(json.dumps({"op": "subscribe", "uids": [POSE]}))
                receive_until(ws, lambda m: m["type"] == "data")
                hub = running.thread.server.app.state.hub
                assert hub.open_readers() == 1  # the web view does hold a reader now
                assert POSE in {i.uid for i in bb.list_all()}
                raw = bb.list("Position3DInterface", "Pose")[0]
                assert raw.num_readers == 2 and sorted(raw.readers) == ["tester", "webview"]
                listed = [i for i in c.get("/api/blackboard/interfaces").json() if i["uid"] == POSE]
                detail = c.get("/api/blackboard/interfaces/Position3DInterface/Pose").json()
                for info in (listed[0], detail):
                    assert info["num_readers"] == 1 and info["readers"] == ["tester"], info
                ws.send_text(json.dumps({"op": "interfaces", "enable": True}))
                msg = receive_until(ws, lambda m: m["type"] == "interfaces")
                streamed = next(i for i in msg["interfaces"] if i["uid"] == POSE)
                assert streamed["num_readers"] == 1 and streamed["readers"] == ["tester"]
    finally:
        bb.close(other)
    assert wait_until(lambda: running.thread.server.app.state.hub.open_readers() == 0, 5.0)


def test_docs_page_is_served_offline(running: Running) -> None:
    with httpx.Client(base_url=running.url, timeout=10) as c:
        page = c.get("/docs")
        assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
        for asset in ("/static/docs.js", "/static/docs.css"):
            assert asset in page.text
            assert c.get(asset).status_code == 200
        assert "http://" not in page.text and "https://" not in page.text
        assert "http" not in c.get("/static/docs.js").text.replace("http.response", "")
        spec = c.get("/api/openapi.json").json()
        assert "partial" in spec["components"]["schemas"]["Plugin"]["properties"]["state"]["enum"]
