"""``Time`` is a tuple underneath but behaves only as a time (SPEC §16; §23 P10).

``Time`` became a ``tuple`` subclass so that listings build one in one C call; these tests
pin that nothing of a tuple's own comparison or arithmetic leaks into it.
"""

from __future__ import annotations

import copy
import pickle
from typing import Any

import pytest

from fawkes.clock import Time


def test_equal_only_to_another_time() -> None:
    t = Time(1, 2)
    assert t == Time(1, 2) and not t != Time(1, 2)
    assert t != Time(1, 3) and not t == Time(1, 3)
    plain: Any = (1, 2)
    assert t != plain and not t == plain
    assert plain != t and not plain == t
    assert t != [1, 2] and t != 1.000002
    assert hash(t) == hash((1, 2)) == hash(Time(1, 2))
    assert len({Time(1, 2), Time(1, 2), Time(2, 0)}) == 2


@pytest.mark.parametrize("other", [(1, 3), [1, 3], 5, 1.5, "x"])
def test_orders_only_against_a_time(other: Any) -> None:
    t: Any = Time(1, 2)
    assert eval("t < Time(1, 3)", {"t": t, "Time": Time})
    for op in ("<", "<=", ">", ">="):
        with pytest.raises(TypeError, match="not supported"):
            eval(f"t {op} other", {"t": t, "other": other})
        with pytest.raises(TypeError, match="not supported"):
            eval(f"other {op} t", {"t": t, "other": other})


def test_ordering_and_sorting_of_times() -> None:
    a, b, c = Time(1, 999_999), Time(2, 0), Time(-1, 5)
    assert c < a < b and b > a > c and a <= a and a >= a
    assert sorted([b, a, c]) == [c, a, b]
    assert max(a, b) is b and min(a, c) is c


def test_no_tuple_arithmetic() -> None:
    t: Any = Time(1, 2)
    for expr in ("t * 2", "2 * t", "t + (1,)", "(1,) + t", "t + 'x'"):
        with pytest.raises(TypeError):
            eval(expr, {"t": t})
    assert t + 0.5 == Time(1, 500_002)
    assert 0.5 + t == Time(1, 500_002)
    assert t - 1.0 == Time(0, 2)
    assert Time(3, 0) - Time(1, 500_000) == pytest.approx(1.5)


def test_immutable_and_normalised() -> None:
    t: Any = Time(1, 2_500_000)
    assert (t.sec, t.usec) == (3, 500_000)
    assert Time(0, -1) == Time(-1, 999_999)
    with pytest.raises(AttributeError, match="immutable"):
        t.sec = 5
    with pytest.raises(AttributeError, match="immutable"):
        t.other = 5
    with pytest.raises(TypeError, match="sec must be int"):
        Time(1.5, 0)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="usec must be int"):
        Time(1, True)
    assert repr(t) == "Time(3, 500000)" and str(t) == "3.500000"
    assert float(Time(1, 500_000)) == 1.5 and Time(2, 3).in_usec() == 2_000_003
    assert not Time() and Time(0, 1) and Time().is_zero()


def test_copy_and_pickle_keep_the_value() -> None:
    t = Time(1_766_000_000, 123_456)
    for other in (copy.copy(t), copy.deepcopy(t), pickle.loads(pickle.dumps(t))):
        assert type(other) is Time and other == t
