"""The hot paths of the Zenoh remote blackboard: data at both ends, messages at the hub.

The serving side builds each data frame from a cached header and the block; the remote side
takes a frame whose header it recognised before after one prefix compare. These tests pin
what both shortcuts must keep: the frames on the wire are exactly the documented data frames
(the writer's serial, the *changed* flag), and the receiving mirror takes only frames that
pass the full checks, copying the block unless it is its own writer's echo. The hub takes a
remote reader's message frame with a layout it checked before without decoding it again:
every message still arrives whole, and the owner and proxy checks still apply (SPEC §15,
§23 P7-P9).
"""

from __future__ import annotations

import threading
import time
import uuid
from collections.abc import Iterator
from typing import Any

import pytest
import zenoh

from fawkes.app import Application
from fawkes.blackboard import BlackBoardInterfaceListener
from fawkes.clock.clock import Clock
from fawkes.clock.time import Time
from fawkes.errors import InvalidMessageError, MessageAlreadyQueuedError, NetworkError
from fawkes.interface import Interface
from fawkes.interfaces import MotorInterface
from fawkes.interfaces import TestInterface as TI
from fawkes.net import RemoteBlackBoard
from fawkes.net._mirror import RemoteShared
from fawkes.net.frames import decode_data, encode_data, encode_message
from fawkes.net.keys import Keys
from fawkes.net.session import close_session, open_session, undeclare, zenoh_config

from ._support import endpoint, served_app, wait_until


@pytest.fixture(scope="module")
def served() -> Iterator[tuple[Application, int]]:
    app, port = served_app("datapath")
    yield app, port
    app.stop()


def _block(iface: Interface) -> bytes:
    return bytes(iface.to_bytes())


def test_served_frames_are_the_documented_data_frames(served: tuple[Application, int]) -> None:
    """Every write of a served interface goes out as ``encode_data(...)`` of its block: the
    writer's serial in the header, *changed* set exactly when values changed, and a new
    writer's serial once it replaces the old one."""
    app, port = served
    frames: list[bytes] = []
    lock = threading.Lock()

    def on_frame(sample: zenoh.Sample) -> None:
        with lock:
            frames.append(sample.payload.to_bytes())

    def taken() -> list[bytes]:
        with lock:
            return list(frames)

    key = Keys("datapath").iface("data", "TestInterface", "Frames")
    watcher = open_session(zenoh_config(mode="client", connect=[endpoint(port)]))
    sub = watcher.declare_subscriber(key, on_frame)
    w = app.blackboard.open_for_writing(TI, "Frames", owner="writer")
    try:
        with RemoteBlackBoard(endpoint(port), "datapath", timeout=3.0, local_link=False) as bb:
            r = bb.open_for_reading(TI, "Frames", owner="remote-reader")
            expected: list[bytes] = []

            def write_and_expect(writer: Any, changed: bool) -> None:
                n = len(expected)
                writer.write()
                expected.append(
                    encode_data("TestInterface", "Frames", TI.hash(), writer.serial(),
                                _block(writer), changed)
                )  # fmt: skip
                assert wait_until(lambda: len(taken()) >= n + 1)

            # the subscription reaches the hub: wait for a frame of a first write
            w.test_int = 1

            def written() -> bool:
                w.write()
                return bool(taken())

            assert wait_until(written)
            for _ in range(50):  # until the warm-up's frames stopped arriving (bounded)
                n = len(taken())
                time.sleep(0.05)
                if len(taken()) == n:
                    break
            with lock:
                frames.clear()
            w.test_int = 2
            write_and_expect(w, True)
            write_and_expect(w, False)  # the same values, a new timestamp
            w.test_string = "x"
            write_and_expect(w, True)
            w.close()
            w2: Any = app.blackboard.open_for_writing(TI, "Frames", owner="writer2")
            w2.test_int = 3
            write_and_expect(w2, True)
            write_and_expect(w2, False)
            got = taken()
            assert got == expected
            flags = [decode_data(f).changed for f in got]
            assert flags == [True, False, True, True, False]
            assert decode_data(got[-1]).serial == w2.serial() != decode_data(got[0]).serial

            def seen() -> bool:
                r.read()
                return bool(r.test_int == 3)

            assert wait_until(seen)
            w2.close()
    finally:
        if w.is_valid():
            w.close()
        undeclare(sub)
        close_session(watcher)


