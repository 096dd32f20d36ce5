"""``Plugin``: a loadable unit contributing threads (Fawkes' ``fawkes::Plugin``).

A plugin is a subclass of :class:`Plugin` with a ``description``, optional ``depends`` (names
of plugins to load first) and a ``threads()`` method returning its threads, which is called
once at load with ``self.config`` set::

    class ExamplePlugin(Plugin):
        description = "Says hello every iteration"

        def threads(self) -> list[Thread]:
            return [HelloThread()]
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader
    from fawkes.core.thread import Thread

__all__ = ["Plugin", "PluginInfo"]


class Plugin:
    """Base class of plugins.

    Attributes:
        name: The plugin's name (set by the plugin manager at load).
        description: One line saying what the plugin does.
        depends: Names of plugins that must be loaded before this one.
        config: The application's configuration (set before ``threads()`` is called).
    """

    description: ClassVar[str] = ""
    depends: ClassVar[tuple[str, ...]] = ()

    def __init__(self) -> None:
        self.name = ""
        self.config: ConfigReader | None = None

    def threads(self) -> list[Thread]:
        """The plugin's threads, in the order they are initialised (called once at load)."""
        return []


@dataclass(frozen=True, slots=True)
class PluginInfo:
    """What ``PluginManager.available()`` tells about one plugin.

    Attributes:
        name: The plugin name.
        description: Its one-line description.
        loaded: True if it is loaded now.
        meta: True for a meta plugin (a list of plugins from the config).
    """

    name: str
    description: str
    loaded: bool
    meta: bool = False
