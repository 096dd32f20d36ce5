"""``FawkesNetworkServer``: accepts Fawkes protocol clients and dispatches their frames.

One thread runs a selector over the listening socket and every client connection (no thread
per client). Frames go to the handler registered for their component id; a frame for a
component nobody handles, or one a handler does not know, is ignored (logged at debug level).
A malformed frame — a header announcing an oversized payload, or a payload a handler cannot
decode (it raises ``ValueError``) — closes that client's connection with a logged reason; the
server and the other clients carry on.

Handlers and any other thread send with :meth:`FawkesNetworkServer.send` and
:meth:`FawkesNetworkServer.broadcast`; sending is thread-safe and never blocks.
"""

from __future__ import annotations

import logging
import socket
import threading
from collections.abc import Iterable
from dataclasses import dataclass

from fawkes.errors import NetworkError
from fawkes.netcomm._io import DEFAULT_MAX_QUEUED, Connection, IOLoop
from fawkes.netcomm.frame import DEFAULT_MAX_PAYLOAD, Frame, encode_frame
from fawkes.netcomm.handler import FawkesNetworkHandler
from fawkes.netcomm.ids import msg_name

__all__ = ["DEFAULT_PORT", "ClientInfo", "FawkesNetworkServer", "parse_address"]

_log = logging.getLogger("fawkes.netcomm")

#: The port C++ Fawkes listens on.
DEFAULT_PORT = 1910


def parse_address(text: str, default_port: int = DEFAULT_PORT) -> tuple[str, int]:
    """``"host:port"``, ``"host"``, ``":port"`` or ``"[v6addr]:port"`` as (host, port).

    Raises:
        ValueError: If the port is not a number in 0..65535.
    """
    text = text.strip()
    host, port = text, ""
    if text.startswith("["):
        end = text.find("]")
        if end < 0:
            raise ValueError(f"address {text!r}: missing ']'")
        host, rest = text[1:end], text[end + 1 :]
        if rest.startswith(":"):
            port = rest[1:]
        elif rest:
            raise ValueError(f"address {text!r}: unexpected {rest!r} after ']'")
    elif text.count(":") == 1:
        host, port = text.split(":")
    if not port:
        return host or "127.0.0.1", default_port
    try:
        number = int(port)
    except ValueError:
        raise ValueError(f"address {text!r}: port {port!r} is not a number") from None
    if not 0 <= number <= 0xFFFF:
        raise ValueError(f"address {text!r}: port {number} out of range")
    return host or "127.0.0.1", number


@dataclass(frozen=True, slots=True)
class ClientInfo:
    """A connected client, for tools and tests.

    Attributes:
        id: The client id handlers see.
        peer: The client's address, ``"host:port"``.
        frames_in: Frames received and handled so far.
        frames_out: Frames sent (or queued) so far.
        queued_bytes: Bytes waiting in the send queue.
    """

    id: int
    peer: str
    frames_in: int
    frames_out: int
    queued_bytes: int


