"""Replaying a recorded C++ conversation against a fawkes-py ``fawkesnet`` server.

The recorded client frames are sent, connection by connection, to the fawkes-py server; each
recorded server frame is then expected as the next frame on its connection (the order across
connections is not fixed, PROTOCOL-NOTES §1, so only the order per connection is checked).
Instance serials differ in every run: the replay learns the mapping recorded serial → actual
serial from the replies (it must stay one-to-one) and rewrites the serials in the client frames
it sends. A connection is closed after its last recorded frame, as the C++ tools did.

Deviations are listed per scenario, each with its reason: a recorded frame fawkes-py does not
send (``Deviation(reason)``), a recorded frame compared differently
(``Deviation(reason, check)``), or a frame fawkes-py sends that C++ did not (``Extra``).
"""

from __future__ import annotations

import dataclasses
import socket
import time
import uuid
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from fawkes.netcomm import Frame, FrameDecoder, decode_frame, encode_frame
from fawkes.netcomm.bb_messages import (
    DataMessage,
    InterfaceInfoEntry,
    InterfaceMessageMessage,
    SerialMessage,
)
from fawkes.netcomm.dialect import Dialect

from ._recordings import RecFrame


@dataclass(frozen=True)
class Deviation:
    """A recorded server frame that fawkes-py legitimately answers differently.

    Attributes:
        reason: Why.
        check: Compares the recorded frame with what fawkes-py sends instead (it reads the
            frame(s) itself from ``replay``); None: fawkes-py sends nothing here.
    """

    reason: str
    check: Callable[[Replay, RecFrame], None] | None = None


@dataclass(frozen=True)
class Extra:
    """A frame fawkes-py sends where C++ sent none.

    Attributes:
        conn: The recorded connection it goes to.
        cid: Its component id.
        msgid: Its message id.
        reason: Why.
        check: Checks the decoded payload.
    """

    conn: int
    cid: int
    msgid: int
    reason: str
    check: Callable[[Any], None] = lambda _m: None


@dataclass
class Plan:
    """The deviations of one scenario."""

    deviations: dict[int, Deviation] = field(default_factory=dict)
    extras: dict[int, list[Extra]] = field(default_factory=dict)


