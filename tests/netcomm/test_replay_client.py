"""The other direction: recorded C++ server frames fed to the fawkes-py client.

A scripted server (``_script_server``) plays the recorded C++ Fawkes. First every scenario goes
through :class:`FawkesNetworkClient`: each recorded server frame must arrive intact and decode.
Then the blackboard scenarios are driven through :class:`FawkesRemoteBlackBoard`: the test does
what the recorded C++ client did, the script checks that fawkes-py sends the same client
frames (listed exceptions: time stamps the fawkes-py client sets itself, and hashes of classes
made for the test), and the remote blackboard must present the recorded values.
"""

from __future__ import annotations

import threading
import uuid
from typing import Any

import pytest

from fawkes.clock import Time
from fawkes.errors import InterfaceNotFoundError, InterfaceVersionMismatchError, WriterActiveError
from fawkes.netcomm import (
    ComponentId,
    FawkesNetworkClient,
    FawkesNetworkClientHandler,
    FawkesRemoteBlackBoard,
    Frame,
    PluginMsg,
    decode_frame,
)
from fawkes.netcomm.bb_messages import InterfaceListMessage
from fawkes.netcomm.dialect import Dialect, serial_from_u32
from fawkes.netcomm.plugin_messages import PluginNameMessage

from ._recordings import SCENARIOS, SCENARIOS_13, RecFrame, load, require_recordings
from ._script_server import ScriptServer, same_except
from .test_remote_blackboard import TEST_V2, NoSuchInterface, Recorder, observing, wait_for

require_recordings()

TEST_HASH = bytes.fromhex("e4e201a9c8878d3da3abc9cdf30f5a33")
DATA_TS = same_except(20, 36)  # DATA_*: the writer's time stamp (fawkes-py sets its own)
MSG_TS = same_except(108, 124)  # INTERFACE_MESSAGE: time enqueued (C++ sends zeros)
OPEN_HASH = same_except(112, 128)  # OPEN_*: the hash of a class made for the test


class Collect(FawkesNetworkClientHandler):
    def __init__(self) -> None:
        self.frames: list[Frame] = []
        self.cond = threading.Condition()

    def inbound_received(self, frame: Frame) -> None:
        with self.cond:
            self.frames.append(frame)
            self.cond.notify_all()

    def wait_count(self, n: int) -> None:
        with self.cond:
            assert self.cond.wait_for(lambda: len(self.frames) >= n, 10)


@pytest.mark.parametrize("scenario", SCENARIOS + SCENARIOS_13)
def test_every_recorded_server_frame_reaches_the_client_and_decodes(scenario: str) -> None:
    dialect = Dialect.V1_3 if scenario in SCENARIOS_13 else Dialect.MASTER
    frames = load(scenario)
    script = ScriptServer(frames)
    clients: dict[int, tuple[FawkesNetworkClient, Collect]] = {}
    last = {f.conn: f.index for f in frames}
    try:
        for rec in frames:
            if rec.conn not in clients:
                c = FawkesNetworkClient("127.0.0.1", script.port, auto_reconnect=False)
                coll = Collect()
                for cid in ComponentId:
                    c.register_handler(cid, coll)
                c.connect()
                clients[rec.conn] = (c, coll)
            c, coll = clients[rec.conn]
            if rec.dir == "c2s":
                c.enqueue(rec.cid, rec.msgid, rec.payload)
            else:
                n = sum(1 for f in frames[: rec.index + 1] if f.conn == rec.conn and f.dir == "s2c")
                coll.wait_count(n)
                got = coll.frames[n - 1]
                assert got == Frame(rec.cid, rec.msgid, rec.payload), f"[{rec.index}]"
                assert decode_frame(got, dialect) is not None
            if last[rec.conn] == rec.index:
                c.disconnect()
        script.join()
    finally:
        for c, _ in clients.values():
            c.disconnect()
        script.close()


def _rec(scenario: str, i: int) -> RecFrame:
    return load(scenario)[i]


def _serial(hex_: str) -> uuid.UUID:
    return uuid.UUID(hex_)


def test_remote_blackboard_presents_bb_list() -> None:
    script = ScriptServer(load("bb_list"))
    try:
        with FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect="master") as a:
            (test,) = a.list_all()
            assert (test.uid, test.hash, test.mem_serial) == ("TestInterface::Test", TEST_HASH, 1)
            assert (test.has_writer, test.num_readers, test.timestamp) == (True, 1, Time(0, 0))
        with FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect="master") as b:
            assert [i.uid for i in b.list_all()] == ["TestInterface::Test"]
            assert [i.uid for i in b.list("Test*", "T*")] == ["TestInterface::Test"]
            assert b.list("*", "NoMatch*") == []
        script.join()
    finally:
        script.close()


