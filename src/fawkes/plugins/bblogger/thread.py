"""``BBLoggerThread``: writes every change of the chosen interfaces to an MCAP file."""

from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Any

from fawkes.aspect import (
    BlackBoardAspect,
    BlockedTimingAspect,
    ClockAspect,
    LoggingAspect,
    WakeupHook,
)
from fawkes.blackboard.interface_observer import BlackBoardInterfaceObserver
from fawkes.core.thread import Thread
from fawkes.errors import ConfigError
from fawkes.interface.interface import Interface
from fawkes.plugins._mcap import (
    ENCODINGS,
    JSON_MESSAGE_ENCODING,
    JSON_SCHEMA_ENCODING,
    RAW_MESSAGE_ENCODING,
    RAW_SCHEMA_ENCODING,
    json_schema,
    raw_schema,
    time_to_ns,
)

__all__ = ["PREFIX", "BBLoggerThread", "LoggerSettings", "parse_settings"]

PREFIX = "/fawkes/bblogger"


@dataclass(frozen=True)
class LoggerSettings:
    """The configuration of one recorder.

    Attributes:
        file: Output path; ``{time}`` is replaced by the UTC start time.
        patterns: ``(type_glob, id_glob)`` pairs of the interfaces to record.
        encoding: ``"json"`` or ``"raw"``.
        hook: The hook the recorder runs at.
        chunk_size: MCAP chunk size in bytes (a crash loses at most one unflushed chunk).
        flush_interval: Seconds (monotonic) between flushes; 0 flushes every loop.
    """

    file: str
    patterns: tuple[tuple[str, str], ...] = (("*", "*"),)
    encoding: str = "json"
    hook: WakeupHook = WakeupHook.POST_LOOP
    chunk_size: int = 16384
    flush_interval: float = 0.5


def _hook(value: str, path: str) -> WakeupHook:
    try:
        return WakeupHook[value.strip().upper()]
    except KeyError:
        names = ", ".join(h.name for h in WakeupHook)
        raise ConfigError(f"{path}: unknown hook {value!r} (one of {names})", path=path) from None


def parse_patterns(specs: list[str], path: str) -> tuple[tuple[str, str], ...]:
    """``["Type::id", ...]`` glob specs as ``(type, id)`` pairs.

    Raises:
        ConfigError: For an entry without ``::``.
    """
    out = []
    for s in specs:
        t, sep, i = str(s).strip().partition("::")
        if not sep or not t or not i:
            raise ConfigError(f"{path}: {s!r} is not a 'Type::id' pattern", path=path)
        out.append((t, i))
    return tuple(out)


def parse_settings(config: Any) -> LoggerSettings:
    """Read ``/fawkes/bblogger/...`` from a configuration.

    Raises:
        ConfigError: For an unusable value.
    """
    enc = str(config.get_string(f"{PREFIX}/encoding", "json")).strip().lower()
    if enc not in ENCODINGS:
        raise ConfigError(
            f"{PREFIX}/encoding: {enc!r} is not one of {', '.join(ENCODINGS)}",
            path=f"{PREFIX}/encoding",
        )
    chunk = int(config.get_int(f"{PREFIX}/chunk_size", 16384))
    if chunk < 1:
        raise ConfigError(f"{PREFIX}/chunk_size must be >= 1", path=f"{PREFIX}/chunk_size")
    flush = float(config.get_float(f"{PREFIX}/flush_interval", 0.5))
    if flush < 0:
        raise ConfigError(f"{PREFIX}/flush_interval must be >= 0", path=f"{PREFIX}/flush_interval")
    return LoggerSettings(
        file=str(config.get_string(f"{PREFIX}/file", "bblog-{time}.mcap")),
        patterns=parse_patterns(
            list(config.get_strings(f"{PREFIX}/interfaces", ["*::*"])), f"{PREFIX}/interfaces"
        ),
        encoding=enc,
        hook=_hook(str(config.get_string(f"{PREFIX}/hook", "POST_LOOP")), f"{PREFIX}/hook"),
        chunk_size=chunk,
        flush_interval=flush,
    )


class _Observer(BlackBoardInterfaceObserver):
    """Sets a flag when a matching interface is created (the loop then re-scans)."""

    def __init__(self, patterns: tuple[tuple[str, str], ...]) -> None:
        super().__init__()
        for t, i in patterns:
            self.bbio_add_observed_create(t, i)
        self.dirty = threading.Event()
        self.dirty.set()

    def bb_interface_created(self, type: str, id: str) -> None:
        self.dirty.set()


@dataclass
class _Recorded:
    iface: Interface
    channel: int
    last_ns: int


