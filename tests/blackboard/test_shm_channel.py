"""The local channel of the shared-memory blackboard: frames, requests, coalescing, caps."""

from __future__ import annotations

import socket
import struct
import threading
import time
from collections.abc import Iterator
from typing import Any

import pytest

from fawkes._wire import decode_json
from fawkes.blackboard import _shm_channel
from fawkes.blackboard._shm_channel import (
    K_DATA,
    K_EVT,
    K_REQ,
    Channel,
    unpack_data,
)
from fawkes.errors import NetworkError, SharedMemoryError


class Side:
    """One end: records frames, answers requests with ``{"echo": op}``."""

    def __init__(self, sock: socket.socket, name: str, answer: bool = True) -> None:
        self.frames: list[tuple[int, bytes]] = []
        self.closed = threading.Event()
        self.lock = threading.Lock()
        self.answer = answer
        self.ch = Channel(sock, self.on_frame, self.closed.set, name)

    def on_frame(self, kind: int, payload: memoryview) -> None:
        if kind == K_REQ and self.answer:
            req = decode_json(payload)
            self.ch.reply(req["rid"], {"ok": True, "echo": req["op"]})
            return
        with self.lock:
            self.frames.append((kind, bytes(payload)))

    def wait_frames(self, n: int, timeout: float = 10.0) -> list[tuple[int, bytes]]:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self.lock:
                if len(self.frames) >= n:
                    return list(self.frames)
            time.sleep(0.001)
        raise AssertionError(f"only {len(self.frames)} of {n} frames arrived")


@pytest.fixture
def pair() -> Iterator[tuple[Side, Side]]:
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    sa, sb = Side(a, "a"), Side(b, "b")
    sa.ch.start()
    sb.ch.start()
    yield sa, sb
    sa.ch.close()
    sb.ch.close()


def test_request_reply_and_events(pair: tuple[Side, Side]) -> None:
    a, b = pair
    assert a.ch.request({"op": "ping"}) == {"ok": True, "echo": "ping", "rid": 1}
    assert a.ch.request({"op": "list"})["rid"] == 2
    a.ch.post_json(K_EVT, {"ev": "x", "n": 1})
    a.ch.post_data(7, True)
    frames = b.wait_frames(2)
    assert frames[0] == (K_EVT, b'{"ev":"x","n":1}')
    assert frames[1][0] == K_DATA and unpack_data(frames[1][1]) == (7, True)


def test_backlog_keeps_order_and_coalesces_data(pair: tuple[Side, Side]) -> None:
    a, b = pair
    big = b"x" * (1 << 20)
    # a big frame fills the socket buffer: what follows goes through the backlog
    for _ in range(4):
        a.ch.post(K_EVT, b'{"big":"' + big + b'"}')
    for _ in range(1000):
        a.ch.post_data(3, False)
    a.ch.post_data(3, True)
    a.ch.post_json(K_EVT, {"ev": "after"})
    a.ch.post_data(3, False)
    assert a.ch.flush(10.0)
    frames = b.wait_frames(4 + 3)
    time.sleep(0.05)
    with b.lock:
        frames = list(b.frames)
    kinds = [k for k, _ in frames]
    assert kinds[:4] == [K_EVT] * 4
    data = [unpack_data(p) for k, p in frames if k == K_DATA]
    # 1001 data events before "after" collapsed into few (changed OR-ed), order kept
    assert len(data) < 50
    assert (3, True) in data
    i_after = next(i for i, (k, p) in enumerate(frames) if p == b'{"ev":"after"}')
    assert frames[-1][0] == K_DATA and i_after == len(frames) - 2


def test_request_fails_clearly_when_peer_is_gone() -> None:
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    side = Side(a, "a")
    side.ch.start()
    b.close()
    assert side.closed.wait(5)
    with pytest.raises(SharedMemoryError, match="closed"):
        side.ch.request({"op": "ping"})
    side.ch.close()


def test_request_times_out_without_reply() -> None:
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    sa, sb = Side(a, "a"), Side(b, "b", answer=False)
    sa.ch.start()
    sb.ch.start()
    try:
        with pytest.raises(SharedMemoryError, match="no reply to 'slow'"):
            sa.ch.request({"op": "slow"}, timeout=0.2)
    finally:
        sa.ch.close()
        sb.ch.close()


def test_oversized_or_unknown_frames_close_the_channel() -> None:
    for head in (struct.pack("<IB", _shm_channel.MAX_FRAME + 10, K_EVT), struct.pack("<IB", 2, 99)):
        a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        side = Side(a, "a")
        side.ch.start()
        b.sendall(head + b"\0")
        assert side.closed.wait(5)
        side.ch.close()
        b.close()


def test_malformed_payload_network_error_closes() -> None:
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    got: list[Any] = []
    closed = threading.Event()

    def on_frame(kind: int, payload: memoryview) -> None:
        got.append(kind)
        unpack_data(payload)  # raises NetworkError on a bad size

    ch = Channel(a, on_frame, closed.set, "a")
    ch.start()
    b.sendall(struct.pack("<IB", 3, K_DATA) + b"\0\0")
    assert closed.wait(5)
    assert got == [K_DATA]
    ch.close()
    b.close()
    with pytest.raises(NetworkError):
        unpack_data(b"\0")


def test_peer_not_reading_is_capped(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_shm_channel, "MAX_BACKLOG", 1 << 20)
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    closed = threading.Event()
    ch = Channel(a, lambda k, p: None, closed.set, "a")
    ch.start()
    chunk = b"y" * (256 << 10)
    for _ in range(64):  # 16 MiB against a 1 MiB cap: the channel gives up
        ch.post(K_EVT, chunk)
        if ch.closed:
            break
    assert ch.closed
    assert closed.wait(5)
    ch.close()
    b.close()
