"""Plugins (Fawkes' ``libs/plugin``): loadable units of threads, and their manager."""

from fawkes.plugin.loader import PluginLoader
from fawkes.plugin.manager import (
    PluginListener,
    PluginManager,
    PluginManagerStatistics,
    PluginStatus,
)
from fawkes.plugin.plugin import Plugin, PluginInfo
from fawkes.plugin.reloader import PluginReloader

__all__ = [
    "Plugin",
    "PluginInfo",
    "PluginListener",
    "PluginLoader",
    "PluginManager",
    "PluginManagerStatistics",
    "PluginReloader",
    "PluginStatus",
]
