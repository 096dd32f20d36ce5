"""REST API of the web view (SPEC §17): blackboard, plugins, config, log, stats, OpenAPI.

Most requests go through Starlette's TestClient against the server's ASGI app; the first
tests also speak real HTTP over loopback to the port the plugin bound.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from pathlib import Path

import httpx2 as httpx
import pytest
from starlette.routing import Route, WebSocketRoute
from starlette.testclient import TestClient

from fawkes import Application
from fawkes.config import Configuration
from fawkes.errors import PluginLoadError
from fawkes.interfaces import NavigatorInterface
from fawkes.testing import wait_until

from ._fakes import BROKEN_REASON
from .conftest import Running, start_app

NAV = "/api/blackboard/interfaces/NavigatorInterface/Navigator"


@pytest.fixture
def client(running: Running) -> Iterator[TestClient]:
    with TestClient(
        running.thread.server.app, base_url=running.url, raise_server_exceptions=False
    ) as c:
        yield c


# ---------------------------------------------------------------------- real HTTP, lifecycle


def test_real_http_over_loopback(running: Running) -> None:
    assert running.url.startswith("http://127.0.0.1:")
    assert running.thread.server.port > 0
    with httpx.Client(base_url=running.url, timeout=10) as c:
        r = c.get("/api/blackboard/interfaces")
        assert r.status_code == 200
        uids = {i["uid"] for i in r.json()}
        assert {"Position3DInterface::Pose", "NavigatorInterface::Navigator"} <= uids
        page = c.get("/")
        assert page.status_code == 200
        assert '<canvas id="robot-canvas"' in page.text
        assert "default-src 'self'" in page.headers["content-security-policy"]
        for asset in ("app.js", "pages.js", "robot.js", "charts.js", "style.css", "favicon.svg"):
            assert c.get(f"/static/{asset}").status_code == 200, asset


def test_pages_use_no_outside_resources(running: Running) -> None:
    with httpx.Client(base_url=running.url, timeout=10) as c:
        texts = [c.get("/").text] + [
            c.get(f"/static/{a}").text for a in ("app.js", "pages.js", "robot.js", "style.css")
        ]
    for text in texts:
        assert "http://" not in text and "https://" not in text


def test_unload_stops_the_server_and_releases_everything(running: Running) -> None:
    url = running.url
    bb = running.app.blackboard
    assert httpx.get(url + "/api/plugins", timeout=10).status_code == 200
    running.app.plugin_manager.unload("webview")
    with pytest.raises(httpx.TransportError):
        httpx.get(url + "/api/plugins", timeout=2)
    assert all("webview" not in i.readers for i in bb.list_all())


def test_taken_port_fails_the_load_with_the_reason(running: Running) -> None:
    port = running.thread.server.port
    cfg = Configuration()
    cfg.set_value("/webview/port", port, "uint")
    other = Application(cfg)
    try:
        with pytest.raises(PluginLoadError, match=str(port)):
            other.plugin_manager.load("webview")
    finally:
        other.stop()


def test_token_is_stored_per_instance_unless_configured() -> None:
    """Without /webview/token the instance's stored token is used, the same after a restart;
    it is never logged (SPEC §24)."""
    settings = {"/fawkes/instance_name": ("stable-token-test", "string")}
    a = start_app("webview", token="", settings=settings)
    try:
        token = a.thread.token
        assert len(token) >= 16
        cache = a.app.logger.cache_target
        assert cache is not None
        assert not any(token in r.message for r in cache.records())
        assert any("fawkes webview token" in r.message for r in cache.records())
    finally:
        a.app.stop()
    b = start_app("webview", token="", settings=settings)
    try:
        assert b.thread.token == token
        r = httpx.put(
            b.url + "/api/plugins/quiet",
            json={"desired_state": "loaded"},
            headers={"Authorization": f"Bearer {token}"},
            timeout=10,
        )
        assert r.status_code == 200, r.text
    finally:
        b.app.stop()


# ---------------------------------------------------------------------- blackboard


def test_list_interfaces_shape(client: TestClient) -> None:
    r = client.get("/api/blackboard/interfaces")
    assert r.status_code == 200
    by_uid = {i["uid"]: i for i in r.json()}
    pose = by_uid["Position3DInterface::Pose"]
    assert pose["type"] == "Position3DInterface" and pose["id"] == "Pose"
    assert pose["writer"] == "FakeDemoThread" and pose["has_writer"] is True
    assert len(pose["hash"]) == 32 and isinstance(pose["readers"], list)
    assert isinstance(pose["timestamp"], float)
    only = client.get("/api/blackboard/interfaces", params={"type": "Nav*"}).json()
    assert {i["type"] for i in only} == {"NavigatorInterface", "NavPathInterface"}


def test_interface_data(client: TestClient, running: Running) -> None:
    # The fake robot writes its first pose in its first WORLDSTATE hook after the load; on a
    # loaded machine the request can come before that iteration.
    url = "/api/blackboard/interfaces/Position3DInterface/Pose/data"
    assert wait_until(lambda: client.get(url).json().get("frame") == "map", 10.0)
    r = client.get(url)
    assert r.status_code == 200
    data = r.json()
    assert data["frame"] == "map" and len(data["translation"]) == 3
    assert float(r.headers["x-fawkes-timestamp"]) > 0
    nav = client.get(NAV + "/data").json()
    assert nav["drive_mode"] == "MovingNotAllowed"  # enums by item name


def test_reader_per_request_is_closed(client: TestClient, running: Running) -> None:
    bb = running.app.blackboard
    before = bb.statistics().readers
    for _ in range(5):
        assert client.get(NAV + "/data").status_code == 200
        assert client.get(NAV).status_code == 200
    assert client.get("/api/blackboard/interfaces/NavigatorInterface/Nope/data").status_code == 404
    assert bb.statistics().readers == before
    assert not bb.list("NavigatorInterface", "Nope")  # a 404 never creates the interface


def test_unknown_interface_is_a_404_json_error(client: TestClient) -> None:
    for path in (
        "/api/blackboard/interfaces/NavigatorInterface/Nope/data",
        "/api/blackboard/interfaces/NoSuchInterface/X/data",
        "/api/blackboard/interfaces/NoSuchInterface/X",
    ):
        r = client.get(path)
        assert r.status_code == 404, path
        assert r.headers["content-type"].startswith("application/json")
        assert "Nope" in r.json()["error"] or "NoSuchInterface" in r.json()["error"]
    bad = client.get("/api/blackboard/interfaces/Bad*Type/X/data")
    assert bad.status_code == 400 and "Bad*Type" in bad.json()["error"]
    assert client.get("/api/nothing/here").json()["status"] == 404


def test_interface_detail_has_schema(client: TestClient) -> None:
    d = client.get(NAV).json()
    assert d["uid"] == "NavigatorInterface::Navigator"
    fields = {f["name"]: f for f in d["fields"]}
    assert fields["dest_x"]["kind"] == "float"
    assert fields["drive_mode"]["kind"] == "enum"
    assert "AllowBackward" in fields["drive_mode"]["enum"]
    messages = {m["name"]: m for m in d["messages"]}
    goto = {f["name"] for f in messages["CartesianGotoMessage"]["fields"]}
    assert goto == {"x", "y", "orientation"}
    assert d["data"]["final"] is True


def test_send_message_needs_the_token(client: TestClient, running: Running) -> None:
    path = NAV + "/messages/CartesianGotoMessage"
    r = client.post(path, json={"x": 1.0, "y": 2.0})
    assert r.status_code == 401
    assert "token" in r.json()["error"]
    assert r.headers["www-authenticate"] == "Bearer"
    r = client.post(path, json={"x": 1.0}, headers={"Authorization": "Bearer wrong"})
    assert r.status_code == 403
    r = client.post(path, json={"x": 1.0}, headers={"Authorization": "Basic abc"})
    assert r.status_code == 401


def test_send_message_reaches_the_writer(client: TestClient, running: Running) -> None:
    r = client.post(
        NAV + "/messages/CartesianGotoMessage",
        json={"x": 3.5, "y": -1.25, "orientation": 0.5},
        headers=running.auth,
    )
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["msgid"] >= 1 and body["message_type"] == "CartesianGotoMessage"

    def dest() -> float:
        return float(client.get(NAV + "/data").json()["dest_x"])

    assert wait_until(lambda: dest() == 3.5, 10.0)
    # the short name works too
    r = client.post(NAV + "/messages/Stop", json={}, headers=running.auth)
    assert r.status_code == 200 and r.json()["message_type"] == "StopMessage"


def test_bad_field_value_is_a_400_naming_the_field(client: TestClient, running: Running) -> None:
    path = NAV + "/messages/CartesianGotoMessage"
    cases = [
        ({"x": "far"}, "x"),
        ({"y": [1, 2]}, "y"),
        ({"x": 1e39}, "x"),
        ({"speed": 1.0}, "speed"),
    ]
    for values, name in cases:
        r = client.post(path, json=values, headers=running.auth)
        assert r.status_code == 400, values
        assert r.json()["field"] == name
        assert name in r.json()["error"]
    r = client.post(
        NAV + "/messages/SetDriveModeMessage", json={"drive_mode": "Sideways"}, headers=running.auth
    )
    assert r.status_code == 400 and r.json()["field"] == "drive_mode"
    assert "AllowBackward" in r.json()["error"]
    ok = client.post(
        NAV + "/messages/SetDriveModeMessage",
        json={"drive_mode": "AllowBackward"},
        headers=running.auth,
    )
    assert ok.status_code == 200


def test_unknown_message_type_and_bad_bodies(client: TestClient, running: Running) -> None:
    r = client.post(NAV + "/messages/FlyMessage", json={}, headers=running.auth)
    assert r.status_code == 404
    assert "CartesianGotoMessage" in r.json()["error"]
    r = client.post(
        NAV + "/messages/StopMessage",
        content=b"{not json",
        headers={**running.auth, "Content-Type": "application/json"},
    )
    assert r.status_code == 400 and "JSON" in r.json()["error"]
    r = client.post(NAV + "/messages/StopMessage", json=[1, 2], headers=running.auth)
    assert r.status_code == 400
    big = client.post(NAV + "/messages/StopMessage", content=b" " * (2 << 20), headers=running.auth)
    assert big.status_code in (400, 413)
    # the server still answers
    assert client.get(NAV + "/data").status_code == 200


def test_message_to_interface_without_writer_is_refused(
    client: TestClient, running: Running
) -> None:
    bb = running.app.blackboard
    reader = bb.open_for_reading(NavigatorInterface, "Orphan", "test")
    try:
        r = client.post(
            "/api/blackboard/interfaces/NavigatorInterface/Orphan/messages/StopMessage",
            json={},
            headers=running.auth,
        )
        assert r.status_code == 409 and "writer" in r.json()["error"]
    finally:
        bb.close(reader)


# ---------------------------------------------------------------------- plugins


def test_plugins_list(client: TestClient) -> None:
    plugins = {p["name"]: p for p in client.get("/api/plugins").json()}
    assert plugins["fakedemo"]["loaded"] is True
    assert plugins["fakedemo"]["threads"] == ["FakeDemoThread"]
    assert plugins["quiet"]["state"] == "unloaded"
    assert plugins["webview"]["protected"] is True


def test_plugin_unload_and_load(client: TestClient, running: Running) -> None:
    pm = running.app.plugin_manager
    r = client.put("/api/plugins/quiet", json={"desired_state": "loaded"}, headers=running.auth)
    assert r.status_code == 200 and r.json()["state"] == "loaded"
    assert pm.is_loaded("quiet")
    r = client.put("/api/plugins/quiet", json={"desired_state": "unloaded"}, headers=running.auth)
    assert r.status_code == 200 and r.json()["loaded"] is False
    assert not pm.is_loaded("quiet")
    r = client.post("/api/plugins/fakedemo/reload", headers=running.auth)
    assert r.status_code == 200 and pm.is_loaded("fakedemo")


def test_plugin_requests_are_checked(client: TestClient, running: Running) -> None:
    assert client.put("/api/plugins/quiet", json={"desired_state": "loaded"}).status_code == 401
    r = client.put("/api/plugins/quiet", json={"desired_state": "maybe"}, headers=running.auth)
    assert r.status_code == 400 and "desired_state" in r.json()["error"]
    r = client.put("/api/plugins/nosuch", json={"desired_state": "loaded"}, headers=running.auth)
    assert r.status_code == 404
    r = client.put("/api/plugins/webview", json={"desired_state": "unloaded"}, headers=running.auth)
    assert r.status_code == 409 and running.app.plugin_manager.is_loaded("webview")


def test_plugin_load_failure_gives_the_reason(client: TestClient, running: Running) -> None:
    r = client.put("/api/plugins/broken", json={"desired_state": "loaded"}, headers=running.auth)
    assert r.status_code == 409
    assert BROKEN_REASON in r.json()["error"]
    assert r.json()["loaded"] is False
    listed = {p["name"]: p for p in client.get("/api/plugins").json()}
    assert BROKEN_REASON in (listed["broken"]["last_failure"] or "")


# ---------------------------------------------------------------------- config


def test_config_get(client: TestClient, running: Running) -> None:
    cfg = running.app.config
    cfg.set_value("/test/answer", 42, "uint")
    r = client.get("/api/config/test/answer")
    assert r.status_code == 200
    assert r.json() == {
        "path": "/test/answer",
        "type": "uint",
        "value": 42,
        "is_default": False,
        "changed": True,  # a host value without a default (issue 17 item 13)
        "default": None,
    }
    cfg.set_default_uint("/test/answer", 42)
    same = client.get("/api/config/test/answer").json()
    assert (same["changed"], same["default"]) == (False, 42)
    below = client.get("/api/config/test").json()
    assert [e["path"] for e in below["entries"]] == ["/test/answer"]
    assert client.get("/api/config/test/nothing").status_code == 404
    every = client.get("/api/config", params={"prefix": "/test"}).json()
    assert [e["path"] for e in every] == ["/test/answer"]


def test_config_token_is_hidden(client: TestClient, running: Running) -> None:
    r = client.get("/api/config/webview/token")
    assert r.json()["value"] == "(hidden)"
    assert running.token not in client.get("/api/config").text
    shown = client.get("/api/config/webview/token", headers=running.auth)
    assert shown.json()["value"] == running.token


def test_config_put_is_type_checked(client: TestClient, running: Running) -> None:
    cfg = running.app.config
    cfg.set_value("/test/speed", 1.5, "float")
    cfg.set_value("/test/count", 3, "uint")
    path = "/api/config/test/count"
    assert client.put(path, json={"value": 4}).status_code == 401
    r = client.put(path, json={"value": 7}, headers=running.auth)
    assert r.status_code == 200 and r.json()["value"] == 7 and cfg.get_uint("/test/count") == 7
    r = client.put(path, json={"value": -1}, headers=running.auth)
    assert r.status_code == 400 and "uint" in r.json()["error"]
    r = client.put(path, json={"value": "many"}, headers=running.auth)
    assert r.status_code == 400 and "/test/count" in r.json()["error"]
    assert cfg.get_uint("/test/count") == 7
    r = client.put("/api/config/test/speed", json={"text": "2"}, headers=running.auth)
    assert r.status_code == 200 and cfg.get_float("/test/speed") == 2.0
    r = client.put("/api/config/test/speed", json={"text": "fast"}, headers=running.auth)
    assert r.status_code == 400
    r = client.put("/api/config/test/new", json={"value": "hello"}, headers=running.auth)
    assert r.status_code == 200 and cfg.get_string("/test/new") == "hello"
    r = client.put("/api/config/test/list", json={"text": "[1, 2, 3]"}, headers=running.auth)
    assert r.status_code == 200 and r.json()["type"] == "uint[]"
    assert client.put(path, json={}, headers=running.auth).status_code == 400
    r = client.delete("/api/config/test/new", headers=running.auth)
    assert r.status_code == 200 and r.json()["erased"] is True and not cfg.exists("/test/new")


# ---------------------------------------------------------------------- log, stats, openapi


def test_log(client: TestClient, running: Running) -> None:
    running.app.logger.log_warn("tester", "something odd")
    running.app.logger.log_debug("tester", "details")
    records = client.get("/api/log", params={"level": "warn", "n": 50}).json()
    assert records[0]["message"] == "something odd"
    assert records[0]["level"] == "WARN" and records[0]["component"] == "tester"
    assert all(r["level"] in ("WARN", "ERROR") for r in records)
    assert len(client.get("/api/log", params={"n": 1}).json()) == 1
    assert client.get("/api/log", params={"level": "loud"}).status_code == 400
    assert client.get("/api/log", params={"n": "x"}).status_code == 400
    assert client.get("/api/log", params={"n": 0}).status_code == 400
    # the web view never logs its token; one a plugin logs is shown only to requests with it
    running.app.logger.log_info("tester", f"someone pasted {running.token}")
    assert running.token not in client.get("/api/log").text
    assert "someone pasted (token)" in client.get("/api/log").text
    assert running.token in client.get("/api/log", headers=running.auth).text


def test_stats(client: TestClient, running: Running) -> None:
    assert wait_until(lambda: running.app.statistics().mainloop.iterations > 2, 10.0)
    s = client.get("/api/stats").json()
    assert set(s) == {"mainloop", "blackboard", "plugins", "threads", "network", "workers"}
    assert s["mainloop"]["iterations"] > 2
    assert any(h["hook"] == "WORLDSTATE" and h["threads"] == 1 for h in s["mainloop"]["hooks"])
    assert s["blackboard"]["writers"] >= 4
    assert "webview" in {p["name"] for p in s["plugins"]["loaded"]}


def test_openapi(client: TestClient) -> None:
    spec = client.get("/api/openapi.json").json()
    assert spec["openapi"].startswith("3.")
    paths = spec["paths"]
    for p in (
        "/api/blackboard/interfaces",
        "/api/blackboard/interfaces/{type}/{id}/data",
        "/api/blackboard/interfaces/{type}/{id}/messages/{message_type}",
        "/api/plugins",
        "/api/plugins/{name}",
        "/api/config/{path}",
        "/api/log",
        "/api/stats",
    ):
        assert p in paths, p
    assert paths["/api/plugins/{name}"]["put"]["security"] == [{"bearerAuth": []}]
    json.dumps(spec)


def _documented_form(path: str) -> str:
    """A Starlette route path as OpenAPI writes it: ``{id:path}`` becomes ``{id}``."""
    return re.sub(r"\{(\w+):\w+\}", r"{\1}", path)


def test_every_api_route_is_in_the_openapi_document(client: TestClient, running: Running) -> None:
    # Every route the web view serves under /api, with each of its methods, is described;
    # the pages (/, /docs, /static) are not API. The WebSocket is described by its handshake
    # (a GET answered 101). Routes plugins add are listed by the document as they come.
    app = running.thread.server.app
    served: dict[str, set[str]] = {}
    for route in app.routes:
        path = getattr(route, "path", "")
        if not path.startswith("/api/") and path != "/api":
            continue
        if isinstance(route, WebSocketRoute):
            methods = {"GET"}
        else:
            assert isinstance(route, Route), route
            methods = set(route.methods or ()) - {"HEAD"}
        served.setdefault(_documented_form(path), set()).update(methods)
    # The routes were found (the checks below would pass on an empty table).
    assert {"/api/blackboard/interfaces", "/api/plugins/{name}", "/api/ws"} <= set(served)
    paths = client.get("/api/openapi.json").json()["paths"]
    missing = sorted(
        f"{method} {path}"
        for path, methods in served.items()
        for method in methods
        if method.lower() not in paths.get(path, {})
    )
    assert not missing, f"routes missing from the OpenAPI document: {missing}"
    # ...and the document describes nothing that is not served.
    extra = sorted(
        f"{method.upper()} {path}"
        for path, ops in paths.items()
        for method in ops
        if method.upper() not in served.get(path, set())
    )
    assert not extra, f"the OpenAPI document describes routes nobody serves: {extra}"


def test_demo_map_is_a_route_of_the_sim_plugin() -> None:
    """The core web view serves no demo map; the sim adds ``/api/demo/map`` (WebviewAspect)."""
    running = start_app("webview")
    try:
        _check_demo_map(running)
    finally:
        running.app.stop()


def _check_demo_map(running: Running) -> None:
    client = TestClient(running.thread.server.app, base_url=running.url)
    r = client.get("/api/demo/map")
    assert r.status_code == 404 and r.json()["error"] == "no API route /api/demo/map"
    pm = running.app.plugin_manager
    pm.load("sim")
    try:
        m = client.get("/api/demo/map").json()
        assert m["name"] == "office" and len(m["bounds"]) == 4 and m["polygons"]
        assert "/api/demo/map" in client.get("/api/openapi.json").json()["paths"]
        running.app.config.set_string("/demo/map", "no-such-map-here")
        r = client.get("/api/demo/map")
        assert r.status_code == 404 and r.json()["error"].startswith("no demo map: ")
        running.app.config.erase("/demo/map")
        assert client.get("/api/demo/map").json()["name"] == "office"
    finally:
        pm.unload("sim")
    assert client.get("/api/demo/map").status_code == 404


def test_demo_map_cache_is_per_application(tmp_path: Path) -> None:
    """Two applications in one process, two maps: each sim serves its own."""
    from fawkes.plugins._demo.map import resolve_map_path
    from fawkes.plugins.sim.web import SimMapWebThread

    small = tmp_path / "small.yaml"
    small.write_text(resolve_map_path("office").read_text().replace("name: office", "name: small"))
    served = []
    for spec in ("office", str(small)):
        cfg = Configuration()
        cfg.set_string("/demo/map", spec)
        with Application(cfg) as app:
            app.plugin_manager.load("sim")
            (thread,) = [
                t for t in app.plugin_manager.threads_of("sim") if isinstance(t, SimMapWebThread)
            ]
            served.append(thread.map_data()["name"])
            assert thread.map_data() is thread.map_data()  # kept, not rebuilt per request
    assert served == ["office", "small"]


# ---------------------------------------------------------------------- WebviewAspect


def test_webview_aspect_adds_and_removes_routes(client: TestClient, running: Running) -> None:
    pm = running.app.plugin_manager
    assert client.get("/ext/hello").status_code == 404
    pm.load("page")
    r = client.get("/ext/hello")
    assert r.status_code == 200 and "hello from a plugin" in r.text
    pages = client.get("/api/webview").json()["pages"]
    assert {"owner": "PageThread", "title": "Hello", "url": "/ext/hello"} in pages
    assert "/ext/hello" in client.get("/api/openapi.json").json()["paths"]
    pm.unload("page")
    assert client.get("/ext/hello").status_code == 404
    assert client.get("/api/webview").json()["pages"] == []


def test_webview_aspect_works_without_the_web_view() -> None:
    a = start_app("webview")
    try:
        pm = a.app.plugin_manager
        pm.unload("webview")
        pm.load("page")  # registers in the Application's registry
        pm.load("webview")  # a web view started later serves the page
        thread = pm.threads_of("webview")[0]
        r = httpx.get(thread.url + "/ext/hello", timeout=10)
        assert r.status_code == 200
    finally:
        a.app.stop()


def test_robot_view_config(client: TestClient, running: Running) -> None:
    robot = client.get("/api/webview").json()["robot"]
    assert robot["pose"] == "Position3DInterface::Pose"
    assert robot["navigator"] == "NavigatorInterface::Navigator"
    running.app.config.set_value("/webview/robot/pose", "Position3DInterface::SimPose")
    assert client.get("/api/webview").json()["robot"]["pose"] == "Position3DInterface::SimPose"


def test_the_documented_webview_aspect_example_works(running: Running) -> None:
    """The WebviewAspect example of docs/webview.md, run as written."""
    from pathlib import Path

    from fawkes.plugin import Plugin

    doc = (Path(__file__).resolve().parents[2] / "docs" / "webview.md").read_text()
    block = doc.split("## WebviewAspect", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    namespace: dict[str, object] = {}
    exec(compile(block, "docs/webview.md", "exec"), namespace)
    thread_cls = namespace["BatteryWebThread"]

    class BatteryPlugin(Plugin):
        def threads(self) -> list[object]:  # type: ignore[override]
            return [thread_cls()]  # type: ignore[operator]

    pm = running.app.plugin_manager
    pm.register("battery", BatteryPlugin)
    pm.load("battery")
    try:
        with httpx.Client(base_url=running.url, timeout=10) as c:
            assert c.get("/api/battery").json() == {"volts": 24.1}
            assert "24.1 V" in c.get("/ext/battery").text
            pages = c.get("/api/webview").json()["pages"]
            assert [p["title"] for p in pages] == ["Battery"]
    finally:
        pm.unload("battery")
