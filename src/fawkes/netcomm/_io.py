"""The event loop under the server and the client: one selector, one thread, many sockets.

:class:`IOLoop` multiplexes sockets with :mod:`selectors`; other threads hand it work with
:meth:`IOLoop.call_soon` (a socket pair wakes it). :class:`Connection` is one TCP stream:
a :class:`~fawkes.netcomm.frame.FrameDecoder` for what comes in and a send queue for what goes
out. Any thread may send: a frame that follows the previous one on that connection by more
than :data:`COALESCE_NS` is written at once (non-blocking, ``TCP_NODELAY``, header and payload
in one ``send``), so a lone update or request costs no thread hand-off. A stream of frames
(a writer updating as fast as it can) is queued instead and the loop thread writes the whole
queue with one ``send`` — one system call per batch, not per frame, which the receiving side
then also reads and decodes in batches. Frames queued behind a full socket are written when it
becomes writable. A connection whose queue grows beyond its limit (a peer that does not read)
is closed.

Receiving, a connection cuts the frames of each read in one pass, in order. A run of frames
of its ``sink_kinds`` (a writer's stream of data frames) goes to its ``sink`` in one call,
straight from the received bytes — no payload copy, no :class:`Frame`, no dispatch per frame
(:data:`FrameSink`); every other frame, and any the sink declines, goes to ``on_frame``.
"""

from __future__ import annotations

import logging
import selectors
import socket
import struct
import threading
from collections import deque
from collections.abc import Callable
from threading import get_ident as _get_ident
from time import perf_counter_ns as _now_ns

from fawkes._service import Service
from fawkes.netcomm.frame import DEFAULT_MAX_PAYLOAD, HEADER_SIZE, Frame, FrameDecoder

__all__ = [
    "COALESCE_NS",
    "DEFAULT_MAX_QUEUED",
    "Connection",
    "FrameSink",
    "IOLoop",
    "InboundBudget",
    "configure_socket",
    "frame_kind",
]

_log = logging.getLogger("fawkes.netcomm")

#: Default limit of bytes queued for one connection before it is closed (64 MiB).
DEFAULT_MAX_QUEUED = 64 * 1024 * 1024
#: Longest a network loop sleeps in one poll with no traffic (seconds). A stop wakes the loop
#: at once through :meth:`IOLoop.wake`; this only bounds what a missed wake-up would cost.
POLL_INTERVAL = 1.0
#: A frame sent within this many nanoseconds of the previous one on the same connection is
#: queued for the loop thread, which writes all queued frames in one ``send`` (100 µs: far
#: below the spacing of request/reply traffic, far above that of a writer streaming updates).
COALESCE_NS = 100_000
_RECV_SIZE = 65536
# What Connection._send_now did with a frame.
_SENT = "sent"
_REST_QUEUED = "rest queued"
_FAILED = "failed"
_FLUSH_SIZE = 256 * 1024

_Callback = Callable[[], None]
#: A frame header read as (component id << 16 | message id, payload size): the first number
#: is the frame's *kind*, the key of :attr:`Connection.sink_kinds`.
_KIND_SIZE = struct.Struct(">II").unpack_from
# Builds a Frame in one C call (Frame(...) runs the named tuple's Python-level __new__).
_new_frame = tuple.__new__

#: Takes frames straight from the received bytes: ``sink(chunk, pos, end, limit)`` is called
#: when the frame at ``chunk[pos:]`` is of a sink kind; it handles that frame and those
#: following it in ``chunk[:end]`` as long as it can (complete frames, payloads of at most
#: ``limit`` bytes), and returns the position after the last frame it handled and how many it
#: handled. 0 frames: the frame at ``pos`` is delivered to ``on_frame`` as a
#: :class:`~fawkes.netcomm.frame.Frame` instead (and reported there if it is malformed). It
#: handles its own errors: one escaping it closes the connection (the stream position is lost).
FrameSink = Callable[[bytes, int, int, int], tuple[int, int]]


