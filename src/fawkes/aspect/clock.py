"""``ClockAspect``: gives a thread ``self.clock``; ``TimeSourceAspect``: provides the time.

With a ``TimeSourceAspect`` thread (a simulator) loaded, the application's clock follows its
``time_source`` (an object with ``get_time() -> Time``): ``self.clock.now()`` and interface
timestamps then give simulated time. At most one time source exists at a time.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from fawkes.aspect.aspect import Aspect, AspectIniFin, AspectResource
from fawkes.clock.clock import Clock, TimeSource

if TYPE_CHECKING:
    from fawkes.core.thread import Thread

__all__ = ["ClockAspect", "ClockAspectIniFin", "TimeSourceAspect", "TimeSourceAspectIniFin"]


class ClockAspect(Aspect):
    """Thread aspect: the application's clock as ``self.clock``."""

    clock = AspectResource[Clock]("ClockAspect")


class ClockAspectIniFin(AspectIniFin):
    """Hands each thread the clock."""

    aspect = ClockAspect

    def __init__(self, clock: Clock) -> None:
        self._clock = clock

    def init(self, thread: Thread) -> None:
        """Give the thread the clock."""
        assert isinstance(thread, ClockAspect)
        thread.clock = self._clock

    def finalize(self, thread: Thread) -> None:
        """Take it away again."""
        assert isinstance(thread, ClockAspect)
        del thread.clock


class TimeSourceAspect(Aspect):
    """Thread aspect: this thread provides the clock's time.

    Attributes:
        time_source: Set it (class attribute, or in ``__init__``) to an object with
            ``get_time() -> Time``; the thread itself is used if it has ``get_time``.
    """

    time_source: TimeSource | None = None


class TimeSourceAspectIniFin(AspectIniFin):
    """Makes the clock follow the thread's time source (at most one at a time)."""

    aspect = TimeSourceAspect

    def __init__(self, clock: Clock) -> None:
        self._clock = clock
        self._owner: Thread | None = None

    def init(self, thread: Thread) -> None:
        """Register the source; refuse a second one."""
        assert isinstance(thread, TimeSourceAspect)
        source: object = thread.time_source
        if source is None and callable(getattr(thread, "get_time", None)):
            source = thread
        if not isinstance(source, TimeSource):
            raise TypeError("time_source must be an object with get_time() -> Time")
        if self._owner is not None:
            raise ValueError(
                f"there is a time source already (thread {self._owner.name!r}); "
                "at most one TimeSourceAspect thread may run"
            )
        self._clock.set_time_source(source)
        self._owner = thread

    def finalize(self, thread: Thread) -> None:
        """Return the clock to system time."""
        if self._owner is thread:
            self._clock.set_time_source(None)
            self._owner = None

    def users(self) -> int:
        """1 while a time source is registered."""
        return 0 if self._owner is None else 1
