"""``BBLogReplayThread``: publishes recorded interface data with the recorded timestamps."""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from fawkes.aspect import (
    BlackBoardAspect,
    BlockedTimingAspect,
    ClockAspect,
    LoggingAspect,
    WakeupHook,
)
from fawkes.core.thread import Thread
from fawkes.errors import ConfigError, InterfaceVersionMismatchError, UnknownTypeError
from fawkes.interface.interface import Interface
from fawkes.interface.registry import InterfaceRegistry
from fawkes.plugins._mcap import (
    JSON_MESSAGE_ENCODING,
    RAW_MESSAGE_ENCODING,
    RecordedMessage,
    ns_to_time,
    read_flushed,
    time_to_ns,
)

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = ["PREFIX", "BBLogReplayThread", "ReplaySettings", "parse_settings"]

PREFIX = "/fawkes/bblogreplay"


@dataclass(frozen=True)
class ReplaySettings:
    """The configuration of one replay.

    Attributes:
        file: The MCAP file (finished or cut short by a crash).
        hook: The hook the replay runs at.
        realtime: True: at the recorded pace relative to the clock; False: one recorded
            time step (all messages of the next log time) per loop.
        loop: Start over at the end of the recording.
        rate: Recorded seconds per clock second in real-time mode (2.0: twice as fast).
    """

    file: str
    hook: WakeupHook = WakeupHook.SENSOR_ACQUIRE
    realtime: bool = True
    loop: bool = False
    rate: float = 1.0


def parse_settings(config: ConfigReader) -> ReplaySettings:
    """Read ``/fawkes/bblogreplay/...`` from a configuration.

    Raises:
        ConfigError: If the file is not set or the hook is unknown.
    """
    path = str(config.get_string(f"{PREFIX}/file", ""))
    if not path:
        raise ConfigError(f"{PREFIX}/file: no recording given", path=f"{PREFIX}/file")
    hook_s = str(config.get_string(f"{PREFIX}/hook", "SENSOR_ACQUIRE")).strip().upper()
    try:
        hook = WakeupHook[hook_s]
    except KeyError:
        names = ", ".join(h.name for h in WakeupHook)
        raise ConfigError(
            f"{PREFIX}/hook: unknown hook {hook_s!r} (one of {names})", path=f"{PREFIX}/hook"
        ) from None
    rate = float(config.get_float(f"{PREFIX}/rate", 1.0))
    if not (rate > 0 and rate < float("inf")):
        raise ConfigError(f"{PREFIX}/rate must be > 0, got {rate}", path=f"{PREFIX}/rate")
    return ReplaySettings(
        rate=rate,
        file=path,
        hook=hook,
        realtime=bool(config.get_bool(f"{PREFIX}/realtime", True)),
        loop=bool(config.get_bool(f"{PREFIX}/loop", False)),
    )


def _resolve(msg: RecordedMessage, types: InterfaceRegistry) -> type[Interface]:
    cls = types.resolve(msg.type_name)
    if cls is None:
        raise UnknownTypeError(
            f"bblogreplay: recorded interface {msg.topic}: type {msg.type_name!r} unknown "
            "(register it or add its XML directory to the interface registry)",
            uid=msg.topic,
        )
    if msg.hash and msg.hash.upper() != cls.hash_printable():
        # the registry may know another definition of the type (an XML path): the bundled
        # class is the one if it has the recorded hash
        bundled = getattr(importlib.import_module("fawkes.interfaces"), msg.type_name, None)
        if bundled is not None and bundled.hash_printable() == msg.hash.upper():
            return bundled  # type: ignore[no-any-return]
    if msg.hash and msg.hash.upper() != cls.hash_printable():
        raise InterfaceVersionMismatchError(
            f"bblogreplay: recorded interface {msg.topic} has hash {msg.hash.upper()}, "
            f"the local {msg.type_name} definition has {cls.hash_printable()} "
            "(recorded with another version of the interface)",
            uid=msg.topic,
        )
    return cls