def _no_sink(chunk: bytes, pos: int, end: int, limit: int) -> tuple[int, int]:
    """The sink of a connection without one: every frame goes to ``on_frame``."""
    return pos, 0


def frame_kind(cid: int, msgid: int) -> int:
    """The kind of frames of component ``cid`` and message ``msgid`` (see ``sink_kinds``)."""
    return cid << 16 | msgid


def configure_socket(sock: socket.socket) -> None:
    """Make ``sock`` non-blocking with ``TCP_NODELAY`` (small frames leave at once)."""
    sock.setblocking(False)
    try:
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    except OSError:  # pragma: no cover - not a TCP socket (socketpair in tests)
        pass


class IOLoop:
    """A selector with a wake-up socket pair and a queue of calls from other threads.

    Only the thread that runs :meth:`poll` (the loop thread) touches registrations; other
    threads use :meth:`call_soon`.
    """

    def __init__(self) -> None:
        self._sel = selectors.DefaultSelector()
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._wake_w.setblocking(False)
        self._sel.register(self._wake_r, selectors.EVENT_READ, None)
        self._calls: deque[_Callback] = deque()
        self._calls_lock = threading.Lock()
        self._woken = False
        self._closed = False
        self.thread: Service | None = None
        self._ident: int | None = None  # thread id of the loop thread (set by each poll)
        # While the loop handles a batch of events, frames it sends itself are queued and
        # written once per connection after the batch (one send for many replies).
        self.corked = False
        self._dirty: list[Connection] = []

    def in_loop_thread(self) -> bool:
        """True if called from the thread that runs the loop."""
        return _get_ident() == self._ident

    # ------------------------------------------------------------------ registrations

    def register(self, sock: socket.socket, on_read: _Callback) -> None:
        """Watch ``sock`` for reading (loop thread or before the loop runs)."""
        self._sel.register(sock, selectors.EVENT_READ, (on_read, None))

    def set_writer(self, sock: socket.socket, on_write: _Callback | None) -> None:
        """Watch ``sock`` for writability (``on_write``) or stop doing so (None)."""
        try:
            key = self._sel.get_key(sock)
        except (KeyError, ValueError):
            return
        on_read = key.data[0]
        events = selectors.EVENT_READ | (selectors.EVENT_WRITE if on_write else 0)
        if key.events != events or key.data[1] is not on_write:
            self._sel.modify(sock, events, (on_read, on_write))

    def unregister(self, sock: socket.socket) -> None:
        """Stop watching ``sock`` (a no-op if it is not registered)."""
        try:
            self._sel.unregister(sock)
        except (KeyError, ValueError):
            pass

    # ------------------------------------------------------------------ cross-thread calls

    def call_soon(self, fn: _Callback) -> None:
        """Run ``fn`` in the loop thread at its next poll (thread-safe)."""
        with self._calls_lock:
            self._calls.append(fn)
            if self._woken:
                return
            self._woken = True
        self.wake()

    def wake(self) -> None:
        """Interrupt a poll that is waiting."""
        try:
            self._wake_w.send(b"\0")
        except (BlockingIOError, InterruptedError):
            pass  # the pipe is full: the loop is awake anyway
        except OSError:
            pass  # closed during shutdown

    def _run_calls(self) -> None:
        with self._calls_lock:
            calls = list(self._calls)
            self._calls.clear()
            self._woken = False
        for fn in calls:
            try:
                fn()
            except Exception:  # noqa: BLE001 - network loop boundary: logged, the loop goes on
                _log.exception("fawkes network loop: a scheduled call failed")

    # ------------------------------------------------------------------ running

    def poll(self, timeout: float | None) -> None:
        """Wait up to ``timeout`` seconds for events and handle them (loop thread only)."""
        if self._closed:
            return
        self._ident = _get_ident()
        events = self._sel.select(timeout)
        self.corked = True
        try:
            self._handle(events)
        finally:
            self.corked = False
            self._flush_dirty()
        self._run_calls()
        self._flush_dirty()

    def mark_dirty(self, conn: Connection) -> None:
        """Have ``conn``'s queue written after the current batch (loop thread)."""
        self._dirty.append(conn)

    def _flush_dirty(self) -> None:
        dirty, self._dirty = self._dirty, []
        for conn in dirty:
            conn.flush()

    def _handle(self, events: list[tuple[selectors.SelectorKey, int]]) -> None:
        for key, mask in events:
            if key.data is None:
                try:
                    while self._wake_r.recv(4096):
                        pass
                except (BlockingIOError, InterruptedError):
                    pass
                except OSError:
                    pass
                continue
            on_read, on_write = key.data
            try:
                if mask & selectors.EVENT_WRITE and on_write is not None:
                    on_write()
                if mask & selectors.EVENT_READ:
                    on_read()
            except Exception:  # noqa: BLE001 - network loop boundary: logged, the loop goes on
                _log.exception("fawkes network loop: a socket callback failed")

    def close(self) -> None:
        """Release the selector and the wake-up pair (after the loop thread ended)."""
        if self._closed:
            return
        self._closed = True
        self._ident = None
        self._sel.close()
        self._wake_r.close()
        self._wake_w.close()


