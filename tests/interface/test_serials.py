"""Instance serials: random version-4 UUIDs from a pool filled by one system call per 64.

``Interface.__init__`` no longer calls ``uuid.uuid4()`` (a system call and UUID's Python
``__init__`` per instance, about a quarter of ``open_for_reading()``, SPEC §23 P10open); the
serials must still be what ``uuid4()`` gives: RFC 4122 version-4 UUIDs, unique, equal and
hashing like any ``UUID`` of the same value, and never repeated by a forked child.
"""

from __future__ import annotations

import multiprocessing
import pickle
import threading
import uuid

import fawkes.interface.interface as iface_mod
from fawkes.blackboard import LocalBlackBoard
from fawkes.interface import Interface
from fawkes.interface import field as ifield


class SerialInterface(Interface):
    """A minimal interface."""

    value: int = ifield("int32", "A value.")


def test_serials_are_version_4_uuids_like_uuid4s() -> None:
    serials = [iface_mod._new_serial() for _ in range(3 * iface_mod._SERIAL_BATCH + 5)]
    assert len(set(serials)) == len(serials)  # across several refills of the pool
    for s in serials:
        assert type(s) is uuid.UUID
        assert s.version == 4 and s.variant == uuid.RFC_4122
        same = uuid.UUID(str(s))
        assert same == s and hash(same) == hash(s) and same.bytes == s.bytes
        assert s.is_safe is uuid.SafeUUID.unknown
        assert pickle.loads(pickle.dumps(s)) == s
    # 122 random bits: not a counter, not one value with a few bits changed
    assert len({s.int >> 96 for s in serials}) > len(serials) // 2


def test_the_fast_and_the_public_constructor_agree() -> None:
    n = iface_mod._serial_int()
    fast = iface_mod._uuid_from_int_fast(n)
    public = iface_mod._uuid_from_int_checked(n)
    assert (fast, str(fast), hash(fast), fast.is_safe) == (
        public,
        str(public),
        hash(public),
        public.is_safe,
    )


def test_every_opened_instance_has_its_own_serial() -> None:
    bb = LocalBlackBoard()
    try:
        w = bb.open_for_writing(SerialInterface, "S", owner="w")
        readers = [bb.open_for_reading(SerialInterface, "S", owner=f"r{i}") for i in range(50)]
        serials = {w.serial(), *(r.serial() for r in readers)}
        assert len(serials) == 51
        assert all(s.version == 4 for s in serials)
    finally:
        bb.close_all()


def test_threads_never_share_a_serial() -> None:
    got: list[list[uuid.UUID]] = [[] for _ in range(4)]

    def run(out: list[uuid.UUID]) -> None:
        for _ in range(500):
            out.append(iface_mod._new_serial())

    threads = [threading.Thread(target=run, args=(out,)) for out in got]
    for t in threads:
        t.start()
    for t in threads:
        t.join(10)
    flat = [s for out in got for s in out]
    assert len(flat) == 2000 and len(set(flat)) == 2000


def _child_serial(conn: multiprocessing.connection.Connection) -> None:
    conn.send(iface_mod._new_serial().int)
    conn.close()


def test_a_forked_child_does_not_repeat_the_parents_serials() -> None:
    iface_mod._new_serial()  # the pool holds entries now
    assert iface_mod._SERIAL_POOL
    parent_next = iface_mod._SERIAL_POOL[-1]  # what the parent hands out next
    ctx = multiprocessing.get_context("fork")
    here, there = ctx.Pipe()
    p = ctx.Process(target=_child_serial, args=(there,))
    p.start()
    try:
        assert here.poll(20)
        child = here.recv()
    finally:
        p.join(20)
        here.close()
        there.close()
    assert p.exitcode == 0
    assert child != parent_next
    assert iface_mod._new_serial().int == parent_next
