"""``Time``: a time stamp or duration in seconds and microseconds (``fawkes::Time``)."""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from operator import itemgetter
from typing import TYPE_CHECKING, Any

__all__ = ["Time", "sec_usec"]

_USEC = 1_000_000
# tuple.__new__(Time, (sec, usec)): a Time in one C call.
_tuple_new: Callable[[type[Time], tuple[int, int]], Time] = tuple.__new__
_tuple_eq = tuple.__eq__
_tuple_lt = tuple.__lt__
_tuple_le = tuple.__le__
_first = itemgetter(0)
_second = itemgetter(1)


def _order_error(op: str, a: object, b: object) -> TypeError:
    """The TypeError Python gives for an unsupported comparison."""
    return TypeError(
        f"'{op}' not supported between instances of '{type(a).__name__}' and '{type(b).__name__}'"
    )


def sec_usec(ns: int) -> tuple[int, int]:
    """Nanoseconds since the epoch as ``(sec, usec)`` (what interface timestamps hold)."""
    return ns // 1_000_000_000, (ns // 1000) % _USEC


class Time(tuple[int, int]):
    """A time stamp (seconds and microseconds since the epoch of its clock).

    Instances are immutable and hashable. ``Time - Time`` gives float seconds,
    ``Time + float`` and ``Time - float`` give a new ``Time``. ``Time(0, 0)`` is the zero
    time that an interface nobody wrote yet carries.

    A ``tuple`` subclass underneath (``(sec, usec)``), so that a ``Time`` is built in one C
    call where many are made at once (``list_all()`` builds one per interface, SPEC §23 P10)
    and ``sec``/``usec`` are C-level getters. It still behaves as a time, not as a tuple:
    it equals only another ``Time``, orders only against a ``Time``, and ``+``/``*`` do not
    concatenate or repeat.

    Args:
        sec: Whole seconds (may be negative for durations).
        usec: Microseconds; values outside ``0..999999`` are normalised into ``sec``.
    """

    __slots__ = ()

    def __new__(cls, sec: int = 0, usec: int = 0) -> Time:
        if type(sec) is int and type(usec) is int and 0 <= usec < _USEC:
            return _tuple_new(cls, (sec, usec))
        if isinstance(sec, bool) or not isinstance(sec, int):
            raise TypeError(f"Time sec must be int, got {sec!r}")
        if isinstance(usec, bool) or not isinstance(usec, int):
            raise TypeError(f"Time usec must be int, got {usec!r}")
        extra, usec = divmod(usec, _USEC)
        return _tuple_new(cls, (int(sec) + extra, int(usec)))

    def __getnewargs__(self) -> tuple[int, int]:
        return (self[0], self[1])

    @classmethod
    def from_float(cls, seconds: float) -> Time:
        """Build a ``Time`` from float seconds (rounded to the microsecond)."""
        total = round(seconds * _USEC)
        return cls(0, total)

    @classmethod
    def now_system(cls) -> Time:
        """The current system (wall-clock) time."""
        return cls(*sec_usec(_time.time_ns()))

    if TYPE_CHECKING:

        @property
        def sec(self) -> int:
            """Whole seconds."""

        @property
        def usec(self) -> int:
            """Microseconds, ``0 <= usec < 1_000_000``."""

    else:  # C-level getters: the tuple's items
        sec = property(_first, doc="Whole seconds.")
        usec = property(_second, doc="Microseconds, ``0 <= usec < 1_000_000``.")
        # The former slot names, for code that read them.
        _sec = property(_first)
        _usec = property(_second)

    def to_float(self) -> float:
        """The time as float seconds."""
        return self[0] + self[1] / _USEC

    def in_usec(self) -> int:
        """The time as integer microseconds."""
        return self[0] * _USEC + self[1]

    def is_zero(self) -> bool:
        """True for the zero time ``Time(0, 0)``."""
        return self[0] == 0 and self[1] == 0

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("Time is immutable")

    def __sub__(self, other: Time | float) -> float | Time:
        if isinstance(other, Time):
            return (self.in_usec() - other.in_usec()) / _USEC
        if isinstance(other, (int, float)) and not isinstance(other, bool):
            if not math.isfinite(other):
                raise ValueError(f"cannot subtract {other!r} seconds from a Time")
            return Time(0, self.in_usec() - round(other * _USEC))
        return NotImplemented

    def __add__(self, other: float) -> Time:  # type: ignore[override]
        if isinstance(other, (int, float)) and not isinstance(other, bool):
            if not math.isfinite(other):
                raise ValueError(f"cannot add {other!r} seconds to a Time")
            return Time(0, self.in_usec() + round(other * _USEC))
        return NotImplemented

    def __radd__(self, other: float) -> Time:
        if isinstance(other, tuple):  # else tuple's own + would concatenate
            raise TypeError(
                f"unsupported operand type(s) for +: '{type(other).__name__}' and 'Time'"
            )
        return self.__add__(other)

    def __mul__(self, other: object) -> Any:  # not a tuple: no repetition
        return NotImplemented

    __rmul__ = __mul__

    # Comparisons: only with another Time. A plain tuple is not equal, and ordering against
    # one raises TypeError (tuple's own comparison would otherwise answer).
    def __eq__(self, other: object) -> bool:
        if isinstance(other, Time):
            return _tuple_eq(self, other)
        if isinstance(other, tuple):
            return False
        return NotImplemented

    def __ne__(self, other: object) -> bool:
        if isinstance(other, Time):
            return not _tuple_eq(self, other)
        if isinstance(other, tuple):
            return True
        return NotImplemented

    def __lt__(self, other: object) -> bool:
        if isinstance(other, Time):
            return _tuple_lt(self, other)
        if isinstance(other, tuple):
            raise _order_error("<", self, other)
        return NotImplemented

    def __le__(self, other: object) -> bool:
        if isinstance(other, Time):
            return _tuple_le(self, other)
        if isinstance(other, tuple):
            raise _order_error("<=", self, other)
        return NotImplemented

    def __gt__(self, other: object) -> bool:
        if isinstance(other, Time):
            return _tuple_lt(other, self)
        if isinstance(other, tuple):
            raise _order_error(">", self, other)
        return NotImplemented

    def __ge__(self, other: object) -> bool:
        if isinstance(other, Time):
            return _tuple_le(other, self)
        if isinstance(other, tuple):
            raise _order_error(">=", self, other)
        return NotImplemented

    # hash((sec, usec)), as before.
    __hash__ = tuple.__hash__

    def __float__(self) -> float:
        return self.to_float()

    def __bool__(self) -> bool:
        return not self.is_zero()

    def __repr__(self) -> str:
        return f"Time({self[0]}, {self[1]})"

    def __str__(self) -> str:
        return f"{self[0]}.{self[1]:06d}"
