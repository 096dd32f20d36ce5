"""The shared-memory blackboard across real processes: a worker spawned as a fresh
interpreter (never forked) connects to a host over the main process's LocalBlackBoard."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from fawkes import interfaces
from fawkes.blackboard import BlackBoardInterfaceListener, LocalBlackBoard
from fawkes.blackboard._shm_block import list_segments
from fawkes.blackboard._shm_host import SharedMemoryHost

Position3DInterface = interfaces.Position3DInterface
TIface = interfaces.TestInterface

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.multiprocess


def _spawn(call: str) -> subprocess.Popen[str]:
    code = (
        f"import sys; sys.path.insert(0, {str(ROOT)!r}); "
        f"from tests.blackboard._shm_child import {call.split('(')[0]}; {call}"
    )
    return subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _finish(proc: subprocess.Popen[str], kill: bool = False) -> tuple[str, str]:
    if kill and proc.poll() is None:
        proc.kill()
    out, err = proc.communicate(timeout=30)
    return out, err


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
    h = SharedMemoryHost(main_bb, tmp_path / "rt")
    yield h
    h.close()
    assert set(list_segments(os.getpid())) == before, "leaked shared-memory segments"
    assert list((tmp_path / "rt").glob("*.sock")) == []


class _Counter(BlackBoardInterfaceListener):
    def __init__(self) -> None:
        super().__init__("counter")
        self.changed = 0
        self.writers: list[str] = []

    def bb_interface_data_changed(self, iface: Any) -> None:
        self.changed += 1

    def bb_interface_writer_added(self, iface: Any, serial: Any) -> None:
        self.writers.append("added")

    def bb_interface_writer_removed(self, iface: Any, serial: Any) -> None:
        self.writers.append("removed")


def test_main_reader_never_sees_a_torn_block_from_a_worker_writing_at_full_speed(
    host: SharedMemoryHost, main_bb: LocalBlackBoard
) -> None:
    r = main_bb.open_for_reading(Position3DInterface, "Pose", owner="main-reader")
    counter = _Counter()
    counter.bbil_add_data_interface(r)
    counter.bbil_add_writer_interface(r)
    main_bb.register_listener(counter)
    proc = _spawn(f"write_pose({host.accept_worker('w')!r}, 3.0, 2_000_000)")
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "open"
        assert r.has_writer() and r.writer() == "pose-writer"
        seen: set[int] = set()
        reads = 0
        deadline = time.monotonic() + 2.5
        while time.monotonic() < deadline and reads < 500_000 and len(seen) < 5000:
            r.read()
            values = {*r.rotation, *r.translation, *r.covariance}
            assert len(values) == 1, f"torn block: {len(values)} distinct values"
            seen.add(r.visibility_history)
            reads += 1
            if reads % 8 == 0:
                time.sleep(0)  # let the host's channel thread publish (one GIL here)
        out, err = _finish(proc)
    finally:
        _finish(proc, kill=True) if proc.returncode is None else None
    assert proc.returncode == 0, err
    assert err == ""
    assert "wrote" in out
    assert len(seen) > 20, "few writes arrived: the check proved nothing"
    assert counter.changed > 20  # main-process listeners hear the worker's writes
    assert _until(lambda: not r.has_writer())
    assert counter.writers == ["added", "removed"]
    main_bb.unregister_listener(counter)


def test_worker_reader_never_sees_a_torn_block_written_in_the_main_process(
    host: SharedMemoryHost, main_bb: LocalBlackBoard
) -> None:
    w = main_bb.open_for_writing(Position3DInterface, "Pose", owner="main-writer")
    proc = _spawn(f"read_pose({host.accept_worker('w')!r}, 2.0)")
    stop = threading.Event()

    def write() -> None:
        n = 0
        while not stop.is_set() and n < 5_000_000:
            n += 1
            v = float(n) * 1.5
            w.rotation = (v,) * 4
            w.translation = (v,) * 3
            w.covariance = (v,) * 36
            w.visibility_history = n
            w.write()
            if n % 64 == 0:
                time.sleep(0)

    t = threading.Thread(target=write, daemon=True)
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "open"
        t.start()
        out, err = _finish(proc)
    finally:
        stop.set()
        t.join(10)
        if proc.returncode is None:
            _finish(proc, kill=True)
    assert proc.returncode == 0, err
    seen, torn = (int(x) for x in out.split()[-3::2])
    assert torn == 0
    assert seen > 20, out


def test_messages_both_ways_and_worker_data_reaches_main(
    host: SharedMemoryHost, main_bb: LocalBlackBoard
) -> None:
    main_w = main_bb.open_for_writing(TIface, "main", owner="main-writer")
    proc = _spawn(f"echo({host.accept_worker('echo')!r})")
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "open"
        r = main_bb.open_for_reading(TIface, "echo", owner="main-reader")
        assert r.writer() == "echo" and r.has_writer()
        info = {i.uid: i for i in main_bb.list_all()}
        assert info["TestInterface::main"].readers == ("echo-reader",)
        sent = TIface.SetTestIntMessage(test_int=17)
        msgid = r.msgq_enqueue(sent)
        assert msgid == 1
        assert _until(lambda: (r.read(), r.test_int)[1] == 17)
        assert r.test_string == sent.sender_thread_name()  # travels along
        r.msgq_enqueue(TIface.SetTestIntMessage(test_int=99))
        assert _until(lambda: main_w.msgq_size() == 1)
        msg = main_w.msgq_pop()
        assert msg is not None and msg.test_int == 1234 and msg.id() == 1
        senders = {i.serial() for i in main_bb.open_multiple_for_reading("TestInterface", "main")}
        assert msg.sender_id() not in senders  # the worker's reader, not one of ours
    finally:
        _finish(proc, kill=True)
    assert _until(lambda: not r.has_writer())
    assert _until(lambda: host.workers() == [])


def test_kill_9_of_a_worker_drops_its_writer_and_readers_and_segments(
    host: SharedMemoryHost, main_bb: LocalBlackBoard
) -> None:
    main_w = main_bb.open_for_writing(TIface, "main", owner="main-writer")
    watcher = main_bb.open_for_reading(Position3DInterface, "held", owner="watcher")
    proc = _spawn(f"hold({host.accept_worker('holder')!r})")
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "open"
        assert watcher.has_writer() and main_w.num_readers() == 1
        assert len(host.segments("holder")) == 2
        assert host.worker_pid("holder") == proc.pid
        os.kill(proc.pid, signal.SIGKILL)
        t0 = time.monotonic()
        assert _until(lambda: not watcher.has_writer())
        lost = time.monotonic() - t0
        assert _until(lambda: main_w.num_readers() == 0)
    finally:
        _finish(proc, kill=True)
    assert proc.returncode == -signal.SIGKILL
    assert lost < 5.0
    assert _until(lambda: host.workers() == [])
    assert host.segments() == []
    uids = [i.uid for i in main_bb.list_all()]
    assert uids == ["Position3DInterface::held", "TestInterface::main"]
    # and the same name can connect again (a restarted plugin)
    proc2 = _spawn(f"hold({host.accept_worker('holder')!r})")
    try:
        assert proc2.stdout is not None and proc2.stdout.readline().strip() == "open"
        assert watcher.has_writer()
    finally:
        _finish(proc2, kill=True)
    assert _until(lambda: not watcher.has_writer())


def test_a_worker_that_never_connects_leaves_nothing(
    main_bb: LocalBlackBoard, tmp_path: Path
) -> None:
    h = SharedMemoryHost(main_bb, tmp_path / "rt")
    h.accept_worker("late", timeout=0.2)
    assert _until(lambda: list((tmp_path / "rt").glob("*.sock")) == [], 5)
    from fawkes.blackboard.shm import SharedMemoryBlackBoard
    from fawkes.errors import SharedMemoryError

    with pytest.raises(SharedMemoryError, match="cannot connect"):
        SharedMemoryBlackBoard.connect(f"{tmp_path / 'rt' / 'nothing.sock'}#abc")
    with pytest.raises(SharedMemoryError, match="malformed"):
        SharedMemoryBlackBoard.connect("no-token")
    h.close()
