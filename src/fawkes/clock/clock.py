"""``Clock``: the time source of one Application, which a simulator can take over."""

from __future__ import annotations

import threading
from typing import Protocol, runtime_checkable

from fawkes.clock.time import Time

__all__ = ["Clock", "TimeSource"]


@runtime_checkable
class TimeSource(Protocol):
    """Anything that tells the time: an object with ``get_time() -> Time``.

    A simulator provides one through ``TimeSourceAspect``; the clock then follows it.
    """

    def get_time(self) -> Time:
        """Return the current time of this source."""
        ...


class Clock:
    """The clock of an Application (Fawkes' ``fawkes::Clock``, but not a singleton).

    Without an external time source it returns the system time. With one registered
    (``set_time_source``), ``now()`` returns the source's time; ``system_now()`` always gives
    the wall-clock time, which the main loop uses for pacing unless configured otherwise.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        #: The external time source, or None (read-only; use :meth:`set_time_source`).
        self.source: TimeSource | None = None

    def now(self) -> Time:
        """The current time: the external source's if one is set, else the system time."""
        source = self.source
        if source is not None:
            return source.get_time()
        return Time.now_system()

    def system_now(self) -> Time:
        """The current system (wall-clock) time, whatever source is set."""
        return Time.now_system()

    def set_time_source(self, source: TimeSource | None) -> None:
        """Make the clock follow ``source``; None goes back to the system time.

        Raises:
            ValueError: If another source is set already (at most one time source).
        """
        with self._lock:
            if source is not None and self.source is not None and self.source is not source:
                raise ValueError("the clock already has an external time source")
            self.source = source

    def time_source(self) -> TimeSource | None:
        """The external time source, or None if the clock follows the system time."""
        return self.source

    def is_ext_default_timesource(self) -> bool:
        """True if an external time source is set (Fawkes' name for it)."""
        return self.source is not None
