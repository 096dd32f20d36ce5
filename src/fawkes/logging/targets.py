"""Log targets: where records go (console, rotating file, ring-buffer cache, network hook).

Every target is a stdlib ``logging.Handler``, so any other stdlib handler (syslog, a queue
handler, …) can be a target too (``Logger.add_target``). The fawkes targets turn a stdlib
record into a :class:`~fawkes.logging.record.LogRecord` with
:func:`~fawkes.logging.record.to_log_record`.
"""

from __future__ import annotations

import logging as _stdlog
import logging.handlers as _stdhandlers
import os
import sys
import threading
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import TextIO

from fawkes.logging.format import RecordFormatter, format_record
from fawkes.logging.level import LogLevel
from fawkes.logging.record import LogRecord, to_log_record

__all__ = [
    "DEFAULT_BACKUP_COUNT",
    "DEFAULT_CACHE_SIZE",
    "DEFAULT_MAX_BYTES",
    "CacheLogTarget",
    "ConsoleLogTarget",
    "FileLogTarget",
    "LogListener",
    "NetworkLogTarget",
]

#: Default size of a log file before it is rotated (10 MiB).
DEFAULT_MAX_BYTES = 10 * 1024 * 1024
#: Default number of rotated log files kept (``fawkes.log.1`` … ``fawkes.log.5``).
DEFAULT_BACKUP_COUNT = 5
#: Default number of records a :class:`CacheLogTarget` keeps.
DEFAULT_CACHE_SIZE = 1000

#: A network listener: called with every record that reaches the network target.
LogListener = Callable[[LogRecord], object]


def _handler_level(level: LogLevel | str | int | None) -> int:
    return _stdlog.NOTSET if level is None else int(LogLevel.parse(level))


def _check_count(name: str, value: int, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{name} must be an int, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value!r}")
    return value


class ConsoleLogTarget(_stdlog.Handler):
    """Writes records to a text stream, by default the current ``sys.stderr``.

    Format ``HH:MM:SS.uuuuuu LEVEL component: message``, in the level's colour (Fawkes'
    ConsoleLogger colours) when the stream is a terminal and ``NO_COLOR`` is not set.

    Args:
        stream: The stream; None writes to whatever ``sys.stderr`` is at the time of each
            record (so redirections and test capture work).
        colour: True/False to force colour on/off; None decides per stream (TTY or not).
        level: An extra threshold for this target only (None: take all the Logger passes).
    """

    def __init__(
        self,
        stream: TextIO | None = None,
        *,
        colour: bool | None = None,
        level: LogLevel | str | int | None = None,
    ) -> None:
        super().__init__(_handler_level(level))
        self._stream = stream
        self.colour = colour

    @property
    def stream(self) -> TextIO | None:
        """The stream the next record goes to (None if there is no ``sys.stderr``)."""
        return self._stream if self._stream is not None else sys.stderr

    def uses_colour(self) -> bool:
        """Whether the next record is coloured."""
        if self.colour is not None:
            return self.colour
        if os.environ.get("NO_COLOR"):
            return False
        stream = self.stream
        if stream is None:
            return False
        try:
            return bool(stream.isatty())
        except (AttributeError, ValueError, OSError):
            return False

    def emit(self, record: _stdlog.LogRecord) -> None:
        """Write one record and flush."""
        stream = self.stream
        if stream is None:
            return
        try:
            text = format_record(to_log_record(record), colour=self.uses_colour())
            stream.write(text + "\n")
            stream.flush()
        except RecursionError:
            raise
        except Exception:  # noqa: BLE001 - stdlib Handler contract: handleError reports it
            self.handleError(record)


