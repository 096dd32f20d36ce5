"""Time and clocks (Fawkes' ``libs/utils/time``): ``Time``, ``Clock`` and time sources."""

from fawkes.clock.clock import Clock, TimeSource
from fawkes.clock.time import Time

__all__ = ["Clock", "Time", "TimeSource"]
