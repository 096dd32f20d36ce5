"""The web view answers only its own Host names and WebSockets of its own origin (SPEC §24).

The attacks of issue 10 item 3, reproduced with raw clients on loopback: DNS rebinding (a
request that reaches 127.0.0.1 but names ``Host: evil.example``) and cross-site WebSocket
hijacking (a handshake with ``Origin: http://evil.example``). The same in a real browser is
in ``tests/webview/test_browser.py``.
"""

from __future__ import annotations

import json
import socket
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import httpx2 as httpx
import pytest
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from fawkes import Application
from fawkes.config import Configuration
from fawkes.webview.guard import HostGuard

TOKEN = "host-origin-token-0123456789"


@dataclass
class Web:
    app: Application
    port: int
    guard: HostGuard

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"


@pytest.fixture
def web(tmp_path: Any, monkeypatch: pytest.MonkeyPatch) -> Iterator[Web]:
    """The web view alone, with one configured extra name (``robot.local``)."""
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path))
    cfg = Configuration()
    cfg.set_value("/webview/port", 0, "uint")
    cfg.set_value("/webview/token", TOKEN, "string")
    cfg.set_value("/webview/allowed_hosts", ["robot.local", "proxy.example:443"], "string[]")
    app = Application(cfg)
    app.start()
    try:
        app.plugin_manager.load("webview")
        thread = app.plugin_manager.threads_of("webview")[0]
        server = thread.server
        yield Web(app, server.port, server.app.state.guard)
    finally:
        app.stop()


def raw_request(port: int, head: bytes) -> tuple[int, str]:
    """Send ``head`` (request line and headers) on a fresh socket; (status, body)."""
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(head)
        data = b""
        for _ in range(1000):  # bounded: the server closes after its answer
            chunk = s.recv(65536)
            if not chunk:
                break
            data += chunk
    header, _, body = data.partition(b"\r\n\r\n")
    status = int(header.split(b" ", 2)[1])
    return status, body.decode("utf-8", "replace")


def get(web: Web, path: str, host: str, **headers: str) -> httpx.Response:
    return httpx.get(web.url + path, headers={"Host": host, **headers}, timeout=10)


def test_dns_rebinding_host_is_refused_for_every_read(web: Web) -> None:
    for path in (
        "/",
        "/static/app.js",
        "/api/blackboard/interfaces",
        "/api/log",
        "/api/config",
        "/api/plugins",
        "/api/openapi.json",
        "/api/no/such/route",
    ):
        r = get(web, path, f"evil.example:{web.port}")
        assert r.status_code == 403, (path, r.status_code)
        assert "evil.example" in r.text and "/webview/allowed_hosts" in r.text, r.text
        assert TOKEN not in r.text
    r = get(web, "/api/plugins", f"evil.example:{web.port}")
    assert r.headers["content-type"].startswith("application/json")
    assert r.json()["status"] == 403
    page = get(web, "/", "evil.example")
    assert page.headers["content-type"].startswith("text/plain")
    assert page.text.startswith("403 Forbidden: Host 'evil.example'")


def test_the_bound_names_and_configured_names_are_answered(web: Web) -> None:
    p = web.port
    for host in (f"127.0.0.1:{p}", f"localhost:{p}", f"[::1]:{p}", f"LOCALHOST:{p}"):
        assert get(web, "/api/plugins", host).status_code == 200, host
    assert get(web, "/api/plugins", f"robot.local:{p}").status_code == 200
    assert get(web, "/api/plugins", "proxy.example:443").status_code == 200
    assert get(web, "/api/plugins", "proxy.example").status_code == 200  # 443 is https' default
    for host in (
        f"127.0.0.1:{p + 1}",  # another port: another site
        "127.0.0.1",
        "localhost",
        f"robot.local:{p + 1}",
        f"proxy.example:{p}",
        f"127.0.0.1.evil.example:{p}",
        f"localhost.:{p}",
    ):
        assert get(web, "/api/plugins", host).status_code == 403, host
    assert web.guard.allowed() == sorted(
        {
            f"127.0.0.1:{p}",
            f"localhost:{p}",
            f"[::1]:{p}",
            f"robot.local:{p}",
            "proxy.example:443",
            "proxy.example",
        }
    )


