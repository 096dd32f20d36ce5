"""Data flow on blackboard instances: private copies, read/write, changed/refreshed and
timestamps (SPEC §3, "Data flow on instances")."""

from __future__ import annotations

import time

import pytest

from fawkes.clock import Time
from fawkes.errors import InterfaceError, InterfaceWriteDeniedError


def _next_usec() -> None:
    """Wait until the system clock has moved on by more than a microsecond (bounded)."""
    start = Time.now_system()
    deadline = time.monotonic() + 1.0
    while Time.now_system().in_usec() <= start.in_usec() + 1 and time.monotonic() < deadline:
        time.sleep(0.001)


@pytest.fixture
def wr(bb, test_cls):
    """A writer and a reader of TestInterface::A."""
    return bb.open_for_writing(test_cls, "A"), bb.open_for_reading(test_cls, "A")


# --------------------------------------------------------------------------- private copies


def test_setter_changes_only_private_copy(wr) -> None:
    w, r = wr
    w.test_int = 5
    assert w.test_int == 5
    r.read()
    assert r.test_int == 0


def test_write_publishes_private_copy_and_read_fetches_it(wr) -> None:
    w, r = wr
    w.test_int = 5
    w.test_string = "abc"
    w.write()
    assert r.test_int == 0  # not before read()
    r.read()
    assert (r.test_int, r.test_string) == (5, "abc")
    assert r.to_bytes() == w.to_bytes()


def test_private_copies_of_readers_are_independent(bb, test_cls, wr) -> None:
    w, r1 = wr
    r2 = bb.open_for_reading(test_cls, "A")
    w.test_int = 1
    w.write()
    r1.read()
    assert (r1.test_int, r2.test_int) == (1, 0)
    r2.read()
    w.test_int = 2
    w.write()
    r1.read()
    assert (r1.test_int, r2.test_int) == (2, 1)


def test_read_overwrites_local_changes_of_reader(wr) -> None:
    w, r = wr
    w.test_int = 3
    w.write()
    r.test_int = 99
    assert r.test_int == 99
    r.read()
    assert r.test_int == 3


def test_reader_setter_does_not_reach_shared(bb, test_cls, wr) -> None:
    _, r = wr
    r.test_int = 99
    r2 = bb.open_for_reading(test_cls, "A")
    r2.read()
    assert r2.test_int == 0


def test_write_on_reader_raises_write_denied(wr) -> None:
    _, r = wr
    r.test_int = 5
    with pytest.raises(InterfaceWriteDeniedError):
        r.write()


def test_writer_read_restores_shared_data(wr) -> None:
    w, _ = wr
    w.test_int = 4
    w.write()
    w.test_int = 8
    w.read()
    assert w.test_int == 4


# --------------------------------------------------------------------------- writer flags


def test_writer_changed_refreshed_false_after_open(wr) -> None:
    w, _ = wr
    assert w.changed() is False
    assert w.refreshed() is False


def test_writer_setter_with_new_value_sets_changed_and_refreshed(wr) -> None:
    w, _ = wr
    w.test_int = 5
    assert w.changed() is True
    assert w.refreshed() is True


def test_writer_setter_with_same_value_sets_refreshed_only(wr) -> None:
    w, _ = wr
    w.test_int = 5
    w.write()
    w.test_int = 5
    assert w.refreshed() is True
    assert w.changed() is False


def test_writer_setter_with_zero_before_first_write_is_not_a_change(wr) -> None:
    w, _ = wr
    w.test_int = 0
    assert w.refreshed() is True
    assert w.changed() is False


def test_writer_changed_refreshed_false_after_write(wr) -> None:
    w, _ = wr
    w.test_int = 5
    w.write()
    assert w.changed() is False
    assert w.refreshed() is False


def test_writer_set_method_and_set_element_count_as_setters(bb, pos_cls) -> None:
    w = bb.open_for_writing(pos_cls, "P")
    w.set("visibility_history", 3)
    assert w.refreshed() and w.changed()
    w.write()
    w.set_element("translation", 1, 2.5)
    assert w.refreshed() and w.changed()
    w.write()
    r = bb.open_for_reading(pos_cls, "P")
    assert r.translation == (0.0, 2.5, 0.0)
    assert r.visibility_history == 3


