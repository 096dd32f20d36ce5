"""Denial of service over the Fawkes protocol (issue 10, items 4 and 5): attack-shaped tests.

Each test reproduces the attack in a bounded form, on loopback only, against the ``fawkesnet``
server: a client opening interface after interface (item 4: a per-client cap answered with
``OPEN_FAILURE``, and a disconnect that closes a client's instances in one pass), and clients
announcing huge frames or opening connection after connection (item 5: one limit for the
bytes of unfinished frames across all connections, and one for the number of connections).
"""

from __future__ import annotations

import socket
import struct
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import pytest

from fawkes.app import Application
from fawkes.blackboard import LocalBlackBoard
from fawkes.blackboard.notifier import ListenerEntries
from fawkes.config import Configuration
from fawkes.interfaces import Position3DInterface
from fawkes.netcomm import FrameDecoder, encode_frame
from fawkes.netcomm.bb_messages import OpenFailureMessage, OpenMessage
from fawkes.netcomm.handlers import BlackBoardNetworkHandler
from fawkes.netcomm.ids import BBError, BBMsg, ComponentId
from fawkes.netcomm.server import FawkesNetworkServer
from fawkes.plugins.fawkesnet import LISTEN_KEY, FawkesNetThread
from fawkes.testing import wait_until

_BB = ComponentId.BLACKBOARD


@contextmanager
def _served(**limits: Any) -> Iterator[tuple[FawkesNetworkServer, LocalBlackBoard]]:
    per_client = limits.pop("max_interfaces_per_client", 1000)
    bb = LocalBlackBoard()
    server = FawkesNetworkServer("127.0.0.1", 0, **limits)
    server.add_handler(BlackBoardNetworkHandler(bb, server, max_interfaces_per_client=per_client))
    server.start()
    try:
        yield server, bb
    finally:
        server.stop()


@contextmanager
def _fawkesnet(values: dict[str, Any]) -> Iterator[tuple[Application, FawkesNetworkServer]]:
    cfg = Configuration()
    cfg.set_string(LISTEN_KEY, "127.0.0.1:0")
    for key, value in values.items():
        cfg.set_value(key, value)
    app = Application(cfg)
    try:
        app.plugin_manager.load("fawkesnet")
        thread = app.plugin_manager.threads_of("fawkesnet")[0]
        assert isinstance(thread, FawkesNetThread) and thread.server is not None
        yield app, thread.server
    finally:
        app.stop()


def _connect(port: int) -> socket.socket:
    s = socket.create_connection(("127.0.0.1", port), timeout=10)
    s.settimeout(10)
    return s


def _opens(n: int, prefix: str = "flood") -> bytes:
    h = Position3DInterface.hash()
    return b"".join(
        encode_frame(
            _BB,
            BBMsg.OPEN_FOR_READING,
            OpenMessage("Position3DInterface", f"{prefix}{i}", h).encode(),
        )
        for i in range(n)
    )


def _replies(s: socket.socket, n: int) -> list[tuple[int, bytes]]:
    dec = FrameDecoder()
    out: list[tuple[int, bytes]] = []
    while len(out) < n:
        data = s.recv(1 << 20)
        assert data, f"server closed the connection after {len(out)} of {n} replies"
        out.extend((f.msgid, f.payload) for f in dec.feed(data) if f.cid == _BB)
        out = [r for r in out if r[0] in (BBMsg.OPEN_SUCCESS, BBMsg.OPEN_FAILURE)]
    return out


def _is_closed(s: socket.socket) -> bool:
    try:
        return s.recv(1 << 16) == b""
    except ConnectionResetError:
        return True


# ---------------------------------------------------------------------- item 4


def test_default_cap_of_open_interfaces_per_client_is_1000() -> None:
    # The attack: OPEN_FOR_READING for new ids, one after the other (20,000 in the report;
    # 1,010 here). Beyond 1,000 each open fails with the protocol's error and opens nothing.
    with _fawkesnet({}) as (app, server):
        s = _connect(server.port)
        s.sendall(_opens(1010))
        replies = _replies(s, 1010)
        assert [m for m, _ in replies[:1000]] == [BBMsg.OPEN_SUCCESS] * 1000
        assert (
            replies[1000:]
            == [(BBMsg.OPEN_FAILURE, OpenFailureMessage(BBError.UNKNOWN_ERR).encode())] * 10
        )
        assert len(app.blackboard.list("Position3DInterface", "flood*")) == 1000
        # another client is not affected by the first one's cap
        other = _connect(server.port)
        other.sendall(_opens(1, "other"))
        assert _replies(other, 1)[0][0] == BBMsg.OPEN_SUCCESS
        s.close()
        other.close()
        assert wait_until(lambda: not app.blackboard.list("Position3DInterface", "*"), 30.0)