def test_raw_requests_without_or_with_odd_host_are_refused(web: Web) -> None:
    p = web.port
    status, body = raw_request(p, b"GET /api/plugins HTTP/1.0\r\n\r\n")
    assert status == 403 and "no Host header" in body
    status, body = raw_request(
        p, b"GET /api/plugins HTTP/1.1\r\nHost: evil.example\r\nConnection: close\r\n\r\n"
    )
    assert status == 403 and "evil.example" in body
    ok = f"GET /api/plugins HTTP/1.1\r\nHost: 127.0.0.1:{p}\r\nConnection: close\r\n\r\n"
    status, body = raw_request(p, ok.encode())
    assert status == 200 and isinstance(json.loads(body), list)


def test_cross_origin_http_requests_are_refused(web: Web) -> None:
    host = f"127.0.0.1:{web.port}"
    evil = get(web, "/api/plugins", host, Origin="http://evil.example")
    assert evil.status_code == 403 and "origin 'http://evil.example'" in evil.text
    other_port = get(web, "/api/log", host, Origin=f"http://127.0.0.1:{web.port + 1}")
    assert other_port.status_code == 403
    assert get(web, "/api/log", host, Origin="null").status_code == 403
    # a page of the web view itself (the browser sends Origin on its own POSTs and PUTs)
    same = get(web, "/api/plugins", host, Origin=f"http://{host}")
    assert same.status_code == 200
    r = httpx.put(
        web.url + "/api/config/test/origin",
        json={"value": 3},
        headers={"Origin": "http://evil.example", "Authorization": f"Bearer {TOKEN}"},
        timeout=10,
    )
    assert r.status_code == 403
    assert not web.app.config.exists("/test/origin")


def ws_connect(web: Web, origin: str | None = None, host: str | None = None) -> Any:
    sock = socket.create_connection(("127.0.0.1", web.port), timeout=10)
    uri = f"ws://{host or f'127.0.0.1:{web.port}'}/api/ws"
    try:
        return connect(uri, sock=sock, origin=origin, proxy=None, open_timeout=10)  # type: ignore[arg-type]
    except BaseException:
        sock.close()
        raise


def interfaces_over(ws: Any) -> Any:
    ws.send(json.dumps({"op": "interfaces", "enable": True}))
    for _ in range(50):
        msg = json.loads(ws.recv(timeout=10))
        if msg["type"] == "interfaces":
            return msg["interfaces"]
    raise AssertionError("no interface list")


def test_websocket_without_origin_or_of_the_same_origin_is_served(web: Web) -> None:
    with ws_connect(web) as ws:
        assert isinstance(interfaces_over(ws), list)
    with ws_connect(web, origin=f"http://127.0.0.1:{web.port}") as ws:
        assert isinstance(interfaces_over(ws), list)
    with ws_connect(web, origin=f"http://localhost:{web.port}", host=f"localhost:{web.port}") as ws:
        assert isinstance(interfaces_over(ws), list)


@pytest.mark.parametrize(
    "origin",
    [
        "http://evil.example",
        "http://127.0.0.1:1",
        "https://127.0.0.1:{port}",  # another scheme is another origin
        "http://localhost:{port}",  # another name than the Host the request names
        "null",
        "not a url",
    ],
)
def test_cross_site_websocket_is_refused(web: Web, origin: str) -> None:
    hub = web.app.plugin_manager.threads_of("webview")[0].server.app.state.hub
    before = web.guard.refused
    with pytest.raises(InvalidStatus) as e:
        ws_connect(web, origin=origin.format(port=web.port))
    assert e.value.response.status_code == 403
    text = e.value.response.body.decode()
    assert "WebSocket from origin" in text and "only pages of this web view" in text
    assert web.guard.refused == before + 1
    assert hub.clients() == 0


def test_websocket_with_a_rebound_host_is_refused(web: Web) -> None:
    with pytest.raises(InvalidStatus) as e:
        ws_connect(web, host=f"evil.example:{web.port}")
    assert e.value.response.status_code == 403
    assert b"evil.example" in e.value.response.body


def test_bad_allowed_hosts_fail_the_load_with_the_reason(
    tmp_path: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path))
    cfg = Configuration()
    cfg.set_value("/webview/port", 0, "uint")
    cfg.set_value("/webview/allowed_hosts", ["robot.local:http"], "string[]")
    app = Application(cfg)
    app.start()
    try:
        with pytest.raises(Exception, match=r"/webview/allowed_hosts: 'robot.local:http'"):
            app.plugin_manager.load("webview")
    finally:
        app.stop()