# --------------------------------------------------------------------------- reader flags


def test_reader_refreshed_and_changed_after_write_with_new_value(wr) -> None:
    w, r = wr
    w.test_int = 5
    w.write()
    r.read()
    assert r.refreshed() is True
    assert r.changed() is True


def test_reader_second_read_without_write_is_neither(wr) -> None:
    w, r = wr
    w.test_int = 5
    w.write()
    r.read()
    r.read()
    assert r.refreshed() is False
    assert r.changed() is False


def test_reader_same_value_newer_timestamp_is_refreshed_not_changed(wr) -> None:
    w, r = wr
    w.set_auto_timestamping(False)
    w.test_int = 5
    w.set_timestamp(Time(100, 0))
    w.write()
    r.read()
    w.test_int = 5
    w.set_timestamp(Time(101, 0))
    w.write()
    r.read()
    assert r.refreshed() is True
    assert r.changed() is False


def test_reader_same_value_auto_timestamp_is_refreshed_not_changed(wr) -> None:
    w, r = wr
    w.test_int = 5
    w.write()
    r.read()
    _next_usec()
    w.test_int = 5
    w.write()
    r.read()
    assert r.refreshed() is True
    assert r.changed() is False


def test_reader_write_without_setter_is_not_refreshed(wr) -> None:
    w, r = wr
    w.test_int = 5
    w.write()
    r.read()
    _next_usec()
    w.write()
    r.read()
    assert r.refreshed() is False
    assert r.changed() is False


def test_reader_older_timestamp_is_changed_not_refreshed(wr) -> None:
    w, r = wr
    w.set_auto_timestamping(False)
    w.test_int = 1
    w.set_timestamp(Time(200, 0))
    w.write()
    r.read()
    w.test_int = 2
    w.set_timestamp(Time(150, 0))
    w.write()
    r.read()
    assert r.test_int == 2
    assert r.refreshed() is False
    assert r.changed() is True