def test_cap_is_configurable_and_counts_open_instances() -> None:
    with _fawkesnet({"/fawkes/fawkesnet/max_interfaces_per_client": 3}) as (_app, server):
        s = _connect(server.port)
        s.sendall(_opens(4))
        assert [m for m, _ in _replies(s, 4)] == [BBMsg.OPEN_SUCCESS] * 3 + [BBMsg.OPEN_FAILURE]
        s.close()


def test_bad_limit_in_config_is_a_clear_error() -> None:
    with pytest.raises(Exception, match="max_interfaces_per_client must be a positive"):
        with _fawkesnet({"/fawkes/fawkesnet/max_interfaces_per_client": 0}):
            pass
    # The failed init leaves no handler worker behind (it once leaked the plugin handler's).
    assert not [t for t in threading.enumerate() if t.name == "fawkesnet-plugin-requests"]


def test_disconnect_closes_a_clients_instances_in_one_pass(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # 20,000 instances took ~15 minutes to close: each close visited every listener record
    # of the blackboard (quadratic). Counted, not timed: closing n instances may touch each
    # record a bounded number of times.
    n = 1500
    calls = 0
    original = ListenerEntries.drop_listener

    def counting(self: ListenerEntries, listener: Any) -> None:
        nonlocal calls
        calls += 1
        original(self, listener)

    with _served(max_interfaces_per_client=n) as (server, bb):
        s = _connect(server.port)
        s.sendall(_opens(n))
        assert [m for m, _ in _replies(s, n)] == [BBMsg.OPEN_SUCCESS] * n
        monkeypatch.setattr(ListenerEntries, "drop_listener", counting)
        s.close()
        assert wait_until(lambda: not bb.list_all(), 30.0)
    assert 0 < calls <= 2 * n, f"{calls} listener-record visits to close {n} instances"


# ---------------------------------------------------------------------- item 5


def test_buffered_bytes_across_connections_are_capped() -> None:
    # The attack: connections announcing huge frames and sending their payload slowly (40
    # announcing 64 MiB grew the process by 2.4 GB). Each frame here is below the 4 MiB cap
    # (bigger ones are refused at their header), but together they exceed it: the server
    # closes the biggest holders and never holds much more than the cap.
    limit = 4 * 1024 * 1024
    header = struct.pack(">HHI", _BB, BBMsg.LIST_ALL, limit - 1)
    chunk = bytes(256 * 1024)
    with _fawkesnet({"/fawkes/fawkesnet/max_buffered_bytes": limit}) as (_app, server):
        attackers = [_connect(server.port) for _ in range(8)]
        for s in attackers:
            s.sendall(header)
        peak = 0
        for _round in range(4):  # 8 connections x 1 MiB = twice the cap
            for s in attackers:
                try:
                    s.sendall(chunk)
                except OSError:
                    pass  # closed by the server: that is the point
            peak = max(peak, server.buffered_bytes)
        assert wait_until(lambda: server.connections_over_budget >= 1, 10.0)
        assert server.buffered_bytes <= limit and peak <= limit + 64 * 1024 * 8
        closed = [s for s in attackers if _is_closed_soon(s)]
        assert closed
        # a well-behaved client is still served
        good = _connect(server.port)
        good.sendall(_opens(1, "good"))
        assert _replies(good, 1)[0][0] == BBMsg.OPEN_SUCCESS
        good.close()
        for s in attackers:
            s.close()


def _is_closed_soon(s: socket.socket) -> bool:
    s.settimeout(0.5)
    try:
        while True:
            data = s.recv(1 << 16)
            if not data:
                return True
    except (ConnectionResetError, BrokenPipeError):
        return True
    except TimeoutError:
        return False


def test_number_of_connections_is_capped() -> None:
    with _fawkesnet({"/fawkes/fawkesnet/max_connections": 4}) as (_app, server):
        kept = [_connect(server.port) for _ in range(4)]
        assert wait_until(lambda: len(server.clients()) == 4, 10.0)
        refused = [_connect(server.port) for _ in range(3)]
        for s in refused:
            assert _is_closed(s)
        assert wait_until(lambda: server.connections_refused == 3, 10.0)
        for s in kept:  # the first four are served as before
            s.sendall(_opens(1, f"k{s.fileno()}-"))
            assert _replies(s, 1)[0][0] == BBMsg.OPEN_SUCCESS
        kept.pop().close()
        assert wait_until(lambda: len(server.clients()) == 3, 10.0)
        again = _connect(server.port)  # room again
        again.sendall(_opens(1, "again"))
        assert _replies(again, 1)[0][0] == BBMsg.OPEN_SUCCESS
        for s in [*kept, *refused, again]:
            s.close()


def test_a_frame_larger_than_the_buffer_cap_is_refused_at_its_header() -> None:
    with _served(max_buffered=1024 * 1024) as (server, _bb):
        s = _connect(server.port)
        s.sendall(struct.pack(">HHI", _BB, BBMsg.LIST_ALL, 2 * 1024 * 1024))
        assert _is_closed(s)
        s.close()
