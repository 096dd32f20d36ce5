"""RemoteBlackBoard against an in-process served application (SPEC §3-§5 over §15).

One served application and one client per module (sessions are reused); each test uses its
own interface ids.
"""

from __future__ import annotations

import itertools
import threading
import time
import uuid
from collections.abc import Iterator
from typing import Any

import pytest

from _shared import INTERFACES, require_interfaces
from fawkes.app import Application
from fawkes.blackboard import (
    BBIL_FLAG_ALL,
    BlackBoardInterfaceListener,
    BlackBoardInterfaceObserver,
)
from fawkes.clock import Time
from fawkes.errors import (
    InterfaceInvalidError,
    InterfaceNotFoundError,
    InterfaceVersionMismatchError,
    InterfaceWriteDeniedError,
    InvalidMessageError,
    MessageAlreadyQueuedError,
    NetworkError,
    NoWritingInstanceError,
    WriterActiveError,
)
from fawkes.interface import Interface, Message, field, load_xml, ref
from fawkes.interfaces import Position3DInterface
from fawkes.interfaces import TestInterface as TI
from fawkes.net import RemoteBlackBoard

from ._support import endpoint, free_port, served_app, wait_until

_ids = itertools.count(1)


def uid_id(prefix: str = "R") -> str:
    """A fresh interface id."""
    return f"{prefix}{next(_ids)}"


@pytest.fixture(scope="module", params=["link", "zenoh"])
def data_path(request: pytest.FixtureRequest) -> str:
    """Every test runs with data over the same-machine link and over Zenoh."""
    return str(request.param)


@pytest.fixture(scope="module")
def server(data_path: str) -> Iterator[tuple[Application, int]]:
    app, port = served_app("remotetest")  # one per path: the rounds do not share state
    yield app, port
    app.stop()


@pytest.fixture(scope="module")
def rbb(server: tuple[Application, int], data_path: str) -> Iterator[RemoteBlackBoard]:
    """The client, with data over the same-machine link or over Zenoh."""
    link = data_path == "link"
    with RemoteBlackBoard(endpoint(server[1]), "remotetest", timeout=3.0, local_link=link) as bb:
        assert bb.data_path == ("local" if link else "zenoh")
        yield bb


@pytest.fixture
def app(server: tuple[Application, int]) -> Application:
    return server[0]


class Recorder(BlackBoardInterfaceListener):
    """Records every event, thread-safely."""

    def __init__(self) -> None:
        super().__init__("recorder")
        self.events: list[tuple[Any, ...]] = []
        self.lock = threading.Lock()
        self.veto = False

    def _note(self, *ev: Any) -> None:
        with self.lock:
            self.events.append(ev)

    def kinds(self) -> list[str]:
        with self.lock:
            return [e[0] for e in self.events]

    def bb_interface_data_refreshed(self, iface: Interface) -> None:
        self._note("refreshed", iface)

    def bb_interface_data_changed(self, iface: Interface) -> None:
        self._note("changed", iface)

    def bb_interface_message_received(self, iface: Interface, msg: Message) -> bool:
        self._note("message", iface, msg)
        return not self.veto

    def bb_interface_reader_added(self, iface: Interface, serial: uuid.UUID) -> None:
        self._note("reader_added", iface, serial)

    def bb_interface_reader_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        self._note("reader_removed", iface, serial)

    def bb_interface_writer_added(self, iface: Interface, serial: uuid.UUID) -> None:
        self._note("writer_added", iface, serial)

    def bb_interface_writer_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        self._note("writer_removed", iface, serial)


# ====================================================================== connecting


def test_unreachable_endpoint_raises_network_error_within_timeout() -> None:
    t0 = time.monotonic()
    with pytest.raises(NetworkError, match=r"127\.0\.0\.1"):
        RemoteBlackBoard(endpoint(free_port()), "nobody", timeout=0.5)
    assert time.monotonic() - t0 < 3.0


def test_unknown_instance_raises_network_error(server: tuple[Application, int]) -> None:
    t0 = time.monotonic()
    with pytest.raises(NetworkError, match="'other'"):
        RemoteBlackBoard(endpoint(server[1]), "other", timeout=0.5)
    assert time.monotonic() - t0 < 3.0


