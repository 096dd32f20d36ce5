"""``LoggingAspect``: gives a thread ``self.logger``, bound to the thread's name."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from fawkes.aspect.aspect import Aspect, AspectIniFin, AspectResource

if TYPE_CHECKING:
    from fawkes.core.thread import Thread
    from fawkes.logging.logger import ComponentLogger

__all__ = ["LoggingAspect", "LoggingAspectIniFin"]


class LoggingAspect(Aspect):
    """Thread aspect: the application's logger as ``self.logger``.

    ``self.logger.log_info(self.name, "text")`` (Fawkes style) and ``self.logger.info("text")``
    (stdlib style, component = the thread's name) both work.
    """

    logger = AspectResource["ComponentLogger"]("LoggingAspect")


class LoggingAspectIniFin(AspectIniFin):
    """Hands each thread a logger for its component name.

    Args:
        factory: Makes the logger of one component (thread name).
    """

    aspect = LoggingAspect

    def __init__(self, factory: Callable[[str], ComponentLogger]) -> None:
        self._factory = factory

    def init(self, thread: Thread) -> None:
        """Give the thread its logger."""
        assert isinstance(thread, LoggingAspect)
        thread.logger = self._factory(thread.name)

    def finalize(self, thread: Thread) -> None:
        """Take it away again."""
        assert isinstance(thread, LoggingAspect)
        del thread.logger
