"""Sending in batches: a lone frame leaves at once, a stream of frames in few ``send`` calls.

A frame that follows the previous one on a connection within ``COALESCE_NS`` is queued for the
loop thread, which writes the whole queue with one ``send``; everything still arrives intact
and in order, and a remote reader hears every update of a writer streaming as fast as it can.
"""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Iterator
from typing import Any

import pytest

from fawkes.blackboard import BBIL_FLAG_DATA, BlackBoardInterfaceListener
from fawkes.netcomm import (
    FawkesNetworkServer,
    FawkesRemoteBlackBoard,
    FrameDecoder,
    _io,
    encode_frame,
)
from fawkes.netcomm._io import Connection, IOLoop

from ._fixtures import fawkes_app
from ._recordings import require_recordings


class CountingSocket(socket.socket):
    """A socket that counts its ``send`` calls."""

    def __init__(self, fileno: int) -> None:
        super().__init__(fileno=fileno)
        self.sends = 0

    def send(self, data: Any, flags: int = 0) -> int:
        self.sends += 1
        return super().send(data, flags)


@pytest.fixture
def pair() -> Iterator[tuple[IOLoop, Connection, CountingSocket, socket.socket]]:
    """A connection (on a counting socket) to a plain socket, and its loop (not running)."""
    a, b = socket.socketpair()
    sock = CountingSocket(a.detach())
    loop = IOLoop()
    closed: list[str] = []
    conn = Connection(loop, sock, 1, "pair", lambda c, f: None, lambda c, r: closed.append(r))
    conn.start()
    b.settimeout(5)
    yield loop, conn, sock, b
    conn.close("test over")
    loop.close()
    b.close()


def _frames(b: socket.socket, n: int) -> list[bytes]:
    dec = FrameDecoder()
    out: list[bytes] = []
    deadline = time.monotonic() + 10
    while len(out) < n and time.monotonic() < deadline:
        data = b.recv(65536)
        assert data, "connection closed"
        out += [f.payload for f in dec.feed(data)]
    return out


def _nothing_waiting(b: socket.socket) -> bool:
    b.setblocking(False)
    try:
        b.recv(1)
    except BlockingIOError:
        return True
    finally:
        b.settimeout(5)
    return False


def test_a_lone_frame_is_written_at_once_without_the_loop(pair: Any) -> None:
    _loop, conn, sock, b = pair
    assert conn.send(encode_frame(7, 1, b"alone"))
    assert sock.sends == 1
    assert _frames(b, 1) == [b"alone"]  # nobody polled the loop: it went out in send()


def test_a_burst_waits_for_the_loop_and_leaves_in_one_send(
    pair: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    loop, conn, sock, b = pair
    monkeypatch.setattr(_io, "COALESCE_NS", 10**12)  # every frame after the first is "soon"
    for i in range(200):
        assert conn.send(encode_frame(7, 1, i.to_bytes(4, "big")))
    assert sock.sends == 1  # the first frame; the others wait for the loop thread
    assert _frames(b, 1) == [(0).to_bytes(4, "big")]
    assert _nothing_waiting(b)
    assert conn.queued_bytes() == 199 * 12
    loop.poll(0)  # the loop runs the scheduled flush: all 199 in one send
    assert sock.sends == 2
    assert conn.queued_bytes() == 0
    assert _frames(b, 199) == [i.to_bytes(4, "big") for i in range(1, 200)]


def test_frames_after_a_pause_are_written_at_once_again(
    pair: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    _loop, conn, sock, b = pair
    monkeypatch.setattr(_io, "COALESCE_NS", 1_000_000)  # 1 ms
    conn.send(encode_frame(7, 1, b"a"))
    time.sleep(0.01)
    conn.send(encode_frame(7, 1, b"b"))
    assert sock.sends == 2
    assert _frames(b, 2) == [b"a", b"b"]


def test_a_stream_from_another_thread_arrives_complete_and_in_order() -> None:
    srv = FawkesNetworkServer("127.0.0.1", 0)
    srv.start()
    s = socket.create_connection(("127.0.0.1", srv.port), timeout=5)
    try:
        deadline = time.monotonic() + 5
        while not srv.clients() and time.monotonic() < deadline:
            time.sleep(0.005)
        (cid,) = srv.clients()
        n = 5000
        for i in range(n):  # this thread is not the server's loop thread
            assert srv.send(cid, 7, 1, i.to_bytes(4, "big"))
        assert _frames(s, n) == [i.to_bytes(4, "big") for i in range(n)]
    finally:
        s.close()
        srv.stop()


def test_a_remote_reader_hears_every_update_of_a_streaming_writer_in_order() -> None:
    require_recordings()

    class Seen(BlackBoardInterfaceListener):
        def __init__(self) -> None:
            super().__init__("seen")
            self.values: list[int] = []
            self.done = threading.Event()

        def bb_interface_data_changed(self, iface: Any) -> None:
            iface.read()
            self.values.append(iface.test_int)
            # Done at the n-th event, not at the first reading n: an event may find a later
            # value in the mirror (the next frame of the same read came first), so value n can
            # show before the last event ran.
            if len(self.values) == n:
                self.done.set()

    n = 3000
    with (
        fawkes_app() as (_app, port),
        FawkesRemoteBlackBoard("127.0.0.1", port) as wbb,
        FawkesRemoteBlackBoard("127.0.0.1", port) as rbb,
    ):
        w: Any = wbb.open_for_writing("TestInterface", "stream")
        r: Any = rbb.open_for_reading("TestInterface", "stream")
        seen = Seen()
        seen.bbil_add_data_interface(r)
        rbb.register_listener(seen, BBIL_FLAG_DATA)
        for i in range(1, n + 1):
            w.test_int = i
            w.write()
        assert seen.done.wait(30), (len(seen.values), seen.values[-5:])
        # Every write is a change the server forwards; the reader reads in its callback, so
        # it may see a later value than the frame that woke it, but never an older one.
        assert seen.values == sorted(seen.values)
        assert seen.values[-1] == n
        assert len(seen.values) == n
