"""``WebviewServer``: the web view's HTTP server (uvicorn) in a thread of its own.

The listening socket is bound in :meth:`WebviewServer.start` itself, so a taken port fails
there with a clear error and ``port`` is known at once (port 0 picks a free one). uvicorn then
serves the application in its own event loop and thread; :meth:`WebviewServer.stop` asks it
to exit, joins the thread, and releases the hub's readers and the request threads.
"""

from __future__ import annotations

import functools
import logging
import socket
import threading
from typing import TYPE_CHECKING

import uvicorn

from fawkes._service import Service
from fawkes.webview.asgi import create_app
from fawkes.webview.hub import MAX_MESSAGE

if TYPE_CHECKING:
    from starlette.applications import Starlette

    from fawkes.webview.services import WebviewServices

__all__ = ["WebviewServer"]

_log = logging.getLogger("fawkes.webview")

#: How long ``start()`` waits for the server to run, and ``stop()`` for it to end (seconds).
START_TIMEOUT = 10.0
STOP_TIMEOUT = 10.0


class _Server(uvicorn.Server):
    """uvicorn's server with an event set once its start-up is over (run or failed), so
    ``start()`` wakes when the server accepts connections instead of polling ``started``."""

    def __init__(self, config: uvicorn.Config) -> None:
        super().__init__(config)
        self.startup_done = threading.Event()

    async def startup(self, sockets: list[socket.socket] | None = None) -> None:
        try:
            await super().startup(sockets=sockets)
        finally:
            self.startup_done.set()


def _bind(host: str, port: int) -> socket.socket:
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror as e:
        raise OSError(f"web view: cannot resolve host {host!r}: {e}") from None
    last: OSError | None = None
    for family, kind, proto, _, addr in infos:
        sock = socket.socket(family, kind, proto)
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.bind(addr)
            sock.listen(64)
            sock.setblocking(False)
            return sock
        except OSError as e:
            sock.close()
            last = e
    raise OSError(f"web view: cannot listen on {host}:{port}: {last}")


class WebviewServer:
    """Serves the web view on ``host:port`` from a background thread.

    Args:
        services: What the web view reads and drives.
        host: The address to bind (loopback by default).
        port: The port; 0 picks a free one (see :attr:`port`).
    """

    def __init__(
        self, services: WebviewServices, host: str = "127.0.0.1", port: int = 8088
    ) -> None:
        self.services = services
        self.host = host
        self.requested_port = port
        self.app: Starlette = create_app(services)
        self._sock: socket.socket | None = None
        self._server: _Server | None = None
        self._thread: Service | None = None
        self._port = 0

    @property
    def port(self) -> int:
        """The port the server listens on (0 before ``start()``)."""
        return self._port

    @property
    def url(self) -> str:
        """The base URL, e.g. ``http://127.0.0.1:8088``."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self._port}"

    def is_running(self) -> bool:
        """True while the server thread runs."""
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> None:
        """Bind the socket and start serving; returns once the server accepts connections.

        Raises:
            OSError: If the address cannot be bound (e.g. the port is taken).
            RuntimeError: If the server did not come up.
        """
        if self._thread is not None:
            raise RuntimeError("web view server was started already")
        sock = _bind(self.host, self.requested_port)
        self._sock = sock
        self._port = int(sock.getsockname()[1])
        self.app.state.guard.bind(self.host, self._port)
        config = uvicorn.Config(
            self.app,
            host=self.host,
            port=self._port,
            log_config=None,
            access_log=False,
            lifespan="off",
            ws="websockets-sansio",
            ws_max_size=MAX_MESSAGE,
            timeout_graceful_shutdown=2,
            server_header=False,
        )
        server = _Server(config)
        self._server = server
        thread = Service(
            "webview-server",
            functools.partial(self._serve, server, sock),
            join_timeout=STOP_TIMEOUT,
        )
        self._thread = thread
        thread.start()
        server.startup_done.wait(START_TIMEOUT)  # set by the start-up, or by a failed thread
        if not server.started:
            self.stop()
            raise RuntimeError(f"web view server on {self.url} did not start")

    @staticmethod
    def _serve(server: _Server, sock: socket.socket) -> None:
        try:
            server.run(sockets=[sock])
        except BaseException:  # noqa: BLE001 - server thread boundary: logged
            _log.exception("web view server failed")
        finally:
            server.startup_done.set()  # a server that ended before (or in) its start-up

    def stop(self) -> bool:
        """Stop serving, join the server thread and the request threads. Idempotent.

        Returns:
            True if every thread ended in time.
        """
        server, thread = self._server, self._thread
        ended = True
        if server is not None and thread is not None:
            server.should_exit = True
            if not thread.join(warn=False):
                server.force_exit = True
                thread.join()
            ended = not thread.is_alive()
        if ended:
            self.app.state.hub.close()
        workers_ended = self.app.state.workers.close()
        if self._sock is not None:
            self._sock.close()
            self._sock = None
        self._server = None
        return ended and workers_ended
