"""``FawkesNetworkClient``: a connection to a Fawkes (C++ or fawkes-py) network server.

Like C++ ``FawkesNetworkClient``: handlers registered per component id receive the frames of
their component (:class:`~fawkes.netcomm.handler.FawkesNetworkClientHandler`); frames of
components nobody handles — e.g. the blackboard's ``INTERFACE_CREATED`` broadcasts that reach
every client — are ignored. One thread receives; any thread sends (:meth:`enqueue`).

With ``auto_reconnect`` (the default) a lost connection is re-established every
``reconnect_interval`` seconds; handlers hear ``connection_died`` and, once back,
``connection_established``. :meth:`request` sends a frame and waits for the reply, for simple
request/response tools.
"""

from __future__ import annotations

import logging
import socket
import threading
import time
from collections.abc import Collection

from fawkes._service import Service
from fawkes.errors import NetworkError
from fawkes.netcomm._io import (
    DEFAULT_MAX_QUEUED,
    POLL_INTERVAL,
    Connection,
    FrameSink,
    IOLoop,
    _no_sink,
    frame_kind,
)
from fawkes.netcomm.frame import DEFAULT_MAX_PAYLOAD, Frame, encode_frame
from fawkes.netcomm.handler import FawkesNetworkClientHandler
from fawkes.netcomm.ids import msg_name
from fawkes.netcomm.server import DEFAULT_PORT

__all__ = ["FawkesNetworkClient"]

_log = logging.getLogger("fawkes.netcomm")

#: Bound of one reconnection attempt's TCP connect (seconds; shorter if the retry interval
#: is): a server that does not answer must not keep the loop from its other work for long.
_RETRY_TIMEOUT = 2.0


class _Waiter:
    __slots__ = ("cid", "done", "frame", "msgids")

    def __init__(self, cid: int, msgids: Collection[int]) -> None:
        self.cid = cid
        self.msgids = frozenset(msgids)
        self.done = threading.Event()
        self.frame: Frame | None = None


