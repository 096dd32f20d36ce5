"""The local channel between a worker's shared-memory blackboard and the main process.

Everything that is not interface data travels here: open/close requests and their replies,
messages, listener and observer events, listings. One connected Unix stream socket carries
length-prefixed frames::

    offset size  field
    0      4     length of what follows (kind + payload), little-endian uint32
    4      1     kind (:data:`K_REQ` ... :data:`K_MSG`)
    5      ...   payload

Payloads are compact UTF-8 JSON (requests, replies, events), a 5-byte data event
(:data:`K_DATA`: uint32 slot handle, uint8 flags) or a slot handle followed by a message frame
of :mod:`fawkes._wire` (:data:`K_MSG`). Nothing a peer sends is unpickled; every frame is
size-checked before it is read (:data:`MAX_FRAME`), and a peer that stops reading costs at most
:data:`MAX_BACKLOG` bytes before the channel is declared broken.

Sending never blocks the caller: a frame goes out with one non-blocking ``send``; what the
socket does not take waits in a backlog that a daemon thread flushes, in order. Consecutive
data events of one slot are coalesced while the backlog is not empty (the receiver reads the
shared block anyway, so only the fact "written, values changed or not" matters).
"""

from __future__ import annotations

import collections
import contextlib
import itertools
import logging
import socket
import struct
import threading
import time
from collections.abc import Callable
from typing import Any, Final

from fawkes._service import Service
from fawkes._wire import MAX_FRAME_SIZE, decode_json, encode_json
from fawkes.errors import NetworkError, SharedMemoryError

__all__ = [
    "K_DATA",
    "K_EVT",
    "K_MSG",
    "K_REP",
    "K_REQ",
    "MAX_BACKLOG",
    "MAX_FRAME",
    "Channel",
    "pack_data",
    "unpack_data",
]

_log = logging.getLogger("fawkes.blackboard.shm")

K_REQ: Final = 1  #: a JSON request ``{"rid": n, "op": ..., ...}`` (worker → main)
K_REP: Final = 2  #: a JSON reply ``{"rid": n, "ok": bool, ...}`` (main → worker)
K_EVT: Final = 3  #: a JSON event ``{"ev": ..., ...}`` (either way)
K_DATA: Final = 4  #: a data event: slot handle + flags (either way)
K_MSG: Final = 5  #: a slot handle + a message frame (either way)
_KINDS: Final = frozenset((K_REQ, K_REP, K_EVT, K_DATA, K_MSG))

#: Largest frame accepted (a message frame of the largest block plus the slot handle).
MAX_FRAME: Final = MAX_FRAME_SIZE + 64
#: Bytes a channel buffers for a peer that does not read before it gives up on the peer.
MAX_BACKLOG: Final = 64 << 20
#: How long a request waits for its reply.
REQUEST_TIMEOUT: Final = 10.0

_HEAD = struct.Struct("<IB")
_DATA = struct.Struct("<IB")
_FLAG_CHANGED: Final = 1


def pack_data(handle: int, changed: bool) -> bytes:
    """The payload of a data event."""
    return _DATA.pack(handle, _FLAG_CHANGED if changed else 0)


def unpack_data(payload: bytes | memoryview) -> tuple[int, bool]:
    """``(handle, changed)`` of a data event payload.

    Raises:
        NetworkError: If the payload has the wrong size.
    """
    if len(payload) != _DATA.size:
        raise NetworkError(f"malformed data event: {len(payload)} bytes, expected {_DATA.size}")
    handle, flags = _DATA.unpack(payload)
    return int(handle), bool(flags & _FLAG_CHANGED)


class _Pending:
    """One request waiting for its reply."""

    __slots__ = ("done", "reply")

    def __init__(self) -> None:
        self.done = threading.Event()
        self.reply: dict[str, Any] | None = None


