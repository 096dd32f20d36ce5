"""``FawkesRemoteBlackBoard`` against the fawkes-py ``fawkesnet`` server, on loopback.

The first two tests do with the remote blackboard everything the C++ test client did in the
recorded scenarios ``bb_rw`` and ``bb_errors`` (see their ``.md`` files), checking what the
remote blackboard presents at each step; the others cover the rest of the §3-§5 API.
"""

from __future__ import annotations

import socket
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from typing import Any

import pytest

from fawkes.blackboard import (
    BBIL_FLAG_DATA,
    BlackBoardInterfaceListener,
    BlackBoardInterfaceObserver,
    LocalBlackBoard,
)
from fawkes.errors import (
    InterfaceInvalidError,
    InterfaceNotFoundError,
    InterfaceVersionMismatchError,
    MessageEnqueueError,
    NetworkError,
    NoWritingInstanceError,
    WriterActiveError,
)
from fawkes.interface import Interface, Message, load_xml, registry
from fawkes.interface import field as ifield
from fawkes.netcomm import BBMsg, ComponentId, FawkesNetworkServer, FawkesRemoteBlackBoard
from fawkes.netcomm.bb_messages import DataMessage, SerialMessage
from fawkes.netcomm.handlers import BlackBoardNetworkHandler

from ._fixtures import fawkes_app
from ._recordings import INTERFACES, require_recordings

require_recordings()


class NoSuchInterface(Interface):
    """Known to the client only (never registered), so the server does not know it."""

    value: int = ifield("int32", "A value")

    class SetValueMessage(Message):
        """Set it."""


# Same type name as TestInterface, other bytes: another hash (another "version").
TEST_V2 = load_xml((INTERFACES / "TestInterface.xml").read_bytes() + b"\n<!-- v2 -->\n")


