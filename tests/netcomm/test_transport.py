"""Transport: server and client on loopback (TCP_NODELAY, one write per frame, reconnection)."""

from __future__ import annotations

import logging
import socket
import threading
import time

import pytest

from fawkes.errors import NetworkError
from fawkes.netcomm import (
    FawkesNetworkClient,
    FawkesNetworkClientHandler,
    FawkesNetworkHandler,
    FawkesNetworkServer,
    Frame,
    FrameDecoder,
    encode_frame,
    parse_address,
)


class Echo(FawkesNetworkHandler):
    """Echoes every frame of component 7; payload b"bad" is malformed."""

    component_id = 7

    def __init__(self, server: FawkesNetworkServer) -> None:
        self.server = server
        self.connected: list[int] = []
        self.disconnected: list[int] = []

    def handle_frame(self, client_id: int, frame: Frame) -> None:
        if frame.payload == b"bad":
            raise ValueError("bad payload")
        self.server.send(client_id, frame.cid, frame.msgid + 1, frame.payload)

    def client_connected(self, client_id: int) -> None:
        self.connected.append(client_id)

    def client_disconnected(self, client_id: int) -> None:
        self.disconnected.append(client_id)


class Collect(FawkesNetworkClientHandler):
    def __init__(self) -> None:
        self.frames: list[Frame] = []
        self.cond = threading.Condition()
        self.established = 0
        self.died = 0

    def inbound_received(self, frame: Frame) -> None:
        with self.cond:
            self.frames.append(frame)
            self.cond.notify_all()

    def connection_established(self) -> None:
        self.established += 1

    def connection_died(self) -> None:
        self.died += 1

    def wait(self, n: int, timeout: float = 5.0) -> list[Frame]:
        with self.cond:
            assert self.cond.wait_for(lambda: len(self.frames) >= n, timeout), self.frames
            return list(self.frames)


def _until(pred: object, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():  # type: ignore[operator]
            return
        time.sleep(0.005)
    raise AssertionError("condition not reached")


@pytest.fixture
def server() -> object:
    srv = FawkesNetworkServer("127.0.0.1", 0)
    echo = Echo(srv)
    srv.add_handler(echo)
    srv.start()
    yield srv, echo
    srv.stop()


def _raw(port: int) -> socket.socket:
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    s.settimeout(5)
    return s


def _read_frames(s: socket.socket, n: int) -> list[Frame]:
    dec = FrameDecoder()
    out: list[Frame] = []
    while len(out) < n:
        data = s.recv(65536)
        assert data, "connection closed"
        out += dec.feed(data)
    return out


def test_parse_address() -> None:
    assert parse_address("127.0.0.1:1910") == ("127.0.0.1", 1910)
    assert parse_address("localhost") == ("localhost", 1910)
    assert parse_address(":0") == ("127.0.0.1", 0)
    assert parse_address("[::1]:99") == ("::1", 99)
    with pytest.raises(ValueError):
        parse_address("host:port")
    with pytest.raises(ValueError):
        parse_address("h:70000")


def test_frames_split_anywhere_are_reassembled(server: tuple[FawkesNetworkServer, Echo]) -> None:
    srv, _ = server
    s = _raw(srv.port)
    try:
        stream = b"".join(encode_frame(7, i, bytes([i]) * i) for i in range(1, 30))
        for i in range(0, len(stream), 3):
            s.sendall(stream[i : i + 3])
        frames = _read_frames(s, 29)
        assert [(f.msgid, f.payload) for f in frames] == [
            (i + 1, bytes([i]) * i) for i in range(1, 30)
        ]
    finally:
        s.close()


def test_unknown_component_is_ignored_and_malformed_frame_closes(
    server: tuple[FawkesNetworkServer, Echo], caplog: pytest.LogCaptureFixture
) -> None:
    srv, echo = server
    caplog.set_level(logging.DEBUG, logger="fawkes.netcomm")
    s = _raw(srv.port)
    other = _raw(srv.port)
    try:
        s.sendall(encode_frame(99, 1, b"x") + encode_frame(7, 1, b"ok"))
        assert _read_frames(s, 1) == [Frame(7, 2, b"ok")]
        s.sendall(encode_frame(7, 1, b"bad"))
        assert s.recv(100) == b""  # closed by the server
        _until(lambda: len(echo.disconnected) == 1)
        assert "malformed" in caplog.text and "bad payload" in caplog.text
        assert "unhandled component" in caplog.text
        # the other client is unaffected
        other.sendall(encode_frame(7, 5, b"still"))
        assert _read_frames(other, 1) == [Frame(7, 6, b"still")]
    finally:
        s.close()
        other.close()


def test_oversized_header_closes_the_connection(server: tuple[FawkesNetworkServer, Echo]) -> None:
    srv, echo = server
    s = _raw(srv.port)
    try:
        s.sendall(bytes.fromhex("00070001ffffffff"))
        assert s.recv(100) == b""
        _until(lambda: echo.disconnected)
    finally:
        s.close()


def test_client_round_trip_request_and_nodelay(server: tuple[FawkesNetworkServer, Echo]) -> None:
    srv, echo = server
    coll = Collect()
    c = FawkesNetworkClient("127.0.0.1", srv.port, auto_reconnect=False)
    c.register_handler(7, coll)
    c.connect()
    try:
        assert c.connected() and coll.established == 1
        conn = c._conn
        assert conn is not None
        assert conn.sock.getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY) == 1
        reply = c.request(7, 10, b"hello", {11})
        assert reply == Frame(7, 11, b"hello")
        assert coll.wait(1)[0] == reply
        big = bytes(range(256)) * 4000
        c.enqueue(7, 20, big)
        assert coll.wait(2)[1] == Frame(7, 21, big)
    finally:
        c.disconnect()
    assert not c.connected() and coll.died == 1
    _until(lambda: len(echo.disconnected) == 1)
    with pytest.raises(NetworkError):
        c.enqueue(7, 1)