class FawkesNetworkClient:
    """A client of the Fawkes network protocol.

    Args:
        host: Server address.
        port: Server port (C++ Fawkes: 1910).
        auto_reconnect: Re-connect after the connection was lost.
        reconnect_interval: Seconds between reconnection attempts.
        max_payload: Largest payload accepted from the server.
        max_queued: Bytes that may wait to be sent before the connection is dropped.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        *,
        auto_reconnect: bool = True,
        reconnect_interval: float = 1.0,
        max_payload: int = DEFAULT_MAX_PAYLOAD,
        max_queued: int = DEFAULT_MAX_QUEUED,
    ) -> None:
        self.host = host
        self.port = port
        self.auto_reconnect = auto_reconnect
        self.reconnect_interval = reconnect_interval
        self._max_payload = max_payload
        self._max_queued = max_queued
        self._handlers: dict[int, list[FawkesNetworkClientHandler]] = {}
        self._waiters: list[_Waiter] = []
        self._lock = threading.RLock()
        self._conn: Connection | None = None
        self._loop: IOLoop | None = None
        self._thread: Service | None = None
        self._stop = threading.Event()
        self._connected = threading.Event()
        self._next_retry = 0.0
        self._sink: FrameSink = _no_sink
        self._sink_kinds: frozenset[int] = frozenset()
        self.connects = 0

    # ------------------------------------------------------------------ handlers

    def register_handler(self, cid: int, handler: FawkesNetworkClientHandler) -> None:
        """Deliver frames of component ``cid`` to ``handler`` (several handlers may share one)."""
        with self._lock:
            lst = self._handlers.get(cid, [])
            if all(h is not handler for h in lst):
                self._handlers[cid] = [*lst, handler]
            self._update_sink()

    def deregister_handler(self, cid: int, handler: FawkesNetworkClientHandler) -> None:
        """Stop delivering frames of ``cid`` to ``handler``."""
        with self._lock:
            lst = [h for h in self._handlers.get(cid, []) if h is not handler]
            if lst:
                self._handlers[cid] = lst
            else:
                self._handlers.pop(cid, None)
            self._update_sink()

    def _update_sink(self) -> None:
        """Let the one handler with fast message ids take them straight from the received
        bytes (lock held): while it is the only handler of its component, no other handler
        has fast ids and no :meth:`request` waits (it might wait for such a frame)."""
        fast = [(cid, lst[0]) for cid, lst in self._handlers.items() if lst and lst[0].fast_msgids]
        if len(fast) == 1 and len(self._handlers[fast[0][0]]) == 1:
            cid, handler = fast[0]
            self._sink = handler.inbound_frames
            self._sink_kinds = frozenset(frame_kind(cid, m) for m in handler.fast_msgids)
        else:
            self._sink = _no_sink
            self._sink_kinds = frozenset()
        conn = self._conn
        if conn is not None:
            self._arm(conn)

    def _arm(self, conn: Connection) -> None:
        """Give ``conn`` the sink and its kinds — none while a request waits (lock held).

        The loop thread reads the kinds after each ``recv``: a request's waiter is in place
        (and the kinds cleared) before the request goes out, so its reply cannot be taken.
        """
        conn.sink = self._sink
        conn.sink_kinds = frozenset() if self._waiters else self._sink_kinds

    def _all_handlers(self) -> list[FawkesNetworkClientHandler]:
        with self._lock:
            return [h for lst in self._handlers.values() for h in lst]

    # ------------------------------------------------------------------ connecting

    def connected(self) -> bool:
        """True while the connection is up."""
        return self._connected.is_set()

    def in_network_thread(self) -> bool:
        """True if called from the client's receiving thread (handlers run there)."""
        return self._thread is not None and self._thread.is_current()

    def connect(self, timeout: float = 5.0) -> None:
        """Connect (a no-op when connected) and start receiving.

        Raises:
            NetworkError: If the server cannot be reached within ``timeout`` seconds.
        """
        if self.connected():
            return
        self._join_finished_thread()
        try:
            sock = socket.create_connection((self.host, self.port), timeout=timeout)
        except OSError as e:
            raise NetworkError(
                f"cannot connect to the Fawkes network server {self.host}:{self.port}: {e}"
            ) from e
        if self._thread is None:
            self._stop.clear()
            self._loop = IOLoop()
            self._adopt(sock)
            t = Service(
                f"fawkesnet-client:{self.host}:{self.port}", self._run, wake=self._loop.wake
            )
            self._loop.thread = t
            self._thread = t
            t.start()
        else:
            loop = self._loop
            assert loop is not None
            ready = threading.Event()

            def adopt() -> None:
                if self._conn is None:
                    self._adopt(sock)
                else:
                    sock.close()
                ready.set()

            loop.call_soon(adopt)
            if not ready.wait(timeout):
                raise NetworkError(f"connecting to {self.host}:{self.port} timed out")
        if not self._connected.wait(timeout):
            raise NetworkError(f"connecting to {self.host}:{self.port} timed out")

    def _adopt(self, sock: socket.socket) -> None:
        """Take a connected socket into use (loop thread, or before it runs)."""
        loop = self._loop
        assert loop is not None
        peer = f"{self.host}:{self.port}"
        conn = Connection(
            loop,
            sock,
            0,
            peer,
            self._dispatch,
            self._closed,
            self._max_payload,
            self._max_queued,
            on_batch=self._batch_done,
        )
        with self._lock:
            self._arm(conn)
            self._conn = conn
        conn.start()
        self.connects += 1
        self._connected.set()
        _log.debug("connected to the Fawkes network server %s", peer)
        for h in self._all_handlers():
            try:
                h.connection_established()
            except Exception:  # noqa: BLE001 - handler boundary: logged, the other handlers still run
                _log.exception("connection_established of %r failed", h)

    def _join_finished_thread(self) -> None:
        t = self._thread
        if t is not None and not t.is_alive():
            t.join()  # ended already: returns at once
            self._thread = None
            if self._loop is not None:
                self._loop.close()
                self._loop = None

    def _run(self) -> None:
        loop = self._loop
        assert loop is not None
        while not self._stop.is_set():
            if self._conn is not None or not self.auto_reconnect:
                loop.poll(POLL_INTERVAL)
                continue
            now = time.monotonic()
            if now < self._next_retry:
                loop.poll(min(self._next_retry - now, POLL_INTERVAL))
                continue
            self._next_retry = now + self.reconnect_interval
            try:
                sock = socket.create_connection(
                    (self.host, self.port), timeout=min(self.reconnect_interval, _RETRY_TIMEOUT)
                )
            except OSError:
                continue
            self._adopt(sock)
        conn = self._conn
        if conn is not None:
            conn.close("client disconnected")

    def disconnect(self) -> None:
        """Close the connection and stop (and join) the receiving thread. Idempotent."""
        self._stop.set()
        t = self._thread
        loop = self._loop
        if t is None or loop is None:
            return
        if t.is_current():
            conn = self._conn
            if conn is not None:
                conn.close("client disconnected")
            return
        stopped = t.stop()
        self._thread = None
        self._loop = None
        if stopped:  # a thread still running (logged by stop()) keeps using its loop
            loop.close()

    close = disconnect

    def __enter__(self) -> FawkesNetworkClient:
        self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.disconnect()

    def _closed(self, conn: Connection, reason: str) -> None:
        with self._lock:
            if self._conn is conn:
                self._conn = None
            waiters, self._waiters = self._waiters, []
        self._next_retry = time.monotonic() + self.reconnect_interval
        level = logging.DEBUG if reason == "client disconnected" else logging.WARNING
        _log.log(level, "connection to %s:%d closed: %s", self.host, self.port, reason)
        for w in waiters:
            w.done.set()
        for h in self._all_handlers():
            try:
                h.connection_died()
            except Exception:  # noqa: BLE001 - handler boundary: logged, the other handlers still run
                _log.exception("connection_died of %r failed", h)
        # Only now: whoever sees connected() turn False finds the handlers done with the loss
        # (a remote blackboard's instances invalid already).
        self._connected.clear()

    # ------------------------------------------------------------------ frames

    def _dispatch(self, conn: Connection, frame: Frame) -> None:
        if not self._waiters:  # the common case: one handler of the frame's component
            mine = self._handlers.get(frame.cid)
            if mine is not None and len(mine) == 1:
                try:
                    mine[0].inbound_received(frame)
                except ValueError as e:
                    conn.close(f"malformed {msg_name(frame.cid, frame.msgid)} frame: {e}")
                except Exception:  # noqa: BLE001 - handler boundary: logged, the connection goes on
                    _log.exception(
                        "handler %r failed on %s", mine[0], msg_name(frame.cid, frame.msgid)
                    )
                return
        waiter = None
        if self._waiters:
            with self._lock:
                for i, w in enumerate(self._waiters):
                    if w.cid == frame.cid and frame.msgid in w.msgids:
                        waiter = self._waiters.pop(i)
                        if not self._waiters:
                            self._arm(conn)
                        break
        handlers = self._handlers.get(frame.cid, ())  # lists are replaced, never changed
        if waiter is not None:
            waiter.frame = frame
            waiter.done.set()
        if not handlers and waiter is None:
            _log.debug("ignoring frame %s (no handler)", msg_name(frame.cid, frame.msgid))
        for h in handlers:
            try:
                h.inbound_received(frame)
            except ValueError as e:
                conn.close(f"malformed {msg_name(frame.cid, frame.msgid)} frame: {e}")
                return
            except Exception:  # noqa: BLE001 - handler boundary: logged, the connection goes on
                _log.exception("handler %r failed on %s", h, msg_name(frame.cid, frame.msgid))

    def _batch_done(self, conn: Connection) -> None:
        for handlers in self._handlers.values():  # lists are replaced, never changed
            for h in handlers:
                try:
                    h.inbound_batch_done()
                except Exception:  # noqa: BLE001 - handler boundary: logged, the others still run
                    _log.exception("inbound_batch_done of %r failed", h)

    def enqueue(self, cid: int, msgid: int, payload: bytes = b"") -> None:
        """Send one frame (any thread, never blocks).

        Raises:
            NetworkError: If the client is not connected.
        """
        conn = self._conn
        if conn is None or not conn.send(encode_frame(cid, msgid, payload)):
            raise NetworkError(
                f"not connected to the Fawkes network server {self.host}:{self.port}"
            )

    def send_raw(self, data: bytes) -> None:
        """Send already encoded frame bytes (see :func:`~fawkes.netcomm.frame.encode_frame`).

        Raises:
            NetworkError: If the client is not connected.
        """
        conn = self._conn
        if conn is None or not conn.send(data):
            raise NetworkError(
                f"not connected to the Fawkes network server {self.host}:{self.port}"
            )

    def send(self, frame: Frame) -> None:
        """Send ``frame`` (see :meth:`enqueue`)."""
        self.enqueue(frame.cid, frame.msgid, frame.payload)

    def _forget_waiter(self, w: _Waiter) -> None:
        with self._lock:
            self._waiters = [x for x in self._waiters if x is not w]
            if not self._waiters and self._conn is not None:
                self._arm(self._conn)

    def request(
        self,
        cid: int,
        msgid: int,
        payload: bytes,
        reply_msgids: Collection[int],
        timeout: float = 5.0,
    ) -> Frame:
        """Send a frame and wait for the next frame of ``cid`` with one of ``reply_msgids``.

        The reply is also delivered to the registered handlers.

        Raises:
            NetworkError: If not connected, the connection dies or no reply comes in time.
            RuntimeError: If called from the receiving thread (it would wait for itself).
        """
        if self.in_network_thread():
            raise RuntimeError("request() from the network thread would wait for itself")
        w = _Waiter(cid, reply_msgids)
        with self._lock:
            self._waiters.append(w)
            if self._conn is not None:
                self._arm(self._conn)
        try:
            self.enqueue(cid, msgid, payload)
        except NetworkError:
            self._forget_waiter(w)
            raise
        if not w.done.wait(timeout):
            self._forget_waiter(w)
            raise NetworkError(
                f"no reply to {msg_name(cid, msgid)} from {self.host}:{self.port} "
                f"within {timeout} s"
            )
        if w.frame is None:
            raise NetworkError(f"connection to {self.host}:{self.port} lost during a request")
        return w.frame
