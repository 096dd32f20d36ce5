"""``write()`` stamps the system time exactly as ``sec_usec(time_ns())`` (SPEC §2.4, §23 P1).

``write()`` keeps the second of its last stamp and derives a stamp within it with one
subtraction; these tests feed it chosen clock readings — within a second, across second
boundaries, backwards, before the epoch — and compare each stamp with ``sec_usec``.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import pytest

import fawkes.interface.interface as interface_module
from fawkes.blackboard import LocalBlackBoard
from fawkes.clock.time import Time, sec_usec
from fawkes.interface import Interface, field


class StampInterface(Interface):
    """One int field to set before each write."""

    value: int = field("int32", "a value")


_S = 1_000_000_000
_READINGS = [
    1_766_000_000 * _S + 123_456_789,
    1_766_000_000 * _S + 123_456_999,  # same microsecond
    1_766_000_000 * _S + 999_999_999,  # last ns of the second
    1_766_000_001 * _S,  # first ns of the next
    1_766_000_001 * _S + 999,
    1_766_000_000 * _S + 5,  # backwards, into the previous second
    1_766_000_100 * _S + 500_000_000,  # a jump ahead
    0,
    999,
    -1,  # before the epoch: floor division, as sec_usec
    -(3 * _S) - 1_500,
    1_766_000_100 * _S + 500_000_001,
]


def test_each_stamp_is_sec_usec_of_the_clock(monkeypatch: pytest.MonkeyPatch) -> None:
    readings = iter(_READINGS)
    monkeypatch.setattr(interface_module, "_time_ns", lambda: next(readings))
    bb = LocalBlackBoard()
    try:
        w: Any = bb.open_for_writing(StampInterface, "x", owner="w")
        r: Any = bb.open_for_reading(StampInterface, "x", owner="r")
        for i, ns in enumerate(_READINGS):
            w.value = i
            w.write()
            assert w.timestamp() == Time(*sec_usec(ns)), ns
            r.read()
            assert r.timestamp() == Time(*sec_usec(ns)), ns
    finally:
        bb.close_all()


def test_stamps_follow_the_real_clock_from_many_threads() -> None:
    bb = LocalBlackBoard()
    errors: list[str] = []
    try:
        writers: list[Any] = [
            bb.open_for_writing(StampInterface, f"t{i}", owner=f"w{i}") for i in range(4)
        ]

        def run(w: Any) -> None:
            for k in range(2000):
                lo = sec_usec(time.time_ns())
                w.value = k
                w.write()
                hi = sec_usec(time.time_ns())
                got = (w.timestamp().sec, w.timestamp().usec)
                if not lo <= got <= hi:
                    errors.append(f"{got} not in [{lo}, {hi}]")
                    return

        threads = [threading.Thread(target=run, args=(w,), daemon=True) for w in writers]
        for t in threads:
            t.start()
        for t in threads:
            t.join(30)
        assert not any(t.is_alive() for t in threads)
    finally:
        bb.close_all()
    assert errors == []


def test_no_setter_no_stamp_and_a_given_stamp_stays() -> None:
    bb = LocalBlackBoard()
    try:
        w: Any = bb.open_for_writing(StampInterface, "x", owner="w")
        w.value = 1
        w.write()
        first = w.timestamp()
        w.write()  # nothing set: the stamp stays
        assert w.timestamp() == first
        w.set_auto_timestamping(False)
        w.set_timestamp(Time(5, 6))
        w.value = 2
        w.write()
        assert w.timestamp() == Time(5, 6)
    finally:
        bb.close_all()