def test_remote_blackboard_is_alive_and_closes(server: tuple[Application, int]) -> None:
    bb = RemoteBlackBoard(endpoint(server[1]), "remotetest", timeout=2.0)
    assert bb.is_alive()
    r = bb.open_for_reading(TI, uid_id(), owner="x")
    bb.close()
    assert not bb.is_alive() and not r.is_valid()
    with pytest.raises(NetworkError):
        bb.open_for_reading(TI, uid_id())
    bb.close()  # idempotent


# ====================================================================== data flow


def test_remote_reader_sees_local_writer_updates(app: Application, rbb: RemoteBlackBoard) -> None:
    ident = uid_id()
    w = app.blackboard.open_for_writing(TI, ident, owner="local-writer")
    w.test_int = 3
    w.write()
    r = rbb.open_for_reading(TI, ident, owner="remote-reader")
    assert r.test_int == 3 and r.has_writer() and r.writer() == "local-writer"
    assert r.readers() == ["remote-reader"] and r.num_readers() == 1
    assert not r.is_writer() and r.uid() == f"TestInterface::{ident}"
    for value in range(10, 20):
        w.test_int = value
        w.write()
    assert wait_until(lambda: (r.read(), r.test_int)[1] == 19)
    assert r.timestamp() == w.timestamp()
    assert r.refreshed() and r.changed()
    r.read()
    assert not r.refreshed() and not r.changed()
    with pytest.raises(InterfaceWriteDeniedError):
        r.write()
    rbb.close(r)
    w.close()


def test_remote_writer_reaches_local_readers_with_its_timestamp(
    app: Application, rbb: RemoteBlackBoard
) -> None:
    ident = uid_id()
    lr = app.blackboard.open_for_reading(TI, ident, owner="local-reader")
    rw = rbb.open_for_writing(TI, ident, owner="remote-writer")
    assert rw.is_writer() and rw.readers() == ["local-reader"]
    assert wait_until(lambda: lr.has_writer() and lr.writer() == "remote-writer")
    rw.set_auto_timestamping(False)
    rw.set_timestamp(Time(1234, 5678))
    rw.test_string = "over the wire"
    rw.write()
    assert wait_until(lambda: (lr.read(), lr.test_string)[1] == "over the wire")
    assert lr.timestamp() == Time(1234, 5678)
    rw.close()  # Interface.close on a remote instance
    assert not rw.is_valid()
    assert wait_until(lambda: not lr.has_writer())
    lr.close()


def test_remote_writer_write_triggers_local_and_remote_listeners(
    app: Application, rbb: RemoteBlackBoard
) -> None:
    ident = uid_id()
    lr = app.blackboard.open_for_reading(TI, ident, owner="local-reader")
    rw = rbb.open_for_writing(TI, ident, owner="remote-writer")
    rr = rbb.open_for_reading(TI, ident, owner="remote-reader")
    local, remote = Recorder(), Recorder()
    local.bbil_add_data_interface(lr)
    app.blackboard.register_listener(local)
    remote.bbil_add_data_interface(rr)
    rbb.register_listener(remote)
    rw.test_int = 1
    rw.write()
    rw.write()  # no setter call: refreshed only
    assert wait_until(lambda: local.kinds() == ["refreshed", "changed", "refreshed"]), local.kinds()
    assert wait_until(lambda: remote.kinds() == ["refreshed", "changed", "refreshed"])
    assert all(e[1] is rr for e in remote.events)
    rr.read()
    assert rr.test_int == 1
    app.blackboard.unregister_listener(local)
    rbb.unregister_listener(remote)
    for i in (rr, rw):
        rbb.close(i)
    lr.close()