def test_reader_flags_before_first_read_compare_with_copy_taken_at_open(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    w.test_int = 5
    w.write()
    r = bb.open_for_reading(test_cls, "A")  # copy at open already has 5 and its timestamp
    r.read()
    assert r.refreshed() is False
    assert r.changed() is False


def test_reader_first_read_after_write_following_open_sees_refresh(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    w.test_int = 5
    w.write()
    r = bb.open_for_reading(test_cls, "A")
    _next_usec()
    w.test_int = 6
    w.write()
    r.read()
    assert r.refreshed() is True
    assert r.changed() is True


def test_reader_opened_at_zero_first_read_of_zero_write_is_refreshed_only(wr) -> None:
    w, r = wr
    w.test_int = 0  # setter called, value equals the zeroed data
    w.write()
    r.read()
    assert r.refreshed() is True
    assert r.changed() is False


def test_reader_changed_ignores_manual_timestamp_only_change(wr) -> None:
    w, r = wr
    w.set_auto_timestamping(False)
    w.set_timestamp(Time(300, 0))
    w.write()
    r.read()
    assert r.timestamp() == Time(300, 0)
    assert r.refreshed() is True
    assert r.changed() is False


# --------------------------------------------------------------------------- timestamps


def test_timestamp_is_fawkes_time(wr) -> None:
    w, r = wr
    assert isinstance(w.timestamp(), Time)
    assert isinstance(r.timestamp(), Time)


def test_write_after_setter_stamps_current_time(wr) -> None:
    w, r = wr
    before = Time.now_system()
    w.test_int = 5
    w.write()
    after = Time.now_system()
    assert before <= w.timestamp() <= after
    r.read()
    assert r.timestamp() == w.timestamp()


def test_write_without_setter_keeps_timestamp(wr) -> None:
    w, r = wr
    w.test_int = 5
    w.write()
    t1 = w.timestamp()
    _next_usec()
    w.write()
    assert w.timestamp() == t1
    r.read()
    assert r.timestamp() == t1


def test_first_write_without_setter_keeps_zero_timestamp(wr) -> None:
    w, r = wr
    w.write()
    r.read()
    assert w.timestamp() == Time(0, 0)
    assert r.timestamp() == Time(0, 0)


def test_auto_timestamping_off_setter_write_keeps_timestamp(wr) -> None:
    w, r = wr
    w.set_auto_timestamping(False)
    w.test_int = 5
    w.write()
    r.read()
    assert r.test_int == 5
    assert r.timestamp() == Time(0, 0)


def test_manual_timestamp_is_published(wr) -> None:
    w, r = wr
    w.set_auto_timestamping(False)
    w.test_int = 1
    w.set_timestamp(Time(100, 5))
    w.write()
    assert w.timestamp() == Time(100, 5)
    r.read()
    assert r.timestamp() == Time(100, 5)


def test_manual_timestamp_published_by_write_without_setter_call(wr) -> None:
    w, r = wr
    w.set_auto_timestamping(False)
    w.test_int = 1
    w.set_timestamp(Time(100, 0))
    w.write()
    r.read()
    w.set_timestamp(Time(200, 0))
    w.write()
    r.read()
    assert r.timestamp() == Time(200, 0)
    assert r.refreshed() is True
    assert r.test_int == 1


def test_set_timestamp_none_uses_current_time(wr) -> None:
    w, r = wr
    w.set_auto_timestamping(False)
    before = Time.now_system()
    w.set_timestamp()
    after = Time.now_system()
    w.write()
    r.read()
    assert before <= r.timestamp() <= after


def test_set_timestamp_on_reader_raises_write_denied(wr) -> None:
    _, r = wr
    with pytest.raises(InterfaceWriteDeniedError):
        r.set_timestamp(Time(1, 0))


def test_set_timestamp_with_auto_timestamping_on_raises_interface_error(wr) -> None:
    w, r = wr
    with pytest.raises(InterfaceError):
        w.set_timestamp(Time(1, 0))
    w.write()
    r.read()
    assert r.timestamp() == Time(0, 0)


def test_auto_timestamping_back_on_stamps_again(wr) -> None:
    w, r = wr
    w.set_auto_timestamping(False)
    w.set_timestamp(Time(5, 0))
    w.write()
    w.set_auto_timestamping(True)
    before = Time.now_system()
    w.test_int = 9
    w.write()
    r.read()
    assert r.timestamp() >= before


# --------------------------------------------------------------------------- blackboard clock


class _FixedSource:
    def __init__(self, t: Time) -> None:
        self.t = t

    def get_time(self) -> Time:
        return self.t


@pytest.fixture
def sim_bb():
    """A blackboard whose clock follows a fixed simulated time source."""
    from fawkes.blackboard import LocalBlackBoard
    from fawkes.clock import Clock

    clock = Clock()
    clock.set_time_source(_FixedSource(Time(1234, 5678)))
    board = LocalBlackBoard(clock=clock)
    yield board
    board.close_all()


def test_write_stamps_time_of_blackboard_clock(sim_bb, test_cls) -> None:
    w = sim_bb.open_for_writing(test_cls, "A")
    r = sim_bb.open_for_reading(test_cls, "A")
    w.test_int = 1
    w.write()
    r.read()
    assert r.timestamp() == Time(1234, 5678)


def test_set_timestamp_none_uses_blackboard_clock(sim_bb, test_cls) -> None:
    w = sim_bb.open_for_writing(test_cls, "A")
    w.set_auto_timestamping(False)
    w.set_timestamp()
    w.write()
    assert sim_bb.list_all()[0].timestamp == Time(1234, 5678)


def test_time_enqueued_from_blackboard_clock(sim_bb, test_cls) -> None:
    w = sim_bb.open_for_writing(test_cls, "A")
    r = sim_bb.open_for_reading(test_cls, "A")
    m = test_cls.SetTestIntMessage(test_int=1)
    r.msgq_enqueue(m)
    assert w.msgq_first().time_enqueued() == Time(1234, 5678)
