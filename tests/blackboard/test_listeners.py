"""Interface listeners and observers (SPEC §5, and the listener rules of §3 and §4)."""

from __future__ import annotations

import logging
import threading

import pytest

from fawkes import blackboard
from fawkes.blackboard import (
    BBIL_FLAG_ALL,
    BBIL_FLAG_DATA,
    BBIL_FLAG_MESSAGES,
    BBIL_FLAG_READER,
    BBIL_FLAG_WRITER,
)
from fawkes.clock import Time


@pytest.fixture
def wr(bb, test_cls):
    """A writer and a reader of TestInterface::A."""
    return bb.open_for_writing(test_cls, "A"), bb.open_for_reading(test_cls, "A")


def _run_in_thread(name: str, fn) -> None:
    errors: list[BaseException] = []

    def run() -> None:
        try:
            fn()
        except BaseException as e:  # handed back to the test thread
            errors.append(e)

    t = threading.Thread(target=run, name=name)
    t.start()
    t.join(10)
    assert not t.is_alive()
    if errors:
        raise errors[0]


def test_flag_constants() -> None:
    assert (
        blackboard.BBIL_FLAG_DATA,
        blackboard.BBIL_FLAG_MESSAGES,
        blackboard.BBIL_FLAG_READER,
        blackboard.BBIL_FLAG_WRITER,
        blackboard.BBIL_FLAG_ALL,
    ) == (1, 2, 4, 8, 15)


# --------------------------------------------------------------------------- data events


def test_data_refreshed_on_every_write(bb, wr, listener_cls) -> None:
    w, r = wr
    lst = listener_cls("L")
    lst.bbil_add_data_interface(r)
    bb.register_listener(lst)
    w.test_int = 1
    w.write()
    w.write()  # no setter call: still a refresh for listeners
    w.test_int = 1
    w.write()
    refreshed = lst.log.of("data_refreshed")
    assert len(refreshed) == 3
    assert all(e.iface is r for e in refreshed)  # the listener's own registered instance


def test_data_changed_only_when_a_value_differs(bb, wr, listener_cls) -> None:
    w, r = wr
    lst = listener_cls("L")
    lst.bbil_add_data_interface(r)
    bb.register_listener(lst)
    w.test_int = 5
    w.write()
    assert lst.log.kinds() == ["data_refreshed", "data_changed"]
    lst.log.clear()
    w.test_int = 5
    w.write()
    w.write()
    assert lst.log.kinds() == ["data_refreshed", "data_refreshed"]
    lst.log.clear()
    w.test_int = 6
    w.write()
    assert lst.log.kinds() == ["data_refreshed", "data_changed"]


def test_data_changed_before_first_write_zeros_count_as_published(bb, wr, listener_cls) -> None:
    w, r = wr
    lst = listener_cls("L")
    lst.bbil_add_data_interface(r)
    bb.register_listener(lst)
    w.test_int = 0
    w.test_string = ""
    w.write()
    assert lst.log.kinds() == ["data_refreshed"]


def test_data_changed_ignores_timestamp_only_change(bb, wr, listener_cls) -> None:
    w, r = wr
    lst = listener_cls("L")
    lst.bbil_add_data_interface(r)
    bb.register_listener(lst)
    w.set_auto_timestamping(False)
    w.set_timestamp(Time(50, 0))
    w.write()
    assert lst.log.kinds() == ["data_refreshed"]


def test_data_changed_against_previous_write_not_against_reader_copy(bb, wr, listener_cls) -> None:
    w, r = wr
    lst = listener_cls("L")
    lst.bbil_add_data_interface(r)
    bb.register_listener(lst)
    w.test_int = 1
    w.write()
    w.test_int = 2
    w.write()
    w.test_int = 2
    w.write()  # r never read(); still not a change against the previous write
    assert lst.log.kinds() == ["data_refreshed", "data_changed"] * 2 + ["data_refreshed"]


def test_data_listener_runs_synchronously_in_writer_thread(bb, wr, listener_cls) -> None:
    w, r = wr
    lst = listener_cls("L")
    lst.bbil_add_data_interface(r)
    bb.register_listener(lst)
    seen_after_write: list[list[str]] = []

    def write() -> None:
        w.test_int = 3
        w.write()
        seen_after_write.append(lst.log.kinds())

    _run_in_thread("WriterThread", write)
    assert seen_after_write == [["data_refreshed", "data_changed"]]
    assert {e.thread for e in lst.log.events} == {"WriterThread"}


