"""The text form of a log record, as Fawkes' ConsoleLogger and FileLogger print it."""

from __future__ import annotations

import logging as _stdlog
import time as _time

from fawkes.clock import Time
from fawkes.logging.level import LogLevel
from fawkes.logging.record import LogRecord, to_log_record

__all__ = ["LEVEL_COLOURS", "RESET_COLOUR", "RecordFormatter", "format_record", "format_time"]

#: ANSI colour per level, as Fawkes' ConsoleLogger uses them (debug light gray, info the
#: terminal's normal colour, warn brown, error red).
LEVEL_COLOURS: dict[LogLevel, str] = {
    LogLevel.DEBUG: "\033[2;37m",
    LogLevel.INFO: "",
    LogLevel.WARN: "\033[0;33m",
    LogLevel.ERROR: "\033[0;31m",
}
#: ANSI code that goes back to the normal colour.
RESET_COLOUR = "\033[0;39m"


def format_time(time: Time) -> str:
    """``HH:MM:SS.uuuuuu`` of ``time`` in local time (seconds.micros if out of range)."""
    try:
        clock = _time.strftime("%H:%M:%S", _time.localtime(time.sec))
    except (OverflowError, OSError, ValueError):
        return str(time)
    return f"{clock}.{time.usec:06d}"


def format_record(record: LogRecord, *, colour: bool = False) -> str:
    """One record as text: ``HH:MM:SS.uuuuuu LEVEL component: message``.

    A traceback, if the record has one, follows on the next lines. No trailing newline.

    Args:
        record: The record.
        colour: Wrap the text in the ANSI colour of its level (for terminals).
    """
    text = f"{format_time(record.time)} {record.level.name} {record.component}: {record.message}"
    if record.exception:
        text = f"{text}\n{record.exception}"
    if colour:
        code = LEVEL_COLOURS.get(record.level, "")
        if code:
            text = f"{code}{text}{RESET_COLOUR}"
    return text


class RecordFormatter(_stdlog.Formatter):
    """A stdlib ``Formatter`` that gives :func:`format_record`'s text for any stdlib record.

    Args:
        colour: Whether to add ANSI level colours.
    """

    def __init__(self, *, colour: bool = False) -> None:
        super().__init__()
        self.colour = colour

    def format(self, record: _stdlog.LogRecord) -> str:
        """The text of ``record`` (converted with :func:`to_log_record`)."""
        return format_record(to_log_record(record), colour=self.colour)
