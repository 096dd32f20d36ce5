"""Messages from readers to the writer (SPEC §4)."""

from __future__ import annotations

import threading
from typing import Any

import pytest

from fawkes.clock import Time
from fawkes.errors import (
    InterfaceWriteDeniedError,
    InvalidMessageError,
    MessageAlreadyQueuedError,
    MessageEnqueueError,
    NoWritingInstanceError,
)
from fawkes.interface import MessageQueue


@pytest.fixture
def wr(bb, test_cls):
    """A writer and a reader of TestInterface::A."""
    return bb.open_for_writing(test_cls, "A"), bb.open_for_reading(test_cls, "A")


# --------------------------------------------------------------------------- enqueue


def test_enqueue_returns_ids_from_one_per_reader(bb, test_cls, wr) -> None:
    _, r1 = wr
    r2 = bb.open_for_reading(test_cls, "A")
    ids1 = [r1.msgq_enqueue(test_cls.SetTestIntMessage(test_int=i)) for i in range(3)]
    ids2 = [r2.msgq_enqueue(test_cls.SetTestIntMessage(test_int=i)) for i in range(2)]
    assert ids1 == [1, 2, 3]
    assert ids2 == [1, 2]


def test_enqueue_sets_id_sender_source_and_enqueued(wr, test_cls) -> None:
    _, r = wr
    m = test_cls.SetTestIntMessage(test_int=5)
    assert (m.id(), m.enqueued()) == (0, False)
    msgid = r.msgq_enqueue(m)
    assert m.id() == msgid == 1
    assert m.enqueued() is True
    assert m.sender_id() == r.serial()
    assert m.source_id() == r.serial()
    assert m.hops() == 0


def test_enqueue_stamps_time_enqueued(wr, test_cls) -> None:
    _, r = wr
    m = test_cls.SetTestIntMessage(test_int=5)
    assert m.time_enqueued() == Time(0, 0)
    before = Time.now_system()
    r.msgq_enqueue(m)
    after = Time.now_system()
    assert before <= m.time_enqueued() <= after


def test_enqueue_twice_raises_already_queued(bb, test_cls, wr) -> None:
    w, r = wr
    m = test_cls.SetTestIntMessage(test_int=5)
    r.msgq_enqueue(m)
    with pytest.raises(MessageAlreadyQueuedError):
        r.msgq_enqueue(m)
    other = bb.open_for_reading(test_cls, "A")
    with pytest.raises(MessageAlreadyQueuedError):
        other.msgq_enqueue(m)
    assert w.msgq_size() == 1


def test_enqueue_on_writer_raises_message_enqueue_error(wr, test_cls) -> None:
    w, _ = wr
    m = test_cls.SetTestIntMessage(test_int=5)
    with pytest.raises(MessageEnqueueError):
        w.msgq_enqueue(m)
    with pytest.raises(MessageEnqueueError):
        w.msgq_enqueue_copy(m)
    assert w.msgq_size() == 0
    assert m.enqueued() is False


def test_enqueue_message_of_other_interface_raises_invalid_message(wr, switch_cls) -> None:
    w, r = wr
    m = switch_cls.EnableSwitchMessage()
    with pytest.raises(InvalidMessageError):
        r.msgq_enqueue(m)
    assert w.msgq_size() == 0
    assert m.enqueued() is False


def test_enqueue_without_writer_raises_no_writing_instance(bb, test_cls) -> None:
    r = bb.open_for_reading(test_cls, "A")
    m = test_cls.SetTestIntMessage(test_int=5)
    with pytest.raises(NoWritingInstanceError):
        r.msgq_enqueue(m)
    assert m.enqueued() is False
    w = bb.open_for_writing(test_cls, "A")
    assert w.msgq_size() == 0
    r.msgq_enqueue(m)  # the failed attempt left the message enqueueable
    assert w.msgq_first() is m


def test_enqueue_copy_without_writer_raises_no_writing_instance(bb, test_cls) -> None:
    r = bb.open_for_reading(test_cls, "A")
    with pytest.raises(NoWritingInstanceError):
        r.msgq_enqueue_copy(test_cls.SetTestIntMessage(test_int=5))
    assert bb.open_for_writing(test_cls, "A").msgq_empty()


def test_enqueue_copy_queues_a_clone_and_writes_id(wr, test_cls) -> None:
    w, r = wr
    m = test_cls.SetTestIntMessage(test_int=5)
    msgid = r.msgq_enqueue_copy(m)
    assert msgid == 1
    assert m.id() == 1
    assert m.enqueued() is False
    queued = w.msgq_first()
    assert queued is not m
    assert type(queued) is type(m)
    assert queued.test_int == 5
    assert queued.id() == 1
    assert queued.enqueued() is True
    assert queued.sender_id() == r.serial()