class InboundBudget:
    """The bytes that incoming, not yet complete frames hold across many connections.

    A server shares one budget between its connections (loop thread only). Each read charges
    the connection for what its decoder buffers; when the total exceeds ``limit`` the
    connections holding the most are closed until it fits again, so one peer announcing huge
    frames cannot crowd out the others, and many peers together cannot exhaust memory.

    Args:
        limit: The most bytes all connections together may buffer.

    Attributes:
        enforced: How many connections were closed for exceeding the budget.
    """

    def __init__(self, limit: int) -> None:
        if limit < 1:
            raise ValueError(f"inbound buffer limit must be at least 1 byte, got {limit}")
        self.limit = limit
        self.used = 0
        self.enforced = 0
        self._holders: dict[int, Connection] = {}

    def charge(self, conn: Connection) -> bool:
        """Account ``conn``'s buffered bytes now; True if the budget is exceeded."""
        now = conn.decoder.buffered
        self.used += now - conn.accounted
        conn.accounted = now
        if now:
            self._holders[id(conn)] = conn
        else:
            self._holders.pop(id(conn), None)
        return self.used > self.limit

    def release(self, conn: Connection) -> None:
        """Forget ``conn``'s bytes (it closed)."""
        self.used -= conn.accounted
        conn.accounted = 0
        self._holders.pop(id(conn), None)

    def enforce(self) -> None:
        """Close the biggest holders until the total fits the limit."""
        holders = sorted(self._holders.values(), key=lambda c: c.accounted, reverse=True)
        for conn in holders:
            if self.used <= self.limit:
                break
            self.enforced += 1
            conn.close(
                f"incoming data limit: {conn.accounted} bytes of unfinished frames, and all "
                f"connections together hold more than {self.limit} "
                "(/fawkes/fawkesnet/max_buffered_bytes)"
            )


