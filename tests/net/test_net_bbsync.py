"""The bbsync plugin between in-process applications (and through any BlackBoard)."""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterator
from typing import Any

import pytest

from fawkes.app import Application
from fawkes.blackboard import LocalBlackBoard
from fawkes.config import Configuration
from fawkes.errors import ConfigError, PluginLoadError
from fawkes.interfaces import HeartbeatInterface
from fawkes.interfaces import TestInterface as TI
from fawkes.plugins.bbsync import BBSyncThread, PeerConfig, SyncSpec, parse_peers, parse_spec

from ._support import endpoint, free_port, served_app, wait_until

_n = itertools.count(1)


@pytest.fixture(scope="module")
def peer() -> Iterator[tuple[Application, int]]:
    app, port = served_app("peerA")
    yield app, port
    app.stop()


def sync_app(name: str, peer_port: int, **peer_values: Any) -> Application:
    """A started application (network off) with bbsync of one peer ``peerA``."""
    cfg = Configuration()
    cfg.set_value("/fawkes/instance_name", name)
    cfg.set_value("/fawkes/bbsync/interval", 0.05)
    base = "/fawkes/bbsync/peers/peerA"
    cfg.set_value(f"{base}/endpoint", endpoint(peer_port))
    cfg.set_value(f"{base}/timeout", 1.0)
    for key, value in peer_values.items():
        cfg.set_value(f"{base}/{key}", value)
    app = Application(cfg)
    app.start()
    return app


def read(iface: Any, field: str = "test_int") -> Any:
    iface.read()
    return getattr(iface, field)


def test_parse_specs_and_peers() -> None:
    assert parse_spec("TestInterface::A", "x") == SyncSpec("TestInterface", "A", "A")
    assert parse_spec(" TestInterface::/a b = B ", "x") == SyncSpec("TestInterface", "/a b", "B")
    assert str(SyncSpec("T", "a", "b")) == "T::a=b"
    for bad in ("TestInterface", "::A", "Test*::A", "TestInterface::a*b", "T::a=b*"):
        with pytest.raises(ConfigError):
            parse_spec(bad, "/fawkes/bbsync/peers/p/reading")
    cfg = Configuration()
    cfg.set_value("/fawkes/bbsync/peers/b/endpoint", "tcp/127.0.0.1:1")
    cfg.set_value("/fawkes/bbsync/peers/b/reading", ["TestInterface::X"])
    cfg.set_value("/fawkes/bbsync/peers/a/endpoint", "127.0.0.1:1910")
    cfg.set_value("/fawkes/bbsync/peers/a/transport", "fawkes")
    cfg.set_value("/fawkes/bbsync/peers/c/endpoint", "x")
    cfg.set_value("/fawkes/bbsync/peers/c/active", False)
    peers = parse_peers(cfg)
    assert [p.name for p in peers] == ["a", "b"]
    assert peers[0].transport == "fawkes" and peers[1].instance == "b"
    assert peers[1].reading == (SyncSpec("TestInterface", "X", "X"),)
    cfg.set_value("/fawkes/bbsync/peers/b/transport", "carrier-pigeon")
    with pytest.raises(ConfigError, match="transport"):
        parse_peers(cfg)


def test_bad_configuration_fails_the_load() -> None:
    app = Application(Configuration())
    try:
        with pytest.raises(PluginLoadError, match="no peers"):
            app.plugin_manager.load("bbsync")
        app.config.set_value("/fawkes/bbsync/peers/p/endpoint", "tcp/127.0.0.1:1")
        app.config.set_value("/fawkes/bbsync/peers/p/writing", ["TestInterface::A", "nonsense"])
        with pytest.raises(PluginLoadError, match="nonsense"):
            app.plugin_manager.load("bbsync")
    finally:
        app.stop()


