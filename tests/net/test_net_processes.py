"""Fawkes instances in separate processes on loopback (distinct ports, scouting off).

The serving instances run ``tests/net/_instance.py``; this process is the remote side. Every
subprocess is killed in teardown and every wait is bounded.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Iterator

import pytest

from fawkes.app import Application
from fawkes.errors import InterfaceInvalidError, WriterActiveError
from fawkes.interfaces import HeartbeatInterface
from fawkes.interfaces import TestInterface as TI
from fawkes.net import RemoteBlackBoard

from ._support import REPO, Instance, endpoint, free_port, served_app, wait_until

pytestmark = pytest.mark.multiprocess


@pytest.fixture(scope="module")
def srv() -> Iterator[Instance]:
    inst = Instance("srv", free_port(), "--writer", "TestInterface::W")
    yield inst
    inst.kill()


@pytest.fixture(scope="module")
def rbb(srv: Instance) -> Iterator[RemoteBlackBoard]:
    with RemoteBlackBoard(endpoint(srv.port), "srv", timeout=5.0) as bb:
        yield bb


def test_remote_reader_sees_the_writer_of_another_process(
    srv: Instance, rbb: RemoteBlackBoard
) -> None:
    r = rbb.open_for_reading(TI, "W", owner="remote-reader")
    assert r.writer() == "srv-writer"
    for value in (5, 6, 7):
        assert srv.command("set", "W", value) == {"ok": True}
    assert wait_until(lambda: (r.read(), r.test_int)[1] == 7)
    rbb.close(r)


def test_remote_writer_reaches_the_readers_of_another_process(
    srv: Instance, rbb: RemoteBlackBoard
) -> None:
    rw = rbb.open_for_writing(TI, "R", owner="remote-writer")
    rw.test_int = 31
    rw.write()

    def seen() -> bool:
        a = srv.command("read", "R")
        return bool(a["test_int"] == 31 and a["writer"] == "remote-writer")

    assert wait_until(seen, timeout=5.0, step=0.02)
    t = rw.timestamp()
    a = srv.command("read", "R")
    assert (a["sec"], a["usec"]) == (t.sec, t.usec)
    rbb.close(rw)


def test_a_second_writer_is_refused_locally_and_remotely(
    srv: Instance, rbb: RemoteBlackBoard
) -> None:
    with pytest.raises(WriterActiveError, match="srv-writer"):
        rbb.open_for_writing(TI, "W")
    rw = rbb.open_for_writing(TI, "R2", owner="first-remote")
    answer = srv.command("openw", "R2")
    assert answer["error"] == "WriterActiveError" and "first-remote" in answer["message"]
    with RemoteBlackBoard(endpoint(srv.port), "srv", timeout=5.0) as other:
        with pytest.raises(WriterActiveError, match="first-remote"):
            other.open_for_writing(TI, "R2")
    rbb.close(rw)
    assert srv.command("openw", "R2") == {"ok": True}


def test_message_from_a_remote_reader_reaches_the_writer_with_one_hop(
    srv: Instance, rbb: RemoteBlackBoard
) -> None:
    r = rbb.open_for_reading(TI, "W", owner="remote-reader")
    msgid = r.msgq_enqueue(TI.SetTestIntMessage(test_int=77))
    got = srv.next_message()
    assert got["type"] == "SetTestIntMessage" and got["fields"] == {"test_int": 77}
    assert got["hops"] == 1 and got["id"] == msgid == 1
    assert got["sender"] == r.serial().hex
    assert wait_until(lambda: (r.read(), r.test_int)[1] == 77)  # the writer acted on it
    rbb.close(r)


def test_killing_the_serving_instance_invalidates_and_restarting_restores() -> None:
    port = free_port()
    inst = Instance("victim", port, "--writer", "TestInterface::V")
    try:
        with RemoteBlackBoard(endpoint(port), "victim", timeout=5.0) as bb:
            r = bb.open_for_reading(TI, "V", owner="remote-reader")
            rw = bb.open_for_writing(TI, "Mine", owner="remote-writer")
            inst.command("set", "V", 1)
            assert wait_until(lambda: (r.read(), r.test_int)[1] == 1)
            t0 = time.monotonic()
            inst.kill()
            assert wait_until(lambda: not r.is_valid() and not rw.is_valid(), timeout=2.0)
            assert time.monotonic() - t0 < 2.0
            assert not bb.is_alive()
            with pytest.raises(InterfaceInvalidError):
                r.read()
            inst = Instance("victim", port, "--writer", "TestInterface::V")
            assert bb.wait_alive(10.0)
            assert r.is_valid() and rw.is_valid()
            inst.command("set", "V", 2)
            assert wait_until(lambda: (r.read(), r.test_int)[1] == 2, timeout=5.0)
            assert inst.command("read", "Mine")["writer"] == "remote-writer"
            assert inst.command("openw", "Mine")["error"] == "WriterActiveError"
    finally:
        inst.kill()


CLIENT = """
import sys, time
from fawkes.net import RemoteBlackBoard
from fawkes.interfaces import TestInterface
bb = RemoteBlackBoard(sys.argv[1], sys.argv[2], timeout=5.0)
bb.open_for_writing(TestInterface, "Held", owner="doomed")
print("ready", flush=True)
time.sleep(60)
"""


def test_a_killed_remote_writer_releases_the_interface() -> None:
    app, port = served_app("holder")
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    proc = subprocess.Popen(
        [sys.executable, "-c", CLIENT, endpoint(port), "holder"],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "ready"
        with pytest.raises(WriterActiveError, match="doomed"):
            app.blackboard.open_for_writing(TI, "Held")
        proc.kill()
        proc.wait(10)

        def free() -> bool:
            return not app.blackboard.list("TestInterface", "Held")

        assert wait_until(free, timeout=3.0)
        app.blackboard.open_for_writing(TI, "Held", owner="local").close()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
        if proc.stdout is not None:
            proc.stdout.close()
        app.stop()


def test_bbsync_mirrors_a_to_b_and_forwards_messages_back() -> None:
    pa, pb = free_port(), free_port()
    a = Instance("A", pa, "--writer", "TestInterface::Sync")
    b = None
    try:
        b = Instance("B", pb, "--bbsync", f"A={endpoint(pa)}/A;TestInterface::Sync=FromA")
        with RemoteBlackBoard(endpoint(pb), "B", timeout=5.0) as bb:
            mirror = bb.open_for_reading(TI, "FromA", owner="watcher")
            heartbeat = bb.open_for_reading(HeartbeatInterface, "bbsync/A")
            assert wait_until(lambda: (heartbeat.read(), heartbeat.alive)[1], timeout=5.0)
            for value in (1, 2, 3):
                a.command("set", "Sync", value)
            assert wait_until(lambda: (mirror.read(), mirror.test_int)[1] == 3, timeout=5.0)
            original = a.command("read", "Sync")
            t = mirror.timestamp()
            assert (t.sec, t.usec) == (original["sec"], original["usec"])  # timestamps kept
            assert mirror.writer() == "bbsync-A"
            # A message sent to B's mirror reaches A's writer (hops: here → B, B → A).
            mirror.msgq_enqueue(TI.SetTestIntMessage(test_int=99))
            got = a.next_message()
            assert got["type"] == "SetTestIntMessage" and got["fields"] == {"test_int": 99}
            assert got["hops"] == 2
            assert wait_until(lambda: (mirror.read(), mirror.test_int)[1] == 99, timeout=5.0)
            # A goes away: B's heartbeat of A says so; A comes back: the mirror follows again.
            a.kill()
            assert wait_until(lambda: not (heartbeat.read(), heartbeat.alive)[1], timeout=5.0)
            a = Instance("A", pa, "--writer", "TestInterface::Sync")
            a.command("set", "Sync", 42)
            assert wait_until(lambda: (mirror.read(), mirror.test_int)[1] == 42, timeout=10.0)
            assert wait_until(lambda: (heartbeat.read(), heartbeat.alive)[1], timeout=5.0)
        uids = a.command("list")["uids"]
        assert "HeartbeatInterface::bbsync/B" in uids  # B's heartbeat on A
    finally:
        a.kill()
        if b is not None:
            b.kill()


def test_served_app_fixture_helper_is_on_loopback() -> None:
    app, port = served_app("loopcheck")
    try:
        hub = app.network
        assert hub is not None
        assert hub.settings.listen == ["local", f"tcp/127.0.0.1:{port}"]
        assert hub.settings.multicast is False
    finally:
        app.stop()
    assert isinstance(app, Application)
