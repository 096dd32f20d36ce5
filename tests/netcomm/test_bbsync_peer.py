"""bbsync against a C++-shaped peer (issue 16, item 2).

The peer's types are the C++ XML (the corpus, in the registry's paths here, as a robot that
talks to C++ Fawkes has them). bbsync resolves every type — the heartbeat's included —
through the registry, and one interface that cannot be opened on the peer does not stop the
others; it is retried on its own, with backoff.
"""

from __future__ import annotations

from typing import Any

from fawkes.app import Application
from fawkes.blackboard import LocalBlackBoard
from fawkes.config import Configuration
from fawkes.interface import registry
from fawkes.interfaces import HeartbeatInterface as BundledHeartbeat
from fawkes.plugins.bbsync import BBSyncThread, PeerConfig, SyncSpec
from fawkes.plugins.bbsync.sync_thread import MAX_BACKOFF, _Backoff
from fawkes.testing import wait_until

from ._recordings import require_recordings

require_recordings()

#: MD5 of C++ bbsync's HeartbeatInterface.xml (the corpus file), not the bundled class's.
CPP_HEARTBEAT = bytes.fromhex("341b7581da169eb328bfe5616fb21489")


def _peer(reading: tuple[str, ...] = (), writing: tuple[str, ...] = ()) -> PeerConfig:
    def spec(text: str) -> SyncSpec:
        t, i = text.split("::")
        return SyncSpec(t, i, i)

    return PeerConfig(
        name="cxx",
        endpoint="-",
        instance="-",
        transport="fawkes",
        timeout=1.0,
        heartbeat=True,
        reading=tuple(spec(r) for r in reading),
        writing=tuple(spec(w) for w in writing),
    )


def _run(peer_bb: LocalBlackBoard, cfg: PeerConfig) -> tuple[Application, BBSyncThread]:
    app = Application(Configuration())
    app.start()
    thread = BBSyncThread(cfg, "me", 0.02, lambda _p: peer_bb)
    app.thread_manager.add(thread)
    return app, thread


def test_the_heartbeat_is_the_registry_type_the_peer_knows() -> None:
    assert registry.get("HeartbeatInterface").hash() == CPP_HEARTBEAT  # the corpus XML
    other = LocalBlackBoard()
    src: Any = other.open_for_writing("TestInterface", "Src")
    app, thread = _run(other, _peer(reading=("TestInterface::Src",)))
    try:
        assert wait_until(lambda: bool(other.list("HeartbeatInterface", "bbsync/me")), 10.0)
        (hb,) = other.list("HeartbeatInterface", "bbsync/me")
        assert hb.hash == CPP_HEARTBEAT
        (local_hb,) = app.blackboard.list("HeartbeatInterface", "bbsync/cxx")
        assert local_hb.hash == CPP_HEARTBEAT
        app.thread_manager.remove(thread)
    finally:
        app.stop()
        other.close(src)


def test_a_heartbeat_the_peer_refuses_does_not_stop_the_mirrors() -> None:
    # The peer has HeartbeatInterface::bbsync/me with another definition (as C++ bbsync
    # would with its own XML when ours differed): opening it fails with a hash mismatch.
    other = LocalBlackBoard()
    theirs = other.open_for_reading(BundledHeartbeat, "bbsync/me")
    src: Any = other.open_for_writing("TestInterface", "Src")
    app, thread = _run(other, _peer(reading=("TestInterface::Src",)))
    try:
        dst: Any = app.blackboard.open_for_reading("TestInterface", "Src")
        src.test_int = 31
        src.write()
        assert wait_until(lambda: (dst.read(), dst.test_int)[1] == 31, 10.0)
        assert thread._hb_backoff.failures >= 1  # tried, failed, retried later on its own
        app.thread_manager.remove(thread)
    finally:
        app.stop()
        other.close(theirs)
        other.close(src)


def test_one_interface_that_fails_does_not_stop_the_others_and_is_retried() -> None:
    other = LocalBlackBoard()
    busy = other.open_for_writing("TestInterface", "Busy")  # the peer has a writer already
    src: Any = other.open_for_writing("TestInterface", "Ok")
    cfg = _peer(reading=("TestInterface::Ok",), writing=("TestInterface::Busy",))
    app, thread = _run(other, cfg)
    try:
        dst: Any = app.blackboard.open_for_reading("TestInterface", "Ok")
        src.test_int = 7
        src.write()
        assert wait_until(lambda: (dst.read(), dst.test_int)[1] == 7, 10.0)
        busy_pair = next(p for p in thread.pairs if p.spec.source_id == "Busy")
        assert busy_pair.remote is None and busy_pair.backoff.failures >= 1
        other.close(busy)  # the peer's writer goes away: the next retry succeeds
        assert wait_until(lambda: busy_pair.remote is not None, 10.0)
        local_w = next(p for p in thread.pairs if p.spec.source_id == "Busy").local
        assert local_w is not None
        app.thread_manager.remove(thread)
    finally:
        app.stop()
        other.close(src)


def test_backoff_doubles_from_the_interval_up_to_the_cap() -> None:
    b = _Backoff()
    assert b.due(0.0)
    waits = []
    for _ in range(12):
        b.failed(100.0, 0.5)
        waits.append(b.next_try - 100.0)
    assert waits[:4] == [0.5, 1.0, 2.0, 4.0] and max(waits) == MAX_BACKOFF
    assert not b.due(100.0 + 0.4) or b.failures == 0
    b.reset()
    assert b.due(0.0) and b.failures == 0
