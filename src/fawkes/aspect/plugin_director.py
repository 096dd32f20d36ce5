"""``PluginDirectorAspect``: gives a thread ``self.plugin_manager`` to load and unload plugins.

Such a thread may not also have ``BlockedTimingAspect``: plugins are loaded between main-loop
iterations, so a thread running inside an iteration would wait for itself.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from fawkes.aspect.aspect import Aspect, AspectIniFin, AspectResource
from fawkes.aspect.blocked_timing import BlockedTimingAspect

if TYPE_CHECKING:
    from fawkes.core.thread import Thread

__all__ = ["PluginDirectorAspect", "PluginDirectorAspectIniFin"]


class PluginDirectorAspect(Aspect):
    """Thread aspect: the plugin manager as ``self.plugin_manager``."""

    plugin_manager = AspectResource[Any]("PluginDirectorAspect")


class PluginDirectorAspectIniFin(AspectIniFin):
    """Hands the plugin manager to threads that are not blocked-timing threads."""

    aspect = PluginDirectorAspect

    def __init__(self, plugin_manager: object) -> None:
        self._pm = plugin_manager

    def init(self, thread: Thread) -> None:
        """Refuse BlockedTimingAspect threads; give the plugin manager."""
        assert isinstance(thread, PluginDirectorAspect)
        if isinstance(thread, BlockedTimingAspect):
            raise ValueError(
                "PluginDirectorAspect cannot be combined with BlockedTimingAspect "
                "(plugins load between main-loop iterations)"
            )
        thread.plugin_manager = self._pm

    def finalize(self, thread: Thread) -> None:
        """Take it away again."""
        assert isinstance(thread, PluginDirectorAspect)
        del thread.plugin_manager