def _plugin(client: FawkesNetworkClient, msgid: int, name: str, replies: set[int]) -> Any:
    reply = client.request(
        ComponentId.PLUGINMANAGER, msgid, PluginNameMessage(name).encode(), replies
    )
    return reply.msgid, decode_frame(reply)


def test_remote_blackboard_presents_bb_events() -> None:
    script = ScriptServer(load("bb_events"))
    try:
        with FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect="master") as c0:
            obs = observing(c0, "c0")
            assert c0.list_all() == []
            done = {PluginMsg.LOADED, PluginMsg.LOAD_FAILED}
            with FawkesNetworkClient("127.0.0.1", script.port, auto_reconnect=False) as c1:
                assert _plugin(c1, PluginMsg.LOAD, "example", done) == (
                    PluginMsg.LOADED,
                    PluginNameMessage("example"),
                )
            obs.wait("created", "TestInterface", "Test")
            gone = {PluginMsg.UNLOADED, PluginMsg.UNLOAD_FAILED}
            with FawkesNetworkClient("127.0.0.1", script.port, auto_reconnect=False) as c2:
                assert _plugin(c2, PluginMsg.UNLOAD, "example", gone)[0] == PluginMsg.UNLOAD_FAILED
            with FawkesNetworkClient("127.0.0.1", script.port, auto_reconnect=False) as c3:
                assert _plugin(c3, PluginMsg.UNLOAD, "example", gone)[0] == PluginMsg.UNLOADED
            obs.wait("destroyed", "TestInterface", "Test")
            assert c0.list_all() == []
        script.join()
    finally:
        script.close()


def test_remote_blackboard_speaks_and_presents_bb_rw() -> None:
    checks = {i: DATA_TS for i in (6, 9, 12, 15, 22, 27, 38, 62)}
    checks.update({i: MSG_TS for i in (32, 34, 36)})
    script = ScriptServer(load("bb_rw"), checks)
    W_SERIAL = _serial("ca90478d75c945c0b23f66ae1cafc8a1")
    R_SERIAL = _serial("5cb803488ee2451ba4bfb1d035a66354")
    L = FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect="master")
    W = FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect="master")
    R = FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect="master")
    try:
        lobs = observing(L, "L")
        assert [i.uid for i in L.list_all()] == ["TestInterface::Test"]
        w: Any = W.open_for_writing("TestInterface", "Wire")
        assert w.serial() == W_SERIAL and (w.has_writer(), w.num_readers()) == (True, 0)
        lobs.wait("created", "TestInterface", "Wire")
        wl = Recorder("W")
        wl.bbil_add_data_interface(w)
        wl.bbil_add_reader_interface(w)
        W.register_listener(wl)
        for k, flag in ((1, True), (2, False), (3, True)):
            w.test_bool, w.test_int, w.test_string, w.test_uint = flag, k, f"wire-{k}", 1000 + k
            w.write()
        w.write()  # unchanged: DATA_REFRESHED
        wait_for(lambda: len(wl.events) == 7)
        assert wl.take() == [("refreshed", "Wire"), ("changed", "Wire")] * 3 + [
            ("refreshed", "Wire")
        ]
        wire = {i.id: i for i in L.list_all()}["Wire"]
        assert wire.timestamp == Time(1797267497, 420003) and wire.has_writer
        r: Any = R.open_for_reading("TestInterface", "Wire")
        assert r.serial() == R_SERIAL
        assert (r.test_bool, r.test_int, r.test_string, r.test_uint) == (True, 3, "wire-3", 1003)
        assert r.timestamp() == Time(1797267497, 420003)
        wl.wait("reader+", "Wire", R_SERIAL)
        rl = Recorder("R")
        rl.bbil_add_data_interface(r)
        rl.bbil_add_writer_interface(r)
        R.register_listener(rl)
        for k, flag in ((4, False), (5, True)):
            w.test_bool, w.test_int, w.test_string, w.test_uint = flag, -k, f"wire-{k}", 1000 + k
            w.write()
        wait_for(lambda: len(rl.events) == 4)
        r.read()
        assert (r.test_bool, r.test_int, r.test_string, r.test_uint) == (True, -5, "wire-5", 1005)
        assert r.msgq_enqueue(r.SetTestIntMessage(test_int=42)) == 1
        assert r.msgq_enqueue(r.SetTestStringMessage(test_string="hello")) == 2
        assert r.msgq_enqueue(r.CalculateMessage(summand=17, addend=25)) == 3
        wait_for(lambda: w.msgq_size() == 3)
        m1, m2, m3 = w.msgq_list()
        assert (m1.type_name(), m1.test_int, m1.id(), m1.source_id()) == (
            "SetTestIntMessage",
            42,
            1,
            R_SERIAL,
        )
        assert (m2.test_string, m3.summand, m3.addend, m3.hops()) == (
            "hello",
            17,
            25,
            1,
        )  # hops 0 on the wire, +1 here
        w.msgq_flush()
        w.test_int, w.test_string, w.result = 42, "hello", 42
        w.write()
        wait_for(lambda: ("changed", "Wire") in rl.events[4:])
        r.read()
        assert (r.test_int, r.test_string, r.result) == (42, "hello", 42)
        R.close(r)
        wl.wait("reader-", "Wire", R_SERIAL)
        r2: Any = R.open_for_reading("TestInterface", "Wire")
        assert r2.serial() == _serial("fe6bcc1e9b1b484f8a975c05a79cf482")
        r2l = Recorder("R2")
        r2l.bbil_add_writer_interface(r2)
        R.register_listener(r2l)
        W.close(w)
        r2l.wait("writer-", "Wire", W_SERIAL)
        assert not r2.has_writer()
        R.close(r2)
        lobs.wait("destroyed", "TestInterface", "Wire")
        r3: Any = R.open_for_reading("TestInterface", "Wire2")
        assert (r3.has_writer(), r3.num_readers()) == (False, 1)
        r3l = Recorder("R3")
        r3l.bbil_add_writer_interface(r3)
        r3l.bbil_add_data_interface(r3)
        R.register_listener(r3l)
        w2: Any = W.open_for_writing("TestInterface", "Wire2")
        assert (w2.has_writer(), w2.num_readers()) == (True, 1)
        r3l.wait("writer+", "Wire2", w2.serial())
        w2.test_int = 7
        w2.write()
        r3l.wait("changed", "Wire2")
        r3.read()
        assert r3.test_int == 7
        W.close(w2)
        r3l.wait("writer-", "Wire2", w2.serial())
        R.close(r3)
        lobs.wait("destroyed", "TestInterface", "Wire2")
        assert [i.uid for i in L.list_all()] == ["TestInterface::Test"]
        script.join()
    finally:
        for bb in (L, W, R):
            bb.shutdown()
        script.close()


