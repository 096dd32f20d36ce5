"""Opening and closing interfaces on the local blackboard (SPEC §3, open/close bullets)."""

from __future__ import annotations

import gc
import threading
import uuid

import pytest

from fawkes._context import acting_as
from fawkes.clock import Time
from fawkes.errors import InterfaceInvalidError, WriterActiveError


def _in_thread(name: str, fn):
    """Run ``fn`` in a Python thread called ``name``; return its result or raise its error."""
    out: dict[str, object] = {}

    def run() -> None:
        try:
            out["value"] = fn()
        except BaseException as e:  # handed back to the test thread
            out["error"] = e

    t = threading.Thread(target=run, name=name)
    t.start()
    t.join(10)
    assert not t.is_alive()
    if "error" in out:
        raise out["error"]
    return out["value"]


# --------------------------------------------------------------------------- open_for_writing


def test_open_for_writing_creates_interface_with_zeroed_data(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    assert isinstance(w, test_cls)
    assert w.is_writer() and w.is_valid()
    assert w.type_name() == "TestInterface"
    assert w.id() == "A"
    assert w.uid() == "TestInterface::A"
    assert w.to_bytes() == bytes(test_cls.data_size())
    assert w.timestamp() == Time(0, 0)
    assert [i.uid for i in bb.list_all()] == ["TestInterface::A"]


def test_open_for_writing_accepts_type_name_string(bb, test_cls, registered) -> None:
    w = bb.open_for_writing("TestInterface", "A")
    assert isinstance(w, test_cls)
    assert w.uid() == "TestInterface::A"


def test_open_for_writing_existing_starts_as_copy_of_shared_data(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    r = bb.open_for_reading(test_cls, "A")
    w.test_int = 42
    w.test_string = "hello"
    w.write()
    published = w.to_bytes()
    w.close()
    w2 = bb.open_for_writing(test_cls, "A")
    assert w2.test_int == 42
    assert w2.test_string == "hello"
    assert w2.to_bytes() == published
    r.close()


def test_second_writer_raises_writer_active_error_naming_owner(bb, test_cls) -> None:
    bb.open_for_writing(test_cls, "A", owner="MotorThread")
    with pytest.raises(WriterActiveError) as ei:
        bb.open_for_writing(test_cls, "A", owner="Other")
    assert "MotorThread" in str(ei.value)
    assert "TestInterface::A" in str(ei.value)
    assert ei.value.writer == "MotorThread"
    info = bb.list_all()[0]
    assert info.writer == "MotorThread"
    assert info.num_readers == 0


def test_writer_for_another_id_is_fine(bb, test_cls) -> None:
    a = bb.open_for_writing(test_cls, "A")
    b = bb.open_for_writing(test_cls, "B")
    assert a.uid() != b.uid()
    assert [i.uid for i in bb.list_all()] == ["TestInterface::A", "TestInterface::B"]


def test_new_writer_may_open_after_writer_closes(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    w.close()
    w2 = bb.open_for_writing(test_cls, "A")
    assert w2.is_writer() and w2.is_valid()
    r = bb.open_for_reading(test_cls, "A")
    w2.close()
    w3 = bb.open_for_writing(test_cls, "A")
    assert r.has_writer() and w3.is_valid()


def test_owner_defaults_to_python_thread_name(bb, test_cls) -> None:
    w = _in_thread("OwnerThread", lambda: bb.open_for_writing(test_cls, "A"))
    r = _in_thread("ReaderThread", lambda: bb.open_for_reading(test_cls, "A"))
    assert w.owner() == "OwnerThread"
    assert r.owner() == "ReaderThread"
    assert r.writer() == "OwnerThread"
    assert r.readers() == ["ReaderThread"]
    main = bb.open_for_reading(test_cls, "B")
    assert main.owner() == threading.current_thread().name


def test_owner_defaults_to_fawkes_thread_name(bb, test_cls) -> None:
    with acting_as("LaserThread"):
        w = bb.open_for_writing(test_cls, "A")
        r = bb.open_for_reading(test_cls, "A")
    assert w.owner() == "LaserThread"
    assert r.owner() == "LaserThread"
    assert bb.list_all()[0].writer == "LaserThread"


def test_explicit_owner_is_used(bb, test_cls) -> None:
    with acting_as("LaserThread"):
        w = bb.open_for_writing(test_cls, "A", owner="Explicit")
    r = bb.open_for_reading(test_cls, "A", owner="Reader1")
    assert w.owner() == "Explicit"
    assert r.owner() == "Reader1"


# --------------------------------------------------------------------------- open_for_reading


def test_open_for_reading_creates_interface_without_writer(bb, test_cls) -> None:
    r = bb.open_for_reading(test_cls, "A")
    assert not r.is_writer() and r.is_valid()
    assert r.has_writer() is False
    assert r.writer() == ""
    assert r.num_readers() == 1
    assert r.to_bytes() == bytes(test_cls.data_size())
    assert r.timestamp() == Time(0, 0)
    r.read()
    assert r.test_int == 0 and r.timestamp().is_zero()
    assert [i.uid for i in bb.list_all()] == ["TestInterface::A"]


def test_open_for_reading_accepts_type_name_string(bb, test_cls, registered) -> None:
    r = bb.open_for_reading("TestInterface", "A")
    assert isinstance(r, test_cls)
    assert not r.is_writer()


def test_reader_opened_before_writer_sees_writer_later(bb, test_cls) -> None:
    r = bb.open_for_reading(test_cls, "A")
    w = bb.open_for_writing(test_cls, "A")
    assert r.has_writer() and w.has_writer()
    w.test_int = 3
    w.write()
    r.read()
    assert r.test_int == 3


def test_reader_private_copy_starts_as_copy_of_shared_data(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    w.test_int = 7
    w.test_bool = True
    w.write()
    r = bb.open_for_reading(test_cls, "A")
    assert r.test_int == 7 and r.test_bool is True
    assert r.timestamp() == w.timestamp()
    assert r.to_bytes() == w.to_bytes()


def test_serial_unique_per_instance_mem_serial_shared(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    r1 = bb.open_for_reading(test_cls, "A")
    r2 = bb.open_for_reading(test_cls, "A")
    other = bb.open_for_reading(test_cls, "B")
    serials = {w.serial(), r1.serial(), r2.serial(), other.serial()}
    assert all(isinstance(s, uuid.UUID) for s in serials)
    assert len(serials) == 4
    assert w.mem_serial() == r1.mem_serial() == r2.mem_serial()
    assert other.mem_serial() != w.mem_serial()


def test_has_writer_num_readers_writer_readers(bb, test_cls) -> None:
    r1 = bb.open_for_reading(test_cls, "A", owner="R1")
    assert (r1.has_writer(), r1.num_readers(), r1.writer(), r1.readers()) == (
        False,
        1,
        "",
        ["R1"],
    )
    w = bb.open_for_writing(test_cls, "A", owner="W")
    r2 = bb.open_for_reading(test_cls, "A", owner="R2")
    for inst in (w, r1, r2):
        assert inst.has_writer() is True
        assert inst.num_readers() == 2
        assert inst.writer() == "W"
        assert sorted(inst.readers()) == ["R1", "R2"]
    r2.close()
    w.close()
    assert (r1.has_writer(), r1.num_readers(), r1.writer(), r1.readers()) == (
        False,
        1,
        "",
        ["R1"],
    )


# --------------------------------------------------------------------------- close


def test_blackboard_close_closes_instance(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    r = bb.open_for_reading(test_cls, "A")
    bb.close(r)
    assert not r.is_valid()
    assert w.num_readers() == 0
    bb.close(w)
    assert not w.is_valid()
    assert bb.list_all() == []


def test_iface_close_closes_instance(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    r = bb.open_for_reading(test_cls, "A")
    r.close()
    assert not r.is_valid()
    assert w.num_readers() == 0
    w.close()
    assert bb.list_all() == []
    w.close()  # closing a closed instance is a no-op
    assert bb.list_all() == []


def test_interfaces_are_context_managers(bb, test_cls) -> None:
    with bb.open_for_writing(test_cls, "A") as w:
        assert w.is_valid()
        with bb.open_for_reading(test_cls, "A") as r:
            assert w.num_readers() == 1
        assert not r.is_valid()
        assert w.num_readers() == 0
    assert not w.is_valid()
    assert bb.list_all() == []


def test_context_manager_closes_on_exception(bb, test_cls) -> None:
    with pytest.raises(KeyError), bb.open_for_writing(test_cls, "A"):
        raise KeyError("boom")
    assert bb.list_all() == []


def test_closed_instance_read_write_raise_invalid(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    r = bb.open_for_reading(test_cls, "A")
    r.close()
    w.close()
    with pytest.raises(InterfaceInvalidError):
        r.read()
    with pytest.raises(InterfaceInvalidError):
        w.write()


def test_data_stays_while_any_instance_open(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    r = bb.open_for_reading(test_cls, "A")
    w.test_int = 11
    w.write()
    w.close()
    r.read()
    assert r.test_int == 11
    r2 = bb.open_for_reading(test_cls, "A")
    assert r2.test_int == 11
    assert [i.uid for i in bb.list_all()] == ["TestInterface::A"]


def test_last_close_destroys_interface_later_reader_sees_zeros(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    r = bb.open_for_reading(test_cls, "A")
    w.test_int = 5
    w.write()
    r.close()
    w.close()
    assert bb.list_all() == []
    r2 = bb.open_for_reading(test_cls, "A")
    assert r2.to_bytes() == bytes(test_cls.data_size())
    assert r2.timestamp() == Time(0, 0)
    assert r2.has_writer() is False


def test_unreferenced_instances_stay_open(bb, test_cls) -> None:
    bb.open_for_writing(test_cls, "A", owner="W")
    bb.open_for_reading(test_cls, "A", owner="R")
    gc.collect()
    info = bb.list_all()[0]
    assert info.has_writer and info.num_readers == 1
    with pytest.raises(WriterActiveError):
        bb.open_for_writing(test_cls, "A")