def test_remote_data_listeners_in_order_failing_one_logged_changed_only_on_change(
    app: Application, rbb: RemoteBlackBoard, caplog: pytest.LogCaptureFixture
) -> None:
    """The mirror's dispatch: every data listener in order, a raising one does not stop the
    others, *changed* only when values changed, nothing after unregistering."""
    ident = uid_id()
    w = app.blackboard.open_for_writing(TI, ident, owner="local-writer")
    r = rbb.open_for_reading(TI, ident, owner="remote-reader")
    seen: list[str] = []

    class Failing(BlackBoardInterfaceListener):
        def bb_interface_data_refreshed(self, iface: Interface) -> None:
            seen.append("failing")
            raise RuntimeError("listener bug")

    class RefreshedOnly(BlackBoardInterfaceListener):
        def bb_interface_data_refreshed(self, iface: Interface) -> None:
            seen.append("refreshed-only")

    failing, only, rec = Failing("failing"), RefreshedOnly("refreshed-only"), Recorder()
    for lst in (failing, only, rec):
        lst.bbil_add_data_interface(r)
        rbb.register_listener(lst)
    with caplog.at_level("ERROR", logger="fawkes.blackboard"):
        w.test_int = 5
        w.write()  # changed
        assert wait_until(lambda: len(rec.kinds()) == 2)
        w.write()  # the same values: refreshed only
        assert wait_until(lambda: len(rec.kinds()) == 3)
    assert rec.kinds() == ["refreshed", "changed", "refreshed"]
    assert all(e[1] is r for e in rec.events)
    assert seen == ["failing", "refreshed-only"] * 2
    failures = [m for m in caplog.messages if "raised an exception" in m]
    assert len(failures) == 2 and all("failing" in m for m in failures)
    for lst in (failing, only, rec):
        rbb.unregister_listener(lst)
    w.test_int = 6
    w.write()
    assert wait_until(lambda: (r.read(), r.test_int)[1] == 6)
    time.sleep(0.05)
    assert rec.kinds() == ["refreshed", "changed", "refreshed"] and len(seen) == 4
    rbb.close(r)
    w.close()


def test_writer_reading_back_and_changed(rbb: RemoteBlackBoard) -> None:
    rw = rbb.open_for_writing(TI, uid_id(), owner="w")
    assert not rw.changed() and not rw.refreshed()
    rw.test_int = 5
    assert rw.changed() and rw.refreshed()
    rw.write()
    assert not rw.changed()
    rw.test_int = 6
    rw.read()  # a writer reading back the (mirrored) shared block
    assert rw.test_int == 5
    rbb.close(rw)


# ====================================================================== one writer


def test_second_writer_refused_local_first(app: Application, rbb: RemoteBlackBoard) -> None:
    ident = uid_id()
    w = app.blackboard.open_for_writing(TI, ident, owner="local-owner")
    with pytest.raises(WriterActiveError, match="local-owner") as info:
        rbb.open_for_writing(TI, ident)
    assert info.value.writer == "local-owner"
    w.close()
    rw = rbb.open_for_writing(TI, ident, owner="now-remote")  # free again
    rbb.close(rw)


def test_second_writer_refused_remote_first(
    server: tuple[Application, int], app: Application, rbb: RemoteBlackBoard
) -> None:
    ident = uid_id()
    rw = rbb.open_for_writing(TI, ident, owner="remote-owner")
    with pytest.raises(WriterActiveError, match="remote-owner"):
        app.blackboard.open_for_writing(TI, ident)
    with pytest.raises(WriterActiveError):
        rbb.open_for_writing(TI, ident)
    with RemoteBlackBoard(endpoint(server[1]), "remotetest", timeout=2.0) as other:
        with pytest.raises(WriterActiveError, match="remote-owner"):
            other.open_for_writing(TI, ident)
    rbb.close(rw)
    assert wait_until(lambda: not app.blackboard.list("TestInterface", ident))
    w = app.blackboard.open_for_writing(TI, ident)
    w.close()


def test_closing_the_remote_blackboard_frees_its_writers(
    server: tuple[Application, int], app: Application
) -> None:
    ident = uid_id()
    other = RemoteBlackBoard(endpoint(server[1]), "remotetest", timeout=2.0)
    other.open_for_writing(TI, ident, owner="leaving")
    other.open_for_reading(TI, uid_id(), owner="leaving")
    other.close()
    w = app.blackboard.open_for_writing(TI, ident)
    assert w.readers() == []
    w.close()


# ====================================================================== messages