def test_connect_failure_is_a_network_error() -> None:
    probe = socket.socket()
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    c = FawkesNetworkClient("127.0.0.1", port, auto_reconnect=False)
    with pytest.raises(NetworkError):
        c.connect(timeout=1.0)
    c.disconnect()


def test_client_reconnects_after_the_server_restarts() -> None:
    srv = FawkesNetworkServer("127.0.0.1", 0)
    srv.add_handler(Echo(srv))
    srv.start()
    port = srv.port
    coll = Collect()
    c = FawkesNetworkClient("127.0.0.1", port, reconnect_interval=0.05)
    c.register_handler(7, coll)
    try:
        c.connect()
        srv.stop()
        _until(lambda: not c.connected())
        # The handlers hear of the loss from the receiver thread, just after the state changed.
        _until(lambda: coll.died == 1)
        assert coll.died == 1
        srv2 = FawkesNetworkServer("127.0.0.1", port)
        srv2.add_handler(Echo(srv2))
        srv2.start()
        try:
            _until(c.connected)
            _until(lambda: coll.established == 2)
            assert coll.established == 2
            assert c.request(7, 1, b"again", {2}).payload == b"again"
        finally:
            srv2.stop()
    finally:
        c.disconnect()


def test_slow_reader_is_disconnected_when_its_queue_overflows() -> None:
    srv = FawkesNetworkServer("127.0.0.1", 0, max_queued=256 * 1024)
    echo = Echo(srv)
    srv.add_handler(echo)
    srv.start()
    s = _raw(srv.port)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    try:
        _until(lambda: srv.clients())
        (cid,) = srv.clients()
        payload = b"x" * 60000
        sent = 0
        while srv.send(cid, 7, 1, payload) and sent < 2000:
            sent += 1
        _until(lambda: echo.disconnected == [cid])
    finally:
        s.close()
        srv.stop()


def test_server_port_in_use_is_a_network_error() -> None:
    a = FawkesNetworkServer("127.0.0.1", 0)
    a.start()
    try:
        b = FawkesNetworkServer("127.0.0.1", a.port)
        with pytest.raises(NetworkError, match="cannot listen"):
            b.start()
    finally:
        a.stop()
