"""Streams: the answers of watching operations, pulled event by event by a transport.

A :class:`Stream` is opened by :func:`fawkes.control.handlers.open_stream`; the transport calls
``next_event(timeout)`` until it gets an end or the client goes away, then ``close()``. Events
are JSON-ready dicts. Listener-based streams queue at most :data:`QUEUE_LIMIT` events; what does
not fit is dropped and reported as ``{"dropped": n}`` with the next event.
"""

from __future__ import annotations

import abc
import queue
import threading
import time
from typing import TYPE_CHECKING

from fawkes.control.blackboard_ops import open_existing, snapshot
from fawkes.errors import ConfigError, FawkesError, InterfaceInvalidError
from fawkes.logging.level import LogLevel

if TYPE_CHECKING:
    from fawkes.blackboard.blackboard import BlackBoard
    from fawkes.config.configuration import Configuration
    from fawkes.config.values import ConfigValue
    from fawkes.logging.logger import Logger
    from fawkes.logging.record import LogRecord

__all__ = [
    "QUEUE_LIMIT",
    "BlackBoardWatch",
    "ConfigWatch",
    "LogFollow",
    "Stream",
    "StreamEnd",
]

#: Most events a listener-based stream holds for a slow client.
QUEUE_LIMIT = 10_000


class StreamEnd:
    """Returned by ``next_event`` when the stream is over; ``reason`` says why."""

    __slots__ = ("reason",)

    def __init__(self, reason: str) -> None:
        self.reason = reason


class Stream(abc.ABC):
    """Base class: ``next_event(timeout)`` → an event, None (nothing yet) or a StreamEnd."""

    @abc.abstractmethod
    def next_event(self, timeout: float) -> dict[str, object] | StreamEnd | None:
        """The next event, waiting at most ``timeout`` seconds."""

    def close(self) -> None:  # noqa: B027 - streams without resources need no close
        """Release what the stream holds (idempotent)."""


class _QueueStream(Stream):
    """A stream fed by a listener through a bounded queue."""

    def __init__(self) -> None:
        self._queue: queue.Queue[dict[str, object]] = queue.Queue(QUEUE_LIMIT)
        self._dropped = 0
        self._dropped_lock = threading.Lock()

    def _put(self, event: dict[str, object]) -> None:
        try:
            self._queue.put_nowait(event)
        except queue.Full:
            with self._dropped_lock:
                self._dropped += 1

    def next_event(self, timeout: float) -> dict[str, object] | StreamEnd | None:
        try:
            event = self._queue.get(timeout=max(timeout, 0.0))
        except queue.Empty:
            return None
        with self._dropped_lock:
            dropped, self._dropped = self._dropped, 0
        if dropped:
            event = {**event, "dropped": dropped}
        return event


class BlackBoardWatch(Stream):
    """Polls a reader of one interface and reports its data when it changes.

    The first event is the current data; then one event whenever the field values differ from
    the previous read (with ``every_write``: whenever the writer wrote), or the writer came or
    went. Each event is :func:`~fawkes.control.blackboard_ops.snapshot`.

    Args:
        bb: The blackboard.
        uid: ``TYPE::ID`` of an existing interface.
        interval: Seconds between reads (at least 0.01).
        every_write: Report every write, not only changes.

    Raises:
        ValueError: For a malformed uid.
        InterfaceNotFoundError: If the interface does not exist.
    """

    def __init__(
        self, bb: BlackBoard, uid: str, interval: float = 0.1, every_write: bool = False
    ) -> None:
        self._bb = bb
        self._iface = open_existing(bb, uid)
        self._interval = max(float(interval), 0.01)
        self._every_write = every_write
        self._first = True
        self._writer: bool | None = None
        self._next = 0.0
        self._closed = False

    def next_event(self, timeout: float) -> dict[str, object] | StreamEnd | None:
        deadline = time.monotonic() + max(timeout, 0.0)
        while True:
            now = time.monotonic()
            if now >= self._next:
                self._next = now + self._interval
                try:
                    event = self._poll()
                except InterfaceInvalidError as e:
                    return StreamEnd(str(e))
                if event is not None:
                    return event
            now = time.monotonic()
            if now >= deadline:
                return None
            time.sleep(max(0.0, min(self._next, deadline) - now))

    def _poll(self) -> dict[str, object] | None:
        iface = self._iface
        iface.read()
        writer = iface.has_writer()
        changed = iface.refreshed() if self._every_write else iface.changed()
        if self._first or changed or writer != self._writer:
            self._first = False
            self._writer = writer
            return snapshot(iface)
        return None

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            try:
                self._bb.close(self._iface)
            except (FawkesError, OSError):  # the blackboard may be gone when the instance stops
                pass


