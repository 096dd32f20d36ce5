"""``BBLoggerThread``: writes every change of the chosen interfaces to an MCAP file."""

from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from fnmatch import fnmatchcase
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fawkes.aspect import (
    BlackBoardAspect,
    BlockedTimingAspect,
    ClockAspect,
    ConfigurableAspect,
    LoggingAspect,
    WakeupHook,
)
from fawkes.blackboard import BBIL_FLAG_DATA, BlackBoardInterfaceListener
from fawkes.blackboard.interface_observer import BlackBoardInterfaceObserver
from fawkes.core.thread import Thread
from fawkes.errors import ConfigError, InterfaceVersionMismatchError
from fawkes.interface.interface import Interface
from fawkes.plugins._mcap import (
    ENCODINGS,
    FIELDS_SUFFIX,
    JSON_MESSAGE_ENCODING,
    JSON_SCHEMA_ENCODING,
    RAW_MESSAGE_ENCODING,
    RAW_SCHEMA_ENCODING,
    VIEW_METADATA,
    json_schema,
    ns_to_time,
    raw_schema,
    time_to_ns,
)

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = [
    "PREFIX",
    "BBLoggerThread",
    "LoggerSettings",
    "open_existing_reader",
    "parse_settings",
]

PREFIX = "/fawkes/bblogger"
SCHEMAS = ("fawkes", "foxglove")
"""The values of ``/fawkes/bblogger/schemas``."""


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
        schemas: ``"fawkes"`` (one channel per interface) or ``"foxglove"``: also typed
            channels with Foxglove's schemas (``foxglove.LaserScan`` ... and ``/tf`` as
            ``foxglove.FrameTransforms``, ``/map``), so Foxglove's 3D panel draws it.
    """

    file: str
    patterns: tuple[tuple[str, str], ...] = (("*", "*"),)
    encoding: str = "json"
    hook: WakeupHook = WakeupHook.POST_LOOP
    chunk_size: int = 16384
    flush_interval: float = 0.5
    schemas: str = "fawkes"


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


def parse_settings(config: ConfigReader) -> LoggerSettings:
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
    schemas = str(config.get_string(f"{PREFIX}/schemas", "fawkes")).strip().lower()
    if schemas not in SCHEMAS:
        raise ConfigError(
            f"{PREFIX}/schemas: {schemas!r} is not one of {', '.join(SCHEMAS)}",
            path=f"{PREFIX}/schemas",
        )
    return LoggerSettings(
        schemas=schemas,
        file=str(config.get_string(f"{PREFIX}/file", "bblog-{time}.mcap")),
        patterns=parse_patterns(
            list(config.get_strings(f"{PREFIX}/interfaces", ["*::*"])), f"{PREFIX}/interfaces"
        ),
        encoding=enc,
        hook=_hook(str(config.get_string(f"{PREFIX}/hook", "POST_LOOP")), f"{PREFIX}/hook"),
        chunk_size=chunk,
        flush_interval=flush,
    )


def open_existing_reader(blackboard: Any, info: Any, owner: str | None = None) -> Interface:
    """A reader of the existing interface ``info`` (an ``InterfaceInfo``), by its own class.

    Opening by type name resolves through the registry, which may know another definition
    of the type (an XML directory in ``/fawkes/interfaces/paths`` with the C++
    ``TestInterface`` while the instance uses the bundled one): then the bundled class with the
    interface's hash is used.

    Raises:
        InterfaceVersionMismatchError: If no known class has the interface's hash.
    """
    import importlib

    cls = blackboard.interface_types.resolve(info.type)
    if cls is not None and cls.hash() != info.hash:
        bundled = getattr(importlib.import_module("fawkes.interfaces"), info.type, None)
        if bundled is not None and bundled.hash() == info.hash:
            cls = bundled
    iface: Interface = blackboard.open_for_reading(
        info.type if cls is None else cls, info.id, owner
    )
    return iface


class CreationObserver(BlackBoardInterfaceObserver):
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
    typed: int | None = None  # the Foxglove-typed channel (schemas: foxglove)
    convert: Any = None
    scratch: Any = None  # an unbound instance the queued blocks are decoded in
    tap: Any = None


class _Tap(BlackBoardInterfaceListener):
    """Queues every write of one recorded interface (runs in the writer's thread)."""

    def __init__(self, owner: BBLoggerThread, rec: _Recorded) -> None:
        super().__init__(f"bblogger {rec.iface.uid()}")
        self._owner = owner
        self._rec = rec
        self.bbil_add_data_interface(rec.iface)

    def bb_interface_data_refreshed(self, iface: Interface) -> None:
        self._owner._capture(self._rec)


class BBLoggerThread(
    Thread, BlockedTimingAspect, BlackBoardAspect, ClockAspect, ConfigurableAspect, LoggingAspect
):
    """Records the matching interfaces: one MCAP message per new interface timestamp.

    Attributes:
        path: The file being written (after ``init()``).
        messages_written: Messages written so far.
        dropped: Writes not recorded because more than ``max_queue`` were waiting (the
            recorder fell behind; warned once).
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
        self._observer = CreationObserver(settings.patterns)
        self._writer: Any = None
        self._fh: Any = None
        self._last_flush = 0.0
        self._pending = False
        self._tf_channel: int | None = None
        self._tap_lock = threading.Lock()
        self._refused: set[str] = set()
        self._queue: list[tuple[_Recorded, bytes, bool]] = []
        self._warned_drop = False
        self.dropped = 0
        self.max_queue = 1_000_000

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
        if self.settings.schemas == "foxglove":
            self._open_views()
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

    def _proto_schema(self, cls: Any) -> int:
        schema = cls.get_schema()
        sid = self._schemas.get(schema.name)
        if sid is None:
            sid = self._writer.register_schema(schema.name, schema.encoding, schema.data)
            self._schemas[schema.name] = sid
        return sid

    def _typed(self, type_name: str) -> tuple[int, object] | None:
        """(schema id, converter) of a type with a Foxglove mapping, else None."""
        from fawkes.plugins.foxglove.convert import converter_for

        found = converter_for(type_name)
        if found is None:
            return None
        return self._proto_schema(found[0]), found[1]

    def _open_views(self) -> None:
        """The ``/tf`` and ``/map`` channels of ``schemas: foxglove``."""
        from foxglove.messages import FrameTransforms, SceneUpdate

        from fawkes.plugins.foxglove.convert import map_scene

        meta = {VIEW_METADATA: "foxglove"}
        self._tf_channel = self._writer.register_channel(
            "/tf", "protobuf", self._proto_schema(FrameTransforms), meta
        )
        if self.config.exists("/demo/map"):
            try:
                from fawkes.plugins._demo.map import map_from_config

                scene = map_scene(map_from_config(self.config), self.clock.now())
            except Exception as e:  # noqa: BLE001 - no usable map: logged, the rest is recorded
                self.logger.log_warn(self.name, f"no /map channel: {e}")
                return
            ch = self._writer.register_channel(
                "/map", "protobuf", self._proto_schema(SceneUpdate), meta
            )
            self._writer.add_message(ch, self.start_ns, scene.encode(), self.start_ns, 0)

    def _write_views(self, rec: _Recorded, log_ns: int, publish_ns: int) -> None:
        if rec.typed is not None:
            data = rec.convert(rec.scratch).encode()
            self._writer.add_message(rec.typed, log_ns, data, publish_ns, self.messages_written)
        if self._tf_channel is not None and rec.scratch.type_name() == "TransformInterface":
            from fawkes.plugins.foxglove.convert import frame_transforms
            from fawkes.tf import stamped_from_interface

            tf = stamped_from_interface(rec.scratch)
            if tf is not None:
                data = frame_transforms([tf], ns_to_time(log_ns)).encode()
                self._writer.add_message(
                    self._tf_channel, log_ns, data, publish_ns, self.messages_written
                )

    def _scan(self) -> None:
        self._observer.dirty.clear()
        for info in self.blackboard.list():
            if info.uid in self._recorded or not self._matches(info.type, info.id):
                continue
            if info.writer == self.blackboard_owner or info.uid in self._refused:
                continue
            try:
                iface = open_existing_reader(self.blackboard, info)
            except InterfaceVersionMismatchError as e:  # skip it, record the others
                self._refused.add(info.uid)
                self.logger.log_warn(self.name, f"not recording {info.uid}: {e}")
                continue
            cls = type(iface)
            enc = (
                JSON_MESSAGE_ENCODING
                if self.settings.encoding == "json"
                else (RAW_MESSAGE_ENCODING)
            )
            typed = self._typed(cls.type_name()) if self.settings.schemas == "foxglove" else None
            channel = self._writer.register_channel(
                info.uid + FIELDS_SUFFIX if typed else info.uid,
                enc,
                self._schema_id(cls),
                {"type": cls.type_name(), "id": info.id, "hash": cls.hash_printable()},
            )
            rec = _Recorded(iface, channel, 0)
            rec.scratch = cls()
            if typed is not None:
                rec.typed = self._writer.register_channel(
                    info.uid, "protobuf", typed[0], {VIEW_METADATA: "foxglove"}
                )
                rec.convert = typed[1]
            self._recorded[info.uid] = rec
            rec.tap = _Tap(self, rec)
            self.blackboard.register_listener(rec.tap, BBIL_FLAG_DATA)
            self._capture(rec, initial=True)

    def _capture(self, rec: _Recorded, initial: bool = False) -> None:
        """Queue the interface's current data (in the writer's thread for every write)."""
        with self._tap_lock:
            iface = rec.iface
            if not iface.is_valid():
                return
            iface.read()
            data = iface.to_bytes()
            if len(self._queue) >= self.max_queue:
                self.dropped += 1
                return
            self._queue.append((rec, data, initial))

    def loop(self) -> None:
        """Write what the taps queued since the last loop; re-scan after a creation."""
        if self._observer.dirty.is_set():
            self._scan()
        self._drain()
        if self.dropped and not self._warned_drop:
            self._warned_drop = True
            self.logger.log_warn(
                self.name, f"{self.dropped} records dropped: the recorder cannot keep up"
            )
        if self._pending and time.monotonic() - self._last_flush >= self.settings.flush_interval:
            self.flush()

    def _drain(self) -> None:
        with self._tap_lock:
            items, self._queue = self._queue, []
        if not items:
            return
        now_ns = time_to_ns(self.clock.now())
        raw = self.settings.encoding == "raw"
        foxglove = self.settings.schemas == "foxglove"
        for rec, block, initial in items:
            scratch = rec.scratch
            scratch.from_bytes(block)
            ns = time_to_ns(scratch.timestamp())
            if ns == rec.last_ns or ns == 0:  # a write without new data, or never written
                continue
            rec.last_ns = ns
            data = block if raw else json.dumps(scratch.to_dict()).encode()
            if initial and ns < self.start_ns:
                # the state the interface had when the recording started: stamped at the
                # start (so the recording spans only its own time), the original time kept
                # as the record's publish_time
                log_ns, publish_ns = self.start_ns, ns
            else:
                log_ns, publish_ns = ns, now_ns
            self._writer.add_message(rec.channel, log_ns, data, publish_ns, self.messages_written)
            if foxglove:
                self._write_views(rec, log_ns, publish_ns)
            self.messages_written += 1
            self._pending = True

    def flush(self) -> None:
        """Close the current chunk and push it to the OS (readable after a crash)."""
        if self._writer is not None:
            self._writer.flush()
        self._pending = False
        self._last_flush = time.monotonic()

    def finalize(self) -> None:
        """Record what is still queued, finish the file (summary, footer) and close it."""
        self.blackboard.unregister_observer(self._observer)
        for rec in self._recorded.values():
            if rec.tap is not None:
                self.blackboard.unregister_listener(rec.tap)
                rec.tap = None
        try:
            if self._writer is not None:
                self._drain()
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