class BBLoggerThread(Thread, BlockedTimingAspect, BlackBoardAspect, ClockAspect, LoggingAspect):
    """Records the matching interfaces: one MCAP message per new interface timestamp.

    Attributes:
        path: The file being written (after ``init()``).
        messages_written: Messages written so far.
        start_ns: The clock's time when the recording started, ns. An interface's state
            from before it is recorded with this log time (its own timestamp is the
            record's publish time), so replay does not wait through the time before.
    """

    blackboard_owner = "bblogger"

    def __init__(self, settings: LoggerSettings, name: str = "BBLoggerThread") -> None:
        super().__init__(name=name)
        self.settings = settings
        self.wakeup_hook = settings.hook
        self.path = Path(settings.file)
        self.messages_written = 0
        self.start_ns = 0
        self._recorded: dict[str, _Recorded] = {}
        self._schemas: dict[str, int] = {}
        self._observer = _Observer(settings.patterns)
        self._writer: Any = None
        self._fh: Any = None
        self._last_flush = 0.0
        self._pending = False

    def init(self) -> None:
        """Open the output file, write the MCAP header and register the observer."""
        from mcap.writer import CompressionType, Writer

        stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
        self.path = Path(self.settings.file.replace("{time}", stamp)).expanduser()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.path, "wb")  # closed in finalize()
        self._writer = Writer(
            self._fh, chunk_size=self.settings.chunk_size, compression=CompressionType.NONE
        )
        self._writer.start(profile="fawkes", library="fawkes-py bblogger")
        self.start_ns = time_to_ns(self.clock.now())
        self.blackboard.register_observer(self._observer)
        self._last_flush = time.monotonic()
        self.logger.log_info(self.name, f"recording to {self.path} ({self.settings.encoding})")

    def _matches(self, type_name: str, ident: str) -> bool:
        return any(
            fnmatchcase(type_name, t) and fnmatchcase(ident, i) for t, i in self.settings.patterns
        )

    def _schema_id(self, cls: type[Interface]) -> int:
        key = cls.type_name()
        sid = self._schemas.get(key)
        if sid is None:
            if self.settings.encoding == "json":
                data = json.dumps(json_schema(cls)).encode()
                sid = self._writer.register_schema(key, JSON_SCHEMA_ENCODING, data)
            else:
                data = json.dumps(raw_schema(cls)).encode()
                sid = self._writer.register_schema(key, RAW_SCHEMA_ENCODING, data)
            self._schemas[key] = sid
        return sid

    def _scan(self) -> None:
        self._observer.dirty.clear()
        for info in self.blackboard.list():
            if info.uid in self._recorded or not self._matches(info.type, info.id):
                continue
            if info.writer == self.blackboard_owner:
                continue
            iface = self.blackboard.open_for_reading(info.type, info.id)
            cls = type(iface)
            enc = (
                JSON_MESSAGE_ENCODING
                if self.settings.encoding == "json"
                else (RAW_MESSAGE_ENCODING)
            )
            channel = self._writer.register_channel(
                info.uid,
                enc,
                self._schema_id(cls),
                {"type": cls.type_name(), "id": info.id, "hash": cls.hash_printable()},
            )
            self._recorded[info.uid] = _Recorded(iface, channel, 0)

    def loop(self) -> None:
        """Record every interface whose timestamp changed; re-scan after a creation."""
        if self._observer.dirty.is_set():
            self._scan()
        now_ns = time_to_ns(self.clock.now())
        raw = self.settings.encoding == "raw"
        for rec in self._recorded.values():
            iface = rec.iface
            if not iface.is_valid():
                continue
            iface.read()
            ns = time_to_ns(iface.timestamp())
            if ns == rec.last_ns or ns == 0:
                continue
            first = rec.last_ns == 0
            rec.last_ns = ns
            data = iface.to_bytes() if raw else json.dumps(iface.to_dict()).encode()
            if first and ns < self.start_ns:
                # the state the interface had when the recording started: stamped at the
                # start (so the recording spans only its own time), the original time kept
                # as the record's publish_time
                log_ns, publish_ns = self.start_ns, ns
            else:
                log_ns, publish_ns = ns, now_ns
            self._writer.add_message(rec.channel, log_ns, data, publish_ns, self.messages_written)
            self.messages_written += 1
            self._pending = True
        if self._pending and time.monotonic() - self._last_flush >= self.settings.flush_interval:
            self.flush()

    def flush(self) -> None:
        """Close the current chunk and push it to the OS (readable after a crash)."""
        if self._writer is not None:
            self._writer.flush()
        self._pending = False
        self._last_flush = time.monotonic()

    def finalize(self) -> None:
        """Finish the file (summary, footer) and close it."""
        self.blackboard.unregister_observer(self._observer)
        try:
            if self._writer is not None:
                self._writer.finish()
        finally:
            self._writer = None
            if self._fh is not None:
                self._fh.close()
                self._fh = None
        for rec in self._recorded.values():
            if rec.iface.is_valid():
                self.blackboard.close(rec.iface)
        self._recorded.clear()
        self.logger.log_info(self.name, f"{self.messages_written} messages in {self.path}")