class Channel:
    """Framed, non-blocking-send messaging over a connected Unix stream socket.

    Args:
        sock: The connected socket (the channel owns and closes it).
        on_frame: Called in the receiving thread with ``(kind, payload)`` for every frame
            except replies (which complete :meth:`request`). What it raises is logged; a
            :class:`~fawkes.errors.NetworkError` (a malformed frame) also closes the channel.
        on_close: Called once, in the receiving thread, when the peer is gone or the
            channel was closed.
        name: Names the channel in thread names and log messages.
    """

    def __init__(
        self,
        sock: socket.socket,
        on_frame: Callable[[int, memoryview], None],
        on_close: Callable[[], None],
        name: str,
    ) -> None:
        self.name = name
        self._sock = sock
        sock.setblocking(True)
        self._on_frame = on_frame
        self._on_close = on_close
        self._lock = threading.Lock()
        self._wake = threading.Condition(self._lock)
        self._backlog: collections.deque[bytes] = collections.deque()
        self._backlog_bytes = 0
        self._pending_data: dict[int, bool] = {}
        self._flushing = False
        self._closed = False
        self._rids = itertools.count(1)
        self._waiting: dict[int, _Pending] = {}
        self._reader = Service(f"{name}-rx", self._read_loop)
        self._flusher: Service | None = None

    def start(self) -> None:
        """Start the receiving thread."""
        self._reader.start()

    @property
    def closed(self) -> bool:
        """True once the channel is closed (by either side)."""
        return self._closed

    # ------------------------------------------------------------------ sending

    def post(self, kind: int, payload: bytes) -> None:
        """Send one frame without blocking (queued behind earlier frames if need be)."""
        frame = _HEAD.pack(len(payload) + 1, kind) + payload
        with self._lock:
            if self._closed:
                return
            if self._pending_data:
                self._materialize()
            self._send_locked(frame)

    def post_json(self, kind: int, obj: dict[str, Any]) -> None:
        """Send a JSON frame without blocking."""
        self.post(kind, encode_json(obj))

    def post_data(self, handle: int, changed: bool, defer: bool = False) -> None:
        """Send a data event without blocking, coalesced with a queued one of ``handle``.

        With ``defer`` the sending thread sends it, not the caller: a ``write()`` then
        costs a condition notify instead of a system call that wakes the peer process (on a
        busy machine the kernel may run the woken peer before the ``send`` returns, which
        measured at hundreds of microseconds). While the writing thread keeps the
        interpreter lock, the sender runs at the latest after the switch interval (5 ms).
        """
        with self._lock:
            if self._closed:
                return
            if defer:
                self._pending_data[handle] = self._pending_data.get(handle, False) or changed
                self._kick()
                return
            if not self._backlog and not self._flushing and not self._pending_data:
                frame = _HEAD.pack(_DATA.size + 1, K_DATA) + pack_data(handle, changed)
                self._send_locked(frame)
                return
            self._pending_data[handle] = self._pending_data.get(handle, False) or changed
            self._kick()

    def _materialize(self) -> None:
        """Turn the coalesced data events into queued frames (keeps the order; lock held)."""
        for handle, changed in self._pending_data.items():
            self._queue(_HEAD.pack(_DATA.size + 1, K_DATA) + pack_data(handle, changed))
        self._pending_data.clear()

    def _send_locked(self, frame: bytes) -> None:
        if not self._backlog and not self._flushing:
            try:
                n = self._sock.send(frame, socket.MSG_DONTWAIT)
            except BlockingIOError:
                n = 0
            except OSError:
                self._closed_by_error()
                return
            if n == len(frame):
                return
            frame = frame[n:]
        self._queue(frame)

    def _queue(self, frame: bytes) -> None:
        self._backlog.append(frame)
        self._backlog_bytes += len(frame)
        if self._backlog_bytes > MAX_BACKLOG:
            _log.error(
                "channel %s: the peer did not read %d bytes; closing the channel",
                self.name,
                self._backlog_bytes,
            )
            self._closed_by_error()
            return
        self._kick()

    def _kick(self) -> None:
        if self._flusher is None:
            self._flusher = Service(f"{self.name}-tx", self._flush_loop)
            self._flusher.start()
        self._wake.notify()

    def _flush_loop(self) -> None:
        while True:
            with self._lock:
                while not self._closed and not self._backlog and not self._pending_data:
                    self._flushing = False
                    self._wake.wait()
                if self._closed:
                    return
                self._flushing = True
                if self._pending_data:
                    self._materialize()
                chunk = b"".join(self._backlog)
                self._backlog.clear()
                self._backlog_bytes = 0
            try:
                self._sock.sendall(chunk)
            except OSError:
                with self._lock:
                    self._closed_by_error()
                return

    def _closed_by_error(self) -> None:
        """Mark closed and wake everybody (lock held); the reader reports the close."""
        self._closed = True
        self._wake.notify_all()
        with contextlib.suppress(OSError):
            self._sock.shutdown(socket.SHUT_RDWR)

    # ------------------------------------------------------------------ requests

    def request(self, obj: dict[str, Any], timeout: float = REQUEST_TIMEOUT) -> dict[str, Any]:
        """Send a request and wait for its reply (the ``rid`` field is filled in).

        Raises:
            SharedMemoryError: If the channel is closed or no reply came within ``timeout``.
        """
        rid = next(self._rids)
        pending = _Pending()
        with self._lock:
            if self._closed:
                raise SharedMemoryError(
                    f"the channel {self.name} to the main process is closed", segment=self.name
                )
            self._waiting[rid] = pending
        try:
            self.post_json(K_REQ, {**obj, "rid": rid})
            if not pending.done.wait(timeout):
                raise SharedMemoryError(
                    f"no reply to {obj.get('op')!r} from the main process within {timeout} s",
                    segment=self.name,
                )
        finally:
            with self._lock:
                self._waiting.pop(rid, None)
        reply = pending.reply
        if reply is None:
            raise SharedMemoryError(
                f"the channel {self.name} to the main process closed during {obj.get('op')!r}",
                segment=self.name,
            )
        return reply

    def reply(self, rid: object, obj: dict[str, Any]) -> None:
        """Send the reply to request ``rid``."""
        self.post_json(K_REP, {**obj, "rid": rid})

    # ------------------------------------------------------------------ receiving

    def _recv_exact(self, n: int) -> bytearray | None:
        buf = bytearray(n)
        view = memoryview(buf)
        got = 0
        while got < n:
            try:
                k = self._sock.recv_into(view[got:])
            except OSError:
                return None
            if k == 0:
                return None
            got += k
        return buf

    def _read_loop(self) -> None:
        try:
            while True:
                head = self._recv_exact(_HEAD.size)
                if head is None:
                    return
                length, kind = _HEAD.unpack(head)
                if length < 1 or length - 1 > MAX_FRAME or kind not in _KINDS:
                    _log.error(
                        "channel %s: bad frame (kind %d, %d bytes); closing",
                        self.name,
                        kind,
                        length,
                    )
                    return
                payload = self._recv_exact(length - 1) if length > 1 else bytearray()
                if payload is None:
                    return
                if kind == K_REP:
                    self._complete(payload)
                    continue
                try:
                    self._on_frame(kind, memoryview(payload))
                except NetworkError as exc:
                    _log.error("channel %s: %s; closing", self.name, exc)
                    return
                except Exception:  # noqa: BLE001 - frame handler boundary: logged, the channel goes on
                    _log.exception("channel %s: handling a frame failed", self.name)
        finally:
            with self._lock:
                self._closed = True
                self._wake.notify_all()
                waiting = list(self._waiting.values())
            for p in waiting:
                p.done.set()
            with contextlib.suppress(OSError):
                self._sock.shutdown(socket.SHUT_RDWR)
            try:
                self._on_close()
            except Exception:  # noqa: BLE001 - close handler boundary: logged
                _log.exception("channel %s: close handler failed", self.name)

    def _complete(self, payload: bytearray) -> None:
        try:
            reply = decode_json(payload, "reply")
        except NetworkError as exc:
            _log.error("channel %s: %s", self.name, exc)
            return
        rid = reply.get("rid")
        with self._lock:
            pending = self._waiting.get(rid) if isinstance(rid, int) else None
        if pending is not None:
            pending.reply = reply
            pending.done.set()

    # ------------------------------------------------------------------ closing

    def close(self, timeout: float = 2.0) -> None:
        """Close the channel and join its threads (the peer sees end of file)."""
        with self._lock:
            self._closed = True
            self._wake.notify_all()
        with contextlib.suppress(OSError):
            self._sock.shutdown(socket.SHUT_RDWR)
        self._reader.join(timeout)  # not from its own thread (Service.join returns then)
        flusher = self._flusher
        if flusher is not None:
            flusher.join(timeout)
        self._sock.close()

    def flush(self, timeout: float = 2.0) -> bool:
        """Wait (bounded) until everything posted was handed to the socket; True if so."""
        deadline = time.monotonic() + timeout
        while True:
            with self._lock:
                if self._closed:
                    return False
                if not self._backlog and not self._pending_data and not self._flushing:
                    return True
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.001)