class _Handler:
    """A configuration change handler that feeds a ConfigWatch."""

    def __init__(self, prefix: str, owner: ConfigWatch) -> None:
        self.prefix = prefix
        self._owner = owner

    def config_value_changed(self, path: str, value: ConfigValue) -> None:
        self._owner._changed(path, value)

    def config_value_erased(self, path: str) -> None:
        self._owner._erased(path)


class ConfigWatch(_QueueStream):
    """Reports changes of configuration values below a prefix.

    Events: ``{"path", "change": "set", "type", "value", "is_default"}`` or
    ``{"path", "change": "erased"}``. Only changes made through the instance's configuration
    object are seen (other processes writing the database directly are not).

    Raises:
        ValueError: For a prefix that is neither empty nor starts with ``/``.
    """

    def __init__(self, config: Configuration, prefix: str = "") -> None:
        super().__init__()
        self._config = config
        self._handler = _Handler(prefix, self)
        config.add_change_handler(self._handler)

    def _changed(self, path: str, value: ConfigValue) -> None:
        event: dict[str, object] = {"path": path, "change": "set", "value": value}
        try:
            entry = self._config.get_entry(path)
            event["type"] = entry.type
            event["is_default"] = entry.is_default
        except ConfigError:  # erased again meanwhile: report what the handler heard
            pass
        self._put(event)

    def _erased(self, path: str) -> None:
        self._put({"path": path, "change": "erased"})

    def close(self) -> None:
        self._config.remove_change_handler(self._handler)


class LogFollow(_QueueStream):
    """Reports new log records of at least ``level`` (each ``LogRecord.to_dict()``).

    The listener is registered when the stream is made; :meth:`backlog` then takes the cached
    records, and a record that arrived in between is reported once (in the backlog only).
    """

    def __init__(self, logger: Logger, level: LogLevel | str | int = LogLevel.DEBUG) -> None:
        super().__init__()
        self._logger = logger
        self._level = LogLevel.parse(level)
        self._seen: set[LogRecord] = set()
        self._seen_lock = threading.Lock()
        logger.add_listener(self._record)

    def backlog(self, n: int) -> list[dict[str, object]]:
        """The last ``n`` cached records of at least the level, oldest first."""
        cache = self._logger.cache_target
        if cache is None or n <= 0:
            return []
        with self._seen_lock:  # the listener checks and queues under this lock too
            records = cache.records(n, min_level=self._level)
            records.reverse()
            self._seen = set(records)
            backlog = [r.to_dict() for r in records]
            # drop what the listener queued meanwhile and the backlog already has
            kept: list[dict[str, object]] = []
            while True:
                try:
                    kept.append(self._queue.get_nowait())
                except queue.Empty:
                    break
            for event in kept:
                if event in backlog:
                    self._seen.discard(next(r for r in records if r.to_dict() == event))
                else:
                    self._put(event)
        return backlog

    def _record(self, record: LogRecord) -> None:
        if record.level < self._level:
            return
        with self._seen_lock:
            if record in self._seen:
                self._seen.discard(record)
                return
            self._put(record.to_dict())

    def close(self) -> None:
        self._logger.remove_listener(self._record)
