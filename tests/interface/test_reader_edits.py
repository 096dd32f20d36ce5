"""A reader's local edits against what ``read()`` found (SPEC §23 P2: one copy per new block).

A reader without local edits keeps its last-read block as its private copy, so a new block
costs one copy. Every way of changing a reader's private copy (a scalar setter, a string,
array, bool or enum setter, ``set``, ``set_element``, ``from_bytes``, ``read_from_buffer``)
must first give it its own copy: the block ``read()`` and ``changed()``/``refreshed()``
compare with stays as it was read. Random sequences of writer writes, reader edits and reads
against a model of the documented rules check that, with a second reader and the shared
block as witnesses that no edit leaks.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from fawkes.blackboard import LocalBlackBoard
from fawkes.clock import Clock, Time
from fawkes.interface import CopyState, Interface
from fawkes.interface import field as ifield
from fawkes.interface.binding import shared_block
from fawkes.testing import FakeClock


class EditInterface(Interface):
    """One field of each setter path: view scalar, string, array, bool, enum."""

    class Mode(IntEnum):
        """An enum field."""

        OFF = 0
        ON = 1

    count: int = ifield("int32", "A scalar number (the view path).")
    name: str = ifield("string", "A string.", length=8)
    pair: Any = ifield("int16", "An array.", length=2)
    flag: bool = ifield("bool", "A bool.")
    mode: Any = ifield("Mode", "An enum.")


Values = tuple[int, str, tuple[int, int], bool, int]
ZERO: Values = (0, "", (0, 0), False, 0)


def _values(iface: Any) -> Values:
    return (iface.count, iface.name, tuple(iface.pair), iface.flag, int(iface.mode))


def _set(iface: Any, vals: Values) -> None:
    iface.count, iface.name, iface.pair, iface.flag, iface.mode = vals


VALUES = st.tuples(
    st.integers(-3, 3),
    st.sampled_from(["", "a", "bc"]),
    st.tuples(st.integers(-2, 2), st.integers(-2, 2)),
    st.booleans(),
    st.integers(0, 1),
)

OPS = st.one_of(
    st.tuples(st.just("publish"), VALUES),  # the writer sets everything and writes
    st.tuples(st.just("write")),  # the writer writes again: only the timestamp is newer
    st.tuples(st.just("read")),
    st.tuples(st.just("edit_count"), st.integers(-9, 9)),
    st.tuples(st.just("edit_bad_count")),  # rejected: nothing changes
    st.tuples(st.just("edit_name"), st.sampled_from(["x", "yz"])),
    st.tuples(st.just("edit_pair"), st.integers(-5, 5)),
    st.tuples(st.just("edit_pair_element"), st.integers(-5, 5)),
    st.tuples(st.just("edit_flag")),
    st.tuples(st.just("edit_mode")),
    st.tuples(st.just("edit_set"), st.integers(-9, 9)),
    st.tuples(st.just("edit_from_bytes"), VALUES),
    st.tuples(st.just("save")),  # copy_private_to_buffer(0)
    st.tuples(st.just("load")),  # read_from_buffer(0)
    st.tuples(st.just("tick")),
)


@dataclass
class Model:
    """What the rules say: the shared block, the reader's view of it, its private copy."""

    shared: tuple[int, Values] = (0, ZERO)  # (timestamp sec, values)
    last: tuple[int, Values] = (0, ZERO)
    prev: tuple[int, Values] = (0, ZERO)
    new: bool = False
    priv: Values = ZERO
    buffer: Values = ZERO


def _block(ts: int, vals: Values) -> bytes:
    proto: Any = EditInterface()
    _set(proto, vals)
    raw = bytearray(proto.to_bytes())
    raw[0:8] = ts.to_bytes(8, "little", signed=True)
    return bytes(raw)


def _run(ops: list[tuple[Any, ...]]) -> None:
    fake = FakeClock(Time(1000, 0))
    clock = Clock()
    clock.set_time_source(fake)
    bb = LocalBlackBoard(clock)
    w: Any = bb.open_for_writing(EditInterface, "E", owner="w")
    r: Any = bb.open_for_reading(EditInterface, "E", owner="r")
    other: Any = bb.open_for_reading(EditInterface, "E", owner="other")
    r.resize_buffers(1)
    m = Model()
    try:
        for op in ops:
            _step(w, r, m, fake, op)
            _check(r, other, m)
    finally:
        bb.close_all()