class FileLogTarget(_stdhandlers.RotatingFileHandler):
    """Appends records to a file, rotated at ``max_bytes`` (stdlib ``RotatingFileHandler``).

    Same text as the console, without colour, UTF-8. The directory is created if missing.
    When the file would grow beyond ``max_bytes`` it becomes ``<path>.1`` (older ones move
    up to ``<path>.<backup_count>``, the oldest is deleted).

    Args:
        path: The log file (``~`` is expanded).
        max_bytes: Rotate before the file exceeds this size; 0 never rotates.
        backup_count: How many rotated files to keep.
        level: An extra threshold for this target only.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        max_bytes: int = DEFAULT_MAX_BYTES,
        backup_count: int = DEFAULT_BACKUP_COUNT,
        level: LogLevel | str | int | None = None,
    ) -> None:
        _check_count("max_bytes", max_bytes, 0)
        _check_count("backup_count", backup_count, 0)
        file = Path(path).expanduser()
        file.parent.mkdir(parents=True, exist_ok=True)
        super().__init__(file, maxBytes=max_bytes, backupCount=backup_count, encoding="utf-8")
        self.setLevel(_handler_level(level))
        self.setFormatter(RecordFormatter(colour=False))

    @property
    def path(self) -> Path:
        """The current log file."""
        return Path(self.baseFilename)


class CacheLogTarget(_stdlog.Handler):
    """Keeps the last ``size`` records in memory (Fawkes' CacheLogger), for the web view.

    Thread-safe: records may arrive from any thread while another reads them.

    Args:
        size: How many records to keep (at least 1); older ones are dropped.
        level: An extra threshold for this target only.
    """

    def __init__(
        self, size: int = DEFAULT_CACHE_SIZE, *, level: LogLevel | str | int | None = None
    ) -> None:
        _check_count("cache size", size, 1)
        super().__init__(_handler_level(level))
        self._records: deque[LogRecord] = deque(maxlen=size)
        self._records_lock = threading.Lock()

    @property
    def size(self) -> int:
        """How many records the cache keeps at most."""
        maxlen = self._records.maxlen
        assert maxlen is not None
        return maxlen

    def emit(self, record: _stdlog.LogRecord) -> None:
        """Store one record (dropping the oldest if the cache is full)."""
        try:
            entry = to_log_record(record)
        except RecursionError:
            raise
        except Exception:  # noqa: BLE001 - stdlib Handler contract: handleError reports it
            self.handleError(record)
            return
        with self._records_lock:
            self._records.append(entry)

    def records(
        self, n: int | None = None, *, min_level: LogLevel | str | int | None = None
    ) -> list[LogRecord]:
        """The cached records, newest first.

        Args:
            n: At most this many (None: all).
            min_level: Only records of at least this level.
        """
        with self._records_lock:
            entries = list(self._records)
        entries.reverse()
        if min_level is not None:
            threshold = LogLevel.parse(min_level)
            entries = [e for e in entries if e.level >= threshold]
        if n is not None:
            entries = entries[: max(n, 0)]
        return entries

    def clear(self) -> None:
        """Drop all cached records."""
        with self._records_lock:
            self._records.clear()

    def __len__(self) -> int:
        with self._records_lock:
            return len(self._records)


class NetworkLogTarget(_stdlog.Handler):
    """Hands every record to listeners: the hook the network layer subscribes to.

    Listeners are called in the logging thread, one record at a time in order, and should
    return quickly (queue the record and send it elsewhere). An exception in a listener is
    swallowed (and counted in :attr:`listener_errors`); the other listeners still get the
    record.

    Args:
        level: An extra threshold for this target only.
    """

    def __init__(self, *, level: LogLevel | str | int | None = None) -> None:
        super().__init__(_handler_level(level))
        self._listeners: tuple[LogListener, ...] = ()
        self._listeners_lock = threading.Lock()
        self.listener_errors = 0

    def add_listener(self, callback: LogListener) -> None:
        """Call ``callback(record)`` for every record from now on (once, even if added twice)."""
        if not callable(callback):
            raise TypeError(f"log listener must be callable, got {callback!r}")
        with self._listeners_lock:
            if callback not in self._listeners:
                self._listeners = (*self._listeners, callback)

    def remove_listener(self, callback: LogListener) -> None:
        """Stop calling ``callback``; a callback that is not registered is ignored."""
        with self._listeners_lock:
            self._listeners = tuple(cb for cb in self._listeners if cb != callback)

    def listeners(self) -> tuple[LogListener, ...]:
        """The registered listeners."""
        return self._listeners

    def emit(self, record: _stdlog.LogRecord) -> None:
        """Give one record to every listener."""
        listeners = self._listeners
        if not listeners:
            return
        entry = to_log_record(record)
        for callback in listeners:
            try:
                callback(entry)
            except Exception:  # noqa: BLE001 - listener boundary: counted in listener_errors, the log goes on
                self.listener_errors += 1