def test_message_from_remote_reader_reaches_local_writer(
    app: Application, rbb: RemoteBlackBoard
) -> None:
    ident = uid_id()
    w = app.blackboard.open_for_writing(TI, ident, owner="writer")
    r = rbb.open_for_reading(TI, ident, owner="reader")
    m1 = TI.SetTestIntMessage(test_int=11)
    assert r.msgq_enqueue(m1) == 1
    assert m1.enqueued() and m1.sender_id() == r.serial() and m1.hops() == 0
    with pytest.raises(MessageAlreadyQueuedError):
        r.msgq_enqueue(m1)
    m2 = TI.CalculateMessage(summand=2, addend=3)
    assert r.msgq_enqueue_copy(m2) == 2 and m2.id() == 2 and not m2.enqueued()
    assert wait_until(lambda: w.msgq_size() == 2)
    got = w.msgq_list()
    assert [type(m) for m in got] == [TI.SetTestIntMessage, TI.CalculateMessage]
    assert [m.id() for m in got] == [1, 2]
    assert all(m.hops() == 1 and m.sender_id() == r.serial() for m in got)
    assert all(m.source_id() == r.serial() and m.enqueued() for m in got)
    assert got[0].test_int == 11 and got[1].summand == 2 and got[1].addend == 3
    assert got[0].time_enqueued() >= m1.time_enqueued()  # stamped again by the serving side
    w.msgq_flush()
    rbb.close(r)
    w.close()


def test_message_errors_on_remote_reader(app: Application, rbb: RemoteBlackBoard) -> None:
    ident = uid_id()
    r = rbb.open_for_reading(TI, ident)
    with pytest.raises(NoWritingInstanceError):
        r.msgq_enqueue(TI.SetTestIntMessage(test_int=1))
    w = app.blackboard.open_for_writing(TI, ident)
    assert wait_until(r.has_writer)
    with pytest.raises(InvalidMessageError):
        r.msgq_enqueue(NetOnlyInterface.SetValueMessage(value=1))
    w.close()
    rbb.close(r)


def test_message_from_local_reader_reaches_remote_writer(
    app: Application, rbb: RemoteBlackBoard
) -> None:
    ident = uid_id()
    rw = rbb.open_for_writing(TI, ident, owner="remote-writer")
    lr = app.blackboard.open_for_reading(TI, ident, owner="local-reader")
    rec = Recorder()
    rec.bbil_add_message_interface(rw)
    rbb.register_listener(rec, BBIL_FLAG_ALL)
    assert lr.msgq_enqueue(TI.SetTestStringMessage(test_string="hello")) == 1
    assert wait_until(lambda: rw.msgq_size() == 1)
    msg = rw.msgq_pop()
    assert isinstance(msg, TI.SetTestStringMessage)
    assert msg.test_string == "hello" and msg.id() == 1 and msg.hops() == 1
    assert msg.sender_id() == lr.serial()
    assert rec.kinds() == ["message"] and rec.events[0][1] is rw
    rec.veto = True
    lr.msgq_enqueue(TI.SetTestIntMessage(test_int=4))
    assert wait_until(lambda: rec.kinds() == ["message", "message"])
    time.sleep(0.05)
    assert rw.msgq_empty()  # vetoed by the remote listener
    rbb.unregister_listener(rec)
    lr.close()
    rbb.close(rw)


def test_message_between_two_remote_clients_counts_two_hops(
    server: tuple[Application, int], rbb: RemoteBlackBoard
) -> None:
    ident = uid_id()
    rw = rbb.open_for_writing(TI, ident, owner="remote-writer")
    with RemoteBlackBoard(endpoint(server[1]), "remotetest", timeout=2.0) as other:
        rr = other.open_for_reading(TI, ident, owner="other-reader")
        assert rr.has_writer()
        rr.msgq_enqueue(TI.SetTestIntMessage(test_int=8))
        assert wait_until(lambda: rw.msgq_size() == 1)
        msg = rw.msgq_pop()
        assert msg is not None and msg.hops() == 2 and msg.sender_id() == rr.serial()
    rbb.close(rw)


# ====================================================================== events