def test_listener_on_writers_own_instance_is_notified(bb, wr, listener_cls) -> None:
    w, _ = wr
    lst = listener_cls("L")
    lst.bbil_add_data_interface(w)
    bb.register_listener(lst)
    w.test_int = 2
    w.write()
    assert lst.log.kinds() == ["data_refreshed", "data_changed"]
    assert all(e.iface is w for e in lst.log.events)


def test_data_listener_sees_published_data_in_callback(bb, wr, listener_cls) -> None:
    w, r = wr
    values: list[int] = []

    class Reading(listener_cls):
        def bb_interface_data_changed(self, iface) -> None:
            iface.read()
            values.append(iface.test_int)

    lst = Reading("L")
    lst.bbil_add_data_interface(r)
    bb.register_listener(lst)
    w.test_int = 12
    w.write()
    assert values == [12]


def test_several_listeners_each_get_refreshed_then_changed_before_next(
    bb, wr, listener_cls, event_log
) -> None:
    w, r = wr
    for name in ("L1", "L2", "L3"):
        lst = listener_cls(name, event_log)
        lst.bbil_add_data_interface(r)
        bb.register_listener(lst)
    w.test_int = 1
    w.write()
    evs = [(e.who, e.kind) for e in event_log.events]
    assert len(evs) == 6
    for i in range(0, 6, 2):
        assert evs[i][1] == "data_refreshed"
        assert evs[i + 1] == (evs[i][0], "data_changed")
    assert {who for who, _ in evs} == {"L1", "L2", "L3"}


def test_data_listener_on_other_uid_not_notified(bb, test_cls, wr, listener_cls) -> None:
    w, _ = wr
    other = bb.open_for_reading(test_cls, "B")
    lst = listener_cls("L")
    lst.bbil_add_data_interface(other)
    bb.register_listener(lst)
    w.test_int = 1
    w.write()
    assert lst.log.events == []


# --------------------------------------------------------------------------- reader/writer events


def test_reader_added_and_removed_with_serial(bb, test_cls, wr, listener_cls) -> None:
    w, _ = wr
    lst = listener_cls("L")
    lst.bbil_add_reader_interface(w)
    bb.register_listener(lst)
    r2 = bb.open_for_reading(test_cls, "A")
    serial = r2.serial()
    r2.close()
    assert lst.log.kinds() == ["reader_added", "reader_removed"]
    for e in lst.log.events:
        assert e.iface is w
        assert e.arg == serial


def test_writer_added_and_removed_with_serial(bb, test_cls, listener_cls) -> None:
    r = bb.open_for_reading(test_cls, "A")
    lst = listener_cls("L")
    lst.bbil_add_writer_interface(r)
    bb.register_listener(lst)
    w = bb.open_for_writing(test_cls, "A")
    serial = w.serial()
    w.close()
    assert lst.log.kinds() == ["writer_added", "writer_removed"]
    for e in lst.log.events:
        assert e.iface is r
        assert e.arg == serial


def test_reader_events_not_reported_for_writer_or_other_uid(bb, test_cls, listener_cls) -> None:
    r = bb.open_for_reading(test_cls, "A")
    lst = listener_cls("L")
    lst.bbil_add_reader_interface(r)
    bb.register_listener(lst)
    bb.open_for_writing(test_cls, "A").close()
    bb.open_for_reading(test_cls, "B").close()
    assert lst.log.events == []


# --------------------------------------------------------------------------- message events


def test_message_received_with_listeners_writer_and_the_message(
    bb, test_cls, wr, listener_cls
) -> None:
    w, r = wr
    lst = listener_cls("L")
    lst.bbil_add_message_interface(w)
    bb.register_listener(lst)
    m = test_cls.SetTestIntMessage(test_int=4)
    msgid = r.msgq_enqueue(m)
    [ev] = lst.log.events
    assert ev.kind == "message_received"
    assert ev.iface is w
    assert ev.arg is m
    assert w.msgq_list() == [m]
    assert msgid == m.id() == 1


def test_add_message_interface_on_reader_raises_value_error(wr, listener_cls) -> None:
    _, r = wr
    lst = listener_cls("L")
    with pytest.raises(ValueError):
        lst.bbil_add_message_interface(r)


