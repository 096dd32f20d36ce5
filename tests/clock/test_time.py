"""Tests of fawkes.clock.Time and Clock."""

import pytest

from fawkes.clock import Clock, Time


def test_time_arithmetic_and_normalisation() -> None:
    t = Time(1, 1_500_000)
    assert (t.sec, t.usec) == (2, 500_000)
    assert Time(3, 0) - Time(1, 500_000) == pytest.approx(1.5)
    assert Time(1, 0) + 0.25 == Time(1, 250_000)
    assert Time(1, 0) - 0.5 == Time(0, 500_000)
    assert Time(1, 0) < Time(1, 1) <= Time(1, 1)
    assert Time(0, 0).is_zero() and not Time(0, 0)


def test_time_rejects_bad_input() -> None:
    with pytest.raises(TypeError):
        Time("1", 0)  # type: ignore[arg-type]
    with pytest.raises(AttributeError):
        Time(1, 0).sec = 5  # type: ignore[misc]


def test_clock_follows_time_source() -> None:
    class Fake:
        def get_time(self) -> Time:
            return Time(42, 7)

    c = Clock()
    assert c.now().sec > 1_000_000_000
    src = Fake()
    c.set_time_source(src)
    assert c.now() == Time(42, 7)
    with pytest.raises(ValueError):
        c.set_time_source(Fake())
    c.set_time_source(None)
    assert c.now().sec > 1_000_000_000