class Connection:
    """One TCP stream: frame reassembly in, a send queue out.

    Args:
        loop: The loop that watches the socket.
        sock: The connected socket (made non-blocking here).
        ident: The connection's id (a server's client id).
        peer: The peer address as text, for logs.
        on_frame: Called in the loop thread for every complete frame.
        on_close: Called in the loop thread once the connection closed, with the reason.
        max_payload: Largest payload accepted; a bigger one closes the connection.
        max_queued: Bytes allowed in the send queue; more closes the connection.
        budget: The shared limit of incoming buffered bytes (a server's), or None.
        on_batch: Called in the loop thread after the frames of one read were handed to
            ``on_frame`` (None: not needed).

    Attributes:
        sink: Takes frames of the kinds in ``sink_kinds`` straight from the received bytes
            (loop thread; see :data:`FrameSink`).
        sink_kinds: The frame kinds (:func:`frame_kind`) offered to ``sink`` first.
    """

    def __init__(
        self,
        loop: IOLoop,
        sock: socket.socket,
        ident: int,
        peer: str,
        on_frame: Callable[[Connection, Frame], None],
        on_close: Callable[[Connection, str], None],
        max_payload: int = DEFAULT_MAX_PAYLOAD,
        max_queued: int = DEFAULT_MAX_QUEUED,
        budget: InboundBudget | None = None,
        on_batch: Callable[[Connection], None] | None = None,
    ) -> None:
        configure_socket(sock)
        self._on_batch = on_batch
        self.sink: FrameSink = _no_sink
        self.sink_kinds: frozenset[int] = frozenset()
        self.budget = budget
        self.accounted = 0
        self.loop = loop
        self.sock = sock
        self.ident = ident
        self.peer = peer
        self.decoder = FrameDecoder(max_payload)
        self._on_frame = on_frame
        self._on_close = on_close
        self._max_queued = max_queued
        self._out: deque[bytes | memoryview] = deque()
        self._out_bytes = 0
        self._last_send = 0  # perf_counter_ns of the last send(): tells a stream of frames
        self._lock = threading.Lock()
        self.closed = False
        self._shut = False  # closed or closing: send() refuses
        self.frames_in = 0
        self.frames_out = 0

    def start(self) -> None:
        """Register with the loop (loop thread, or before the loop runs)."""
        self.loop.register(self.sock, self._readable)

    # ------------------------------------------------------------------ sending

    def send(self, data: bytes, frames: int = 1) -> bool:
        """Send encoded frame bytes (``frames`` frames) from any thread; False if closed."""
        with self._lock:
            if self._shut:
                return False
            self.frames_out += frames
            out = self._out
            if out:  # frames wait already (the common case of a stream): this one goes last
                self._last_send = _now_ns()
                out.append(data)
                queued = self._out_bytes + len(data)
                self._out_bytes = queued
                if queued > self._max_queued:
                    self._overflow()
                return True
            now = _now_ns()
            streaming = now - self._last_send < COALESCE_NS
            self._last_send = now
            loop = self.loop
            hand_off = False
            if loop.corked or streaming:
                if loop.in_loop_thread():
                    if loop.corked:  # written after the loop's current batch of events
                        out.append(data)
                        self._out_bytes += len(data)
                        loop.mark_dirty(self)
                        return True
                elif streaming:  # the loop thread writes this and what follows in one send
                    out.append(data)
                    self._out_bytes += len(data)
                    hand_off = True
            result = _SENT if hand_off else self._send_now(data)
        if hand_off:
            loop.call_soon(self.flush)
        elif result is _REST_QUEUED:
            if loop.in_loop_thread():
                loop.set_writer(self.sock, self._writable)
            else:
                loop.call_soon(self._want_write)
        return result is not _FAILED

    def _overflow(self) -> None:
        """The send queue outgrew its limit (lock held): close the connection soon."""
        self._shut = True
        reason = (
            f"send queue overflow ({self._out_bytes} bytes queued, limit "
            f"{self._max_queued}): the peer does not read"
        )
        self.loop.call_soon(lambda: self.close(reason))

    def _send_now(self, data: bytes) -> object:
        """Write ``data`` at once (lock held): ``_SENT``, ``_REST_QUEUED`` or ``_FAILED``."""
        try:
            n = self.sock.send(data)
        except (BlockingIOError, InterruptedError):
            n = 0
        except OSError as e:
            self._shut = True
            reason = f"send failed: {e}"
            self.loop.call_soon(lambda: self.close(reason))
            return _FAILED
        if n < len(data):
            self._out.append(memoryview(data)[n:])
            self._out_bytes += len(data) - n
            return _REST_QUEUED
        return _SENT

    def _want_write(self) -> None:
        if not self.closed:
            with self._lock:
                pending = bool(self._out)
            self.loop.set_writer(self.sock, self._writable if pending else None)

    def flush(self) -> None:
        """Write what is queued, many frames per ``send`` (loop thread)."""
        reason = ""
        with self._lock:
            if self.closed:
                return
            out = self._out
            try:
                while out:
                    if len(out) == 1:
                        chunk = out.popleft()
                    else:
                        parts: list[bytes | memoryview] = []
                        size = 0
                        while out and size < _FLUSH_SIZE:
                            part = out.popleft()
                            parts.append(part)
                            size += len(part)
                        chunk = b"".join(parts)
                    try:
                        n = self.sock.send(chunk)
                    except (BlockingIOError, InterruptedError):
                        n = 0
                    self._out_bytes -= n
                    if n < len(chunk):
                        out.appendleft(memoryview(chunk)[n:])
                        break
            except OSError as e:
                reason = f"send failed: {e}"
                self._shut = True
            pending = bool(out)
        if reason:
            self.close(reason)
        elif not self.closed:
            self.loop.set_writer(self.sock, self._writable if pending else None)

    def _writable(self) -> None:
        self.flush()

    def queued_bytes(self) -> int:
        """Bytes waiting in the send queue."""
        return self._out_bytes

    # ------------------------------------------------------------------ receiving

    def _readable(self) -> None:
        try:
            data = self.sock.recv(_RECV_SIZE)
        except (BlockingIOError, InterruptedError):
            return
        except OSError as e:
            self.close(f"receive failed: {e}")
            return
        if not data:
            self.close("closed by the peer")
            return
        decoder = self.decoder
        chunk = decoder.begin(data)
        if chunk is not None:
            # One pass over the frames of this read, each handled as it is cut, in order: a run
            # of frames of the sink kinds goes to the sink in one call — it cuts them itself,
            # no payload copy, no Frame, no dispatch chain —, the others to on_frame as Frames.
            pos = 0
            end = len(chunk)
            limit = decoder.max_payload
            need = HEADER_SIZE
            kinds = self.sink_kinds
            sink = self.sink
            on_frame = self._on_frame
            handled = 0
            try:
                while end - pos >= HEADER_SIZE:
                    kind, size = _KIND_SIZE(chunk, pos)
                    if size > limit:
                        raise decoder.oversized(kind >> 16, kind & 0xFFFF, size)
                    start = pos + HEADER_SIZE
                    stop = start + size
                    if stop > end:
                        need = stop - pos
                        break
                    if kind in kinds:
                        try:
                            pos, taken = sink(chunk, pos, end, limit)
                        except Exception:  # noqa: BLE001 - handler boundary: logged, then closed
                            _log.exception("fawkes network %s: a frame sink failed", self.peer)
                            self.close("a frame sink failed")
                            return
                        if taken:
                            handled += taken
                            if self.closed:
                                return
                            continue
                    pos = stop
                    frame = _new_frame(Frame, (kind >> 16, kind & 0xFFFF, chunk[start:stop]))
                    on_frame(self, frame)
                    handled += 1
                    if self.closed:
                        return
            except ValueError as e:
                self.close(f"malformed frame: {e}")
                return
            finally:
                self.frames_in += handled
                if handled and self._on_batch is not None:
                    self._on_batch(self)
            decoder.keep(chunk, pos, need)
        budget = self.budget
        if budget is not None and budget.charge(self):
            budget.enforce()

    # ------------------------------------------------------------------ closing

    def close(self, reason: str) -> None:
        """Close the connection (loop thread); ``on_close`` hears the reason once."""
        with self._lock:
            if self.closed:
                return
            self.closed = True
            self._shut = True
            self._out.clear()
            self._out_bytes = 0
        if self.budget is not None:
            self.budget.release(self)
        self.loop.unregister(self.sock)
        try:
            self.sock.close()
        except OSError:  # pragma: no cover
            pass
        self._on_close(self, reason)

    def close_soon(self, reason: str) -> None:
        """Close the connection from any thread (in the loop thread, at its next poll)."""
        if self.loop.in_loop_thread():
            self.close(reason)
        else:
            self.loop.call_soon(lambda: self.close(reason))