def test_message_listener_veto_keeps_message_out_of_queue(bb, test_cls, wr, listener_cls) -> None:
    w, r = wr
    lst = listener_cls("L", accept=False)
    lst.bbil_add_message_interface(w)
    bb.register_listener(lst)
    m = test_cls.SetTestIntMessage(test_int=4)
    msgid = r.msgq_enqueue(m)
    assert msgid == 1
    assert w.msgq_empty()
    assert lst.log.kinds() == ["message_received"]
    assert r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=5)) == 2


def test_message_listeners_run_in_registration_order(
    bb, test_cls, wr, listener_cls, event_log
) -> None:
    w, r = wr
    for name in ("L1", "L2", "L3"):
        lst = listener_cls(name, event_log)
        lst.bbil_add_message_interface(w)
        bb.register_listener(lst)
    r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=4))
    assert [e.who for e in event_log.events] == ["L1", "L2", "L3"]
    assert w.msgq_size() == 1


def test_message_listener_veto_stops_later_listeners(
    bb, test_cls, wr, listener_cls, event_log
) -> None:
    w, r = wr
    for name, accept in (("L1", True), ("L2", False), ("L3", True)):
        lst = listener_cls(name, event_log, accept=accept)
        lst.bbil_add_message_interface(w)
        bb.register_listener(lst)
    r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=4))
    assert [e.who for e in event_log.events] == ["L1", "L2"]
    assert w.msgq_empty()


def test_message_received_runs_in_senders_thread(bb, test_cls, wr, listener_cls) -> None:
    w, r = wr
    lst = listener_cls("L")
    lst.bbil_add_message_interface(w)
    bb.register_listener(lst)
    _run_in_thread("SenderThread", lambda: r.msgq_enqueue(test_cls.SetTestIntMessage()))
    assert [e.thread for e in lst.log.events] == ["SenderThread"]
    assert w.msgq_size() == 1


def test_message_received_for_enqueue_copy_gets_the_clone(bb, test_cls, wr, listener_cls) -> None:
    w, r = wr
    lst = listener_cls("L")
    lst.bbil_add_message_interface(w)
    bb.register_listener(lst)
    m = test_cls.SetTestIntMessage(test_int=8)
    r.msgq_enqueue_copy(m)
    [ev] = lst.log.events
    assert ev.arg is not m
    assert ev.arg is w.msgq_first()
    assert ev.arg.test_int == 8


# --------------------------------------------------------------------------- flags


def _exercise_all(bb, test_cls, w, r, lst) -> None:
    """Cause one event of each kind for a listener on (w, r)."""
    w.test_int += 1
    w.write()
    r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=1))
    bb.open_for_reading(test_cls, "A").close()


def _listener_on_all(listener_cls, w, r):
    lst = listener_cls("L")
    lst.bbil_add_data_interface(r)
    lst.bbil_add_message_interface(w)
    lst.bbil_add_reader_interface(w)
    lst.bbil_add_writer_interface(r)
    return lst


@pytest.mark.parametrize(
    ("flags", "expected"),
    [
        (
            BBIL_FLAG_ALL,
            {
                "data_refreshed",
                "data_changed",
                "message_received",
                "reader_added",
                "reader_removed",
                "writer_added",
                "writer_removed",
            },
        ),
        (BBIL_FLAG_DATA, {"data_refreshed", "data_changed"}),
        (BBIL_FLAG_MESSAGES, {"message_received"}),
        (BBIL_FLAG_READER, {"reader_added", "reader_removed"}),
        (BBIL_FLAG_WRITER, {"writer_added", "writer_removed"}),
        (
            BBIL_FLAG_DATA | BBIL_FLAG_WRITER,
            {"data_refreshed", "data_changed", "writer_added", "writer_removed"},
        ),
        (0, set()),
    ],
)
def test_flags_filter_events(bb, test_cls, listener_cls, flags: int, expected) -> None:
    r = bb.open_for_reading(test_cls, "A")
    w = bb.open_for_writing(test_cls, "A")
    lst = _listener_on_all(listener_cls, w, r)
    bb.register_listener(lst, flags)
    _exercise_all(bb, test_cls, w, r, lst)
    w.close()
    w2 = bb.open_for_writing(test_cls, "A")
    assert set(lst.log.kinds()) == expected
    assert w2.msgq_empty()


