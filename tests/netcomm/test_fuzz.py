"""Fuzzing (SPEC §24): random and truncated frames against the server and the client.

Whatever arrives, nothing crashes (no handler or loop error is logged), the connection is
either closed or the frame ignored, and nothing leaks: once the fuzzing client is gone the
blackboard has exactly the interfaces, listeners and observers it had before, and the server
still answers a new client.
"""

from __future__ import annotations

import logging
import socket
import time
from collections.abc import Iterator
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fawkes.netcomm import (
    ComponentId,
    FawkesNetworkClient,
    FawkesNetworkClientHandler,
    FawkesRemoteBlackBoard,
    Frame,
    FrameDecoder,
    PluginMsg,
    decode_frame,
    encode_frame,
    known_kinds,
)
from fawkes.netcomm.dialect import Dialect

from ._fixtures import fawkes_app, fawkesnet_server
from ._recordings import SCENARIOS, SCENARIOS_13, load, require_recordings

require_recordings()

KINDS = [*known_kinds(), (2, 7), (2, 99), (1, 99), (3, 60), (4, 9), (9, 1), (0, 0)]
RECORDED = [f for s in SCENARIOS for f in load(s) if len(f.payload) < 5000]
# Real plugin loads and unloads are left out: they change the system on purpose.
C2S = [
    f
    for f in RECORDED
    if f.dir == "c2s" and (f.cid, f.msgid) not in ((1, PluginMsg.LOAD), (1, PluginMsg.UNLOAD))
]
S2C = [f for f in RECORDED if f.dir == "s2c"]
# Release 1.3.0 (the older blackboard dialect): its recordings and its frame kinds.
KINDS_13 = [*known_kinds(Dialect.V1_3), (2, 16), (2, 17), (2, 99)]
RECORDED_13 = [f for s in SCENARIOS_13 for f in load(s)]
C2S_13 = [f for f in RECORDED_13 if f.dir == "c2s"]
S2C_13 = [f for f in RECORDED_13 if f.dir == "s2c"]


class ErrorLog(logging.Handler):
    """Collects ERROR records of fawkes.netcomm (unexpected exceptions are logged so)."""

    def __init__(self) -> None:
        super().__init__(logging.ERROR)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


@pytest.fixture
def errors() -> Iterator[ErrorLog]:
    h = ErrorLog()
    lg = logging.getLogger("fawkes.netcomm")
    lg.addHandler(h)
    yield h
    lg.removeHandler(h)
    assert not h.records, [r.getMessage() for r in h.records]


def _mutated(frames: list[Any]) -> st.SearchStrategy[bytes]:
    """A recorded frame: truncated, with a flipped byte, or cut off mid-stream."""

    def make(rec: Any, cut: int, flip: int, mode: int) -> bytes:
        p = rec.payload
        if mode == 0:
            return encode_frame(rec.cid, rec.msgid, p[: cut % (len(p) + 1)])
        if mode == 1 and p:
            i = flip % len(p)
            return encode_frame(rec.cid, rec.msgid, p[:i] + bytes([p[i] ^ 0xFF]) + p[i + 1 :])
        whole = encode_frame(rec.cid, rec.msgid, p)
        return whole[: cut % len(whole)]

    return st.builds(
        make,
        st.sampled_from(frames),
        st.integers(0, 10_000),
        st.integers(0, 10_000),
        st.integers(0, 2),
    )


def _frames(
    recorded: list[Any], kinds: list[tuple[int, int]] = KINDS
) -> st.SearchStrategy[list[bytes]]:
    random_kind = st.builds(
        lambda kind, p: encode_frame(kind[0], kind[1], p),
        st.sampled_from(kinds),
        st.binary(max_size=300),
    )
    return st.lists(
        st.one_of(st.binary(min_size=1, max_size=40), random_kind, _mutated(recorded)),
        min_size=1,
        max_size=8,
    )


