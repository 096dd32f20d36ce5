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

import functools
import logging
import socket
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from fawkes._service import Service
from fawkes.errors import NetworkError
from fawkes.netcomm._io import (
    DEFAULT_MAX_QUEUED,
    POLL_INTERVAL,
    Connection,
    InboundBudget,
    IOLoop,
    _no_sink,
    frame_kind,
)
from fawkes.netcomm.dialect import Dialect, parse_dialect
from fawkes.netcomm.frame import DEFAULT_MAX_PAYLOAD, Frame, encode_frame
from fawkes.netcomm.handler import FawkesNetworkHandler
from fawkes.netcomm.ids import msg_name

__all__ = [
    "DEFAULT_MAX_BUFFERED",
    "DEFAULT_MAX_CONNECTIONS",
    "DEFAULT_PORT",
    "ClientInfo",
    "Endpoint",
    "FawkesNetworkServer",
    "parse_address",
    "parse_endpoint",
]

_log = logging.getLogger("fawkes.netcomm")


def _not_connected(data: bytes, frames: int = 1) -> bool:
    """The sender of a client that is not connected: sends nothing."""
    return False


#: The port C++ Fawkes listens on.
DEFAULT_PORT = 1910
#: Default limit of connected clients; more connections are closed at once.
DEFAULT_MAX_CONNECTIONS = 128
#: Default limit of bytes of unfinished incoming frames across all connections (64 MiB).
DEFAULT_MAX_BUFFERED = 64 * 1024 * 1024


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
class Endpoint:
    """One address the server listens on and the blackboard dialect spoken there.

    Attributes:
        host: Address to bind.
        port: TCP port (0: a free one).
        dialect: The blackboard dialect of every client connecting here.
    """

    host: str
    port: int
    dialect: Dialect = Dialect.MASTER


def parse_endpoint(text: str, default_port: int = DEFAULT_PORT) -> Endpoint:
    """``"host:port"`` or ``"host:port/DIALECT"`` (``1.3`` or ``master``) as an :class:`Endpoint`.

    Without a dialect the endpoint speaks ``master`` (the newer blackboard dialect).

    Raises:
        ValueError: If the address or the dialect is malformed.
    """
    addr, dialect = text.strip(), Dialect.MASTER
    if "/" in addr:
        addr, _, name = addr.rpartition("/")
        dialect = parse_dialect(name, f"endpoint {text!r}: dialect")
    host, port = parse_address(addr, default_port)
    return Endpoint(host, port, dialect)


@dataclass(frozen=True, slots=True)
class ClientInfo:
    """A connected client, for tools and tests.

    Attributes:
        id: The client id handlers see.
        peer: The client's address, ``"host:port"``.
        frames_in: Frames received and handled so far.
        frames_out: Frames sent (or queued) so far.
        queued_bytes: Bytes waiting in the send queue.
        dialect: The blackboard dialect of its endpoint.
    """

    id: int
    peer: str
    frames_in: int
    frames_out: int
    queued_bytes: int
    dialect: Dialect = Dialect.MASTER


