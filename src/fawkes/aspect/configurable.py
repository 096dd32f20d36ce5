"""``ConfigurableAspect``: gives a thread ``self.config``."""

from __future__ import annotations

from typing import TYPE_CHECKING

from fawkes.aspect.aspect import Aspect, AspectIniFin, AspectResource

if TYPE_CHECKING:
    from fawkes.config.configuration import Configuration
    from fawkes.core.thread import Thread

__all__ = ["ConfigurableAspect", "ConfigurableAspectIniFin"]


class ConfigurableAspect(Aspect):
    """Thread aspect: the application's configuration as ``self.config``."""

    config = AspectResource["Configuration"]("ConfigurableAspect")


class ConfigurableAspectIniFin(AspectIniFin):
    """Hands each thread the configuration."""

    aspect = ConfigurableAspect

    def __init__(self, config: Configuration) -> None:
        self._config = config

    def init(self, thread: Thread) -> None:
        """Give the thread the configuration."""
        assert isinstance(thread, ConfigurableAspect)
        thread.config = self._config

    def finalize(self, thread: Thread) -> None:
        """Take it away again."""
        assert isinstance(thread, ConfigurableAspect)
        del thread.config
