"""``WebviewServer.start()`` returns once uvicorn's start-up is over (an event, not a poll):
the server answers at once, and a start-up that fails is reported by the load, with the
socket released, well before the start timeout."""

from __future__ import annotations

import socket
import time

import httpx2 as httpx
import pytest
import uvicorn

from fawkes.errors import PluginLoadError
from fawkes.webview.server import START_TIMEOUT

from .conftest import start_app


def test_the_server_answers_as_soon_as_the_load_returns() -> None:
    r = start_app("webview")
    try:
        server = r.thread.server
        assert server.is_running() and server._server.started
        assert server._server.startup_done.is_set()
        assert httpx.get(r.url + "/api/plugins", timeout=10).status_code == 200
    finally:
        r.app.stop()


def test_a_failed_start_up_fails_the_load_at_once(monkeypatch: pytest.MonkeyPatch) -> None:
    async def broken(self: uvicorn.Server, sockets: object = None) -> None:
        raise OSError("no event loop for you")

    monkeypatch.setattr(uvicorn.Server, "startup", broken)
    with socket.socket() as s:  # a free port, bound by the web view next
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    began = time.monotonic()
    with pytest.raises(PluginLoadError, match="did not start"):
        start_app("webview", settings={"/webview/port": (port, "uint")})
    # the failed thread woke start(): it did not sit out its timeout
    assert time.monotonic() - began < START_TIMEOUT / 2
    with socket.socket() as s:  # and the socket was released
        s.bind(("127.0.0.1", port))
