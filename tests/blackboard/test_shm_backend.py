"""Semantics of the shared-memory backend beyond the shared conformance tests: what the main
process sees of a worker, events across the boundary, errors, caps and the end of a worker.

The worker-side blackboard runs in this process here (its data still goes through the
segments and everything else through the channel); ``test_shm_process.py`` uses real
processes.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from fawkes import interfaces
from fawkes.blackboard import (
    BlackBoardInterfaceListener,
    BlackBoardInterfaceObserver,
    LocalBlackBoard,
    SharedMemoryBlackBoard,
    SharedMemoryHost,
)
from fawkes.blackboard._shm_block import FLAG_HAS_WRITER, ShmBlock, list_segments
from fawkes.errors import (
    BlackBoardOutOfMemoryError,
    InterfaceInvalidError,
    InterfaceNotFoundError,
    InterfaceVersionMismatchError,
    NoWritingInstanceError,
    SharedMemoryError,
    WriterActiveError,
)
from fawkes.interface import Interface, load_xml

from .conftest import CORPUS


def _private(type_name: str) -> type[Interface]:
    """SwitchInterface under another type name: known to no registry."""
    xml = (CORPUS / "SwitchInterface.xml").read_bytes()
    return load_xml(xml.replace(b'name="SwitchInterface"', f'name="{type_name}"'.encode()))


def _until(pred: Any, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.002)
    return bool(pred())


@pytest.fixture
def main_bb() -> Iterator[LocalBlackBoard]:
    board = LocalBlackBoard()
    yield board
    board.close_all()


@pytest.fixture
def host(main_bb: LocalBlackBoard, tmp_path: Path) -> Iterator[SharedMemoryHost]:
    before = set(list_segments(os.getpid()))
    h = SharedMemoryHost(main_bb, tmp_path / "rt", max_instances=8)
    yield h
    h.close()
    assert set(list_segments(os.getpid())) == before


@pytest.fixture
def worker(host: SharedMemoryHost) -> Iterator[SharedMemoryBlackBoard]:
    board = SharedMemoryBlackBoard.connect(host.accept_worker("w"))
    yield board
    board.shutdown()


class Rec(BlackBoardInterfaceListener):
    def __init__(self) -> None:
        super().__init__("rec")
        self.events: list[tuple[str, Any]] = []
        self.lock = threading.Lock()

    def _note(self, kind: str, arg: Any = None) -> None:
        with self.lock:
            self.events.append((kind, arg))

    def kinds(self) -> list[str]:
        with self.lock:
            return [k for k, _ in self.events]

    def bb_interface_data_refreshed(self, iface: Any) -> None:
        self._note("refreshed")

    def bb_interface_data_changed(self, iface: Any) -> None:
        self._note("changed")

    def bb_interface_message_received(self, iface: Any, msg: Any) -> bool:
        self._note("message", msg.test_int)
        return msg.test_int != 13  # veto 13

    def bb_interface_reader_added(self, iface: Any, serial: Any) -> None:
        self._note("reader_added", serial)

    def bb_interface_reader_removed(self, iface: Any, serial: Any) -> None:
        self._note("reader_removed", serial)

    def bb_interface_writer_added(self, iface: Any, serial: Any) -> None:
        self._note("writer_added", serial)

    def bb_interface_writer_removed(self, iface: Any, serial: Any) -> None:
        self._note("writer_removed", serial)


def test_main_sees_worker_instances_as_local_ones(
    worker: SharedMemoryBlackBoard, main_bb: LocalBlackBoard, test_cls: type[Interface]
) -> None:
    w: Any = worker.open_for_writing(test_cls, "A", owner="worker-writer")
    wr = worker.open_for_reading(test_cls, "A", owner="worker-reader")
    (info,) = main_bb.list_all()
    assert info.writer == "worker-writer" and info.readers == ("worker-reader",)
    assert info.mem_serial == w.mem_serial()
    # the same serials on both sides
    assert {i.serial() for i in main_bb.open_multiple_for_reading("TestInterface", "A")}
    with pytest.raises(WriterActiveError, match="worker-writer") as ei:
        main_bb.open_for_writing(test_cls, "A", owner="main")
    assert ei.value.writer == "worker-writer"
    w.test_int = 5
    w.write()
    r: Any = main_bb.open_for_reading(test_cls, "A", owner="main-reader")
    assert _until(lambda: (r.read(), r.test_int)[1] == 5)
    assert r.timestamp() == w.timestamp()  # the worker's timestamp is published as it is
    assert wr.num_readers() == 3  # asked from the main process
    assert sorted(wr.readers()) == ["MainThread", "main-reader", "worker-reader"]
    assert wr.writer() == "worker-writer"


def test_worker_cannot_open_a_second_writer_of_a_main_interface(
    worker: SharedMemoryBlackBoard, main_bb: LocalBlackBoard, test_cls: type[Interface]
) -> None:
    main_bb.open_for_writing(test_cls, "A", owner="main-writer")
    with pytest.raises(WriterActiveError, match="main-writer") as ei:
        worker.open_for_writing(test_cls, "A")
    assert ei.value.writer == "main-writer"
    r = worker.open_for_reading(test_cls, "A")
    assert r.has_writer() and r.writer() == "main-writer"


def test_version_mismatch_and_unknown_type(
    worker: SharedMemoryBlackBoard,
    main_bb: LocalBlackBoard,
    test_cls: type[Interface],
    test_v2_cls: type[Interface],
) -> None:
    main_bb.open_for_reading(test_cls, "A")
    with pytest.raises(InterfaceVersionMismatchError):
        worker.open_for_reading(test_v2_cls, "A")
    with pytest.raises(InterfaceNotFoundError):
        worker.open_for_reading("NoSuchInterface", "A")
    assert [i.num_readers for i in main_bb.list_all()] == [1]


def test_a_type_unknown_to_the_main_registry_travels_as_its_definition(
    worker: SharedMemoryBlackBoard, main_bb: LocalBlackBoard
) -> None:
    cls = _private("PrivateSwitchInterface")
    w: Any = worker.open_for_writing(cls, "S")
    w.enabled = True
    w.write()
    (info,) = main_bb.list_all()
    assert info.hash == cls.hash()
    r: Any = main_bb.open_for_reading("PrivateSwitchInterface", "S")
    assert type(r).hash() == cls.hash()
    assert _until(lambda: (r.read(), r.enabled)[1] is True)


def test_events_from_main_reach_worker_listeners(
    worker: SharedMemoryBlackBoard, main_bb: LocalBlackBoard, test_cls: type[Interface]
) -> None:
    wr = worker.open_for_reading(test_cls, "A")
    rec = Rec()
    for add in (
        rec.bbil_add_data_interface,
        rec.bbil_add_reader_interface,
        rec.bbil_add_writer_interface,
    ):
        add(wr)
    worker.register_listener(rec)
    mw: Any = main_bb.open_for_writing(test_cls, "A", owner="main-writer")
    mw.test_int = 1
    mw.write()
    # writes while an event is pending coalesce into it: wait for it before the next one
    assert _until(lambda: "changed" in rec.kinds())
    mw.write()  # refreshed only
    mr = main_bb.open_for_reading(test_cls, "A")
    mr.close()
    mw.close()
    want = [
        ("writer_added", mw.serial()),
        ("refreshed", None),
        ("changed", None),
        ("refreshed", None),
        ("reader_added", mr.serial()),
        ("reader_removed", mr.serial()),
        ("writer_removed", mw.serial()),
    ]
    assert _until(lambda: len(rec.events) >= len(want)), rec.events
    time.sleep(0.05)
    assert rec.events == want
    assert not wr.has_writer()


def test_messages_to_a_worker_writer_run_its_listeners_and_may_be_vetoed(
    worker: SharedMemoryBlackBoard, main_bb: LocalBlackBoard, test_cls: type[Interface]
) -> None:
    w: Any = worker.open_for_writing(test_cls, "A")
    rec = Rec()
    rec.bbil_add_message_interface(w)
    worker.register_listener(rec)
    r: Any = main_bb.open_for_reading(test_cls, "A")
    m = test_cls.SetTestIntMessage(test_int=4)  # type: ignore[attr-defined]
    assert r.msgq_enqueue(m) == 1
    assert r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=13)) == 2  # type: ignore[attr-defined]
    assert r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=6)) == 3  # type: ignore[attr-defined]
    assert _until(lambda: w.msgq_size() == 2)
    first, second = w.msgq_list()
    assert (first.test_int, first.id(), first.sender_id()) == (4, 1, r.serial())
    assert (second.test_int, second.id()) == (6, 3)
    assert first.time_enqueued() == m.time_enqueued()
    assert [a for k, a in rec.events if k == "message"] == [4, 13, 6]


def test_worker_reader_messages_and_no_writer(
    worker: SharedMemoryBlackBoard, main_bb: LocalBlackBoard, test_cls: type[Interface]
) -> None:
    wr: Any = worker.open_for_reading(test_cls, "A")
    with pytest.raises(NoWritingInstanceError):
        wr.msgq_enqueue(test_cls.SetTestIntMessage(test_int=1))  # type: ignore[attr-defined]
    mw = main_bb.open_for_writing(test_cls, "A")
    assert wr.has_writer()
    assert wr.msgq_enqueue(test_cls.SetTestIntMessage(test_int=1)) == 1  # type: ignore[attr-defined]
    assert _until(lambda: mw.msgq_size() == 1)
    msg = mw.msgq_pop()
    assert msg is not None and msg.test_int == 1 and msg.sender_id() == wr.serial()


def test_observers_hear_main_creations_once_and_own_ones_in_order(
    worker: SharedMemoryBlackBoard, main_bb: LocalBlackBoard, test_cls: type[Interface]
) -> None:
    events: list[tuple[str, str]] = []

    class Obs(BlackBoardInterfaceObserver):
        def bb_interface_created(self, t: str, i: str) -> None:
            events.append(("created", i))

        def bb_interface_destroyed(self, t: str, i: str) -> None:
            events.append(("destroyed", i))

    obs = Obs()
    obs.bbio_add_observed_create("TestInterface")
    obs.bbio_add_observed_destroy("TestInterface")
    worker.register_observer(obs)
    own = worker.open_for_reading(test_cls, "own")
    assert events == [("created", "own")]  # synchronously, as locally
    m = main_bb.open_for_reading(test_cls, "main")
    m.close()
    assert _until(lambda: len(events) == 3)  # from the main process: asynchronously
    own.close()
    assert events == [
        ("created", "own"),
        ("created", "main"),
        ("destroyed", "main"),
        ("destroyed", "own"),
    ]


def test_open_multiple_rolls_back_when_a_type_is_unknown_here(
    worker: SharedMemoryBlackBoard, main_bb: LocalBlackBoard, test_cls: type[Interface]
) -> None:
    private = _private("MainOnlySwitchInterface")
    main_bb.open_for_writing(interfaces.TestInterface, "A")
    main_bb.open_for_writing(private, "B")
    with pytest.raises(InterfaceNotFoundError):
        worker.open_multiple_for_reading("*")
    assert [i.num_readers for i in main_bb.list_all()] == [0, 0]
    opened = worker.open_multiple_for_reading("TestInterface")
    assert [i.uid() for i in opened] == ["TestInterface::A"]


def test_instance_cap_per_worker(worker: SharedMemoryBlackBoard, test_cls: type[Interface]) -> None:
    for i in range(8):
        worker.open_for_reading(test_cls, f"i{i}")
    with pytest.raises(BlackBoardOutOfMemoryError, match="cap"):
        worker.open_for_reading(test_cls, "one-too-many")
    assert worker.statistics().readers == 8


def test_worker_gone_closes_its_instances_and_unlinks_its_segments(
    host: SharedMemoryHost, main_bb: LocalBlackBoard, test_cls: type[Interface]
) -> None:
    wbb = SharedMemoryBlackBoard.connect(host.accept_worker("gone"))
    w: Any = wbb.open_for_writing(test_cls, "A", owner="ww")
    segs = host.segments("gone")
    assert len(segs) == 1 and segs[0] in list_segments(os.getpid())
    r = main_bb.open_for_reading(test_cls, "A")
    assert r.has_writer()
    host.worker_gone("gone")
    assert not r.has_writer()
    assert segs[0] not in list_segments()
    assert _until(lambda: not wbb.is_alive())
    with pytest.raises(InterfaceInvalidError):
        w.write()
    wbb.shutdown()  # closing after the host went away is quiet
    host.worker_gone("gone")  # idempotent


def test_has_writer_reads_the_header_flag(
    worker: SharedMemoryBlackBoard, main_bb: LocalBlackBoard, test_cls: type[Interface]
) -> None:
    wr = worker.open_for_reading(test_cls, "A")
    (seg,) = [s for s in list_segments(os.getpid())]
    block = ShmBlock.attach(seg)
    try:
        assert not block.flags & FLAG_HAS_WRITER
        mw = main_bb.open_for_writing(test_cls, "A")
        assert block.flags & FLAG_HAS_WRITER and wr.has_writer()
        mw.close()
        assert not block.flags & FLAG_HAS_WRITER and not wr.has_writer()
    finally:
        block.close()


def test_worker_name_and_address_checks(host: SharedMemoryHost) -> None:
    with pytest.raises(ValueError, match="invalid worker name"):
        host.accept_worker("../x")
    addr = host.accept_worker("dup")
    with pytest.raises(ValueError, match="connected already"):
        host.accept_worker("dup")
    path = addr.rpartition("#")[0]
    with pytest.raises(SharedMemoryError, match="refused"):
        SharedMemoryBlackBoard.connect(f"{path}#wrong-token")
    host.worker_gone("dup")


def test_writes_while_an_event_is_pending_coalesce_but_the_last_one_arrives(
    worker: SharedMemoryBlackBoard, main_bb: LocalBlackBoard, test_cls: type[Interface]
) -> None:
    """Each side posts at most one data event per block in flight; none is lost."""
    w: Any = worker.open_for_writing(test_cls, "A")
    r: Any = main_bb.open_for_reading(test_cls, "A")
    seen: list[int] = []

    class L(BlackBoardInterfaceListener):
        def bb_interface_data_refreshed(self, iface: Any) -> None:
            r.read()
            seen.append(r.test_int)

    lst = L("main")
    lst.bbil_add_data_interface(r)
    main_bb.register_listener(lst)
    for i in range(1, 2001):
        w.test_int = i
        w.write()
    assert _until(lambda: seen and seen[-1] == 2000)
    assert seen == sorted(seen)  # in order, possibly fewer than 2000
    mw: Any = main_bb.open_for_writing(test_cls, "B")
    wr: Any = worker.open_for_reading(test_cls, "B")
    got: list[int] = []

    class W(BlackBoardInterfaceListener):
        def bb_interface_data_changed(self, iface: Any) -> None:
            wr.read()
            got.append(wr.test_int)

    wl = W("worker")
    wl.bbil_add_data_interface(wr)
    worker.register_listener(wl)
    for i in range(1, 501):
        mw.test_int = i
        mw.write()
    assert _until(lambda: got and got[-1] == 500)
    assert got == sorted(got)
    main_bb.unregister_listener(lst)


def test_two_workers_sharing_an_interface_do_not_deadlock(
    host: SharedMemoryHost, main_bb: LocalBlackBoard, test_cls: type[Interface]
) -> None:
    """One worker writes while another opens and closes readers of the same interface.

    Publishing a write runs the other worker's watch listener, and closing a reader fires
    events to the writer's; neither may hold its slot lock while the other runs.
    """
    a = SharedMemoryBlackBoard.connect(host.accept_worker("a"))
    b = SharedMemoryBlackBoard.connect(host.accept_worker("b"))
    try:
        w: Any = a.open_for_writing(test_cls, "X", owner="a-writer")
        ra = a.open_for_reading(test_cls, "Y", owner="a-reader")
        wb: Any = b.open_for_writing(test_cls, "Y", owner="b-writer")
        stop = time.monotonic() + 2.0
        errors: list[BaseException] = []

        def churn() -> None:
            try:
                k = 0
                while time.monotonic() < stop and k < 100_000:
                    k += 1
                    r = b.open_for_reading(test_cls, "X", owner="b-reader")
                    wb.test_int = k
                    wb.write()
                    r.close()
            except BaseException as exc:  # reported below
                errors.append(exc)

        t = threading.Thread(target=churn, daemon=True)
        t.start()
        i = 0
        while time.monotonic() < stop and i < 1_000_000:
            i += 1
            w.test_int = i
            w.write()
            ra.read()
        t.join(20)
        assert not t.is_alive(), "deadlock: the churning worker never finished"
        assert errors == []
        r = main_bb.open_for_reading(test_cls, "X")
        assert _until(lambda: (r.read(), r.test_int)[1] == i)
        r.close()
    finally:
        a.shutdown()
        b.shutdown()


def test_a_worker_write_is_in_the_segment_under_the_seqlock_when_write_returns(
    worker: SharedMemoryBlackBoard, test_cls: type[Interface]
) -> None:
    w: Any = worker.open_for_writing(test_cls, "Seq", owner="worker-writer")
    local: Any = worker.open_for_reading(test_cls, "Seq", owner="worker-reader")
    block = w._m.store.block  # the segment the main process and other workers read
    for i in range(1, 6):
        before = block.generation()
        w.test_int = i
        w.write()
        # one seqlock section per write, closed (even) again before write() returned
        assert block.generation() == before + 2 and block.generation() % 2 == 0
        assert block.snapshot() == w.to_bytes()
        local.read()  # a reader in the worker sees the write at once (the private mirror)
        assert local.test_int == i
    w.close()
    # with its writer gone the record reads the segment again (the refreshing guard)
    local.read()
    assert local.test_int == 5