def test_reading_and_writing_both_ways_with_messages(peer: tuple[Application, int]) -> None:
    a, port = peer
    n = next(_n)
    wa = a.blackboard.open_for_writing(TI, f"ToB{n}", owner="a-writer")
    b = sync_app(
        "appB",
        port,
        reading=[f"TestInterface::ToB{n}=FromA{n}"],
        writing=[f"TestInterface::ToA{n}"],
    )
    try:
        b.plugin_manager.load("bbsync")
        wb = b.blackboard.open_for_writing(TI, f"ToA{n}", owner="b-writer")
        mirror_b = b.blackboard.open_for_reading(TI, f"FromA{n}", owner="b-reader")
        # A -> B, original timestamps
        for value in (1, 2, 3):
            wa.test_int = value
            wa.write()
        assert wait_until(lambda: read(mirror_b) == 3)
        assert mirror_b.timestamp() == wa.timestamp() and mirror_b.writer() == "bbsync-peerA"
        # B -> A
        mirror_a = a.blackboard.open_for_reading(TI, f"ToA{n}", owner="a-reader")
        assert wait_until(mirror_a.has_writer)
        wb.test_string = "from B"
        wb.write()
        assert wait_until(lambda: read(mirror_a, "test_string") == "from B")
        assert mirror_a.timestamp() == wb.timestamp()
        # Messages to a mirror reach the original writer.
        mirror_b.msgq_enqueue(TI.SetTestIntMessage(test_int=40))
        assert wait_until(lambda: wa.msgq_size() == 1)
        msg = wa.msgq_pop()
        assert msg is not None and msg.test_int == 40 and msg.hops() == 1
        mirror_a.msgq_enqueue(TI.SetTestIntMessage(test_int=41))
        assert wait_until(lambda: wb.msgq_size() == 1)
        msg = wb.msgq_pop()
        assert msg is not None and msg.test_int == 41 and msg.hops() == 1
        # Heartbeats: ours of the peer here, and this instance's on the peer.
        hb = b.blackboard.open_for_reading(HeartbeatInterface, "bbsync/peerA")
        assert wait_until(lambda: read(hb, "alive") is True)
        hb_a = a.blackboard.open_for_reading(HeartbeatInterface, "bbsync/appB")
        assert wait_until(lambda: read(hb_a, "alive") is True)
        t0 = hb_a.timestamp()
        assert wait_until(lambda: (hb_a.read(), hb_a.timestamp() > t0)[1])
        hb.close()
        hb_a.close()
        mirror_a.close()
    finally:
        b.stop()
    wa.close()
    assert wait_until(lambda: not a.blackboard.list("TestInterface", f"ToA{n}"))
    assert not a.blackboard.list("HeartbeatInterface", "bbsync/appB")


def test_peer_that_goes_away_and_comes_back(peer: tuple[Application, int]) -> None:
    a, port = peer
    n = next(_n)
    wa = a.blackboard.open_for_writing(TI, f"Flaky{n}", owner="a-writer")
    b = sync_app("appB2", port, reading=[f"TestInterface::Flaky{n}"])
    try:
        b.plugin_manager.load("bbsync")
        mirror = b.blackboard.open_for_reading(TI, f"Flaky{n}")
        hb = b.blackboard.open_for_reading(HeartbeatInterface, "bbsync/peerA")
        wa.test_int = 1
        wa.write()
        assert wait_until(lambda: read(mirror) == 1)
        hub = a.network
        assert hub is not None
        hub.stop()
        assert wait_until(lambda: read(hb, "alive") is False)
        assert mirror.has_writer()  # the mirror stays, with its last data
        wa.test_int = 2
        wa.write()  # missed while the peer is away
        time.sleep(0.1)
        assert read(mirror) == 1
        hub.start()
        assert wait_until(lambda: read(mirror) == 2, timeout=5.0)  # caught up on return
        assert wait_until(lambda: read(hb, "alive") is True)
        wa.test_int = 3
        wa.write()
        assert wait_until(lambda: read(mirror) == 3)
    finally:
        b.stop()
        if a.network is not None and not a.network.is_running():
            a.network.start()
    wa.close()


