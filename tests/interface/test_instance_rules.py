"""Random call sequences against the rules of an instance's state (InstanceBinding, CopyState).

A writer and a reader of one interface on a local blackboard with a fake clock get random
sequences of set / write / read / set_timestamp / from_bytes / read_from_buffer / auto
time-stamping / enqueue / pop / close calls. A small model written from the documented rules
(``Interface.write`` / ``read``, :mod:`fawkes.interface.state`, :mod:`fawkes.interface.binding`)
predicts every observable result: values and timestamps, ``refreshed()``/``changed()``,
message ids and queue contents, and which calls raise once an instance is closed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fawkes.blackboard import LocalBlackBoard
from fawkes.clock import Clock, Time
from fawkes.errors import InterfaceError, InterfaceInvalidError, NoWritingInstanceError
from fawkes.interface import CopyState, Interface, Lifecycle, Message
from fawkes.interface import field as ifield
from fawkes.interface import ref as iref
from fawkes.interface.binding import InstanceBinding
from fawkes.testing import FakeClock


class RuleInterface(Interface):
    """The interface of the property test: one value, one message."""

    value: int = ifield("int32", "A value.")

    class SetValueMessage(Message):
        value: int = iref()


OPS = st.one_of(
    st.tuples(st.just("set"), st.integers(-5, 5)),
    st.tuples(st.just("write")),
    st.tuples(st.just("read")),
    st.tuples(st.just("tick"), st.integers(1, 3)),
    st.tuples(st.just("auto"), st.booleans()),
    st.tuples(st.just("set_ts"), st.integers(1, 50)),
    st.tuples(st.just("from_bytes"), st.integers(-5, 5), st.integers(1, 50)),
    st.tuples(st.just("save")),
    st.tuples(st.just("load")),
    st.tuples(st.just("enqueue"), st.integers(-5, 5)),
    st.tuples(st.just("pop")),
    st.tuples(st.just("close_writer")),
    st.tuples(st.just("close_reader")),
)


@dataclass
class Model:
    """What the rules say the instances hold."""

    now: int = 1000
    shared: tuple[int, int] = (0, 0)  # (timestamp sec, value)
    w_priv: tuple[int, int] = (0, 0)
    w_state: CopyState = CopyState.CLOCK
    w_set: bool = False
    auto: bool = True
    buffer: tuple[int, int] = (0, 0)
    r_last: tuple[int, int] = (0, 0)
    r_prev: tuple[int, int] = (0, 0)
    r_new: bool = False
    w_open: bool = True
    r_open: bool = True
    next_id: int = 1
    queue: list[tuple[int, int]] = field(default_factory=list)  # (msgid, value)

    def write(self) -> None:
        ts, val = self.w_priv
        if self.w_state is not CopyState.GIVEN:
            if self.w_state is CopyState.BUFFER:
                ts = self.shared[0]
            if self.w_set and self.auto:
                ts = self.now
        self.w_priv = (ts, val)
        self.shared = (ts, val)
        self.w_set = False
        self.w_state = CopyState.CLOCK


def _priv(iface: Interface) -> tuple[int, int]:
    return iface.timestamp().sec, iface.value  # type: ignore[attr-defined]


def _block(ts: int, value: int) -> bytes:
    proto = RuleInterface()
    proto.value = value  # type: ignore[attr-defined]
    raw = bytearray(proto.to_bytes())
    raw[0:8] = ts.to_bytes(8, "little", signed=True)
    raw[8:16] = bytes(8)
    return bytes(raw)


def _run(ops: list[tuple[Any, ...]]) -> None:
    fake = FakeClock(Time(1000, 0))
    clock = Clock()
    clock.set_time_source(fake)
    bb = LocalBlackBoard(clock)
    w = bb.open_for_writing(RuleInterface, "P", owner="w")
    r = bb.open_for_reading(RuleInterface, "P", owner="r")
    w.resize_buffers(1)
    m = Model()
    try:
        for op in ops:
            _step(bb, w, r, m, fake, op)
            _check(w, r, m)
    finally:
        bb.close_all()
    assert w.is_valid() is False and r.is_valid() is False


def _step(
    bb: LocalBlackBoard, w: Any, r: Any, m: Model, fake: FakeClock, op: tuple[Any, ...]
) -> None:
    kind = op[0]
    if kind == "tick":
        fake.advance(op[1])
        m.now += op[1]
    elif kind == "set":
        w.value = op[1]
        m.w_priv = (m.w_priv[0], op[1])
        m.w_set = True
    elif kind == "auto":
        w.set_auto_timestamping(op[1])
        m.auto = op[1]
    elif kind == "set_ts":
        if m.auto:
            with pytest.raises(InterfaceError):
                w.set_timestamp(Time(op[1], 0))
        else:
            w.set_timestamp(Time(op[1], 0))
            m.w_priv = (op[1], m.w_priv[1])
            m.w_state = CopyState.GIVEN
    elif kind == "from_bytes":
        w.from_bytes(_block(op[2], op[1]))
        m.w_priv = (op[2], op[1])
        m.w_set = True
        m.w_state = CopyState.GIVEN
    elif kind == "save":
        w.copy_private_to_buffer(0)
        m.buffer = m.w_priv
    elif kind == "load":
        w.read_from_buffer(0)
        m.w_priv = m.buffer
        m.w_set = True
        if m.w_state is not CopyState.GIVEN:
            m.w_state = CopyState.BUFFER
    elif kind == "write":
        if not m.w_open:
            with pytest.raises(InterfaceInvalidError):
                w.write()
            return
        w.write()
        m.write()
    elif kind == "read":
        if not m.r_open:
            with pytest.raises(InterfaceInvalidError):
                r.read()
            return
        r.read()
        if m.shared != m.r_last:
            m.r_prev, m.r_last, m.r_new = m.r_last, m.shared, True
        else:
            m.r_new = False
    elif kind == "enqueue":
        msg = RuleInterface.SetValueMessage(value=op[1])
        if not m.r_open:
            with pytest.raises(InterfaceInvalidError):
                r.msgq_enqueue(msg)
            return
        if not m.w_open:
            with pytest.raises(NoWritingInstanceError):
                r.msgq_enqueue(msg)
            assert not msg.enqueued()
            return
        assert r.msgq_enqueue(msg) == m.next_id
        assert msg.enqueued() and msg.id() == m.next_id and msg.sender_id() == r.serial()
        assert msg.time_enqueued() == Time(m.now, 0)
        m.queue.append((m.next_id, op[1]))
        m.next_id += 1
    elif kind == "pop":
        if not m.w_open:
            with pytest.raises(InterfaceInvalidError):
                w.msgq_pop()
            return
        got = w.msgq_pop()
        if m.queue:
            msgid, value = m.queue.pop(0)
            assert got is not None and (got.id(), got.value) == (msgid, value)
        else:
            assert got is None
    elif kind == "close_writer":
        w.close()
        w.close()  # twice: a no-op
        m.w_open = False
        m.queue.clear()
    elif kind == "close_reader":
        r.close()
        m.r_open = False


def _check(w: Any, r: Any, m: Model) -> None:
    assert w.is_valid() is m.w_open and r.is_valid() is m.r_open
    assert (w._life is Lifecycle.OPEN) is m.w_open
    assert (w._life is Lifecycle.CLOSED) is not m.w_open
    # the data paths' gate: the mediator exactly while OPEN
    for inst in (w, r):
        assert inst._live is (inst._m if inst._life is Lifecycle.OPEN else None)
    assert _priv(w) == m.w_priv
    assert w.refreshed() is m.w_set
    # the copy states of the two roles never mix
    assert w._copy in (CopyState.CLOCK, CopyState.GIVEN, CopyState.BUFFER)
    assert r._copy in (CopyState.CURRENT, CopyState.NEW)
    if m.w_open:
        assert w._copy is m.w_state
        assert w.msgq_size() == len(m.queue)
    assert _priv(r) == m.r_last
    assert r.refreshed() is (m.r_new and m.r_last[0] > m.r_prev[0])
    assert r.changed() is (m.r_new and m.r_last[1] != m.r_prev[1])


@settings(max_examples=300, deadline=None)
@given(st.lists(OPS, max_size=40))
def test_random_call_sequences_follow_the_rules(ops: list[tuple[Any, ...]]) -> None:
    _run(ops)


def test_a_given_timestamp_survives_a_loaded_buffer() -> None:
    # set_timestamp, then read_from_buffer: the write publishes the buffer's timestamp
    _run([("auto", False), ("save",), ("set_ts", 7), ("load",), ("write",), ("read",)])


def test_an_unbound_instance_is_unbound_and_not_valid() -> None:
    iface = RuleInterface()
    assert iface._life is Lifecycle.UNBOUND and not iface.is_valid()
    assert iface._live is None
    with pytest.raises(InterfaceInvalidError):
        iface.read()


def test_lose_restore_rebind_move_the_data_paths_gate() -> None:
    """INVALID closes read/write/msgq_enqueue; restore/rebind open them again (rule 2)."""
    bb = LocalBlackBoard()
    try:
        w: Any = bb.open_for_writing(RuleInterface, "gate")
        r: Any = bb.open_for_reading(RuleInterface, "gate")
        rb = InstanceBinding.of(r)
        mediator = r._m
        rb.lose()
        assert r._live is None and not r.is_valid()
        for call in (r.read, lambda: r.msgq_enqueue(RuleInterface.SetValueMessage(value=1))):
            with pytest.raises(InterfaceInvalidError):
                call()
        rb.restore(r.serial(), r.mem_serial())
        assert r._live is mediator and r.is_valid()
        w.value = 4
        w.write()
        r.read()
        assert r.value == 4
        wb = InstanceBinding.of(w)
        wb.lose(drop_queue=True)
        assert w._live is None
        with pytest.raises(InterfaceInvalidError):
            w.write()
        wb.rebind(mediator, w.serial())
        assert w._live is mediator
        w.value = 5
        w.write()
        r.read()
        assert r.value == 5
        r.close()
        assert r._live is None and r._m is mediator  # the mediator is kept, the gate shut
    finally:
        bb.close_all()