def _step(w: Any, r: Any, m: Model, fake: FakeClock, op: tuple[Any, ...]) -> None:
    kind = op[0]
    if kind == "publish":
        _set(w, op[1])
        w.write()
        m.shared = (fake.get_time().sec, op[1])
    elif kind == "write":
        w.count = w.count  # a setter call: the write stamps the time
        w.write()
        m.shared = (fake.get_time().sec, m.shared[1])
    elif kind == "tick":
        fake.advance(1)
    elif kind == "read":
        r.read()
        if m.shared == m.last:
            m.new = False
        else:
            m.prev, m.last, m.new = m.last, m.shared, True
        m.priv = m.last[1]
    elif kind == "edit_count":
        r.count = op[1]
        m.priv = (op[1], *m.priv[1:])  # type: ignore[assignment]
    elif kind == "edit_bad_count":
        try:
            r.count = 2**40
        except ValueError:
            pass
        else:
            raise AssertionError("an out-of-range value was accepted")
    elif kind == "edit_name":
        r.name = op[1]
        m.priv = (m.priv[0], op[1], *m.priv[2:])  # type: ignore[assignment]
    elif kind == "edit_pair":
        r.pair = (op[1], op[1])
        m.priv = (*m.priv[:2], (op[1], op[1]), *m.priv[3:])  # type: ignore[assignment]
    elif kind == "edit_pair_element":
        r.set_element("pair", 1, op[1])
        p = m.priv[2]
        m.priv = (*m.priv[:2], (p[0], op[1]), *m.priv[3:])  # type: ignore[assignment]
    elif kind == "edit_flag":
        r.flag = not m.priv[3]
        m.priv = (*m.priv[:3], not m.priv[3], m.priv[4])  # type: ignore[assignment]
    elif kind == "edit_mode":
        r.mode = EditInterface.Mode(1 - m.priv[4])
        m.priv = (*m.priv[:4], 1 - m.priv[4])  # type: ignore[assignment]
    elif kind == "edit_set":
        r.set("count", op[1])
        m.priv = (op[1], *m.priv[1:])  # type: ignore[assignment]
    elif kind == "edit_from_bytes":
        r.from_bytes(_block(7, op[1]))
        m.priv = op[1]
    elif kind == "save":
        r.copy_private_to_buffer(0)
        m.buffer = m.priv
    elif kind == "load":
        r.read_from_buffer(0)
        m.priv = m.buffer
    else:  # pragma: no cover - the strategy lists every kind
        raise AssertionError(kind)


def _check(r: Any, other: Any, m: Model) -> None:
    assert _values(r) == m.priv
    assert r.to_bytes()[16:] == _block(0, m.priv)[16:]
    assert r._copy is (CopyState.NEW if m.new else CopyState.CURRENT)
    assert r.refreshed() is (m.new and m.last[0] > m.prev[0])
    assert r.changed() is (m.new and m.last[1] != m.prev[1])
    # no edit of the reader reaches the shared block or another reader
    block, _ = shared_block(r)
    expected = _block(m.shared[0], m.shared[1])
    assert block[:8] == expected[:8] and block[16:] == expected[16:]
    other.read()
    assert _values(other) == m.shared[1]


@settings(max_examples=300, deadline=None)
@given(st.lists(OPS, max_size=40))
def test_reader_edits_never_change_what_read_compares_with(ops: list[tuple[Any, ...]]) -> None:
    _run(ops)


def test_an_edit_after_a_new_read_is_undone_by_the_next_read() -> None:
    bb = LocalBlackBoard()
    try:
        w: Any = bb.open_for_writing(EditInterface, "E", owner="w")
        r: Any = bb.open_for_reading(EditInterface, "E", owner="r")
        w.count = 5
        w.write()
        r.read()
        assert r.count == 5 and r.changed() and r.refreshed()
        r.count = 9  # a local edit of the block the read found
        r.name = "x"
        assert (r.count, r.name) == (9, "x")
        r.read()  # nothing new: back to what was read, and nothing counts as new
        assert (r.count, r.name) == (5, "")
        assert not r.changed() and not r.refreshed()
        w.count = 6
        w.write()
        r.count = 42
        r.read()  # new: compared with the block read before (5), not with the edit (42)
        assert r.count == 6 and r.changed()
        r.read()
        assert r.count == 6 and not r.changed()
    finally:
        bb.close_all()


def test_a_held_field_view_of_a_dropped_reader_still_stores() -> None:
    bb = LocalBlackBoard()
    w: Any = bb.open_for_writing(EditInterface, "E", owner="w")
    r: Any = bb.open_for_reading(EditInterface, "E", owner="r")
    w.count = 3
    w.write()
    r.read()
    view = r._cv  # the guarded view of the block the read found
    bb.close(r)
    del r
    assert view.__dict__["_owner"]() is None
    view.f16 = 11  # the owner is gone: a plain store into the view's own buffer
    assert view.f16 == 11
    bb.close_all()