class FawkesNetworkServer:
    """A Fawkes network protocol server (C++ ``FawkesNetworkServerThread`` + hub).

    Args:
        host: Address to bind (default loopback only).
        port: TCP port; 0 picks a free one (see :attr:`port` after :meth:`start`).
        dialect: The blackboard dialect spoken on this endpoint (more endpoints, each with
            its dialect: :meth:`add_endpoint`).
        max_payload: Largest payload accepted from a client (at most ``max_buffered``).
        max_queued: Bytes that may wait for one client before it is disconnected.
        max_connections: Clients served at a time; a connection beyond is closed at once.
        max_buffered: Bytes of unfinished incoming frames all clients together may hold;
            beyond it the connections holding most are closed.

    Raises:
        ValueError: If a limit is not positive.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        *,
        dialect: Dialect | str = Dialect.MASTER,
        max_payload: int = DEFAULT_MAX_PAYLOAD,
        max_queued: int = DEFAULT_MAX_QUEUED,
        max_connections: int = DEFAULT_MAX_CONNECTIONS,
        max_buffered: int = DEFAULT_MAX_BUFFERED,
    ) -> None:
        if max_connections < 1:
            raise ValueError(f"max_connections must be at least 1, got {max_connections}")
        self._endpoints = [Endpoint(host, port, parse_dialect(dialect))]
        self._host = host
        self._port = port
        self._budget = InboundBudget(max_buffered)
        self._max_payload = min(max_payload, max_buffered)
        self._max_queued = max_queued
        self._max_connections = max_connections
        self._handlers: dict[int, FawkesNetworkHandler] = {}
        self._sink_kinds: frozenset[int] = frozenset()
        self._fast_handler: FawkesNetworkHandler | None = None
        self._conns: dict[int, Connection] = {}
        self._dialects: dict[int, Dialect] = {}
        self._lock = threading.Lock()
        self._next_id = 1
        self._accepted = 0
        self._refused = 0
        self._refusal_logged = 0.0
        self._loop: IOLoop | None = None
        self._listeners: list[tuple[socket.socket, Endpoint]] = []
        self._stop = threading.Event()
        self._thread: Service | None = None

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
            self._update_sink()

    def remove_handler(self, handler: FawkesNetworkHandler) -> None:
        """Stop dispatching to ``handler``."""
        with self._lock:
            if self._handlers.get(handler.component_id) is handler:
                del self._handlers[handler.component_id]
            self._update_sink()

    def _update_sink(self) -> None:
        """Let the one handler with fast message ids take them straight from the received
        bytes (lock held; with several such handlers, none does)."""
        fast = [h for h in self._handlers.values() if h.fast_msgids]
        self._fast_handler = fast[0] if len(fast) == 1 else None
        self._sink_kinds = (
            frozenset(frame_kind(fast[0].component_id, m) for m in fast[0].fast_msgids)
            if len(fast) == 1
            else frozenset()
        )
        for conn in self._conns.values():
            self._arm(conn)

    def _arm(self, conn: Connection) -> None:
        """Give ``conn`` the fast handler's ``handle_frames`` as its sink (lock held)."""
        h = self._fast_handler
        conn.sink = functools.partial(h.handle_frames, conn.ident) if h is not None else _no_sink
        conn.sink_kinds = self._sink_kinds

    def handlers(self) -> list[FawkesNetworkHandler]:
        """The registered handlers."""
        with self._lock:
            return list(self._handlers.values())

    # ------------------------------------------------------------------ life cycle

    def add_endpoint(self, host: str, port: int, dialect: Dialect | str) -> None:
        """Listen on ``host:port`` too, speaking ``dialect`` there (before :meth:`start`).

        Raises:
            RuntimeError: If the server runs already.
        """
        if self._thread is not None:
            raise RuntimeError("endpoints are added before the server starts")
        self._endpoints.append(Endpoint(host, port, parse_dialect(dialect)))

    def endpoints(self) -> list[Endpoint]:
        """The endpoints (with the real ports after :meth:`start`)."""
        return list(self._endpoints)

    @property
    def host(self) -> str:
        """The bound address (of the first endpoint)."""
        return self._host

    @property
    def port(self) -> int:
        """The bound port of the first endpoint (the real one after :meth:`start`)."""
        return self._port

    def client_dialect(self, client_id: int) -> Dialect:
        """The blackboard dialect of ``client_id``'s endpoint (``MASTER`` if unknown)."""
        return self._dialects.get(client_id, Dialect.MASTER)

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
        bound: list[tuple[socket.socket, Endpoint]] = []
        try:
            for ep in self._endpoints:
                sock = self._bind(ep)
                bound.append((sock, Endpoint(ep.host, sock.getsockname()[1], ep.dialect)))
        except BaseException:
            for sock, _ep in bound:
                sock.close()
            raise
        self._listeners = bound
        self._endpoints = [ep for _sock, ep in bound]
        self._port = self._endpoints[0].port
        loop = IOLoop()
        self._loop = loop
        for sock, ep in bound:
            loop.register(sock, functools.partial(self._accept, sock, ep))
        self._stop.clear()
        t = Service(f"fawkesnet-server:{self._port}", self._run, wake=loop.wake)
        loop.thread = t
        self._thread = t
        t.start()
        for ep in self._endpoints:
            _log.info(
                "fawkes network server listening on %s:%d (blackboard dialect %s)",
                ep.host,
                ep.port,
                ep.dialect.value,
            )

    @staticmethod
    def _bind(ep: Endpoint) -> socket.socket:
        try:
            infos = socket.getaddrinfo(
                ep.host, ep.port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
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
                f"fawkes network server cannot listen on {ep.host}:{ep.port}: {e}"
            ) from e
        return sock

    def _run(self) -> None:
        loop = self._loop
        assert loop is not None
        while not self._stop.is_set():
            loop.poll(POLL_INTERVAL)
        self._shutdown_in_loop()

    def _shutdown_in_loop(self) -> None:
        if self._loop is not None:
            for sock, _ep in self._listeners:
                self._loop.unregister(sock)
                sock.close()
        self._listeners = []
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
        if not t.is_current():
            t.stop()
        else:  # pragma: no cover - a handler stopping its own server
            self._shutdown_in_loop()
        for h in self.handlers():
            try:
                h.shutdown()
            except Exception:  # noqa: BLE001 - handler shutdown: logged, the others still shut down
                _log.exception("fawkes network handler %r failed to shut down", h)
        if loop is not None and not t.is_alive():  # one still running keeps using it
            loop.close()
        self._thread = None
        _log.info("fawkes network server on %s:%d stopped", self._host, self._port)

    def __enter__(self) -> FawkesNetworkServer:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # ------------------------------------------------------------------ connections

    def _refuse(self, sock: socket.socket, peer: str) -> None:
        self._refused += 1
        sock.close()
        now = time.monotonic()
        if now - self._refusal_logged >= 10.0:  # one line per 10 s under a connection flood
            self._refusal_logged = now
            _log.warning(
                "fawkes network server: connection from %s refused: %d clients connected, the "
                "limit (/fawkes/fawkesnet/max_connections); %d refused so far",
                peer,
                len(self._conns),
                self._refused,
            )

    def _accept(self, listener: socket.socket, ep: Endpoint) -> None:
        loop = self._loop
        if loop is None:
            return
        for _ in range(64):
            try:
                sock, addr = listener.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError as e:
                _log.warning("fawkes network server: accept failed: %s", e)
                return
            peer = f"{addr[0]}:{addr[1]}"
            if len(self._conns) >= self._max_connections:
                self._refuse(sock, peer)
                continue
            with self._lock:
                ident = self._next_id
                self._next_id += 1
            conn = Connection(
                loop,
                sock,
                ident,
                peer,
                self._dispatch,
                self._closed,
                self._max_payload,
                self._max_queued,
                self._budget,
            )
            with self._lock:
                self._arm(conn)
                self._conns[ident] = conn
                self._dialects[ident] = ep.dialect
                self._accepted += 1
                handlers = list(self._handlers.values())
            conn.start()
            _log.debug("fawkes network client %d connected from %s", ident, peer)
            for h in handlers:
                try:
                    h.client_connected(ident)
                except Exception:  # noqa: BLE001 - handler boundary: logged, the others still run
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
            except Exception:  # noqa: BLE001 - handler boundary: logged, the others still run
                _log.exception("client_disconnected of %r failed", h)
        with self._lock:
            self._dialects.pop(conn.ident, None)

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
        except Exception:  # noqa: BLE001 - handler boundary: logged, the connection goes on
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

    @property
    def connections_refused(self) -> int:
        """How many connections were closed at once because ``max_connections`` were served."""
        return self._refused

    @property
    def connections_over_budget(self) -> int:
        """How many connections were closed for exceeding ``max_buffered`` together."""
        return self._budget.enforced

    @property
    def buffered_bytes(self) -> int:
        """Bytes of unfinished incoming frames held right now, all connections together."""
        return self._budget.used

    def client_info(self) -> list[ClientInfo]:
        """The connected clients with their frame counters, by id."""
        with self._lock:
            conns = sorted(self._conns.values(), key=lambda c: c.ident)
        return [
            ClientInfo(
                c.ident,
                c.peer,
                c.frames_in,
                c.frames_out,
                c.queued_bytes(),
                self.client_dialect(c.ident),
            )
            for c in conns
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

    def sender(self, client_id: int) -> Callable[..., bool]:
        """A function that sends encoded frame bytes to ``client_id`` (False once it left).

        Called as ``send(data)`` or ``send(data, frames)`` (``data`` holds ``frames`` frames).

        The connection's own ``send``, looked up once: a handler streaming frames to one
        client keeps it instead of looking the client up for every frame.
        """
        conn = self._conns.get(client_id)
        return conn.send if conn is not None else _not_connected

    def send_raw(self, client_id: int, data: bytes) -> bool:
        """Send already encoded frame bytes to ``client_id``."""
        conn = self._conns.get(client_id)
        return conn.send(data) if conn is not None else False

    def broadcast(
        self,
        cid: int,
        msgid: int,
        payload: bytes = b"",
        clients: Iterable[int] | None = None,
        *,
        dialect: Dialect | None = None,
    ) -> int:
        """Send one frame to every client (or to ``clients``); returns how many got it.

        With ``dialect``, only to the clients of endpoints of that blackboard dialect.
        """
        data = encode_frame(cid, msgid, payload)
        with self._lock:
            if clients is None:
                conns = list(self._conns.values())
            else:
                conns = [c for i in clients if (c := self._conns.get(i)) is not None]
            if dialect is not None:
                conns = [c for c in conns if self._dialects.get(c.ident) is dialect]
        return sum(1 for c in conns if c.send(data))