class Replay:
    """Drives one scenario against a server on 127.0.0.1:``port``."""

    def __init__(
        self,
        port: int,
        server: Any,
        frames: tuple[RecFrame, ...],
        dialect: Dialect = Dialect.MASTER,
    ) -> None:
        self.dialect = dialect
        self.port = port
        self.server = server
        self.frames = frames
        self.socks: dict[int, socket.socket] = {}
        self.decoders: dict[int, FrameDecoder] = {}
        self.inbox: dict[int, deque[Frame]] = {}
        self.sent: dict[int, int] = {}
        self.serials: dict[uuid.UUID, uuid.UUID] = {}
        self.last = {f.conn: f.index for f in frames}
        self.compared = 0

    # ------------------------------------------------------------------ sockets

    def sock(self, conn: int) -> socket.socket:
        s = self.socks.get(conn)
        if s is None:
            s = socket.create_connection(("127.0.0.1", self.port), timeout=10)
            s.settimeout(10)
            self.socks[conn] = s
            self.decoders[conn] = FrameDecoder()
            self.inbox[conn] = deque()
            self.sent[conn] = 0
            self._wait_processed(conn)  # accepted: the server counts it as a client
        return s

    def _peer_info(self, conn: int) -> Any:
        host, port = self.socks[conn].getsockname()[:2]
        name = f"{host}:{port}"
        for info in self.server.client_info():
            if info.peer == name:
                return info
        return None

    def _wait_processed(self, conn: int) -> None:
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            info = self._peer_info(conn)
            if info is not None and info.frames_in >= self.sent[conn]:
                return
            time.sleep(0.001)
        raise AssertionError(f"server did not process the frames of connection {conn}")

    def send(self, rec: RecFrame) -> None:
        s = self.sock(rec.conn)
        s.sendall(encode_frame(rec.cid, rec.msgid, self._rewrite(rec)))
        self.sent[rec.conn] += 1
        self._wait_processed(rec.conn)

    def recv(self, conn: int) -> Frame:
        box = self.inbox[conn]
        s = self.socks[conn]
        while not box:
            data = s.recv(1 << 20)
            assert data, f"connection {conn} closed by the server"
            box.extend(self.decoders[conn].feed(data))
        return box.popleft()

    def drain(self, conn: int) -> list[Frame]:
        """Frames that already arrived on ``conn`` (without waiting)."""
        s = self.socks[conn]
        s.setblocking(False)
        try:
            while True:
                data = s.recv(1 << 20)
                if not data:
                    break
                self.inbox[conn].extend(self.decoders[conn].feed(data))
        except (BlockingIOError, InterruptedError):
            pass
        finally:
            s.settimeout(10)
        out = list(self.inbox[conn])
        self.inbox[conn].clear()
        return out

    def close(self, conn: int) -> None:
        unexpected = self.drain(conn)
        assert not unexpected, f"unexpected frames on connection {conn}: {unexpected}"
        self.socks.pop(conn).close()

    def close_all(self) -> None:
        for s in self.socks.values():
            s.close()
        self.socks.clear()

    # ------------------------------------------------------------------ serials

    def map_serial(self, recorded: uuid.UUID, actual: uuid.UUID) -> None:
        known = self.serials.get(recorded)
        if known is None:
            assert actual not in self.serials.values(), f"serial {actual} mapped twice"
            self.serials[recorded] = actual
        else:
            assert known == actual, f"recorded serial {recorded} is {known}, now {actual}"

    def _rewrite(self, rec: RecFrame) -> bytes:
        d = self.dialect
        msg = decode_frame(Frame(rec.cid, rec.msgid, rec.payload), d)
        m = self.serials
        if isinstance(msg, SerialMessage):
            return SerialMessage(m.get(msg.serial, msg.serial)).encode(d)
        if isinstance(msg, DataMessage):
            return DataMessage(m.get(msg.serial, msg.serial), msg.data).encode(d)
        if isinstance(msg, InterfaceMessageMessage):
            return dataclasses.replace(
                msg, serial=m.get(msg.serial, msg.serial), source=m.get(msg.source, msg.source)
            ).encode(d)
        return rec.payload

    # ------------------------------------------------------------------ comparing

    def match(self, expected: Any, actual: Any, where: str) -> None:
        """Compare decoded payloads; serials through the mapping, memory serials not at all."""
        if isinstance(expected, uuid.UUID):
            assert isinstance(actual, uuid.UUID), where
            self.map_serial(expected, actual)
        elif dataclasses.is_dataclass(expected) and not isinstance(expected, type):
            assert type(actual) is type(expected), f"{where}: {actual!r} is no {type(expected)}"
            for f in dataclasses.fields(expected):
                if isinstance(expected, InterfaceInfoEntry) and f.name == "mem_serial":
                    continue  # memory serials are the server's own numbering
                self.match(getattr(expected, f.name), getattr(actual, f.name), f"{where}.{f.name}")
        elif isinstance(expected, tuple):
            assert isinstance(actual, tuple) and len(actual) == len(expected), (
                f"{where}: {actual!r} != {expected!r}"
            )
            for i, (e, a) in enumerate(zip(expected, actual, strict=True)):
                self.match(e, a, f"{where}[{i}]")
        else:
            assert actual == expected, f"{where}: {actual!r} != {expected!r}"

    def expect(self, rec: RecFrame) -> Any:
        """Receive the next frame on ``rec``'s connection and compare it with ``rec``."""
        got = self.recv(rec.conn)
        where = f"[{rec.index}] {rec.note}"
        assert (got.cid, got.msgid) == (rec.cid, rec.msgid), f"{where}: got {got}"
        expected = decode_frame(Frame(rec.cid, rec.msgid, rec.payload), self.dialect)
        actual = decode_frame(got, self.dialect)
        self.match(expected, actual, where)
        self.compared += 1
        return actual

    def expect_kind(self, conn: int, cid: int, msgid: int) -> Any:
        got = self.recv(conn)
        assert (got.cid, got.msgid) == (cid, msgid), f"expected {cid}/{msgid}, got {got}"
        return decode_frame(got, self.dialect)

    # ------------------------------------------------------------------ running

    def run(self, plan: Plan) -> None:
        try:
            first: dict[int, RecFrame] = {}
            for rec in self.frames:
                first.setdefault(rec.conn, rec)
            for conn, rec in sorted(first.items()):
                if rec.dir == "s2c":  # connected (and idle) before it got its first frame
                    self.sock(conn)
            for rec in self.frames:
                dev = plan.deviations.get(rec.index)
                if rec.dir == "c2s":
                    assert dev is None
                    self.send(rec)
                elif dev is None:
                    self.expect(rec)
                elif dev.check is not None:
                    self.sock(rec.conn)
                    dev.check(self, rec)
                    self.compared += 1
                for extra in plan.extras.get(rec.index, ()):
                    extra.check(self.expect_kind(extra.conn, extra.cid, extra.msgid))
                if self.last[rec.conn] == rec.index and rec.conn in self.socks:
                    self.close(rec.conn)
        finally:
            self.close_all()
