"""The logging calls that ``Logger`` and ``ComponentLogger`` share (both call styles)."""

from __future__ import annotations

import sys
from types import TracebackType
from typing import TYPE_CHECKING, TypeAlias

from fawkes.logging.level import LogLevel

if TYPE_CHECKING:
    from fawkes.logging.logger import Logger

__all__ = ["ExcInfo"]

_SysExcInfo: TypeAlias = (
    "tuple[type[BaseException], BaseException, TracebackType | None] | tuple[None, None, None]"
)
#: What the stdlib-style methods accept as ``exc_info`` (as ``logging`` does).
ExcInfo: TypeAlias = "bool | BaseException | _SysExcInfo | None"


def _exc_info_tuple(exc_info: ExcInfo) -> _SysExcInfo | None:
    if exc_info is None or exc_info is False:
        return None
    if isinstance(exc_info, BaseException):
        return (type(exc_info), exc_info, exc_info.__traceback__)
    if isinstance(exc_info, tuple):
        return exc_info if exc_info[0] is not None else None
    current = sys.exc_info()
    return current if current[0] is not None else None


def _describe(exc: BaseException) -> str:
    text = str(exc)
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


class _LogMethods:
    """The logging calls shared by :class:`Logger` and :class:`ComponentLogger`."""

    __slots__ = ()

    _sink: Logger
    _bound: str | None  # the component of stdlib-style calls; None: the running fawkes thread

    # Fawkes-style: the component is given with each call; %-args as in Fawkes' printf API.

    def log_debug(self, component: str, message: object, *args: object) -> None:
        """Log ``message`` (``%``-formatted with ``args`` if any) at DEBUG for ``component``."""
        self._sink._emit(LogLevel.DEBUG, component, message, args, None)

    def log_info(self, component: str, message: object, *args: object) -> None:
        """Log ``message`` at INFO for ``component``."""
        self._sink._emit(LogLevel.INFO, component, message, args, None)

    def log_warn(self, component: str, message: object, *args: object) -> None:
        """Log ``message`` at WARN for ``component``."""
        self._sink._emit(LogLevel.WARN, component, message, args, None)

    def log_error(self, component: str, message: object, *args: object) -> None:
        """Log ``message`` at ERROR for ``component``."""
        self._sink._emit(LogLevel.ERROR, component, message, args, None)

    def log(
        self, level: LogLevel | str | int, component: str, message: object, *args: object
    ) -> None:
        """Log ``message`` at ``level`` for ``component``.

        Raises:
            ValueError: If ``level`` names no log level.
        """
        self._sink._emit(LogLevel.parse(level), component, message, args, None)

    def log_exception(
        self,
        component: str,
        exc: BaseException,
        message: object = None,
        *,
        level: LogLevel | str | int = LogLevel.ERROR,
    ) -> None:
        """Log ``exc`` with its traceback for ``component``.

        Args:
            component: Who logs.
            exc: The exception; its traceback goes into the record's ``exception``.
            message: The message; None gives ``"<ExceptionType>: <exception text>"``.
            level: The level (default ERROR).
        """
        text = _describe(exc) if message is None else message
        self._sink._emit(LogLevel.parse(level), component, text, (), exc)

    # stdlib-style: the component is the bound one (or the running fawkes thread's name).

    def debug(self, msg: object, *args: object, exc_info: ExcInfo = None) -> None:
        """Log at DEBUG, like ``logging.Logger.debug``."""
        self._sink._emit(LogLevel.DEBUG, self._bound, msg, args, exc_info)

    def info(self, msg: object, *args: object, exc_info: ExcInfo = None) -> None:
        """Log at INFO, like ``logging.Logger.info``."""
        self._sink._emit(LogLevel.INFO, self._bound, msg, args, exc_info)

    def warning(self, msg: object, *args: object, exc_info: ExcInfo = None) -> None:
        """Log at WARN, like ``logging.Logger.warning``."""
        self._sink._emit(LogLevel.WARN, self._bound, msg, args, exc_info)

    def error(self, msg: object, *args: object, exc_info: ExcInfo = None) -> None:
        """Log at ERROR, like ``logging.Logger.error``."""
        self._sink._emit(LogLevel.ERROR, self._bound, msg, args, exc_info)

    def critical(self, msg: object, *args: object, exc_info: ExcInfo = None) -> None:
        """Log at ERROR (Fawkes has no higher level), like ``logging.Logger.critical``."""
        self._sink._emit(LogLevel.ERROR, self._bound, msg, args, exc_info)

    def exception(self, msg: object, *args: object, exc_info: ExcInfo = True) -> None:
        """Log at ERROR with the exception being handled, like ``logging.Logger.exception``."""
        self._sink._emit(LogLevel.ERROR, self._bound, msg, args, exc_info)

    def loglevel(self) -> LogLevel:
        """The Logger's level: records below it are dropped."""
        return self._sink._level

    def is_enabled_for(self, level: LogLevel | str | int) -> bool:
        """Whether a record at ``level`` would be logged."""
        parsed = LogLevel.parse(level)
        return self._sink._level <= parsed < LogLevel.NONE and not self._sink._closed
