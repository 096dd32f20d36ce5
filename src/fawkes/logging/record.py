"""``LogRecord``: one log entry as Fawkes sees it, and its conversion from stdlib records."""

from __future__ import annotations

import logging as _stdlog
from dataclasses import dataclass
from typing import Any

from fawkes.clock import Time
from fawkes.logging.level import LogLevel

__all__ = ["COMPONENT_ATTR", "TIME_ATTR", "LogRecord", "to_log_record"]

#: Attribute of a stdlib ``logging.LogRecord`` that holds the fawkes component name.
COMPONENT_ATTR = "fawkes_component"
#: Attribute of a stdlib ``logging.LogRecord`` that holds the fawkes clock ``Time``.
TIME_ATTR = "fawkes_time"
# Attribute that caches the converted fawkes LogRecord on a stdlib record.
_CACHE_ATTR = "fawkes_record"

_exception_formatter = _stdlog.Formatter()


@dataclass(frozen=True, slots=True)
class LogRecord:
    """One log entry: what every log target receives.

    Attributes:
        time: When it was logged, on the Logger's fawkes clock (simulated time if a
            simulator drives the clock).
        level: Its level.
        component: Who logged it: a thread or plugin name, ``"fawkes"``, or the stdlib
            logger name for records of third-party libraries.
        message: The message text (``%``-arguments applied).
        exception: The formatted traceback if an exception was logged, else None.
    """

    time: Time
    level: LogLevel
    component: str
    message: str
    exception: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """The record as JSON-ready data (for the web view and the network)."""
        return {
            "time": self.time.to_float(),
            "sec": self.time.sec,
            "usec": self.time.usec,
            "level": self.level.name,
            "component": self.component,
            "message": self.message,
            "exception": self.exception,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LogRecord:
        """The record that :meth:`to_dict` gave ``data`` for.

        Raises:
            ValueError: If a key is missing or has a value of the wrong kind.
        """
        try:
            sec, usec = data["sec"], data["usec"]
            if not isinstance(sec, int) or not isinstance(usec, int):
                raise ValueError(f"log record time must be int sec/usec, got {sec!r}/{usec!r}")
            component, message = data["component"], data["message"]
            exception = data.get("exception")
            if not isinstance(component, str) or not isinstance(message, str):
                raise ValueError("log record component and message must be strings")
            if exception is not None and not isinstance(exception, str):
                raise ValueError(f"log record exception must be a string, got {exception!r}")
            level = data["level"]
            if not isinstance(level, (str, int)):
                raise ValueError(f"log record level must be a name, got {level!r}")
            return cls(Time(sec, usec), LogLevel.parse(level), component, message, exception)
        except KeyError as exc:
            raise ValueError(f"log record data lacks the key {exc.args[0]!r}") from None
        except TypeError as exc:
            raise ValueError(f"bad log record data: {exc}") from None


def _message_of(record: _stdlog.LogRecord) -> str:
    try:
        return record.getMessage()
    except (TypeError, ValueError, KeyError):
        # Mismatched %-arguments: show what was given rather than lose the entry.
        return f"{record.msg!s} (bad log arguments {record.args!r})"


def _exception_of(record: _stdlog.LogRecord) -> str | None:
    text: str | None = None
    if record.exc_info and record.exc_info[0] is not None:
        if not record.exc_text:
            record.exc_text = _exception_formatter.formatException(record.exc_info)
        text = record.exc_text
    elif record.exc_text:
        text = record.exc_text
    if record.stack_info:
        text = f"{text}\n{record.stack_info}" if text else record.stack_info
    return text


def to_log_record(record: _stdlog.LogRecord) -> LogRecord:
    """The fawkes ``LogRecord`` for a stdlib ``logging.LogRecord``.

    Records made by a fawkes ``Logger`` carry their component and clock time as the
    attributes ``fawkes_component`` and ``fawkes_time``; for other records the stdlib logger
    name and the record's creation time are used. The result is cached on the stdlib record,
    so several targets share one conversion.
    """
    cached = getattr(record, _CACHE_ATTR, None)
    if isinstance(cached, LogRecord):
        return cached
    time = getattr(record, TIME_ATTR, None)
    if not isinstance(time, Time):
        time = Time(0, round(record.created * 1_000_000))
    component = getattr(record, COMPONENT_ATTR, None)
    if not isinstance(component, str):
        component = record.name
    result = LogRecord(
        time=time,
        level=LogLevel.from_stdlib(record.levelno),
        component=component,
        message=_message_of(record),
        exception=_exception_of(record),
    )
    setattr(record, _CACHE_ATTR, result)
    return result