def test_register_listener_default_flags_is_all(bb, test_cls, listener_cls) -> None:
    r = bb.open_for_reading(test_cls, "A")
    w = bb.open_for_writing(test_cls, "A")
    lst = _listener_on_all(listener_cls, w, r)
    bb.register_listener(lst)
    _exercise_all(bb, test_cls, w, r, lst)
    assert set(lst.log.kinds()) == {
        "data_refreshed",
        "data_changed",
        "message_received",
        "reader_added",
        "reader_removed",
    }


def test_message_flag_off_does_not_veto(bb, test_cls, wr, listener_cls) -> None:
    w, r = wr
    lst = listener_cls("L", accept=False)
    lst.bbil_add_message_interface(w)
    bb.register_listener(lst, BBIL_FLAG_DATA)
    r.msgq_enqueue(test_cls.SetTestIntMessage())
    assert w.msgq_size() == 1
    assert lst.log.events == []


# --------------------------------------------------------------------------- (un)registering


def test_register_listener_twice_raises_value_error(bb, wr, listener_cls) -> None:
    w, r = wr
    lst = listener_cls("L")
    lst.bbil_add_data_interface(r)
    bb.register_listener(lst)
    with pytest.raises(ValueError):
        bb.register_listener(lst)
    w.write()
    assert lst.log.kinds() == ["data_refreshed"]  # still registered once


def test_unregister_listener_stops_events(bb, test_cls, wr, listener_cls) -> None:
    w, r = wr
    lst = _listener_on_all(listener_cls, w, r)
    bb.register_listener(lst)
    bb.unregister_listener(lst)
    _exercise_all(bb, test_cls, w, r, lst)
    assert lst.log.events == []
    assert w.msgq_size() == 1


def test_listener_can_register_again_after_unregister(bb, wr, listener_cls) -> None:
    w, r = wr
    lst = listener_cls("L")
    lst.bbil_add_data_interface(r)
    bb.register_listener(lst)
    bb.unregister_listener(lst)
    bb.register_listener(lst)
    w.write()
    assert lst.log.kinds() == ["data_refreshed"]


def test_update_listener_changes_flags(bb, test_cls, wr, listener_cls) -> None:
    w, r = wr
    lst = _listener_on_all(listener_cls, w, r)
    bb.register_listener(lst, BBIL_FLAG_DATA)
    bb.update_listener(lst, BBIL_FLAG_READER)
    _exercise_all(bb, test_cls, w, r, lst)
    assert lst.log.kinds() == ["reader_added", "reader_removed"]


def test_update_listener_picks_up_added_interfaces(bb, test_cls, wr, listener_cls) -> None:
    w, r = wr
    lst = listener_cls("L")
    lst.bbil_add_data_interface(r)
    bb.register_listener(lst)
    lst.bbil_add_reader_interface(w)
    bb.update_listener(lst, BBIL_FLAG_ALL)
    bb.open_for_reading(test_cls, "A").close()
    w.write()
    assert lst.log.kinds() == ["reader_added", "reader_removed", "data_refreshed"]


def test_listener_on_several_interfaces(bb, test_cls, listener_cls) -> None:
    wa = bb.open_for_writing(test_cls, "A")
    wb = bb.open_for_writing(test_cls, "B")
    ra = bb.open_for_reading(test_cls, "A")
    rb = bb.open_for_reading(test_cls, "B")
    lst = listener_cls("L")
    lst.bbil_add_data_interface(ra)
    lst.bbil_add_data_interface(rb)
    bb.register_listener(lst, BBIL_FLAG_DATA)
    wb.write()
    wa.write()
    assert [e.iface for e in lst.log.events] == [rb, ra]


# --------------------------------------------------------------------------- observers


def test_observer_created_once_per_new_uid(bb, test_cls, observer_cls) -> None:
    obs = observer_cls("O")
    obs.bbio_add_observed_create("TestInterface")
    bb.register_observer(obs)
    w = bb.open_for_writing(test_cls, "A")
    bb.open_for_reading(test_cls, "A")
    bb.open_for_reading(test_cls, "A")
    w.close()
    bb.open_for_writing(test_cls, "A")
    bb.open_for_reading(test_cls, "B")
    assert [(e.kind, e.iface, e.arg) for e in obs.log.events] == [
        ("created", "TestInterface", "A"),
        ("created", "TestInterface", "B"),
    ]