def test_remote_blackboard_speaks_and_presents_bb_errors() -> None:
    checks = {7: OPEN_HASH, 9: OPEN_HASH, 11: OPEN_HASH, 14: OPEN_HASH}
    script = ScriptServer(load("bb_errors"), checks)
    A = FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect="master")
    B = FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect="master")
    C = FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect="master")
    try:
        with pytest.raises(WriterActiveError):
            A.open_for_writing("TestInterface", "Test")
        a: Any = A.open_for_writing("TestInterface", "ErrW")
        al = Recorder("A")
        al.bbil_add_reader_interface(a)
        A.register_listener(al)
        with pytest.raises(WriterActiveError):
            B.open_for_writing("TestInterface", "ErrW")
        with pytest.raises(InterfaceNotFoundError):
            C.open_for_reading(NoSuchInterface, "x")
        with pytest.raises(InterfaceNotFoundError):
            C.open_for_writing(NoSuchInterface, "y")
        with pytest.raises(InterfaceVersionMismatchError):
            C.open_for_reading(TEST_V2, "ErrW")
        # the upstream leak as the client sees it: READER_ADDED of a reader nobody owns
        al.wait("reader+", "ErrW", _serial("42c41bb21d6a4966a292594abe7c9a64"))
        with pytest.raises(InterfaceVersionMismatchError):
            C.open_for_writing(TEST_V2, "HashW")
        c: Any = C.open_for_reading("TestInterface", "ErrW")
        assert c.serial() == _serial("dc1b1331680f46a19836d52a076dc7e1")
        assert (c.has_writer(), c.num_readers()) == (True, 2)
        al.wait("reader+", "ErrW", c.serial())
        assert a.num_readers() == 2
        for i in (22, 23, 24):
            rec = _rec("bb_errors", i)
            C.client.enqueue(rec.cid, rec.msgid, rec.payload)
        listing = {i.id: (i.has_writer, i.num_readers) for i in C.list_all()}
        assert listing == {"Test": (True, 1), "ErrW": (True, 2), "HashW": (True, 0)}
        C.shutdown()
        al.wait("reader-", "ErrW", c.serial())
        A.close(a)
        assert [i.id for i in A.list_all()] == ["ErrW", "HashW", "Test"]
        script.join()
    finally:
        for bb in (A, B, C):
            bb.shutdown()
        script.close()