def wait_for(pred: Callable[[], object], timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not pred():
        assert time.monotonic() < deadline, "condition not reached in time"
        time.sleep(0.002)


class Recorder(BlackBoardInterfaceListener, BlackBoardInterfaceObserver):
    """Records every listener and observer callback as a tuple."""

    def __init__(self, name: str = "rec") -> None:
        BlackBoardInterfaceListener.__init__(self, name)
        BlackBoardInterfaceObserver.__init__(self)
        self.events: list[tuple[Any, ...]] = []
        self.lock = threading.Lock()
        self.veto = False

    def _record(self, *ev: Any) -> None:
        with self.lock:
            self.events.append(ev)

    def take(self) -> list[tuple[Any, ...]]:
        with self.lock:
            out, self.events = self.events, []
        return out

    def wait(self, *ev: Any) -> None:
        wait_for(lambda: ev in self.events)

    def bb_interface_data_refreshed(self, iface: Interface) -> None:
        self._record("refreshed", iface.id())

    def bb_interface_data_changed(self, iface: Interface) -> None:
        self._record("changed", iface.id())

    def bb_interface_message_received(self, iface: Interface, msg: Message) -> bool:
        self._record("message", iface.id(), msg.type_name())
        return not self.veto

    def bb_interface_reader_added(self, iface: Interface, serial: uuid.UUID) -> None:
        self._record("reader+", iface.id(), serial)

    def bb_interface_reader_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        self._record("reader-", iface.id(), serial)

    def bb_interface_writer_added(self, iface: Interface, serial: uuid.UUID) -> None:
        self._record("writer+", iface.id(), serial)

    def bb_interface_writer_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        self._record("writer-", iface.id(), serial)

    def bb_interface_created(self, type: str, id: str) -> None:
        self._record("created", type, id)

    def bb_interface_destroyed(self, type: str, id: str) -> None:
        self._record("destroyed", type, id)


def observing(bb: FawkesRemoteBlackBoard, name: str) -> Recorder:
    rec = Recorder(name)
    rec.bbio_add_observed_create("TestInterface", "*")
    rec.bbio_add_observed_destroy("TestInterface", "*")
    bb.register_observer(rec)
    return rec


@pytest.fixture
def example_port() -> Iterator[int]:
    with fawkes_app("example") as (_app, port):
        yield port


def test_everything_the_cpp_client_does_in_bb_rw(example_port: int) -> None:
    L = FawkesRemoteBlackBoard("127.0.0.1", example_port)
    W = FawkesRemoteBlackBoard("127.0.0.1", example_port)
    R = FawkesRemoteBlackBoard("127.0.0.1", example_port)
    try:
        obs = {name: observing(bb, name) for name, bb in (("L", L), ("W", W), ("R", R))}
        # 1. L: LIST_ALL
        assert [i.uid for i in L.list_all()] == ["TestInterface::Test"]
        # 2. W opens Wire for writing: created (to W and L), writer=1 readers=0
        w: Any = W.open_for_writing("TestInterface", "Wire")
        obs["L"].wait("created", "TestInterface", "Wire")
        obs["W"].wait("created", "TestInterface", "Wire")
        assert w.is_writer() and w.has_writer() and w.num_readers() == 0
        wl = Recorder("W")
        for add in (
            wl.bbil_add_data_interface,
            wl.bbil_add_reader_interface,
            wl.bbil_add_message_interface,
        ):
            add(w)
        W.register_listener(wl)
        # 3. three changed writes: the echo gives refreshed + changed each
        for k in (1, 2, 3):
            w.test_bool = k % 2 == 1
            w.test_int = k
            w.test_string = f"wire-{k}"
            w.test_uint = 1000 + k
            w.write()
        wait_for(lambda: len(wl.events) == 6)
        assert wl.take() == [("refreshed", "Wire"), ("changed", "Wire")] * 3
        # 4. unchanged write: refreshed only
        w.write()
        wl.wait("refreshed", "Wire")
        assert wl.take() == [("refreshed", "Wire")]
        # 5. L lists: Wire has the writer's timestamp
        info = {i.id: i for i in L.list_all()}["Wire"]
        assert info.has_writer and info.num_readers == 0
        assert info.timestamp == w.timestamp() and info.timestamp.sec > 0
        # 6. R opens a reader: READER_ADDED to W, R has the current data at once
        r: Any = R.open_for_reading("TestInterface", "Wire")
        wl.wait("reader+", "Wire", r.serial())
        assert (r.test_int, r.test_string, r.has_writer(), r.num_readers()) == (
            3,
            "wire-3",
            True,
            1,
        )
        assert w.num_readers() == 1
        rl = Recorder("R")
        rl.bbil_add_data_interface(r)
        rl.bbil_add_writer_interface(r)
        R.register_listener(rl)
        # 7. two more writes reach R (and the echo W)
        for k in (4, 5):
            w.test_int = -k
            w.test_string = f"wire-{k}"
            w.write()
        wait_for(lambda: len(rl.events) == 4)
        assert rl.take() == [("refreshed", "Wire"), ("changed", "Wire")] * 2
        r.read()
        assert (r.test_int, r.test_string, r.refreshed(), r.changed()) == (-5, "wire-5", True, True)
        wait_for(lambda: sum(e[0] == "changed" for e in wl.events) >= 2)  # W's echoes of 4, 5
        wl.take()
        # 8. messages reader -> server -> writer, ids 1..3 kept, source = R's serial
        ids = [
            r.msgq_enqueue(r.SetTestIntMessage(test_int=42)),
            r.msgq_enqueue(r.SetTestStringMessage(test_string="hello")),
            r.msgq_enqueue(r.CalculateMessage(summand=17, addend=25)),
        ]
        assert ids == [1, 2, 3]
        wait_for(lambda: w.msgq_size() == 3)
        got = w.msgq_list()
        assert [m.id() for m in got] == [1, 2, 3]
        assert all(m.source_id() == r.serial() and m.hops() == 1 for m in got)  # +1: this proxy
        assert [e[0] for e in wl.take()] == ["message"] * 3
        # 9. the writer processes its queue and writes; R sees the result
        for m in w.messages():
            if isinstance(m, w.SetTestIntMessage):
                w.test_int = m.test_int
            elif isinstance(m, w.SetTestStringMessage):
                w.test_string = m.test_string
            elif isinstance(m, w.CalculateMessage):
                w.result = m.summand + m.addend
        w.write()
        rl.wait("changed", "Wire")
        r.read()
        assert (r.test_int, r.test_string, r.result) == (42, "hello", 42)
        # 10. R closes (READER_REMOVED to W), reopens (READER_ADDED), W closes (WRITER_REMOVED)
        first = r.serial()
        R.close(r)
        assert not r.is_valid()
        wl.wait("reader-", "Wire", first)
        r2: Any = R.open_for_reading("TestInterface", "Wire")
        wl.wait("reader+", "Wire", r2.serial())
        rl2 = Recorder("R2")
        rl2.bbil_add_writer_interface(r2)
        R.register_listener(rl2)
        wserial = w.serial()
        W.close(w)
        rl2.wait("writer-", "Wire", wserial)
        assert not r2.has_writer()
        with pytest.raises(NoWritingInstanceError):
            r2.msgq_enqueue(r2.SetTestIntMessage(test_int=1))
        # 11. the last instance closes: destroyed to all three
        R.close(r2)
        for o in obs.values():
            o.wait("destroyed", "TestInterface", "Wire")
        # 12. reader first, then a writer; data flows; close both
        r3: Any = R.open_for_reading("TestInterface", "Wire2")
        for o in obs.values():
            o.wait("created", "TestInterface", "Wire2")
        assert (r3.has_writer(), r3.num_readers(), r3.test_int) == (False, 1, 0)
        rl3 = Recorder("R3")
        rl3.bbil_add_writer_interface(r3)
        rl3.bbil_add_data_interface(r3)
        R.register_listener(rl3)
        w2: Any = W.open_for_writing("TestInterface", "Wire2")
        assert (w2.has_writer(), w2.num_readers()) == (True, 1)
        rl3.wait("writer+", "Wire2", w2.serial())
        assert r3.has_writer()
        w2.test_int = 7
        w2.write()
        rl3.wait("changed", "Wire2")
        r3.read()
        assert r3.test_int == 7
        W.close(w2)
        rl3.wait("writer-", "Wire2", w2.serial())
        R.close(r3)
        for o in obs.values():
            o.wait("destroyed", "TestInterface", "Wire2")
        # 13. L: only the example's interface is left
        assert [i.uid for i in L.list_all()] == ["TestInterface::Test"]
    finally:
        for bb in (L, W, R):
            bb.shutdown()


def test_everything_the_cpp_client_does_in_bb_errors(example_port: int) -> None:
    A = FawkesRemoteBlackBoard("127.0.0.1", example_port)
    B = FawkesRemoteBlackBoard("127.0.0.1", example_port)
    C = FawkesRemoteBlackBoard("127.0.0.1", example_port)
    try:
        obs = observing(A, "A")
        # 1. the example plugin writes Test
        with pytest.raises(WriterActiveError):
            A.open_for_writing("TestInterface", "Test")
        # 2. A writes ErrW, B cannot
        a: Any = A.open_for_writing("TestInterface", "ErrW")
        al = Recorder("A")
        al.bbil_add_reader_interface(a)
        A.register_listener(al)
        with pytest.raises(WriterActiveError):
            B.open_for_writing("TestInterface", "ErrW")
        # 3. a type the server does not know
        with pytest.raises(InterfaceNotFoundError):
            C.open_for_reading(NoSuchInterface, "x")
        with pytest.raises(InterfaceNotFoundError):
            C.open_for_writing(NoSuchInterface, "y")
        # 4./5. another hash: refused, and nothing leaks (no reader, no HashW)
        with pytest.raises(InterfaceVersionMismatchError):
            C.open_for_reading(TEST_V2, "ErrW")
        with pytest.raises(InterfaceVersionMismatchError):
            C.open_for_writing(TEST_V2, "HashW")
        # 6. the right hash: success, READER_ADDED to A
        c: Any = C.open_for_reading("TestInterface", "ErrW")
        al.wait("reader+", "ErrW", c.serial())
        assert (c.has_writer(), c.num_readers()) == (True, 1)
        assert al.take() == [("reader+", "ErrW", c.serial())]
        # 7. crafted frames get no reply and do no harm
        bogus = uuid.UUID(bytes=b"\x5a" * 16)
        C.client.enqueue(ComponentId.BLACKBOARD, BBMsg.CLOSE, SerialMessage(bogus).encode())
        C.client.enqueue(
            ComponentId.BLACKBOARD, BBMsg.DATA_CHANGED, DataMessage(bogus, bytes(64)).encode()
        )
        C.client.enqueue(ComponentId.BLACKBOARD, 99)
        # 8. LIST_ALL; C disconnects -> READER_REMOVED to A; A closes; LIST_ALL
        infos = {i.id: (i.has_writer, i.num_readers) for i in C.list_all()}
        assert infos == {"Test": (True, 1), "ErrW": (True, 1)}
        assert c.is_valid()
        C.shutdown()
        al.wait("reader-", "ErrW", c.serial())
        assert not c.is_valid()
        A.close(a)
        obs.wait("destroyed", "TestInterface", "ErrW")
        assert ("created", "TestInterface", "HashW") not in obs.events
        assert [i.id for i in A.list_all()] == ["Test"]
    finally:
        for bb in (A, B, C):
            bb.shutdown()


def test_remote_and_local_instances_interoperate() -> None:
    with fawkes_app() as (app, port):
        local = app.blackboard
        with FawkesRemoteBlackBoard("127.0.0.1", port) as rbb:
            lw: Any = local.open_for_writing("TestInterface", "L")
            rr: Any = rbb.open_for_reading("TestInterface", "L", owner="probe")
            rec = Recorder()
            rec.bbil_add_data_interface(rr)
            rbb.register_listener(rec, BBIL_FLAG_DATA)
            lw.test_int = 11
            lw.write()
            rec.wait("changed", "L")
            rr.read()
            assert rr.test_int == 11 and rr.owner() == "probe"
            assert local.list("TestInterface", "L")[0].readers[0].startswith("remote@127.0.0.1:")
            # remote reader -> local writer
            rr.msgq_enqueue(rr.SetTestIntMessage(test_int=5))
            wait_for(lambda: lw.msgq_size() == 1)
            m = lw.msgq_pop()
            assert m.test_int == 5 and m.id() == 1 and m.source_id() == rr.serial()
            # remote writer -> local reader, local reader's message -> remote writer
            rw: Any = rbb.open_for_writing("TestInterface", "R")
            lr: Any = local.open_for_reading("TestInterface", "R")
            rw.test_string = "from afar"
            rw.write()
            wait_for(lambda: (lr.read(), lr.test_string)[1] == "from afar")
            assert lr.timestamp() == rw.timestamp()
            lr.msgq_enqueue(lr.CalculateMessage(summand=1, addend=2))
            wait_for(lambda: rw.msgq_size() == 1)
            calc = rw.msgq_pop()
            assert (calc.summand, calc.addend, calc.source_id()) == (1, 2, lr.serial())
            # writer-only operations stay writer-only on proxies
            with pytest.raises(MessageEnqueueError):
                rw.msgq_enqueue(rw.SetTestIntMessage())
            # open_multiple_for_reading, statistics
            many = rbb.open_multiple_for_reading("TestInterface", "[LR]")
            assert sorted(i.id() for i in many) == ["L", "R"]
            st = rbb.statistics()
            assert (st.interfaces, st.writers, st.readers, st.listeners) == (2, 1, 3, 1)
            rbb.close_all()
            assert rbb.statistics().readers == 0
            local.close(lw)
            local.close(lr)
        # the server closes a disconnected client's instances in its own thread
        wait_for(lambda: local.list_all() == [])


def test_a_message_listener_on_a_remote_writer_can_veto() -> None:
    with fawkes_app() as (app, port):
        with FawkesRemoteBlackBoard("127.0.0.1", port) as rbb:
            rw: Any = rbb.open_for_writing("TestInterface", "V")
            rec = Recorder()
            rec.bbil_add_message_interface(rw)
            rbb.register_listener(rec)
            lr: Any = app.blackboard.open_for_reading("TestInterface", "V")
            rec.veto = True
            lr.msgq_enqueue(lr.SetTestIntMessage(test_int=1))
            rec.wait("message", "V", "SetTestIntMessage")
            rec.veto = False
            lr.msgq_enqueue(lr.SetTestIntMessage(test_int=2))
            wait_for(lambda: rw.msgq_size() == 1)
            assert rw.msgq_pop().test_int == 2
            app.blackboard.close(lr)


def _free_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = int(s.getsockname()[1])
    s.close()
    return port


def _bb_server(bb: LocalBlackBoard, port: int) -> FawkesNetworkServer:
    srv = FawkesNetworkServer("127.0.0.1", port)
    srv.add_handler(BlackBoardNetworkHandler(bb, srv))
    srv.start()
    return srv


def test_connection_loss_invalidates_and_reconnection_reopens() -> None:
    registry.add_path(INTERFACES)
    bb = LocalBlackBoard()
    port = _free_port()
    srv = _bb_server(bb, port)
    rbb = FawkesRemoteBlackBoard("127.0.0.1", port, reconnect_interval=0.05)
    try:
        r: Any = rbb.open_for_reading("TestInterface", "X")
        assert rbb.is_alive() and r.is_valid()
        srv.stop()
        assert bb.list_all() == []  # the server closed what the client had open
        wait_for(lambda: not rbb.is_alive())
        assert not r.is_valid()
        with pytest.raises(InterfaceInvalidError):
            r.read()
        with pytest.raises(NetworkError):
            rbb.list_all()
        assert rbb.invalid_instances() == [r]
        srv = _bb_server(bb, port)
        wait_for(rbb.is_alive)
        # As C++ try_aliveness_restore(): the invalid instance is opened again, same object
        wait_for(r.is_valid)
        assert rbb.invalid_instances() == []
        r.read()
        r2: Any = rbb.open_for_reading("TestInterface", "X")
        assert r2.is_valid() and r.serial() != r2.serial()
        [info] = bb.list_all()
        assert (info.uid, info.num_readers) == ("TestInterface::X", 2)
    finally:
        rbb.shutdown()
        srv.stop()
    with pytest.raises(NetworkError):
        rbb.list_all()


def test_a_reopened_writer_keeps_its_data_and_listeners_hear_again() -> None:
    registry.add_path(INTERFACES)
    bb = LocalBlackBoard()
    port = _free_port()
    srv = _bb_server(bb, port)
    rbb = FawkesRemoteBlackBoard("127.0.0.1", port, reconnect_interval=0.05)
    rec = Recorder()
    try:
        w: Any = rbb.open_for_writing("TestInterface", "W")
        w.test_int = 5
        w.write()
        rec.bbil_add_reader_interface(w)
        rbb.register_listener(rec)
        srv.stop()  # the server goes away (and closes W) ...
        wait_for(lambda: not w.is_valid())
        srv = _bb_server(bb, port)  # ... and comes back empty
        wait_for(w.is_valid)
        # The re-open runs in the event thread and attaches the listeners again after the
        # instance is valid: wait for it (a call queued now runs after it) before the local
        # reader opens, or its READER_ADDED may come before the listener is back.
        reopened = threading.Event()
        rbb._events.put(reopened.set)
        assert reopened.wait(5)
        assert w.test_int == 5  # the writer's private data survived
        w.write()
        local: Any = bb.open_for_reading("TestInterface", "W")
        wait_for(lambda: (local.read(), local.test_int)[1] == 5)  # the write arrives
        wait_for(lambda: any(e[0] == "reader+" for e in rec.events))
        bb.close(local)
    finally:
        rbb.shutdown()
        srv.stop()


def test_a_reopened_instance_has_its_listeners_before_its_first_event(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # The re-open binds the instance to a new record in the network thread; its listeners
    # must be on that record before the first frame for it is routed. A listener update that
    # runs late (here: slowed down) must not matter: nothing may be lost in between.
    registry.add_path(INTERFACES)
    bb = LocalBlackBoard()
    port = _free_port()
    srv = _bb_server(bb, port)
    rbb = FawkesRemoteBlackBoard("127.0.0.1", port, reconnect_interval=0.05)
    rec = Recorder()
    original = rbb.update_listener

    def slow_update(listener: Any, flags: int) -> None:
        time.sleep(0.5)
        original(listener, flags)

    try:
        w: Any = rbb.open_for_writing("TestInterface", "W")
        rec.bbil_add_reader_interface(w)
        rbb.register_listener(rec)
        monkeypatch.setattr(rbb, "update_listener", slow_update)
        srv.stop()
        wait_for(lambda: not w.is_valid())
        srv = _bb_server(bb, port)
        wait_for(w.is_valid)
        local: Any = bb.open_for_reading("TestInterface", "W")  # READER_ADDED at once
        wait_for(lambda: any(e[0] == "reader+" for e in rec.events), timeout=3.0)
        bb.close(local)
    finally:
        rbb.shutdown()
        srv.stop()


def test_without_auto_reconnect_try_aliveness_restore_reopens() -> None:
    registry.add_path(INTERFACES)
    bb = LocalBlackBoard()
    port = _free_port()
    srv = _bb_server(bb, port)
    rbb = FawkesRemoteBlackBoard("127.0.0.1", port, auto_reconnect=False)
    try:
        r: Any = rbb.open_for_reading("TestInterface", "T")
        srv.stop()
        wait_for(lambda: not r.is_valid())
        assert not rbb.try_aliveness_restore()  # nobody listens yet
        srv = _bb_server(bb, port)
        assert rbb.try_aliveness_restore()
        assert r.is_valid() and rbb.invalid_instances() == []
        assert [i.uid for i in bb.list_all()] == ["TestInterface::T"]
    finally:
        rbb.shutdown()
        srv.stop()


def test_close_without_an_instance_closes_the_remote_blackboard() -> None:
    with fawkes_app() as (app, port):
        rbb = FawkesRemoteBlackBoard("127.0.0.1", port)
        r: Any = rbb.open_for_reading("TestInterface", "C")
        rbb.close()
        assert not rbb.is_alive() and not r.is_valid()
        wait_for(lambda: app.blackboard.list_all() == [])
        with pytest.raises(NetworkError):
            rbb.open_for_reading("TestInterface", "C")


def test_unreachable_server_is_a_network_error() -> None:
    with pytest.raises(NetworkError):
        FawkesRemoteBlackBoard("127.0.0.1", _free_port(), timeout=1.0)


def test_an_application_can_run_its_plugins_on_a_remote_blackboard() -> None:
    """Moving one plugin at a time: fawkes-py threads on the (C++) blackboard of another."""
    from fawkes.app import Application
    from fawkes.aspect import BlackBoardAspect
    from fawkes.core import OpMode, Thread
    from fawkes.plugin import Plugin

    class Publisher(Thread, BlackBoardAspect):
        def __init__(self) -> None:
            super().__init__("Publisher", OpMode.WAIT_FOR_WAKEUP)

        def init(self) -> None:
            self.out: Any = self.blackboard.open_for_writing("TestInterface", "FromPython")
            self.out.test_string = "moved plugin"
            self.out.write()

    class PublisherPlugin(Plugin):
        def threads(self) -> list[Thread]:
            return [Publisher()]

    with fawkes_app() as (robot, port):
        rbb = FawkesRemoteBlackBoard("127.0.0.1", port)
        guest = Application(blackboard=rbb)
        try:
            guest.plugin_manager.register("publisher", PublisherPlugin)
            guest.plugin_manager.load("publisher")
            r: Any = robot.blackboard.open_for_reading("TestInterface", "FromPython")
            assert r.has_writer()
            wait_for(lambda: (r.read(), r.test_string)[1] == "moved plugin")  # data in flight
            robot.blackboard.close(r)
            guest.plugin_manager.unload("publisher")
            wait_for(lambda: robot.blackboard.list_all() == [])  # its instances were closed
        finally:
            guest.stop()
            rbb.shutdown()