def test_observer_destroyed_once_when_last_instance_closes(bb, test_cls, observer_cls) -> None:
    obs = observer_cls("O")
    obs.bbio_add_observed_destroy("TestInterface", "*")
    bb.register_observer(obs)
    w = bb.open_for_writing(test_cls, "A")
    r1 = bb.open_for_reading(test_cls, "A")
    r2 = bb.open_for_reading(test_cls, "A")
    w.close()
    r1.close()
    assert obs.log.events == []
    r2.close()
    assert [(e.kind, e.iface, e.arg) for e in obs.log.events] == [
        ("destroyed", "TestInterface", "A")
    ]


def test_observer_created_again_after_destruction(bb, test_cls, observer_cls) -> None:
    obs = observer_cls("O")
    obs.bbio_add_observed_create("*")
    obs.bbio_add_observed_destroy("*")
    bb.register_observer(obs)
    bb.open_for_reading(test_cls, "A").close()
    bb.open_for_writing(test_cls, "A").close()
    assert obs.log.kinds() == ["created", "destroyed", "created", "destroyed"]


def test_observer_create_and_destroy_are_separate(bb, test_cls, observer_cls) -> None:
    creates = observer_cls("C")
    creates.bbio_add_observed_create("*")
    destroys = observer_cls("D")
    destroys.bbio_add_observed_destroy("*")
    bb.register_observer(creates)
    bb.register_observer(destroys)
    bb.open_for_reading(test_cls, "A").close()
    assert creates.log.kinds() == ["created"]
    assert destroys.log.kinds() == ["destroyed"]


def test_observer_glob_patterns(bb, test_cls, pos_cls, observer_cls) -> None:
    obs = observer_cls("O")
    obs.bbio_add_observed_create("Test*", "[AB]?")
    obs.bbio_add_observed_create("Position3DInterface", "P*")
    bb.register_observer(obs)
    for ident in ("A1", "B2", "C1", "A", "AB3"):
        bb.open_for_reading(test_cls, ident)
    for ident in ("Pose", "A1"):
        bb.open_for_reading(pos_cls, ident)
    assert sorted((e.iface, e.arg) for e in obs.log.events) == [
        ("Position3DInterface", "Pose"),
        ("TestInterface", "A1"),
        ("TestInterface", "B2"),
    ]


def test_observer_without_patterns_gets_nothing(bb, test_cls, observer_cls) -> None:
    obs = observer_cls("O")
    bb.register_observer(obs)
    bb.open_for_reading(test_cls, "A").close()
    assert obs.log.events == []


def test_unregister_observer_stops_events(bb, test_cls, observer_cls) -> None:
    obs = observer_cls("O")
    obs.bbio_add_observed_create("*")
    obs.bbio_add_observed_destroy("*")
    bb.register_observer(obs)
    r = bb.open_for_reading(test_cls, "A")
    bb.unregister_observer(obs)
    r.close()
    bb.open_for_reading(test_cls, "B")
    assert obs.log.kinds() == ["created"]


def test_observer_not_told_about_existing_interfaces(bb, test_cls, observer_cls) -> None:
    bb.open_for_reading(test_cls, "A")
    obs = observer_cls("O")
    obs.bbio_add_observed_create("*")
    bb.register_observer(obs)
    bb.open_for_reading(test_cls, "A")
    assert obs.log.events == []


def test_event_order_created_before_added_removed_before_destroyed(
    bb, test_cls, listener_cls, observer_cls, event_log
) -> None:
    obs = observer_cls("O", event_log)
    obs.bbio_add_observed_create("*")
    obs.bbio_add_observed_destroy("*")
    bb.register_observer(obs)
    r = bb.open_for_reading(test_cls, "A")
    lst = listener_cls("L", event_log)
    lst.bbil_add_writer_interface(r)
    lst.bbil_add_reader_interface(r)
    bb.register_listener(lst)
    w = bb.open_for_writing(test_cls, "A")
    r2 = bb.open_for_reading(test_cls, "A")
    r2.close()
    w.close()
    r.close()
    kinds = event_log.kinds()
    assert kinds[0] == "created"
    assert kinds[-1] == "destroyed"
    assert kinds[1:5] == ["writer_added", "reader_added", "reader_removed", "writer_removed"]
    assert kinds.count("created") == 1 and kinds.count("destroyed") == 1
    # Whether closing the listener's own instance is reported is open; if it is, it comes first.
    assert set(kinds[5:-1]) <= {"reader_removed"}