def _wait(pred: Any, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not pred():
        assert time.monotonic() < deadline, "condition not reached"
        time.sleep(0.002)


@pytest.fixture(scope="module")
def served() -> Iterator[tuple[Any, int]]:
    with fawkes_app("example") as (app, port):
        yield app, port


@pytest.fixture(scope="module")
def served_13() -> Iterator[tuple[Any, int]]:
    with fawkes_app("example", dialect=Dialect.V1_3) as (app, port):
        yield app, port


@pytest.mark.parametrize("dialect", list(Dialect))
@settings(max_examples=300, deadline=None)
@given(kind=st.integers(0, 20), payload=st.binary(max_size=400))
def test_blackboard_decoders_of_both_dialects_raise_only_value_error(
    dialect: Dialect, kind: int, payload: bytes
) -> None:
    # Any payload for any blackboard message id: a decoded object or a ValueError, and what
    # decodes encodes back to a payload that decodes the same.
    try:
        msg = decode_frame(Frame(ComponentId.BLACKBOARD, kind, payload), dialect)
    except ValueError:
        return
    encode = getattr(msg, "encode", None)
    if encode is None:
        return
    try:
        again = encode(dialect)
    except TypeError:
        again = encode()
    assert decode_frame(Frame(ComponentId.BLACKBOARD, kind, again), dialect) == msg


def _probe(port: int) -> Frame:
    """The reply to LIST_LOADED on a new connection (blackboard broadcasts are skipped)."""
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    try:
        s.sendall(encode_frame(ComponentId.PLUGINMANAGER, PluginMsg.LIST_LOADED))
        dec = FrameDecoder()
        while True:
            data = s.recv(65536)
            assert data
            for f in dec.feed(data):
                if f.cid == ComponentId.PLUGINMANAGER:
                    return f
    finally:
        s.close()


@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(frames=_frames(C2S))
def test_server_survives_random_frames(
    served: tuple[Any, int], errors: ErrorLog, frames: list[bytes]
) -> None:
    _server_survives(served, frames)


@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(frames=_frames(C2S_13, KINDS_13))
def test_server_13_endpoint_survives_random_frames(
    served_13: tuple[Any, int], errors: ErrorLog, frames: list[bytes]
) -> None:
    _server_survives(served_13, frames)


def _server_survives(served: tuple[Any, int], frames: list[bytes]) -> None:
    app, port = served
    server = fawkesnet_server(app)
    bb = app.blackboard
    before = ([i.uid for i in bb.list_all()], bb.statistics())
    accepted = server.connections_accepted
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    try:
        for data in frames:
            try:
                s.sendall(data)
            except OSError:
                break  # the server closed the connection on a malformed frame
    finally:
        s.close()
    _wait(lambda: server.connections_accepted > accepted and not server.client_info())
    _wait(lambda: ([i.uid for i in bb.list_all()], bb.statistics()) == before)
    assert server.is_running()
    assert _probe(port).msgid == PluginMsg.LOADED_LIST
    _wait(lambda: server.connections_accepted > accepted + 1 and not server.client_info())


class Decoding(FawkesNetworkClientHandler):
    def __init__(self, dialect: Dialect = Dialect.MASTER) -> None:
        self.dialect = dialect

    def inbound_received(self, frame: Frame) -> None:
        decode_frame(frame, self.dialect)  # a ValueError closes the connection


@pytest.fixture(scope="module")
def fake_server() -> Iterator[socket.socket]:
    srv = socket.create_server(("127.0.0.1", 0))
    srv.settimeout(5)
    yield srv
    srv.close()


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(frames=_frames(S2C))
def test_client_survives_random_frames(
    fake_server: socket.socket, errors: ErrorLog, frames: list[bytes]
) -> None:
    _client_survives(fake_server, frames, Dialect.MASTER)


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(frames=_frames(S2C_13, KINDS_13), auto=st.booleans())
def test_client_13_survives_random_frames(
    fake_server: socket.socket, errors: ErrorLog, frames: list[bytes], auto: bool
) -> None:
    _client_survives(fake_server, frames, Dialect.V1_3, auto)


def _client_survives(
    fake_server: socket.socket, frames: list[bytes], dialect: Dialect, auto: bool = False
) -> None:
    port = fake_server.getsockname()[1]
    rbb = FawkesRemoteBlackBoard(
        "127.0.0.1", port, auto_reconnect=False, dialect="auto" if auto else dialect
    )
    client = FawkesNetworkClient("127.0.0.1", port, auto_reconnect=False)
    for cid in ComponentId:
        client.register_handler(cid, Decoding(dialect))
    try:
        client.connect()
        peers = [fake_server.accept()[0], fake_server.accept()[0]]
        try:
            for peer in peers:
                for data in frames:
                    try:
                        peer.sendall(data)
                    except OSError:
                        break
            # what the client answers (e.g. CLOSE of an unrequested OPEN_SUCCESS) is drained
            peers[0].settimeout(0.05)
            try:
                while peers[0].recv(65536):
                    pass
            except OSError:
                pass
        finally:
            for peer in peers:
                peer.close()
        _wait(lambda: not rbb.is_alive() and not client.connected())
        st_ = rbb.statistics()
        assert (st_.interfaces, st_.writers, st_.readers) == (0, 0, 0)
    finally:
        client.disconnect()
        rbb.shutdown()