class FawkesNetworkServer:
    """A Fawkes network protocol server (C++ ``FawkesNetworkServerThread`` + hub).

    Args:
        host: Address to bind (default loopback only).
        port: TCP port; 0 picks a free one (see :attr:`port` after :meth:`start`).
        max_payload: Largest payload accepted from a client.
        max_queued: Bytes that may wait for one client before it is disconnected.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        *,
        max_payload: int = DEFAULT_MAX_PAYLOAD,
        max_queued: int = DEFAULT_MAX_QUEUED,
    ) -> None:
        self._host = host
        self._port = port
        self._max_payload = max_payload
        self._max_queued = max_queued
        self._handlers: dict[int, FawkesNetworkHandler] = {}
        self._conns: dict[int, Connection] = {}
        self._lock = threading.Lock()
        self._next_id = 1
        self._accepted = 0
        self._loop: IOLoop | None = None
        self._listener: socket.socket | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # ------------------------------------------------------------------ handlers

    def add_handler(self, handler: FawkesNetworkHandler) -> None:
        """Dispatch frames of ``handler.component_id`` to ``handler``.

        Raises:
            ValueError: If another handler has that component id already.
        """
        with self._lock:
            old = self._handlers.get(handler.component_id)
            if old is not None and old is not handler:
                raise ValueError(f"component {handler.component_id} has a handler already")
            self._handlers[handler.component_id] = handler

    def remove_handler(self, handler: FawkesNetworkHandler) -> None:
        """Stop dispatching to ``handler``."""
        with self._lock:
            if self._handlers.get(handler.component_id) is handler:
                del self._handlers[handler.component_id]

    def handlers(self) -> list[FawkesNetworkHandler]:
        """The registered handlers."""
        with self._lock:
            return list(self._handlers.values())

    # ------------------------------------------------------------------ life cycle

    @property
    def host(self) -> str:
        """The bound address."""
        return self._host

    @property
    def port(self) -> int:
        """The bound port (the real one after :meth:`start`, also for port 0)."""
        return self._port

    def is_running(self) -> bool:
        """True between :meth:`start` and :meth:`stop`."""
        t = self._thread
        return t is not None and t.is_alive()

    def start(self) -> None:
        """Bind, listen and start the network thread.

        Raises:
            NetworkError: If the address cannot be bound (in use, not local, ...).
        """
        if self._thread is not None:
            return
        try:
            infos = socket.getaddrinfo(
                self._host, self._port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
            )
            family, _type, _proto, _canon, addr = infos[0]
            sock = socket.socket(family, socket.SOCK_STREAM)
            try:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                sock.bind(addr)
                sock.listen(64)
                sock.setblocking(False)
            except BaseException:
                sock.close()
                raise
        except OSError as e:
            raise NetworkError(
                f"fawkes network server cannot listen on {self._host}:{self._port}: {e}"
            ) from e
        self._port = sock.getsockname()[1]
        self._listener = sock
        loop = IOLoop()
        self._loop = loop
        loop.register(sock, self._accept)
        self._stop.clear()
        t = threading.Thread(target=self._run, name=f"fawkesnet-server:{self._port}", daemon=True)
        loop.thread = t
        self._thread = t
        t.start()
        _log.info("fawkes network server listening on %s:%d", self._host, self._port)

    def _run(self) -> None:
        loop = self._loop
        assert loop is not None
        while not self._stop.is_set():
            loop.poll(1.0)
        self._shutdown_in_loop()

    def _shutdown_in_loop(self) -> None:
        if self._listener is not None and self._loop is not None:
            self._loop.unregister(self._listener)
            self._listener.close()
            self._listener = None
        with self._lock:
            conns = list(self._conns.values())
        for conn in conns:
            conn.close("server stopped")

    def stop(self) -> None:
        """Disconnect every client, stop and join the network thread (idempotent)."""
        t = self._thread
        if t is None:
            return
        self._stop.set()
        loop = self._loop
        if loop is not None:
            loop.wake()
        if t is not threading.current_thread():
            t.join()
        else:  # pragma: no cover - a handler stopping its own server
            self._shutdown_in_loop()
        for h in self.handlers():
            try:
                h.shutdown()
            except Exception:
                _log.exception("fawkes network handler %r failed to shut down", h)
        if loop is not None and t is not threading.current_thread():
            loop.close()
        self._thread = None
        _log.info("fawkes network server on %s:%d stopped", self._host, self._port)

    def __enter__(self) -> FawkesNetworkServer:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # ------------------------------------------------------------------ connections

    def _accept(self) -> None:
        listener = self._listener
        loop = self._loop
        if listener is None or loop is None:
            return
        for _ in range(64):
            try:
                sock, addr = listener.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError as e:
                _log.warning("fawkes network server: accept failed: %s", e)
                return
            with self._lock:
                ident = self._next_id
                self._next_id += 1
            peer = f"{addr[0]}:{addr[1]}"
            conn = Connection(
                loop,
                sock,
                ident,
                peer,
                self._dispatch,
                self._closed,
                self._max_payload,
                self._max_queued,
            )
            with self._lock:
                self._conns[ident] = conn
                self._accepted += 1
                handlers = list(self._handlers.values())
            conn.start()
            _log.debug("fawkes network client %d connected from %s", ident, peer)
            for h in handlers:
                try:
                    h.client_connected(ident)
                except Exception:
                    _log.exception("client_connected of %r failed", h)

    def _closed(self, conn: Connection, reason: str) -> None:
        with self._lock:
            self._conns.pop(conn.ident, None)
            handlers = list(self._handlers.values())
        level = (
            logging.DEBUG if reason in ("closed by the peer", "server stopped") else logging.WARNING
        )
        _log.log(
            level, "fawkes network client %d (%s) disconnected: %s", conn.ident, conn.peer, reason
        )
        for h in handlers:
            try:
                h.client_disconnected(conn.ident)
            except Exception:
                _log.exception("client_disconnected of %r failed", h)

    def _dispatch(self, conn: Connection, frame: Frame) -> None:
        handler = self._handlers.get(frame.cid)
        if handler is None:
            _log.debug(
                "fawkes network client %d: ignoring frame %s for an unhandled component",
                conn.ident,
                msg_name(frame.cid, frame.msgid),
            )
            return
        try:
            handler.handle_frame(conn.ident, frame)
        except ValueError as e:
            conn.close(f"malformed {msg_name(frame.cid, frame.msgid)} frame: {e}")
        except Exception:
            _log.exception(
                "fawkes network handler %r failed on %s from client %d",
                handler,
                msg_name(frame.cid, frame.msgid),
                conn.ident,
            )

    def clients(self) -> list[int]:
        """Ids of the connected clients."""
        with self._lock:
            return sorted(self._conns)

    @property
    def connections_accepted(self) -> int:
        """How many client connections were accepted since :meth:`start`."""
        return self._accepted

    def client_info(self) -> list[ClientInfo]:
        """The connected clients with their frame counters, by id."""
        with self._lock:
            conns = sorted(self._conns.values(), key=lambda c: c.ident)
        return [
            ClientInfo(c.ident, c.peer, c.frames_in, c.frames_out, c.queued_bytes()) for c in conns
        ]

    def client_address(self, client_id: int) -> str:
        """``"host:port"`` of a connected client, or ``""``."""
        conn = self._conns.get(client_id)
        return conn.peer if conn is not None else ""

    def disconnect(self, client_id: int, reason: str = "disconnected by the server") -> None:
        """Close the connection of ``client_id`` (from any thread)."""
        conn = self._conns.get(client_id)
        if conn is not None:
            conn.close_soon(reason)

    # ------------------------------------------------------------------ sending

    def send(self, client_id: int, cid: int, msgid: int, payload: bytes = b"") -> bool:
        """Send one frame to ``client_id`` (any thread); False if it is not connected."""
        conn = self._conns.get(client_id)
        if conn is None:
            return False
        return conn.send(encode_frame(cid, msgid, payload))

    def send_raw(self, client_id: int, data: bytes) -> bool:
        """Send already encoded frame bytes to ``client_id``."""
        conn = self._conns.get(client_id)
        return conn.send(data) if conn is not None else False

    def broadcast(
        self, cid: int, msgid: int, payload: bytes = b"", clients: Iterable[int] | None = None
    ) -> int:
        """Send one frame to every client (or to ``clients``); returns how many got it."""
        data = encode_frame(cid, msgid, payload)
        with self._lock:
            if clients is None:
                conns = list(self._conns.values())
            else:
                conns = [c for i in clients if (c := self._conns.get(i)) is not None]
        return sum(1 for c in conns if c.send(data))
