"""Frames taken straight from the received bytes (a connection's ``sink``), in stream order.

A connection offers frames of its ``sink_kinds`` to its sink first (payload as a slice of the
received chunk, no ``Frame``); the sink may decline one, which then reaches ``on_frame`` as a
``Frame``. Either way every frame is handled once, in the order it was sent, however the
stream is cut into reads. The remote blackboard and the server's blackboard handler take the
data frames this way; frames they decline (wrong size, unknown serial) are still reported.
"""

from __future__ import annotations

import logging
import socket
import threading
import time
from collections.abc import Callable
from typing import Any

import pytest

from fawkes.blackboard import BBIL_FLAG_DATA, BlackBoardInterfaceListener, LocalBlackBoard
from fawkes.netcomm import FawkesNetworkServer, FawkesRemoteBlackBoard, encode_frame
from fawkes.netcomm._io import Connection, IOLoop, frame_kind
from fawkes.netcomm.bb_messages import data_frame_prefix
from fawkes.netcomm.frame import Frame
from fawkes.netcomm.handlers.blackboard import BlackBoardNetworkHandler
from fawkes.netcomm.ids import BBMsg

from ._recordings import require_recordings

FAST = frame_kind(2, 10)


def _stream() -> tuple[bytes, list[tuple[int, int, bytes]]]:
    """Frames of three kinds, interleaved, and what each carries."""
    sent: list[tuple[int, int, bytes]] = []
    for i in range(300):
        cid, msgid = [(2, 10), (2, 9), (1, 10)][i % 3]
        payload = i.to_bytes(2, "big") * (i % 7)
        sent.append((cid, msgid, payload))
    return b"".join(encode_frame(*f) for f in sent), sent


@pytest.mark.parametrize("piece", [1, 5, 84, 1000, 1 << 20])
def test_sink_and_on_frame_see_every_frame_once_in_order(piece: int) -> None:
    """The sink takes runs of its frames (declining some); on_frame gets the rest."""
    a, b = socket.socketpair()
    loop = IOLoop()
    seen: list[tuple[str, int, int, bytes]] = []
    runs: list[int] = []

    def on_frame(conn: Connection, frame: Frame) -> None:
        seen.append(("frame", frame.cid, frame.msgid, frame.payload))

    def sink(chunk: bytes, pos: int, end: int, limit: int) -> tuple[int, int]:
        n = 0
        runs.append(pos)
        while end - pos >= 8:
            head = encode_frame(2, 10)[:4]
            size = int.from_bytes(chunk[pos + 4 : pos + 8], "big")
            stop = pos + 8 + size
            payload = chunk[pos + 8 : stop]
            if chunk[pos : pos + 4] != head or stop > end or payload[:2] == b"\x00\x03":
                break  # not ours, incomplete or declined: delivered as a Frame instead
            seen.append(("sink", 2, 10, payload))
            pos = stop
            n += 1
        return pos, n

    conn = Connection(loop, a, 1, "pair", on_frame, lambda c, r: None)
    conn.sink = sink
    conn.sink_kinds = frozenset({FAST})
    conn.start()
    data, sent = _stream()
    try:
        for pos in range(0, len(data), piece):
            b.sendall(data[pos : pos + piece])
            loop.poll(0.05)
        deadline = time.monotonic() + 10
        while conn.frames_in < len(sent) and time.monotonic() < deadline:
            loop.poll(0.05)
    finally:
        conn.close("test over")
        loop.close()
        b.close()
    assert [(c, m, p) for _how, c, m, p in seen] == sent
    hows = {(c, m, p): how for how, c, m, p in seen}
    for cid, msgid, payload in sent:
        offered = frame_kind(cid, msgid) == FAST and payload[:2] != b"\x00\x03"
        assert hows[(cid, msgid, payload)] == ("sink" if offered else "frame")
    assert conn.frames_in == len(sent)
    assert runs  # the sink was offered runs of frames