class _Counting(BlackBoardInterfaceListener):
    def __init__(self) -> None:
        super().__init__("counting")
        self.events: list[str] = []

    def bb_interface_data_refreshed(self, iface: Interface) -> None:
        self.events.append("refreshed")

    def bb_interface_data_changed(self, iface: Interface) -> None:
        self.events.append("changed")


def _mirror() -> tuple[RemoteShared, _Counting]:
    m = RemoteShared(TI, "M", Clock(), None, lambda iface: None)  # type: ignore[arg-type]
    rec = _Counting()
    m.data_listeners = ((rec, None),)  # type: ignore[assignment]
    return m, rec


def _frame(block: bytes, serial: uuid.UUID, changed: bool = True, **kw: Any) -> bytes:
    type_name = kw.get("type_name", "TestInterface")
    ident = kw.get("ident", "M")
    hash_ = kw.get("hash_", TI.hash())
    return encode_data(type_name, ident, hash_, serial, block, changed)


def test_mirror_fast_path_takes_only_checked_frames() -> None:
    """The first frame and every frame with a header not seen last go through the full
    check; a frame of the right size never passes on its size alone, before or after a
    good frame; a good frame's header lets the next ones through with their own flag."""
    m, rec = _mirror()
    size = TI.data_size()
    serial = uuid.UUID(int=7)
    good = bytes(range(256)) * (size // 256) + bytes(size % 256)
    frame = _frame(good, serial)
    garbage = bytes(len(frame))  # the right length, nothing else right
    with pytest.raises(NetworkError):
        m.on_payload(garbage)
    assert bytes(m.data) == bytes(size) and rec.events == []
    m.on_payload(frame)
    assert bytes(m.data) == good and rec.events == ["refreshed", "changed"]
    for bad in (
        garbage,
        _frame(bytes(size), serial, hash_=bytes(16)),  # wrong hash
        _frame(bytes(size), serial, ident="N"),  # another interface of the same size
        frame[:-1],
        frame + b"\x00",
    ):
        with pytest.raises(NetworkError):
            m.on_payload(bad)
    assert bytes(m.data) == good and rec.events == ["refreshed", "changed"]
    # The same header, new values: taken; the other flag and another writer: taken too.
    second = bytes(reversed(good))
    m.on_payload(_frame(second, serial))
    assert bytes(m.data) == second
    m.on_payload(_frame(good, serial, changed=False))
    assert bytes(m.data) == good
    other = uuid.UUID(int=8)
    m.on_payload(_frame(second, other))
    assert bytes(m.data) == second
    assert rec.events == ["refreshed", "changed"] * 2 + ["refreshed"] + ["refreshed", "changed"]


def test_mirror_keeps_its_own_writers_echo_out_of_the_block() -> None:
    """A frame naming this client's writer (its own write coming back) fires the listeners
    but does not overwrite the mirror, on the first frame and on the fast path alike."""
    m, rec = _mirror()
    size = TI.data_size()
    mine = uuid.UUID(int=9)
    m.writer_serial = mine.bytes
    m.data[:] = b"\x01" * size
    m.on_payload(_frame(bytes(size), mine))
    m.on_payload(_frame(bytes(size), mine))
    assert bytes(m.data) == b"\x01" * size
    assert rec.events == ["refreshed", "changed"] * 2
    m.on_payload(_frame(bytes(size), uuid.UUID(int=10)))  # somebody else's write
    assert bytes(m.data) == bytes(size)


# ====================================================================== messages


def test_repeated_messages_of_a_reader_arrive_whole_and_in_order(
    served: tuple[Application, int],
) -> None:
    """A reader's frames after the first of a layout take the hub's message route: each
    message still arrives with its own id, values, type, hops, sender and thread, in order,
    interleaved types and threads included."""
    app, port = served
    w: Any = app.blackboard.open_for_writing(TI, "Msgs", owner="writer")
    with RemoteBlackBoard(endpoint(port), "datapath", timeout=3.0, local_link=False) as bb:
        r: Any = bb.open_for_reading(TI, "Msgs", owner="reader")
        sent: list[tuple[type, int, int]] = []

        def send(i: int) -> None:
            msg = (
                TI.SetTestIntMessage(test_int=i)
                if i % 3
                else TI.CalculateMessage(summand=i, addend=-i)
            )
            sent.append((type(msg), r.msgq_enqueue(msg), i))

        for i in range(1, 31):
            send(i)
        t = threading.Thread(target=lambda: [send(i) for i in range(31, 41)])
        t.fawkes_thread_name = "other"  # type: ignore[attr-defined] - what fawkes threads carry
        t.start()
        t.join(10.0)
        assert wait_until(lambda: w.msgq_size() == 40)
        got = w.msgq_list()
        assert [(type(m), m.id()) for m in got] == [(c, n) for c, n, _ in sent]
        for m, (_, _, i) in zip(got, sent, strict=True):
            if isinstance(m, TI.SetTestIntMessage):
                assert m.test_int == i
            else:
                assert (m.summand, m.addend) == (i, -i)
            assert m.hops() == 1 and m.sender_id() == r.serial() == m.source_id()
        threads = [m.sender_thread_name() for m in got]
        assert threads == ["Unknown"] * 30 + ["other"] * 10
        w.msgq_flush()
    w.close()


def test_remote_readers_send_the_documented_message_frames(
    served: tuple[Application, int],
) -> None:
    """A remote reader's message frames (built from cached parts) are exactly
    ``encode_message`` of the message: for each type, each reader, each sending thread."""
    app, port = served
    hub = app.network
    assert hub is not None
    key = Keys("datapath").iface("msg", "TestInterface", "Sent")
    frames: list[bytes] = []
    lock = threading.Lock()

    def on_frame(sample: zenoh.Sample) -> None:
        with lock:
            frames.append(sample.payload.to_bytes())

    w: Any = app.blackboard.open_for_writing(TI, "Sent", owner="writer")
    tap = hub.session.declare_subscriber(key, on_frame)
    try:
        with RemoteBlackBoard(endpoint(port), "datapath", timeout=3.0, local_link=False) as bb:
            readers: list[Any] = [bb.open_for_reading(TI, "Sent", owner=f"r{i}") for i in (1, 2)]
            sent: list[tuple[Any, Any]] = []

            def send(r: Any, msg: Any) -> None:
                r.msgq_enqueue(msg)
                sent.append((r, msg))

            for i in range(3):
                for r in readers:
                    send(r, TI.SetTestIntMessage(test_int=i))
                    send(r, TI.CalculateMessage(summand=i, addend=1))
            t = threading.Thread(target=lambda: send(readers[0], TI.SetTestIntMessage()))
            t.fawkes_thread_name = "other"  # type: ignore[attr-defined] - as fawkes threads
            t.start()
            t.join(10.0)
            assert wait_until(lambda: len(frames) == len(sent) and w.msgq_size() == len(sent))
            expected = [
                encode_message(
                    "TestInterface",
                    "Sent",
                    TI.hash(),
                    type(m).__name__,
                    r.serial(),
                    r.serial(),
                    r.serial(),
                    m.id(),
                    0,
                    m.sender_thread_name(),
                    m.to_bytes(),
                )
                for r, m in sent
            ]
            with lock:
                assert frames == expected
            assert sent[-1][1].sender_thread_name() == "other"
            w.msgq_flush()
    finally:
        undeclare(tap)
        w.close()


def test_a_learnt_message_layout_is_still_checked(served: tuple[Application, int]) -> None:
    """The exact bytes of a delivered message frame: dropped as forged from another session,
    refused once the reader closed (even from its own session), never enqueued."""
    app, port = served
    hub = app.network
    assert hub is not None
    key = Keys("datapath").iface("msg", "TestInterface", "Replay")
    frames: list[bytes] = []
    w: Any = app.blackboard.open_for_writing(TI, "Replay", owner="writer")
    # the hub's network session, where the clients' frames arrive
    tap = hub.session.declare_subscriber(key, lambda s: frames.append(s.payload.to_bytes()))
    other = open_session(zenoh_config(mode="client", connect=[endpoint(port)]))
    try:
        with RemoteBlackBoard(endpoint(port), "datapath", timeout=3.0, local_link=False) as bb:
            r: Any = bb.open_for_reading(TI, "Replay", owner="reader")
            for i in (1, 2):  # the second one takes the learnt route
                r.msgq_enqueue(TI.SetTestIntMessage(test_int=i))
            assert wait_until(lambda: w.msgq_size() == 2 and len(frames) == 2)
            w.msgq_flush()
            stats = hub.statistics
            forged, errors = stats()["forged"], stats()["errors"]
            other.put(key, frames[1])  # not the reader's session
            assert wait_until(lambda: stats()["forged"] == forged + 1)
            mirror = bb._mirrors["TestInterface::Replay"]
            source = mirror.msg_source
            bb.session.put(key, frames[1], source_info=source)  # its owner: taken again
            assert wait_until(lambda: w.msgq_size() == 1)
            w.msgq_flush()
            bb.close(r)
            bb.session.put(key, frames[1], source_info=source)  # the reader is gone
            assert wait_until(lambda: stats()["errors"] == errors + 1)
            time.sleep(0.05)
            assert w.msgq_size() == 0
    finally:
        undeclare(tap)
        close_session(other)
        w.close()


# ====================================================================== the sample fast path


def test_forged_data_frames_are_dropped_once_the_hub_is_known(
    served: tuple[Application, int],
) -> None:
    """After the hub's frames taught the mirror its header and the hub's id, a frame with
    that very header (the writer's serial, the same flag) from another session, with no
    source or with its own, is dropped and counted: no block change, no listener call."""
    app, _port = served
    hub = app.network
    assert hub is not None
    w: Any = app.blackboard.open_for_writing(TI, "Forge", owner="writer")
    key = Keys("datapath").iface("data", "TestInterface", "Forge")
    # the local endpoint: a trusted session, without the network session's access control
    local = hub.endpoints[0]
    forger = open_session(zenoh_config(mode="client", connect=[local]))
    pub = forger.declare_publisher(key)
    try:
        with RemoteBlackBoard(local, "datapath", timeout=3.0, local_link=False) as bb:
            r: Any = bb.open_for_reading(TI, "Forge", owner="reader")
            rec = _Counting()
            rec.bbil_add_data_interface(r)
            bb.register_listener(rec)
            w.test_int = 1

            def seen(value: int) -> bool:
                r.read()
                return bool(r.test_int == value)

            assert wait_until(lambda: (w.write(), seen(1))[1])
            assert wait_until(lambda: bb._hub.id is not None)
            time.sleep(0.05)
            events = len(rec.events)
            w.test_int = 99
            forged = encode_data("TestInterface", "Forge", TI.hash(), w.serial(), _block(w))
            w.test_int = 1
            for source in (None, zenoh.SourceInfo(pub.id, 0)):
                pub.put(forged, source_info=source)
            assert wait_until(lambda: bb.forged == 2)
            time.sleep(0.05)
            assert len(rec.events) == events and seen(1)
            w.test_int = 3
            w.write()
            assert wait_until(lambda: seen(3))
            assert bb.errors == 0
            bb.unregister_listener(rec)
    finally:
        undeclare(pub)
        close_session(forger)
        w.close()


def test_a_mirror_takes_the_received_block_and_a_writer_gets_its_own(
    served: tuple[Application, int],
) -> None:
    """Without a writer here the mirror keeps the received frame's bytes as its block (no
    copy); once this client opens the writer, the block is a writable copy again: its writes
    reach the hub and its readers, and a reader opened before sees them."""
    app, port = served
    hw: Any = app.blackboard.open_for_writing(TI, "Zero", owner="hub-writer")
    hr: Any = app.blackboard.open_for_reading(TI, "Zero", owner="hub-reader")
    with RemoteBlackBoard(endpoint(port), "datapath", timeout=3.0, local_link=False) as bb:
        r: Any = bb.open_for_reading(TI, "Zero", owner="reader")
        mirror = bb._mirrors["TestInterface::Zero"]
        hw.test_int = 4

        def seen(value: int) -> bool:
            r.read()
            return bool(r.test_int == value)

        assert wait_until(lambda: (hw.write(), seen(4))[1])
        # the first frames take the full check (a copy); the next ones the fast path
        assert wait_until(lambda: (hw.write(), isinstance(mirror.data, memoryview))[1])
        assert isinstance(mirror.data, memoryview) and mirror.data.readonly and seen(4)
        hw.close()
        rw: Any = bb.open_for_writing(TI, "Zero", owner="remote-writer")
        assert type(mirror.data) is bytearray
        for value in (5, 6):
            rw.test_int = value
            rw.write()
            assert seen(value)  # the mirror at once
            assert wait_until(lambda v=value: (hr.read(), hr.test_int)[1] == v)  # the hub
        rw.close()
    hr.close()


def test_a_mirror_block_taken_without_copy_is_replaced_by_a_copy() -> None:
    """``store`` (a link frame, an open reply) over a block that is a received frame's
    bytes puts a copy in its place; over a ``bytearray`` it copies in place."""
    m, rec = _mirror()
    size = TI.data_size()
    frame = _frame(b"\x02" * size, uuid.UUID(int=11))
    m.data = memoryview(frame)[len(frame) - size :]  # type: ignore[assignment]
    m.apply(True, uuid.UUID(int=12).bytes, memoryview(b"\x03" * size))
    assert type(m.data) is bytearray and bytes(m.data) == b"\x03" * size
    block = m.data
    m.on_payload(_frame(b"\x04" * size, uuid.UUID(int=12)))
    assert m.data is block and bytes(block) == b"\x04" * size
    assert rec.events == ["refreshed", "changed"] * 2


class _FixedTime:
    """A time source that always tells the same time."""

    def __init__(self, sec: int, usec: int) -> None:
        self.time = Time(sec, usec)

    def get_time(self) -> Time:
        return self.time


def test_remote_messages_are_stamped_numbered_and_delivered_as_separate_objects(
    served: tuple[Application, int],
) -> None:
    """A remote reader numbers and stamps each message with its own clock (a time source
    when it has one) and refuses one queued already; the hub delivers the messages of a
    learnt layout as objects of their own: changing one leaves the next untouched."""
    app, port = served
    w: Any = app.blackboard.open_for_writing(TI, "Stamped", owner="writer")
    clock = Clock()
    clock.set_time_source(_FixedTime(1234, 5678))
    with RemoteBlackBoard(
        endpoint(port), "datapath", timeout=3.0, local_link=False, clock=clock
    ) as bb:
        r: Any = bb.open_for_reading(TI, "Stamped", owner="reader")
        sent = [TI.SetTestIntMessage(test_int=i) for i in range(1, 5)]
        assert [r.msgq_enqueue(m) for m in sent] == [1, 2, 3, 4]
        assert all(m.time_enqueued() == Time(1234, 5678) for m in sent)
        assert all(m.enqueued() and m.sender_id() == r.serial() for m in sent)
        with pytest.raises(MessageAlreadyQueuedError):
            r.msgq_enqueue(sent[0])
        with pytest.raises(InvalidMessageError):
            r.msgq_enqueue(MotorInterface.AcquireControlMessage())
        assert wait_until(lambda: w.msgq_size() == 4)
        got = w.msgq_list()
        assert len({id(m) for m in got}) == 4
        got[0].test_int = 100
        assert [m.test_int for m in got] == [100, 2, 3, 4]
        assert [m.id() for m in got] == [1, 2, 3, 4]
        assert all(m.hops() == 1 and m.sender_thread_name() == "Unknown" for m in got)
        w.msgq_flush()
    w.close()
