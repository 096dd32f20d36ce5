"""Blackboard rules an earlier implementation broke (SPEC §3, §5), kept as regression tests.

Each test names its rule: type-name checks before the registry lookup, a reader's change
detection against the previous read (not its local edits), data-changed ignoring the
timestamp, and enqueueing while the writer closes.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import pytest

from fawkes.clock import Time
from fawkes.errors import NoWritingInstanceError

JOIN_SECONDS = 10.0


@pytest.fixture
def wr(bb, test_cls):
    """A writer and a reader of TestInterface::A."""
    return bb.open_for_writing(test_cls, "A"), bb.open_for_reading(test_cls, "A")


def _start(name: str, target: Callable[[], None], errors: list[BaseException]) -> threading.Thread:
    def run() -> None:
        try:
            target()
        except BaseException as e:  # reported by the test thread
            errors.append(e)

    t = threading.Thread(target=run, name=name, daemon=True)
    t.start()
    return t


def _join_all(threads: list[threading.Thread]) -> None:
    deadline = time.monotonic() + JOIN_SECONDS
    for t in threads:
        t.join(max(0.0, deadline - time.monotonic()))
    assert not [t.name for t in threads if t.is_alive()]


# --------------------------------------------------------------------------- §3 reader flags


def test_reader_changed_compares_with_previous_read_not_local_edits(wr) -> None:
    w, r = wr
    w.test_int = 5
    w.write()
    r.read()
    r.test_int = 9  # a local edit of the private copy is not what the previous read found
    r.read()
    assert r.test_int == 5
    assert r.changed() is False
    assert r.refreshed() is False


def test_reader_changed_before_first_read_compares_with_copy_at_open_not_local_edits(
    wr,
) -> None:
    _, r = wr
    r.test_int = 9
    r.read()
    assert r.test_int == 0
    assert r.changed() is False


def test_reader_refreshed_compares_with_previous_read_not_buffer_restore(wr) -> None:
    w, r = wr
    r.resize_buffers(1)
    w.set_auto_timestamping(False)
    w.set_timestamp(Time(10, 0))
    w.write()
    r.read()
    r.copy_private_to_buffer(0)
    w.set_timestamp(Time(20, 0))
    w.write()
    r.read()
    r.read_from_buffer(0)  # private copy back at Time(10); the last read saw Time(20)
    r.read()
    assert r.timestamp() == Time(20, 0)
    assert r.refreshed() is False


# --------------------------------------------------------------------------- §3 names


@pytest.mark.parametrize("bad", ["", "T" * 49, "Test-Interface", "Test Interface", "Täst", "A:B"])
def test_invalid_type_name_raises_value_error(bb, bad: str) -> None:
    with pytest.raises(ValueError):
        bb.open_for_writing(bad, "A")
    with pytest.raises(ValueError):
        bb.open_for_reading(bad, "A")
    assert bb.list_all() == []


# --------------------------------------------------------------------------- §5 data changed


def test_data_changed_ignores_timestamp_of_restored_buffer(bb, wr, listener_cls) -> None:
    w, r = wr
    w.resize_buffers(1)
    w.set_auto_timestamping(False)
    w.test_int = 5
    w.set_timestamp(Time(10, 0))
    w.write()
    w.copy_private_to_buffer(0)
    w.set_timestamp(Time(20, 0))
    w.write()
    lst = listener_cls("L")
    lst.bbil_add_data_interface(r)
    bb.register_listener(lst)
    w.read_from_buffer(0)  # same field values as published, older timestamp
    w.write()
    assert lst.log.kinds() == ["data_refreshed"]


# --------------------------------------------------------------------------- §3 thread safety


def test_enqueue_while_writer_closes_in_another_thread(bb, test_cls, listener_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    r = bb.open_for_reading(test_cls, "A")
    in_callback = threading.Event()
    closed = threading.Event()

    class Blocking(listener_cls):
        def bb_interface_message_received(self, iface, msg) -> bool:
            in_callback.set()
            closed.wait(JOIN_SECONDS)
            return True

    lst = Blocking("L")
    lst.bbil_add_message_interface(w)
    bb.register_listener(lst)
    errors: list[BaseException] = []
    t = _start("Sender", lambda: r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=1)), errors)
    try:
        assert in_callback.wait(JOIN_SECONDS)
        w.close()  # the writer goes away while the sender is between checks and queueing
    finally:
        closed.set()
        _join_all([t])
    assert all(isinstance(e, NoWritingInstanceError) for e in errors), errors
    w2 = bb.open_for_writing(test_cls, "A")
    assert w2.msgq_empty()