# --------------------------------------------------------------------------- failing callbacks


def _logged_with_traceback(caplog) -> bool:
    return any(
        rec.exc_info is not None and "on purpose" in str(rec.exc_info[1]) for rec in caplog.records
    )


def test_exception_in_data_listener_is_logged_and_write_continues(
    bb, wr, listener_cls, event_log, caplog
) -> None:
    w, r = wr
    for name, raise_on in (
        ("L1", frozenset({"data_refreshed", "data_changed"})),
        ("L2", frozenset()),
    ):
        lst = listener_cls(name, event_log, raise_on=raise_on)
        lst.bbil_add_data_interface(r)
        bb.register_listener(lst)
    with caplog.at_level(logging.DEBUG):
        w.test_int = 5
        w.write()
    assert _logged_with_traceback(caplog)
    assert sorted(e.who + ":" + e.kind for e in event_log.events) == [
        "L1:data_changed",
        "L1:data_refreshed",
        "L2:data_changed",
        "L2:data_refreshed",
    ]
    r.read()
    assert r.test_int == 5
    assert w.refreshed() is False


def test_exception_in_message_listener_is_logged_others_still_called(
    bb, test_cls, wr, listener_cls, event_log, caplog
) -> None:
    w, r = wr
    for name, raise_on in (("L1", frozenset({"message_received"})), ("L2", frozenset())):
        lst = listener_cls(name, event_log, raise_on=raise_on)
        lst.bbil_add_message_interface(w)
        bb.register_listener(lst)
    with caplog.at_level(logging.DEBUG):
        msgid = r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=1))
    assert msgid == 1
    assert _logged_with_traceback(caplog)
    assert [e.who for e in event_log.events] == ["L1", "L2"]


def test_exception_in_reader_listener_does_not_break_open_or_close(
    bb, test_cls, wr, listener_cls, event_log, caplog
) -> None:
    w, _ = wr
    for name, raise_on in (
        ("L1", frozenset({"reader_added", "reader_removed"})),
        ("L2", frozenset()),
    ):
        lst = listener_cls(name, event_log, raise_on=raise_on)
        lst.bbil_add_reader_interface(w)
        bb.register_listener(lst)
    with caplog.at_level(logging.DEBUG):
        r2 = bb.open_for_reading(test_cls, "A")
        assert r2.is_valid() and w.num_readers() == 2
        r2.close()
    assert not r2.is_valid() and w.num_readers() == 1
    assert _logged_with_traceback(caplog)
    assert sorted(e.who + ":" + e.kind for e in event_log.events) == [
        "L1:reader_added",
        "L1:reader_removed",
        "L2:reader_added",
        "L2:reader_removed",
    ]


def test_exception_in_writer_listener_does_not_break_open_or_close(
    bb, test_cls, listener_cls, caplog
) -> None:
    r = bb.open_for_reading(test_cls, "A")
    lst = listener_cls("L", raise_on=frozenset({"writer_added", "writer_removed"}))
    lst.bbil_add_writer_interface(r)
    bb.register_listener(lst)
    with caplog.at_level(logging.DEBUG):
        w = bb.open_for_writing(test_cls, "A")
        assert w.is_valid() and r.has_writer()
        w.close()
    assert not r.has_writer()
    assert lst.log.kinds() == ["writer_added", "writer_removed"]
    assert _logged_with_traceback(caplog)
    bb.open_for_writing(test_cls, "A")  # the failed callback left no writer behind
    assert r.has_writer()


def test_exception_in_observer_does_not_break_open_close_or_other_observers(
    bb, test_cls, observer_cls, event_log, caplog
) -> None:
    for name, raise_on in (("O1", frozenset({"created", "destroyed"})), ("O2", frozenset())):
        obs = observer_cls(name, event_log, raise_on=raise_on)
        obs.bbio_add_observed_create("*")
        obs.bbio_add_observed_destroy("*")
        bb.register_observer(obs)
    with caplog.at_level(logging.DEBUG):
        w = bb.open_for_writing(test_cls, "A")
        assert w.is_valid()
        w.close()
    assert bb.list_all() == []
    assert _logged_with_traceback(caplog)
    assert sorted(e.who + ":" + e.kind for e in event_log.events) == [
        "O1:created",
        "O1:destroyed",
        "O2:created",
        "O2:destroyed",
    ]
