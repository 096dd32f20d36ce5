"""``bblogger``: record blackboard interfaces to an MCAP file (SPEC §18).

Keys (see ``docs/record_replay.md``)::

    /fawkes/bblogger/file            string "bblog-{time}.mcap"  output path, {time} = start time
    /fawkes/bblogger/interfaces      list   ["*::*"]             "Type::id" glob patterns
    /fawkes/bblogger/encoding        string "json"               "json" or "raw" (C struct)
    /fawkes/bblogger/hook            string "POST_LOOP"          a WakeupHook name
    /fawkes/bblogger/chunk_size      int    16384                MCAP chunk size (bytes)
    /fawkes/bblogger/flush_interval  float  0.5                  seconds between flushes
    /fawkes/bblogger/schemas         string "fawkes"             "foxglove": also typed views
"""

from __future__ import annotations

from fawkes.core.thread import Thread
from fawkes.plugin import Plugin
from fawkes.plugins.bblogger.thread import BBLoggerThread, LoggerSettings, parse_settings

__all__ = ["BBLoggerPlugin", "BBLoggerThread", "LoggerSettings", "parse_settings"]


class BBLoggerPlugin(Plugin):
    """One recording thread, configured by ``/fawkes/bblogger/...``."""

    description = "Record blackboard interfaces to an MCAP file (JSON or raw struct)"

    def threads(self) -> list[Thread]:
        """The :class:`BBLoggerThread`.

        Raises:
            ConfigError: If a ``/fawkes/bblogger`` value is unusable.
        """
        assert self.config is not None  # the plugin manager sets it before threads()
        return [BBLoggerThread(parse_settings(self.config))]


PLUGIN = BBLoggerPlugin