def test_a_sink_that_raises_is_logged_and_closes_the_connection(
    caplog: pytest.LogCaptureFixture,
) -> None:
    a, b = socket.socketpair()
    loop = IOLoop()
    frames: list[bytes] = []
    reasons: list[str] = []

    def sink(chunk: bytes, pos: int, end: int, limit: int) -> tuple[int, int]:
        raise RuntimeError("sink bug")

    conn = Connection(
        loop, a, 1, "pair", lambda c, f: frames.append(f.payload), lambda c, r: reasons.append(r)
    )
    conn.sink = sink
    conn.sink_kinds = frozenset({FAST})
    conn.start()
    try:
        with caplog.at_level(logging.ERROR, logger="fawkes.netcomm"):
            b.sendall(encode_frame(1, 1, b"before") + encode_frame(2, 10, b"x"))
            deadline = time.monotonic() + 5
            while not reasons and time.monotonic() < deadline:
                loop.poll(0.05)
    finally:
        conn.close("test over")
        loop.close()
        b.close()
    assert frames == [b"before"]
    assert reasons == ["a frame sink failed"]
    assert any("frame sink failed" in r.getMessage() for r in caplog.records)


def test_an_oversized_header_after_good_frames_closes_the_connection() -> None:
    a, b = socket.socketpair()
    loop = IOLoop()
    got: list[bytes] = []
    reasons: list[str] = []

    def sink(chunk: bytes, pos: int, end: int, limit: int) -> tuple[int, int]:
        size = int.from_bytes(chunk[pos + 4 : pos + 8], "big")
        if size > limit:
            return pos, 0
        got.append(chunk[pos + 8 : pos + 8 + size])
        return pos + 8 + size, 1

    conn = Connection(
        loop, a, 1, "pair", lambda c, f: None, lambda c, r: reasons.append(r), max_payload=100
    )
    conn.sink = sink
    conn.sink_kinds = frozenset({FAST})
    conn.start()
    try:
        b.sendall(encode_frame(2, 10, b"ok") + bytes.fromhex("0002000a00010000"))
        deadline = time.monotonic() + 5
        while not reasons and time.monotonic() < deadline:
            loop.poll(0.05)
    finally:
        conn.close("test over")
        loop.close()
        b.close()
    assert got == [b"ok"]
    assert reasons and "announces a payload of 65536 bytes" in reasons[0]


class _Seen(BlackBoardInterfaceListener):
    """Counts refreshed and changed events and remembers the values read at each."""

    def __init__(self) -> None:
        super().__init__("seen")
        self.refreshed = 0
        self.values: list[int] = []
        self.lock = threading.Lock()

    def bb_interface_data_refreshed(self, iface: Any) -> None:
        with self.lock:
            self.refreshed += 1

    def bb_interface_data_changed(self, iface: Any) -> None:
        iface.read()
        with self.lock:
            self.values.append(iface.test_int)


class _OnlyChanged(BlackBoardInterfaceListener):
    def __init__(self) -> None:
        super().__init__("only-changed")
        self.changed = 0

    def bb_interface_data_changed(self, iface: Any) -> None:
        self.changed += 1


def _wait(cond: Callable[[], object], timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.01)
    return bool(cond())


def test_remote_listeners_hear_each_event_they_override() -> None:
    require_recordings()
    bb = LocalBlackBoard()
    srv = FawkesNetworkServer("127.0.0.1", 0)
    handler = BlackBoardNetworkHandler(bb, srv)
    srv.add_handler(handler)
    srv.start()
    wbb = FawkesRemoteBlackBoard("127.0.0.1", srv.port)
    rbb = FawkesRemoteBlackBoard("127.0.0.1", srv.port)
    try:
        w: Any = wbb.open_for_writing("TestInterface", "sink")
        r: Any = rbb.open_for_reading("TestInterface", "sink")
        seen, only = _Seen(), _OnlyChanged()
        for listener in (seen, only):
            listener.bbil_add_data_interface(r)
            rbb.register_listener(listener, BBIL_FLAG_DATA)
        n = 2000
        for i in range(1, n + 1):
            w.test_int = i
            w.write()
        for _ in range(3):  # unchanged writes: refreshed only
            w.write()
        assert _wait(lambda: seen.refreshed == n + 3 and only.changed == n)
        assert seen.values[-1] == n
        assert seen.values == sorted(seen.values)  # in order
        r.read()
        assert r.test_int == n
    finally:
        wbb.shutdown()
        rbb.shutdown()
        srv.stop()


