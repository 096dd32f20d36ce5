"""Logging (Fawkes' ``libs/logging``) on top of Python's stdlib ``logging``.

A :class:`Logger` is the log of one Application (Fawkes' MultiLogger): one level, several
targets at once (:class:`ConsoleLogTarget`, :class:`FileLogTarget`, :class:`CacheLogTarget`,
:class:`NetworkLogTarget`, or any stdlib handler), records stamped by the fawkes clock.
:class:`ComponentLogger` is the view a thread gets as ``self.logger``. With ``capture_root``
the records of third-party libraries that log through stdlib ``logging`` show up too.

This package is ``fawkes.logging``; ``import logging`` anywhere still gives the stdlib.
"""

from fawkes.logging.format import format_record, format_time
from fawkes.logging.level import LogLevel
from fawkes.logging.logger import DEFAULT_COMPONENT, ComponentLogger, ExcInfo, Logger
from fawkes.logging.record import LogRecord, to_log_record
from fawkes.logging.targets import (
    CacheLogTarget,
    ConsoleLogTarget,
    FileLogTarget,
    LogListener,
    NetworkLogTarget,
)

__all__ = [
    "DEFAULT_COMPONENT",
    "CacheLogTarget",
    "ComponentLogger",
    "ConsoleLogTarget",
    "ExcInfo",
    "FileLogTarget",
    "LogLevel",
    "LogListener",
    "LogRecord",
    "Logger",
    "NetworkLogTarget",
    "format_record",
    "format_time",
    "to_log_record",
]