# ---------------------------------------------------------------------- release 1.3.0

DATA_TS_13 = same_except(8, 24)  # 1.3 DATA_CHANGED: u32 serial, u32 size, then the time stamp
MSG_TS_13 = same_except(80, 96)  # 1.3 INTERFACE_MESSAGE: 80-byte header, then time enqueued


@pytest.mark.parametrize("dialect", ["1.3", "auto"])
def test_remote_blackboard_speaks_and_presents_bb_rw_13(dialect: str) -> None:
    # What the 1.3.0 C++ clients did in bb_rw_1.3, done through FawkesRemoteBlackBoard against
    # the recorded 1.3.0 server: every client frame must be what the C++ client sent.
    # With "auto" W probes first (the script leaves the probe unanswered, as an empty
    # blackboard would leave it undecided) and detects the dialect from its OPEN_SUCCESS.
    checks = {i: DATA_TS_13 for i in (7, 9, 11, 13, 20, 23, 32, 54)}
    checks.update({i: MSG_TS_13 for i in (26, 28, 30)})
    probe = [
        (ComponentId.BLACKBOARD, 16),
        (ComponentId.BLACKBOARD, 17),
        (ComponentId.BLACKBOARD, 0),
    ]
    script = ScriptServer(load("bb_rw_1.3"), checks, {1: probe} if dialect == "auto" else None)
    serial = serial_from_u32
    L = FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect="1.3")
    W = FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect=dialect)
    R = FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect="1.3")
    try:
        lobs = observing(L, "L")
        assert [i.uid for i in L.list_all()] == ["TestInterface::Test"]
        w: Any = W.open_for_writing("TestInterface", "Wire")
        assert W.dialect is Dialect.V1_3
        assert w.serial() == serial(3) and (w.has_writer(), w.num_readers()) == (True, 0)
        lobs.wait("created", "TestInterface", "Wire")
        wl = Recorder("W")
        wl.bbil_add_data_interface(w)
        wl.bbil_add_reader_interface(w)
        W.register_listener(wl)
        for k, flag in ((1, True), (2, False), (3, True)):
            w.test_bool, w.test_int, w.test_string, w.test_uint = flag, k, f"wire-{k}", 1000 + k
            w.write()
        w.write()  # unchanged: still a DATA_CHANGED in 1.3.0; its echo is only "refreshed"
        wait_for(lambda: len(wl.events) == 7)
        assert wl.take() == [("refreshed", "Wire"), ("changed", "Wire")] * 3 + [
            ("refreshed", "Wire")
        ]
        recorded = InterfaceListMessage.decode(load("bb_rw_1.3")[16].payload).entries[1]
        wire = {i.id: i for i in L.list_all()}["Wire"]
        assert wire.timestamp == Time(recorded.timestamp_sec, recorded.timestamp_usec)
        r: Any = R.open_for_reading("TestInterface", "Wire")
        assert r.serial() == serial(4)
        assert (r.test_bool, r.test_int, r.test_string, r.test_uint) == (True, 3, "wire-3", 1003)
        wl.wait("reader+", "Wire", serial(4))
        rl = Recorder("R")
        rl.bbil_add_data_interface(r)
        rl.bbil_add_writer_interface(r)
        R.register_listener(rl)
        for k, flag in ((4, False), (5, True)):
            w.test_bool, w.test_int, w.test_string, w.test_uint = flag, -k, f"wire-{k}", 1000 + k
            w.write()
        wait_for(lambda: len(rl.events) == 4)
        r.read()
        assert (r.test_bool, r.test_int, r.test_string, r.test_uint) == (True, -5, "wire-5", 1005)
        # a 1.3.0 reader proxy numbers its messages serial << 16 | n
        assert r.msgq_enqueue(r.SetTestIntMessage(test_int=42)) == 0x40001
        assert r.msgq_enqueue(r.SetTestStringMessage(test_string="hello")) == 0x40002
        assert r.msgq_enqueue(r.CalculateMessage(summand=17, addend=25)) == 0x40003
        wait_for(lambda: w.msgq_size() == 3)
        m1, m2, m3 = w.msgq_list()
        assert (m1.type_name(), m1.test_int, m1.id()) == ("SetTestIntMessage", 42, 0x40001)
        assert (m2.test_string, m3.summand, m3.addend, m3.hops()) == ("hello", 17, 25, 1)
        w.msgq_flush()
        w.test_int, w.test_string, w.result = 42, "hello", 42
        w.write()
        wait_for(lambda: ("changed", "Wire") in rl.events[4:])
        r.read()
        assert (r.test_int, r.test_string, r.result) == (42, "hello", 42)
        R.close(r)
        wl.wait("reader-", "Wire", serial(4))
        r2: Any = R.open_for_reading("TestInterface", "Wire")
        assert r2.serial() == serial(5)
        r2l = Recorder("R2")
        r2l.bbil_add_writer_interface(r2)
        R.register_listener(r2l)
        W.close(w)
        r2l.wait("writer-", "Wire", serial(3))
        R.close(r2)
        lobs.wait("destroyed", "TestInterface", "Wire")
        r3: Any = R.open_for_reading("TestInterface", "Wire2")
        assert (r3.serial(), r3.has_writer(), r3.num_readers()) == (serial(6), False, 1)
        r3l = Recorder("R3")
        r3l.bbil_add_writer_interface(r3)
        r3l.bbil_add_data_interface(r3)
        R.register_listener(r3l)
        w2: Any = W.open_for_writing("TestInterface", "Wire2")
        assert w2.serial() == serial(7)
        r3l.wait("writer+", "Wire2", serial(7))
        w2.test_int = 7
        w2.write()
        r3l.wait("changed", "Wire2")
        r3.read()
        assert r3.test_int == 7
        W.close(w2)
        r3l.wait("writer-", "Wire2", serial(7))
        R.close(r3)
        lobs.wait("destroyed", "TestInterface", "Wire2")
        assert [i.uid for i in L.list_all()] == ["TestInterface::Test"]
        script.join()
    finally:
        for bb in (L, W, R):
            bb.shutdown()
        script.close()


