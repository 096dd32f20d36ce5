"""Plugins (Fawkes' ``libs/plugin``): loadable units of threads, and their manager.

:class:`Plugin`, :class:`PluginInfo` and the loader's names are imported with the package;
the manager's and the reloader's on first use (PEP 562): a plugin module imports ``from
fawkes.plugin import Plugin``, and in an isolated plugin's worker process that need not pull
in the plugin manager and the main loop behind it.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from fawkes.plugin.loader import (
    PLUGIN_NAME_RULE,
    PluginLoader,
    check_plugin_name,
    is_plugin_name,
)
from fawkes.plugin.plugin import Plugin, PluginInfo

if TYPE_CHECKING:
    from fawkes.plugin.manager import (
        PluginListener,
        PluginManager,
        PluginManagerStatistics,
        PluginStatus,
    )
    from fawkes.plugin.reloader import PluginReloader

__all__ = [
    "PLUGIN_NAME_RULE",
    "Plugin",
    "PluginInfo",
    "PluginListener",
    "PluginLoader",
    "PluginManager",
    "PluginManagerStatistics",
    "PluginReloader",
    "PluginStatus",
    "check_plugin_name",
    "is_plugin_name",
]

#: The module of each name imported on first use.
_LAZY = {
    "PluginListener": "manager",
    "PluginManager": "manager",
    "PluginManagerStatistics": "manager",
    "PluginStatus": "manager",
    "PluginReloader": "reloader",
}


def __getattr__(name: str) -> object:
    home = _LAZY.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