def test_reader_and_writer_events_carry_serials(app: Application, rbb: RemoteBlackBoard) -> None:
    ident = uid_id()
    rr = rbb.open_for_reading(TI, ident, owner="watcher")
    rec = Recorder()
    rec.bbil_add_reader_interface(rr)
    rec.bbil_add_writer_interface(rr)
    rbb.register_listener(rec)
    w = app.blackboard.open_for_writing(TI, ident, owner="w")
    r2 = app.blackboard.open_for_reading(TI, ident, owner="r2")
    assert wait_until(lambda: rec.kinds() == ["writer_added", "reader_added"])
    assert rec.events[0][2] == w.serial() and rec.events[1][2] == r2.serial()
    assert wait_until(lambda: rr.num_readers() == 2 and rr.has_writer())
    assert sorted(rr.readers()) == ["r2", "watcher"]
    r2.close()
    w.close()
    assert wait_until(lambda: len(rec.kinds()) == 4)
    assert rec.kinds()[2:] == ["reader_removed", "writer_removed"]
    assert rec.events[3][2] == w.serial()
    assert not rr.has_writer() and rr.writer() == ""
    rbb.unregister_listener(rec)
    rbb.close(rr)


def test_local_listener_sees_remote_reader_with_its_serial(
    app: Application, rbb: RemoteBlackBoard
) -> None:
    ident = uid_id()
    w = app.blackboard.open_for_writing(TI, ident, owner="w")
    rec = Recorder()
    rec.bbil_add_reader_interface(w)
    app.blackboard.register_listener(rec)
    rr = rbb.open_for_reading(TI, ident, owner="remote")
    assert rec.kinds() == ["reader_added"] and rec.events[0][2] == rr.serial()
    rbb.close(rr)
    assert rec.kinds() == ["reader_added", "reader_removed"] and rec.events[1][2] == rr.serial()
    app.blackboard.unregister_listener(rec)
    w.close()


def test_observer_events(app: Application, rbb: RemoteBlackBoard) -> None:
    ident = uid_id("Obs")
    seen: list[tuple[str, str, str]] = []

    class Obs(BlackBoardInterfaceObserver):
        def bb_interface_created(self, type: str, id: str) -> None:
            seen.append(("created", type, id))

        def bb_interface_destroyed(self, type: str, id: str) -> None:
            seen.append(("destroyed", type, id))

    obs = Obs()
    obs.bbio_add_observed_create("TestInterface", "Obs*")
    obs.bbio_add_observed_destroy("TestInterface", "Obs*")
    rbb.register_observer(obs)
    time.sleep(0.05)  # the subscription reaches the hub
    app.blackboard.open_for_writing(Position3DInterface, ident).close()  # not observed
    w = app.blackboard.open_for_writing(TI, ident)
    w.close()
    assert wait_until(lambda: len(seen) == 2)
    assert seen == [("created", "TestInterface", ident), ("destroyed", "TestInterface", ident)]
    rbb.unregister_observer(obs)


# ====================================================================== listing, types


def test_list_and_open_multiple(app: Application, rbb: RemoteBlackBoard) -> None:
    a, b = uid_id("List"), uid_id("List")
    wa = app.blackboard.open_for_writing(TI, a, owner="wa")
    wb = app.blackboard.open_for_writing(TI, b, owner="wb")
    wa.test_int = 1
    wa.write()
    infos = rbb.list("TestInterface", "List*")
    assert [i.id for i in infos] == sorted([a, b])
    assert infos == app.blackboard.list("TestInterface", "List*")
    assert infos[0].writer == "wa" and infos[0].hash == TI.hash()
    assert rbb.list_all() == app.blackboard.list_all()
    opened = rbb.open_multiple_for_reading("TestInterface", "List*", owner="multi")
    assert sorted(i.id() for i in opened) == sorted([a, b])
    assert opened[0].has_writer()
    for i in opened:
        rbb.close(i)
    wa.close()
    wb.close()


def test_open_by_type_name_and_bad_names(rbb: RemoteBlackBoard) -> None:
    r = rbb.open_for_reading("TestInterface", uid_id())
    assert isinstance(r, TI)
    rbb.close(r)
    with pytest.raises(ValueError):
        rbb.open_for_reading("TestInterface", "bad*id")
    with pytest.raises(InterfaceNotFoundError):
        rbb.open_for_reading("NoSuchTypeAnywhere", "x")


def _tiv2() -> type[Interface]:
    """Same type name as TI, another definition (another hash); skips without the corpus."""
    require_interfaces()
    return load_xml((INTERFACES / "TestInterface.xml").read_bytes() + b"<!-- v2 -->")


class NetOnlyInterface(Interface):
    """A type the serving side does not know."""

    value: int = field("int32")

    class SetValueMessage(Message):
        value: int = ref()


