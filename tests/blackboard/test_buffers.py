"""Extra data buffers of an instance (SPEC §3, "Buffers")."""

from __future__ import annotations

import pytest

from fawkes.clock import Time


@pytest.fixture
def wr(bb, test_cls):
    """A writer and a reader of TestInterface::A."""
    return bb.open_for_writing(test_cls, "A"), bb.open_for_reading(test_cls, "A")


def test_no_buffers_after_open(wr) -> None:
    w, r = wr
    assert w.num_buffers() == 0
    assert r.num_buffers() == 0


def test_resize_buffers_sets_num_buffers(wr) -> None:
    _, r = wr
    r.resize_buffers(3)
    assert r.num_buffers() == 3
    r.resize_buffers(1)
    assert r.num_buffers() == 1
    r.resize_buffers(0)
    assert r.num_buffers() == 0


def test_copy_shared_to_buffer_then_read_from_buffer(wr) -> None:
    w, r = wr
    r.resize_buffers(2)
    w.test_int = 5
    w.write()
    r.copy_shared_to_buffer(0)  # without read(): the shared block, not the private copy
    assert r.test_int == 0
    r.read_from_buffer(0)
    assert r.test_int == 5
    assert r.to_bytes() == w.to_bytes()


def test_copy_private_to_buffer_then_read_from_buffer(wr) -> None:
    w, _ = wr
    w.resize_buffers(1)
    w.test_int = 5
    w.test_string = "kept"
    w.copy_private_to_buffer(0)
    w.test_int = 6
    w.test_string = "changed"
    w.read_from_buffer(0)
    assert (w.test_int, w.test_string) == (5, "kept")


def test_buffers_are_independent(wr) -> None:
    w, r = wr
    r.resize_buffers(2)
    for value, index in ((1, 0), (2, 1)):
        w.test_int = value
        w.write()
        r.copy_shared_to_buffer(index)
    r.read_from_buffer(0)
    assert r.test_int == 1
    r.read_from_buffer(1)
    assert r.test_int == 2


def test_read_from_buffer_does_not_touch_shared(bb, test_cls, wr) -> None:
    w, _ = wr
    w.resize_buffers(1)
    w.test_int = 3
    w.copy_private_to_buffer(0)
    w.read_from_buffer(0)
    other = bb.open_for_reading(test_cls, "A")
    other.read()
    assert other.test_int == 0


def test_compare_buffers_zero_when_equal_nonzero_when_different(wr) -> None:
    w, r = wr
    r.resize_buffers(1)
    w.test_int = 5
    w.write()
    r.read()
    r.copy_private_to_buffer(0)
    assert r.compare_buffers(0) == 0
    w.test_int = 6
    w.write()
    r.read()
    assert r.compare_buffers(0) != 0


def test_buffer_timestamp_is_timestamp_of_copied_data(wr) -> None:
    w, r = wr
    r.resize_buffers(2)
    w.set_auto_timestamping(False)
    w.test_int = 1
    w.set_timestamp(Time(10, 20))
    w.write()
    r.copy_shared_to_buffer(0)
    w.set_timestamp(Time(30, 40))
    w.write()
    r.read()
    r.copy_private_to_buffer(1)
    assert r.buffer_timestamp(0) == Time(10, 20)
    assert r.buffer_timestamp(1) == Time(30, 40)
    assert isinstance(r.buffer_timestamp(0), Time)


def test_read_from_buffer_restores_timestamp(wr) -> None:
    w, r = wr
    r.resize_buffers(1)
    w.set_auto_timestamping(False)
    w.set_timestamp(Time(10, 0))
    w.write()
    r.copy_shared_to_buffer(0)
    w.set_timestamp(Time(20, 0))
    w.write()
    r.read()
    r.read_from_buffer(0)
    assert r.timestamp() == Time(10, 0)


@pytest.mark.parametrize(
    "op",
    [
        "copy_shared_to_buffer",
        "copy_private_to_buffer",
        "read_from_buffer",
        "compare_buffers",
        "buffer_timestamp",
    ],
)
@pytest.mark.parametrize("index", [2, 3, -1])
def test_bad_buffer_index_raises_index_error(wr, op: str, index: int) -> None:
    w, r = wr
    for inst in (w, r):
        inst.resize_buffers(2)
        with pytest.raises(IndexError):
            getattr(inst, op)(index)


@pytest.mark.parametrize(
    "op",
    [
        "copy_shared_to_buffer",
        "copy_private_to_buffer",
        "read_from_buffer",
        "compare_buffers",
        "buffer_timestamp",
    ],
)
def test_any_index_raises_index_error_without_buffers(wr, op: str) -> None:
    _, r = wr
    with pytest.raises(IndexError):
        getattr(r, op)(0)


def test_shrinking_buffers_invalidates_high_indices(wr) -> None:
    _, r = wr
    r.resize_buffers(3)
    r.copy_private_to_buffer(2)
    r.resize_buffers(2)
    with pytest.raises(IndexError):
        r.read_from_buffer(2)
    r.read_from_buffer(1)