def test_enqueue_copy_twice_queues_two(wr, test_cls) -> None:
    w, r = wr
    m = test_cls.SetTestIntMessage(test_int=5)
    assert r.msgq_enqueue_copy(m) == 1
    assert r.msgq_enqueue_copy(m) == 2
    assert m.id() == 2
    assert [q.id() for q in w.msgq_list()] == [1, 2]


def test_writer_receives_the_very_message_object(wr, test_cls) -> None:
    w, r = wr
    m = test_cls.CalculateMessage(summand=2, addend=3)
    r.msgq_enqueue(m)
    assert w.msgq_first() is m
    assert w.msgq_pop() is m


# --------------------------------------------------------------------------- writer side


WRITER_OPS = [
    ("msgq_size", ()),
    ("msgq_empty", ()),
    ("msgq_first", ()),
    ("msgq_first_is", None),
    ("msgq_pop", ()),
    ("msgq_remove", (1,)),
    ("msgq_flush", ()),
    ("msgq_list", ()),
]


@pytest.mark.parametrize(("op", "args"), WRITER_OPS, ids=[o for o, _ in WRITER_OPS])
def test_writer_side_ops_on_reader_raise_write_denied(wr, test_cls, op: str, args) -> None:
    w, r = wr
    r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=1))
    if args is None:
        args = (test_cls.SetTestIntMessage,)
    with pytest.raises(InterfaceWriteDeniedError):
        getattr(r, op)(*args)
    assert w.msgq_size() == 1


def test_messages_iterator_on_reader_raises_write_denied(wr) -> None:
    _, r = wr
    with pytest.raises(InterfaceWriteDeniedError):
        list(r.messages())


def test_queue_is_fifo_across_readers(bb, test_cls, wr) -> None:
    w, r1 = wr
    r2 = bb.open_for_reading(test_cls, "A")
    sent = []
    for i in range(6):
        m = test_cls.SetTestIntMessage(test_int=i)
        (r1 if i % 2 else r2).msgq_enqueue(m)
        sent.append(m)
    got = []
    while (m := w.msgq_pop()) is not None:
        got.append(m)
    assert got == sent
    assert [m.test_int for m in got] == list(range(6))


def test_msgq_size_and_empty(wr, test_cls) -> None:
    w, r = wr
    assert (w.msgq_size(), w.msgq_empty()) == (0, True)
    r.msgq_enqueue(test_cls.SetTestIntMessage())
    r.msgq_enqueue(test_cls.SetTestIntMessage())
    assert (w.msgq_size(), w.msgq_empty()) == (2, False)


def test_msgq_first_peeks_and_none_when_empty(wr, test_cls) -> None:
    w, r = wr
    assert w.msgq_first() is None
    a = test_cls.SetTestIntMessage(test_int=1)
    r.msgq_enqueue(a)
    r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=2))
    assert w.msgq_first() is a
    assert w.msgq_first() is a
    assert w.msgq_size() == 2


def test_msgq_first_is_checks_class_of_first(wr, test_cls) -> None:
    w, r = wr
    assert w.msgq_first_is(test_cls.SetTestIntMessage) is False
    r.msgq_enqueue(test_cls.CalculateMessage(summand=1, addend=2))
    r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=2))
    assert w.msgq_first_is(test_cls.CalculateMessage) is True
    assert w.msgq_first_is(test_cls.SetTestIntMessage) is False
    w.msgq_pop()
    assert w.msgq_first_is(test_cls.SetTestIntMessage) is True


def test_msgq_pop_returns_message_and_none_when_empty(wr, test_cls) -> None:
    w, r = wr
    assert w.msgq_pop() is None
    a = test_cls.SetTestIntMessage(test_int=1)
    b = test_cls.SetTestIntMessage(test_int=2)
    r.msgq_enqueue(a)
    r.msgq_enqueue(b)
    assert w.msgq_pop() is a
    assert w.msgq_pop() is b
    assert w.msgq_pop() is None
    assert w.msgq_empty()


def test_msgq_remove_by_message(wr, test_cls) -> None:
    w, r = wr
    a, b, c = (test_cls.SetTestIntMessage(test_int=i) for i in range(3))
    for m in (a, b, c):
        r.msgq_enqueue(m)
    assert w.msgq_remove(b) is True
    assert w.msgq_remove(b) is False
    assert w.msgq_list() == [a, c]


def test_msgq_remove_by_id(wr, test_cls) -> None:
    w, r = wr
    a, b = test_cls.SetTestIntMessage(test_int=1), test_cls.SetTestIntMessage(test_int=2)
    r.msgq_enqueue(a)
    r.msgq_enqueue(b)
    assert w.msgq_remove(a.id()) is True
    assert w.msgq_remove(99) is False
    assert w.msgq_list() == [b]