def test_a_request_waiting_for_a_data_frame_gets_it() -> None:
    require_recordings()
    bb = LocalBlackBoard()
    srv = FawkesNetworkServer("127.0.0.1", 0)
    handler = BlackBoardNetworkHandler(bb, srv)
    srv.add_handler(handler)
    srv.start()
    wbb = FawkesRemoteBlackBoard("127.0.0.1", srv.port)
    try:
        w: Any = wbb.open_for_writing("TestInterface", "sink-req")
        w.test_int = 41
        size = w.data_size()
        payload = data_frame_prefix(BBMsg.DATA_CHANGED, w.serial(), size)[8:] + w.to_bytes()
        # the server echoes the write to the writer's own connection as DATA_REFRESHED first
        reply = wbb.client.request(2, BBMsg.DATA_CHANGED, payload, [BBMsg.DATA_REFRESHED], 5.0)
        assert reply.msgid == BBMsg.DATA_REFRESHED
        assert reply.payload[:16] == w.serial().bytes
        assert wbb.client._conn is not None and wbb.client._conn.sink_kinds  # re-armed
    finally:
        wbb.shutdown()
        srv.stop()


def test_data_frames_the_fast_paths_decline_are_still_reported(
    caplog: pytest.LogCaptureFixture,
) -> None:
    require_recordings()
    bb = LocalBlackBoard()
    srv = FawkesNetworkServer("127.0.0.1", 0)
    handler = BlackBoardNetworkHandler(bb, srv)
    srv.add_handler(handler)
    srv.start()
    wbb = FawkesRemoteBlackBoard("127.0.0.1", srv.port)
    try:
        w: Any = wbb.open_for_writing("TestInterface", "sink-bad")
        size = w.data_size()
        short = data_frame_prefix(BBMsg.DATA_CHANGED, w.serial(), size)[:-4]
        bad = short + (size - 1).to_bytes(4, "big") + bytes(size - 1)
        frame = encode_frame(2, BBMsg.DATA_CHANGED, bad[8:])
        with caplog.at_level(logging.WARNING, logger="fawkes.netcomm"):
            wbb.client.send_raw(frame)
            assert _wait(lambda: any("data bytes for" in r.getMessage() for r in caplog.records))
        local: Any = bb.open_for_reading("TestInterface", "sink-bad")
        w.test_int = 7
        w.write()  # the connection is still up and the next good frame is taken
        assert _wait(lambda: (local.read(), local.test_int)[1] == 7)
        bb.close(local)
    finally:
        wbb.shutdown()
        srv.stop()


def test_one_client_holding_writer_and_reader_hears_every_write_in_order() -> None:
    require_recordings()
    bb = LocalBlackBoard()
    srv = FawkesNetworkServer("127.0.0.1", 0)
    handler = BlackBoardNetworkHandler(bb, srv)
    srv.add_handler(handler)
    srv.start()
    rbb = FawkesRemoteBlackBoard("127.0.0.1", srv.port)
    try:
        w: Any = rbb.open_for_writing("TestInterface", "sink-both")
        r: Any = rbb.open_for_reading("TestInterface", "sink-both")
        seen = _Seen()
        seen.bbil_add_data_interface(r)
        rbb.register_listener(seen, BBIL_FLAG_DATA)
        n = 1000
        for i in range(1, n + 1):
            w.test_int = i
            w.write()
            if i % 100 == 0:
                w.write()  # unchanged: refreshed only
        assert _wait(lambda: seen.refreshed == n + n // 100 and len(seen.values) == n)
        assert seen.values[-1] == n and seen.values == sorted(seen.values)
        # every frame the server sent this client (two per write and instance, two held
        # DATA_REFRESHED + DATA_CHANGED pairs going out in one send) is counted, and arrived
        conn = rbb.client._conn
        assert conn is not None
        assert _wait(lambda: [c.frames_out for c in srv.client_info()] == [conn.frames_in])
        assert conn.frames_in >= 2 * (2 * n + n // 100)
    finally:
        rbb.shutdown()
        srv.stop()
