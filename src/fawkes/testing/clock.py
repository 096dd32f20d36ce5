"""``FakeClock``: a time source that only moves when a test says so (like trio's MockClock).

Install it as the application's time source (``app.clock.set_time_source(fake)``, which
:class:`~fawkes.testing.Harness` does) and ``clock.now()``, ``self.clock.now()`` of threads and
every interface timestamp give the fake time. The main loop's pacing is unaffected: it runs
on the system's monotonic clock.
"""

from __future__ import annotations

import math
import threading

from fawkes.clock.time import Time

__all__ = ["FakeClock"]

#: Where a FakeClock starts unless told otherwise: not the zero time ``Time(0, 0)``, which
#: marks an interface nobody wrote yet.
DEFAULT_START = Time(1000, 0)


def _as_time(value: Time | float, what: str) -> Time:
    if isinstance(value, Time):
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{what}: expected a Time or float seconds, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{what}: {value!r} is not a finite number of seconds")
    return Time.from_float(float(value))


class FakeClock:
    """A manually driven time source (a :class:`~fawkes.clock.TimeSource`).

    Thread-safe: threads may read it while the test advances it.

    Args:
        start: The initial time (a ``Time`` or float seconds); default ``Time(1000, 0)``.
    """

    def __init__(self, start: Time | float = DEFAULT_START) -> None:
        self._lock = threading.Lock()
        self._now = _as_time(start, "FakeClock(start)")

    def get_time(self) -> Time:
        """The current fake time (the ``TimeSource`` protocol)."""
        with self._lock:
            return self._now

    def now(self) -> Time:
        """Same as :meth:`get_time`."""
        return self.get_time()

    def advance(self, seconds: float) -> Time:
        """Move the time forward by ``seconds`` (0 is allowed) and return the new time.

        Raises:
            ValueError: If ``seconds`` is negative or not finite (use :meth:`set` to go back).
            TypeError: If ``seconds`` is not a number.
        """
        if isinstance(seconds, bool) or not isinstance(seconds, (int, float)):
            raise TypeError(f"FakeClock.advance: expected seconds as a number, got {seconds!r}")
        if not math.isfinite(seconds) or seconds < 0:
            raise ValueError(
                f"FakeClock.advance: {seconds!r} is not a non-negative number of seconds"
            )
        with self._lock:
            self._now = self._now + float(seconds)
            return self._now

    def set(self, t: Time | float) -> None:
        """Jump to ``t`` (a ``Time`` or float seconds), forwards or backwards."""
        new = _as_time(t, "FakeClock.set")
        with self._lock:
            self._now = new

    def __repr__(self) -> str:
        return f"FakeClock({self.get_time()!r})"