def test_msgq_remove_not_queued_message_is_false(wr, test_cls) -> None:
    w, r = wr
    r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=1))
    assert w.msgq_remove(test_cls.SetTestIntMessage(test_int=1)) is False
    assert w.msgq_size() == 1


def test_msgq_flush_empties_queue(wr, test_cls) -> None:
    w, r = wr
    for i in range(3):
        r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=i))
    w.msgq_flush()
    assert w.msgq_empty() and w.msgq_size() == 0
    assert w.msgq_pop() is None
    r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=9))
    assert w.msgq_size() == 1


def test_msgq_list_is_fifo_snapshot(wr, test_cls) -> None:
    w, r = wr
    a, b = test_cls.SetTestIntMessage(test_int=1), test_cls.SetTestIntMessage(test_int=2)
    r.msgq_enqueue(a)
    r.msgq_enqueue(b)
    snap = w.msgq_list()
    assert snap == [a, b]
    snap.clear()
    c = test_cls.SetTestIntMessage(test_int=3)
    r.msgq_enqueue(c)
    assert w.msgq_size() == 3
    assert w.msgq_list() == [a, b, c]


def test_messages_iterator_pops_as_it_goes(wr, test_cls) -> None:
    w, r = wr
    sent = [test_cls.SetTestIntMessage(test_int=i) for i in range(3)]
    for m in sent:
        r.msgq_enqueue(m)
    it = iter(w.messages())
    assert next(it) is sent[0]
    assert w.msgq_size() == 2
    assert list(it) == sent[1:]
    assert w.msgq_empty()
    assert list(w.messages()) == []


def test_queued_message_values_visible_to_writer(wr, test_cls) -> None:
    w, r = wr
    r.msgq_enqueue(test_cls.CalculateMessage(summand=2, addend=40))
    r.msgq_enqueue(test_cls.SetTestStringMessage(test_string="hi"))
    calc, setstr = w.msgq_list()
    assert (calc.summand, calc.addend) == (2, 40)
    assert setstr.test_string == "hi"


# --------------------------------------------------------------------------- writer lifetime


def test_closing_writer_drops_pending_messages(bb, test_cls, wr) -> None:
    w, r = wr
    r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=1))
    r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=2))
    w.close()
    w2 = bb.open_for_writing(test_cls, "A")
    assert w2.msgq_empty()
    assert w2.msgq_size() == 0
    assert w2.msgq_pop() is None


def test_new_writer_starts_with_empty_queue_and_receives_new_messages(bb, test_cls, wr) -> None:
    w, r = wr
    r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=1))
    w.close()
    with pytest.raises(NoWritingInstanceError):
        r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=2))
    w2 = bb.open_for_writing(test_cls, "A")
    m = test_cls.SetTestIntMessage(test_int=3)
    assert r.msgq_enqueue(m) >= 1
    assert w2.msgq_list() == [m]


def test_a_message_racing_with_the_writers_close_is_queued_and_dropped_or_refused(
    bb, test_cls
) -> None:
    """Enqueue takes only the writer's queue lock: a close meanwhile closes the queue.

    Every enqueue either returns an id (the message was queued before the close, which
    dropped it) or raises NoWritingInstanceError; no message is left in the closed queue.
    """

    def send(r: Any, start: threading.Barrier, results: list[str]) -> None:
        start.wait()
        for i in range(1000):
            try:
                r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=i))
                results.append("queued")
            except NoWritingInstanceError:
                results.append("refused")

    for _round in range(20):
        w = bb.open_for_writing(test_cls, "race")
        readers = [bb.open_for_reading(test_cls, "race") for _ in range(3)]
        queue = w._msgq
        start = threading.Barrier(len(readers) + 1, timeout=10)
        results: list[str] = []
        threads = [
            threading.Thread(target=send, args=(r, start, results), daemon=True) for r in readers
        ]
        for t in threads:
            t.start()
        start.wait()
        w.close()
        for t in threads:
            t.join(10)
        assert not any(t.is_alive() for t in threads)
        assert len(results) == 3000
        assert queue.closed() and len(queue) == 0  # nothing stranded in the closed queue
        for r in readers:
            r.close()


def test_a_closed_queue_refuses_what_an_open_one_takes(test_cls) -> None:
    q = MessageQueue()
    m1, m2 = test_cls.SetTestIntMessage(test_int=1), test_cls.SetTestIntMessage(test_int=2)
    assert q.put(m1) and len(q) == 1 and not q.closed()
    assert q.close() == 1
    assert q.closed() and len(q) == 0
    assert not q.put(m2) and len(q) == 0
    assert q.pop() is None