def test_a_peer_that_is_down_at_load_is_connected_later() -> None:
    port = free_port()
    # Another instance than the module's "peerA" (one name per machine: its local socket).
    b = sync_app("appB3", port, reading=["TestInterface::Later"], instance="peerLater")
    a = None
    try:
        b.plugin_manager.load("bbsync")  # the peer is not there: loading still works
        mirror = b.blackboard.open_for_reading(TI, "Later")
        hb = b.blackboard.open_for_reading(HeartbeatInterface, "bbsync/peerA")
        assert wait_until(lambda: hb.timestamp().sec > 0 and read(hb, "alive") is False)
        a, _ = served_app("peerLater", port)
        wa = a.blackboard.open_for_writing(TI, "Later")
        wa.test_int = 7
        wa.write()
        assert wait_until(lambda: read(mirror) == 7, timeout=5.0)
    finally:
        b.stop()
        if a is not None:
            a.stop()


class _Cfg:
    def __init__(self) -> None:
        self.peer = PeerConfig(
            name="local",
            endpoint="-",
            instance="-",
            transport="zenoh",
            timeout=1.0,
            heartbeat=True,
            reading=(SyncSpec("TestInterface", "Src", "Dst"),),
            writing=(),
        )


def test_any_blackboard_can_be_the_peer() -> None:
    """The transport is pluggable: here the peer is a LocalBlackBoard (no network)."""
    other = LocalBlackBoard()
    src = other.open_for_writing(TI, "Src", owner="other-writer")
    connects: list[int] = []

    def connector(peer: PeerConfig) -> LocalBlackBoard:
        connects.append(1)
        return other

    app = Application(Configuration())
    app.start()
    try:
        thread = BBSyncThread(_Cfg().peer, "me", 0.02, connector)
        app.thread_manager.add(thread)
        dst = app.blackboard.open_for_reading(TI, "Dst")
        src.test_int = 12
        src.write()
        assert wait_until(lambda: read(dst) == 12)
        assert dst.timestamp() == src.timestamp()
        dst.msgq_enqueue(TI.CalculateMessage(summand=1, addend=2))
        assert wait_until(lambda: src.msgq_size() == 1)
        assert other.list("HeartbeatInterface", "bbsync/me")[0].writer == "bbsync-local"
        app.thread_manager.remove(thread)
        assert connects == [1]
        assert [i.uid for i in other.list_all()] == ["TestInterface::Src"]  # cleaned up
    finally:
        app.stop()
        other.close_all()


def test_fawkes_transport_against_a_fawkesnet_server(peer: tuple[Application, int]) -> None:
    """``transport: fawkes`` uses FawkesRemoteBlackBoard against the fawkesnet plugin."""
    a, _ = peer
    fport = free_port()
    a.config.set_value("/fawkes/fawkesnet/listen", f"127.0.0.1:{fport}")
    a.plugin_manager.load("fawkesnet")
    wa = a.blackboard.open_for_writing(TI, "ViaFawkes", owner="a-writer")
    cfg = Configuration()
    cfg.set_value("/fawkes/instance_name", "appF")
    cfg.set_value("/fawkes/bbsync/interval", 0.05)
    cfg.set_value("/fawkes/bbsync/peers/cxx/endpoint", f"127.0.0.1:{fport}")
    cfg.set_value("/fawkes/bbsync/peers/cxx/transport", "fawkes")
    cfg.set_value("/fawkes/bbsync/peers/cxx/reading", ["TestInterface::ViaFawkes"])
    b = Application(cfg)
    b.start()
    try:
        b.plugin_manager.load("bbsync")
        mirror = b.blackboard.open_for_reading(TI, "ViaFawkes")
        wa.test_int = 21
        wa.write()
        assert wait_until(lambda: read(mirror) == 21, timeout=5.0)
        mirror.msgq_enqueue(TI.SetTestIntMessage(test_int=5))
        assert wait_until(lambda: wa.msgq_size() == 1, timeout=5.0)
    finally:
        b.stop()
        a.plugin_manager.unload("fawkesnet")
        wa.close()