class BBLogReplayThread(Thread, BlockedTimingAspect, BlackBoardAspect, ClockAspect, LoggingAspect):
    """Opens a writer per recorded interface and writes the recording back.

    Attributes:
        messages_replayed: Messages written so far (all passes).
        passes: Completed passes over the recording.
        finished: True once the recording is exhausted (never, with ``loop``).
    """

    blackboard_owner = "bblogreplay"

    def __init__(self, settings: ReplaySettings, name: str = "BBLogReplayThread") -> None:
        super().__init__(name=name)
        self.settings = settings
        self.wakeup_hook = settings.hook
        self.messages: list[RecordedMessage] = []
        self.messages_replayed = 0
        self.passes = 0
        self.finished = False
        self._writers: dict[str, Interface] = {}
        self._next = 0
        self._offset_ns: int | None = None
        self._first_ns = 0

    @property
    def total(self) -> int:
        """Messages in the recording (one pass)."""
        return len(self.messages)

    def init(self) -> None:
        """Read the recording, check every type and hash, open the writers.

        Raises:
            ConfigError: If the file does not exist or holds no message.
            UnknownTypeError: If a recorded type is not known here.
            InterfaceVersionMismatchError: If a recorded hash differs from the local one.
        """
        path = Path(self.settings.file).expanduser()
        if not path.is_file():
            raise ConfigError(f"{PREFIX}/file: {path} does not exist", path=f"{PREFIX}/file")
        msgs = list(read_flushed(path))
        if not msgs:
            raise ConfigError(f"{PREFIX}/file: {path} holds no message", path=f"{PREFIX}/file")
        msgs.sort(key=lambda m: m.log_time)  # stable: file order within one log time
        classes: dict[str, type[Interface]] = {}
        for m in msgs:
            if m.topic not in classes:
                if m.encoding not in (JSON_MESSAGE_ENCODING, RAW_MESSAGE_ENCODING):
                    raise ConfigError(
                        f"{PREFIX}/file: {path}: channel {m.topic} has message encoding "
                        f"{m.encoding!r} (not json or fawkes-raw)",
                        path=f"{PREFIX}/file",
                    )
                classes[m.topic] = _resolve(m, self.blackboard.interface_types)
        try:
            for topic, cls in classes.items():
                ident = next(m.ident for m in msgs if m.topic == topic)
                w = self.blackboard.open_for_writing(cls, ident)
                w.set_auto_timestamping(False)
                self._writers[topic] = w
        except BaseException:
            for w in self._writers.values():
                self.blackboard.close(w)
            self._writers.clear()
            raise
        self.messages = msgs
        self.logger.log_info(
            self.name,
            f"replaying {len(msgs)} messages of {len(classes)} interfaces from {path}",
        )

    def _publish(self, m: RecordedMessage) -> None:
        w = self._writers[m.topic]
        if m.encoding == RAW_MESSAGE_ENCODING:
            w.from_bytes(m.data)
        else:
            for name, value in m.values().items():
                w.set(name, value)
        w.set_timestamp(ns_to_time(m.log_time))
        w.write()
        self.messages_replayed += 1

    def _wrap(self) -> bool:
        """At the end: start the next pass (True) or stop (False)."""
        self.passes += 1
        if not self.settings.loop:
            self.finished = True
            return False
        self._next = 0
        self._offset_ns = None
        return True

    def loop(self) -> None:
        """Write what is due: by the clock (realtime) or the next recorded time step."""
        msgs = self.messages
        if self.finished or not msgs:
            return
        if self._next >= len(msgs) and not self._wrap():
            return
        if self.settings.realtime:
            now = time_to_ns(self.clock.now())
            if self._offset_ns is None:  # anchor: (clock time, recorded time) of this pass
                self._offset_ns = now
                self._first_ns = msgs[self._next].log_time
            due = self._first_ns + round((now - self._offset_ns) * self.settings.rate)
            while self._next < len(msgs) and msgs[self._next].log_time <= due:
                self._publish(msgs[self._next])
                self._next += 1
        else:
            t = msgs[self._next].log_time
            while self._next < len(msgs) and msgs[self._next].log_time == t:
                self._publish(msgs[self._next])
                self._next += 1
        if self._next >= len(msgs) and not self.settings.loop:
            self.passes += 1
            self.finished = True

    def finalize(self) -> None:
        """Close the writers."""
        for w in self._writers.values():
            if w.is_valid():
                self.blackboard.close(w)
        self._writers.clear()
