"""``LogLevel``: Fawkes' log levels, mapped onto the levels of Python's ``logging``."""

from __future__ import annotations

import logging as _stdlog
from enum import IntEnum

__all__ = ["LogLevel"]

_NAMES: dict[str, int] = {
    "debug": _stdlog.DEBUG,
    "info": _stdlog.INFO,
    "warn": _stdlog.WARNING,
    "warning": _stdlog.WARNING,
    "error": _stdlog.ERROR,
    "none": 100,
}


class LogLevel(IntEnum):
    """A log level (Fawkes' ``Logger::LogLevel``): DEBUG < INFO < WARN < ERROR < NONE.

    The values are the stdlib ``logging`` levels (``LogLevel.WARN == logging.WARNING``), so a
    ``LogLevel`` can be handed to any stdlib API. ``NONE`` lies above ``logging.CRITICAL``:
    as a threshold it lets nothing through.
    """

    DEBUG = _stdlog.DEBUG
    INFO = _stdlog.INFO
    WARN = _stdlog.WARNING
    ERROR = _stdlog.ERROR
    NONE = 100

    @classmethod
    def parse(cls, value: LogLevel | str | int) -> LogLevel:
        """The level that ``value`` names.

        Args:
            value: A ``LogLevel``, a name (``"debug"``, ``"info"``, ``"warn"``/``"warning"``,
                ``"error"``, ``"none"``; any case), or one of the level values.

        Raises:
            ValueError: If ``value`` names no level.
        """
        if isinstance(value, LogLevel):
            return value
        if isinstance(value, str):
            number = _NAMES.get(value.strip().lower())
            if number is None:
                raise ValueError(
                    f"unknown log level {value!r} (use one of debug, info, warn, error, none)"
                )
            return cls(number)
        if isinstance(value, int) and not isinstance(value, bool):
            try:
                return cls(value)
            except ValueError:
                raise ValueError(
                    f"unknown log level {value!r} (use one of "
                    + ", ".join(f"{m.value} ({m.name})" for m in cls)
                    + ")"
                ) from None
        raise ValueError(f"unknown log level {value!r}: expected a LogLevel, str or int")

    @classmethod
    def from_stdlib(cls, levelno: int) -> LogLevel:
        """The Fawkes level of a stdlib record level (CRITICAL and above count as ERROR).

        Levels between two Fawkes levels round down (``logging.DEBUG + 5`` is DEBUG).
        """
        if levelno < _stdlog.INFO:
            return cls.DEBUG
        if levelno < _stdlog.WARNING:
            return cls.INFO
        if levelno < _stdlog.ERROR:
            return cls.WARN
        return cls.ERROR

    @property
    def stdlib_level(self) -> int:
        """The stdlib ``logging`` level number (the same as ``int(self)``)."""
        return int(self)

    def __str__(self) -> str:
        return self.name
