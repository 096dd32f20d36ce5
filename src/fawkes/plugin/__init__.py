"""Plugins (Fawkes' ``libs/plugin``): loadable units of threads, and their manager."""

from fawkes.plugin.loader import (
    PLUGIN_NAME_RULE,
    PluginLoader,
    check_plugin_name,
    is_plugin_name,
)
from fawkes.plugin.manager import (
    PluginListener,
    PluginManager,
    PluginManagerStatistics,
    PluginStatus,
)
from fawkes.plugin.plugin import Plugin, PluginInfo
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