def test_hash_mismatch_and_unknown_type_on_the_serving_side(
    app: Application, rbb: RemoteBlackBoard
) -> None:
    tiv2 = _tiv2()
    before = rbb.statistics()
    ident = uid_id()
    w = app.blackboard.open_for_writing(TI, ident)
    with pytest.raises(InterfaceVersionMismatchError):
        rbb.open_for_reading(tiv2, ident)
    with pytest.raises(InterfaceVersionMismatchError):
        rbb.open_for_reading(tiv2, uid_id())  # new uid: checked against the type
    with pytest.raises(InterfaceNotFoundError):
        rbb.open_for_reading(NetOnlyInterface, uid_id())
    w.close()
    assert rbb.statistics() == before  # failed opens leave nothing behind


def test_unregistered_class_of_an_existing_interface_is_found(
    app: Application, rbb: RemoteBlackBoard
) -> None:
    ident = uid_id()
    w = app.blackboard.open_for_writing(NetOnlyInterface, ident)
    w.value = 77
    w.write()
    r = rbb.open_for_reading(NetOnlyInterface, ident)
    assert r.value == 77
    r.msgq_enqueue(NetOnlyInterface.SetValueMessage(value=5))
    assert wait_until(lambda: w.msgq_size() == 1)
    assert w.msgq_pop().value == 5  # type: ignore[union-attr]
    rbb.close(r)
    w.close()


def test_statistics_count_this_sides_instances(rbb: RemoteBlackBoard) -> None:
    before = rbb.statistics()
    r = rbb.open_for_reading(TI, uid_id())
    w = rbb.open_for_writing(TI, uid_id())
    s = rbb.statistics()
    assert (s.interfaces, s.readers, s.writers) == (
        before.interfaces + 2,
        before.readers + 1,
        before.writers + 1,
    )
    rbb.close(r)
    rbb.close(w)
    assert rbb.statistics() == before


# ====================================================================== validity


def test_instances_become_invalid_and_are_reopened(
    server: tuple[Application, int], data_path: str
) -> None:
    app, port = server
    bb = RemoteBlackBoard(endpoint(port), "remotetest", timeout=2.0, local_link=data_path == "link")
    try:
        ident = uid_id()
        w = app.blackboard.open_for_writing(TI, ident, owner="w")
        r = bb.open_for_reading(TI, ident, owner="r")
        rw = bb.open_for_writing(TI, uid_id(), owner="rw")
        rw.test_int = 42
        rw.write()
        old = r.serial()
        hub = app.network
        assert hub is not None
        hub.stop()
        assert wait_until(lambda: not r.is_valid() and not rw.is_valid(), timeout=2.0)
        assert not bb.is_alive()
        with pytest.raises(InterfaceInvalidError):
            r.read()
        with pytest.raises(InterfaceInvalidError):
            rw.write()
        with pytest.raises(NetworkError):
            bb.open_for_reading(TI, uid_id())
        hub.start()
        assert bb.wait_alive(5.0)
        assert r.is_valid() and rw.is_valid() and bb.reconnections() == 1
        assert r.serial() != old and r.readers() == ["r"]
        w.test_int = 9
        w.write()
        assert wait_until(lambda: (r.read(), r.test_int)[1] == 9)
        assert bb.data_path == ("local" if data_path == "link" else "zenoh")  # a new link
        # The remote writer's last data was published again on re-opening.
        lr = app.blackboard.open_for_reading(TI, rw.id())
        assert lr.test_int == 42 and lr.writer() == "rw"
        lr.close()
        w.close()
    finally:
        bb.close()


def test_closing_while_down_is_not_reopened(
    server: tuple[Application, int], data_path: str
) -> None:
    app, port = server
    bb = RemoteBlackBoard(endpoint(port), "remotetest", timeout=2.0, local_link=data_path == "link")
    try:
        ident = uid_id()
        r = bb.open_for_reading(TI, ident)
        hub = app.network
        assert hub is not None
        hub.stop()
        assert wait_until(lambda: not bb.is_alive(), timeout=2.0)
        bb.close(r)
        hub.start()
        assert bb.wait_alive(5.0)
        assert not r.is_valid()
        assert not app.blackboard.list("TestInterface", ident)
    finally:
        bb.close()
