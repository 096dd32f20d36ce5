"""``Time``: a time stamp or duration in seconds and microseconds (``fawkes::Time``)."""

from __future__ import annotations

import math
import time as _time
from functools import total_ordering

__all__ = ["Time", "sec_usec"]

_USEC = 1_000_000


def sec_usec(ns: int) -> tuple[int, int]:
    """Nanoseconds since the epoch as ``(sec, usec)`` (what interface timestamps hold)."""
    return ns // 1_000_000_000, (ns // 1000) % _USEC


@total_ordering
class Time:
    """A time stamp (seconds and microseconds since the epoch of its clock).

    Instances are immutable and hashable. ``Time - Time`` gives float seconds,
    ``Time + float`` and ``Time - float`` give a new ``Time``. ``Time(0, 0)`` is the zero
    time that an interface nobody wrote yet carries.

    Args:
        sec: Whole seconds (may be negative for durations).
        usec: Microseconds; values outside ``0..999999`` are normalised into ``sec``.
    """

    __slots__ = ("_sec", "_usec")

    _sec: int
    _usec: int

    def __init__(self, sec: int = 0, usec: int = 0) -> None:
        if type(sec) is int and type(usec) is int and 0 <= usec < _USEC:
            object.__setattr__(self, "_sec", sec)
            object.__setattr__(self, "_usec", usec)
            return
        if isinstance(sec, bool) or not isinstance(sec, int):
            raise TypeError(f"Time sec must be int, got {sec!r}")
        if isinstance(usec, bool) or not isinstance(usec, int):
            raise TypeError(f"Time usec must be int, got {usec!r}")
        extra, usec = divmod(usec, _USEC)
        object.__setattr__(self, "_sec", sec + extra)
        object.__setattr__(self, "_usec", usec)

    @classmethod
    def from_float(cls, seconds: float) -> Time:
        """Build a ``Time`` from float seconds (rounded to the microsecond)."""
        total = round(seconds * _USEC)
        return cls(0, total)

    @classmethod
    def now_system(cls) -> Time:
        """The current system (wall-clock) time."""
        return cls(*sec_usec(_time.time_ns()))

    @property
    def sec(self) -> int:
        """Whole seconds."""
        return self._sec

    @property
    def usec(self) -> int:
        """Microseconds, ``0 <= usec < 1_000_000``."""
        return self._usec

    def to_float(self) -> float:
        """The time as float seconds."""
        return self._sec + self._usec / _USEC

    def in_usec(self) -> int:
        """The time as integer microseconds."""
        return self._sec * _USEC + self._usec

    def is_zero(self) -> bool:
        """True for the zero time ``Time(0, 0)``."""
        return self._sec == 0 and self._usec == 0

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

    def __add__(self, other: float) -> Time:
        if isinstance(other, (int, float)) and not isinstance(other, bool):
            if not math.isfinite(other):
                raise ValueError(f"cannot add {other!r} seconds to a Time")
            return Time(0, self.in_usec() + round(other * _USEC))
        return NotImplemented

    __radd__ = __add__

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Time):
            return self._sec == other._sec and self._usec == other._usec
        return NotImplemented

    def __lt__(self, other: Time) -> bool:
        if isinstance(other, Time):
            return (self._sec, self._usec) < (other._sec, other._usec)
        return NotImplemented

    def __hash__(self) -> int:
        return hash((self._sec, self._usec))

    def __float__(self) -> float:
        return self.to_float()

    def __bool__(self) -> bool:
        return not self.is_zero()

    def __repr__(self) -> str:
        return f"Time({self._sec}, {self._usec})"

    def __str__(self) -> str:
        return f"{self._sec}.{self._usec:06d}"
