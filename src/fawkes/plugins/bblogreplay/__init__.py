"""``bblogreplay``: write a ``bblogger`` recording back into the blackboard (SPEC §18).

Keys (see ``docs/record_replay.md``)::

    /fawkes/bblogreplay/file      string (required)   the MCAP file
    /fawkes/bblogreplay/hook      string "SENSOR_ACQUIRE"  a WakeupHook name
    /fawkes/bblogreplay/realtime  bool   true         recorded pace vs. one step per loop
    /fawkes/bblogreplay/loop      bool   false        start over at the end
    /fawkes/bblogreplay/rate      float  1.0          speed of real-time replay (2.0: 2x)
"""

from __future__ import annotations

from fawkes.core.thread import Thread
from fawkes.plugin import Plugin
from fawkes.plugins.bblogreplay.thread import BBLogReplayThread, ReplaySettings, parse_settings

__all__ = ["BBLogReplayPlugin", "BBLogReplayThread", "ReplaySettings", "parse_settings"]


class BBLogReplayPlugin(Plugin):
    """One replay thread, configured by ``/fawkes/bblogreplay/...``."""

    description = "Replay an MCAP recording of bblogger into the blackboard"

    def threads(self) -> list[Thread]:
        """The :class:`BBLogReplayThread`.

        Raises:
            ConfigError: If a ``/fawkes/bblogreplay`` value is unusable.
        """
        assert self.config is not None  # the plugin manager sets it before threads()
        return [BBLogReplayThread(parse_settings(self.config))]


PLUGIN = BBLogReplayPlugin
