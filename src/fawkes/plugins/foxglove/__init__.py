"""``foxglove``: the blackboard live in Foxglove, over foxglove-sdk's WebSocket server.

Keys (see ``docs/foxglove.md``)::

    /foxglove/host          string "127.0.0.1"   bind address (loopback; see allow_remote)
    /foxglove/port          int    8765          Foxglove's default port (0: any free one)
    /foxglove/allow_remote  bool   false         allow a non-loopback host (no auth!)
    /foxglove/interfaces    list   ["*::*"]      "Type::id" glob patterns served
    /foxglove/goal_topic    string "/goal_pose"  client poses become navigator goals
    /foxglove/navigator     string "NavigatorInterface::Navigator"
    /foxglove/send_map      bool   true          serve the demo map on /map
    /foxglove/hook          string "POST_LOOP"   the hook the server thread runs at

Needs the ``foxglove`` extra (``foxglove-sdk``).
"""

from __future__ import annotations

from fawkes.core.thread import Thread
from fawkes.plugin import Plugin
from fawkes.plugins.foxglove.thread import FoxgloveSettings, FoxgloveThread, parse_settings

__all__ = ["FoxglovePlugin", "FoxgloveSettings", "FoxgloveThread", "parse_settings"]


class FoxglovePlugin(Plugin):
    """One server thread, configured by ``/foxglove/...``."""

    description = "Serve interfaces, transforms, the map and the log to Foxglove (WebSocket)"

    def threads(self) -> list[Thread]:
        """The :class:`FoxgloveThread`.

        Raises:
            ConfigError: If a ``/foxglove`` value is unusable.
        """
        assert self.config is not None  # the plugin manager sets it before threads()
        return [FoxgloveThread(parse_settings(self.config))]


PLUGIN = FoxglovePlugin