def test_remote_blackboard_speaks_and_presents_bb_errors_13() -> None:
    # The bb_errors steps of the 1.3.0 C++ clients, through FawkesRemoteBlackBoard against
    # the recorded 1.3.0 server (the failures, the upstream leak as a client sees it).
    checks = {9: OPEN_HASH, 11: OPEN_HASH, 13: OPEN_HASH, 16: OPEN_HASH}
    script = ScriptServer(load("bb_errors_1.3"), checks)
    serial = serial_from_u32
    A = FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect="1.3")
    B = FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect="1.3")
    C = FawkesRemoteBlackBoard("127.0.0.1", script.port, dialect="1.3")
    try:
        with pytest.raises(WriterActiveError):
            A.open_for_writing("TestInterface", "Test")
        a: Any = A.open_for_writing("TestInterface", "ErrW")
        assert a.serial() == serial(3)
        al = Recorder("A")
        al.bbil_add_reader_interface(a)
        A.register_listener(al)
        with pytest.raises(WriterActiveError):
            B.open_for_writing("TestInterface", "ErrW")
        with pytest.raises(InterfaceNotFoundError):
            C.open_for_reading(NoSuchInterface, "x")
        with pytest.raises(InterfaceNotFoundError):
            C.open_for_writing(NoSuchInterface, "y")
        with pytest.raises(InterfaceVersionMismatchError):
            C.open_for_reading(TEST_V2, "ErrW")
        al.wait("reader+", "ErrW", serial(4))  # the leaked reader, as 1.3.0 numbers it
        with pytest.raises(InterfaceVersionMismatchError):
            C.open_for_writing(TEST_V2, "HashW")
        c: Any = C.open_for_reading("TestInterface", "ErrW")
        assert c.serial() == serial(6) and (c.has_writer(), c.num_readers()) == (True, 2)
        al.wait("reader+", "ErrW", serial(6))
        for i in (24, 25, 26):  # CLOSE / DATA_CHANGED of serial 0x5a5a5a5a, msgid 99
            rec = _rec("bb_errors_1.3", i)
            C.client.enqueue(rec.cid, rec.msgid, rec.payload)
        listing = {i.id: (i.has_writer, i.num_readers) for i in C.list_all()}
        assert listing == {"Test": (True, 1), "ErrW": (True, 2), "HashW": (True, 0)}
        C.shutdown()
        al.wait("reader-", "ErrW", serial(6))
        A.close(a)
        assert [i.id for i in A.list_all()] == ["ErrW", "HashW", "Test"]
        script.join()
    finally:
        for bb in (A, B, C):
            bb.shutdown()
        script.close()
