"""Payloads of the network logger component (component 4).

``SUBSCRIBE`` and ``UNSUBSCRIBE`` are empty. ``LOGMESSAGE`` is a 16-byte header — a ``u32`` bit
field in host order (little endian: ``log_level`` in bits 0-3, ``exception`` in bit 4), then
``u64 time_sec`` and ``u32 time_usec`` in network order — followed by
``component\\0message\\0``. An exception is sent as one frame per line, each with the
exception bit.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from fawkes.logging.level import LogLevel
from fawkes.netcomm._wire import need
from fawkes.netcomm.ids import LogLevelWire

__all__ = ["LogMessage", "level_from_wire", "level_to_wire"]

_BITS = struct.Struct("<I")
_TIME = struct.Struct(">QI")

_TO_WIRE = {
    LogLevel.DEBUG: LogLevelWire.DEBUG,
    LogLevel.INFO: LogLevelWire.INFO,
    LogLevel.WARN: LogLevelWire.WARN,
    LogLevel.ERROR: LogLevelWire.ERROR,
    LogLevel.NONE: LogLevelWire.NONE,
}
_FROM_WIRE = {v: k for k, v in _TO_WIRE.items()}


def level_to_wire(level: LogLevel) -> int:
    """The C++ ``Logger::LogLevel`` number of a fawkes-py level."""
    return int(_TO_WIRE[LogLevel.parse(level)])


def level_from_wire(value: int) -> LogLevel:
    """The fawkes-py level of a C++ level number (unknown numbers round down)."""
    if value in _FROM_WIRE:
        return _FROM_WIRE[LogLevelWire(value)]
    below = [w for w in _FROM_WIRE if w <= value]
    return _FROM_WIRE[max(below)] if below else LogLevel.DEBUG


@dataclass(frozen=True, slots=True)
class LogMessage:
    """One ``LOGMESSAGE`` frame.

    Attributes:
        level: The C++ level number (0 debug, 1 info, 2 warn, 4 error).
        exception: True if the line belongs to an exception.
        sec: Seconds of the log time.
        usec: Microseconds of the log time.
        component: Who logged.
        message: The text (one line of an exception, if ``exception``).
    """

    level: int
    exception: bool
    sec: int
    usec: int
    component: str
    message: str

    def log_level(self) -> LogLevel:
        """The level as a fawkes-py :class:`~fawkes.logging.LogLevel`."""
        return level_from_wire(self.level)

    def encode(self) -> bytes:
        """The payload (16-byte header, component and message each NUL-terminated)."""
        bits = (self.level & 0xF) | (0x10 if self.exception else 0)
        comp = self.component.encode("utf-8").replace(b"\0", b"")
        text = self.message.encode("utf-8").replace(b"\0", b"")
        return (
            _BITS.pack(bits)
            + _TIME.pack(self.sec & 0xFFFFFFFFFFFFFFFF, self.usec & 0xFFFFFFFF)
            + comp
            + b"\0"
            + text
            + b"\0"
        )

    @classmethod
    def decode(cls, payload: bytes) -> LogMessage:
        """Decode a log message.

        Raises:
            ValueError: If the header is cut off or the two NUL-terminated strings are missing.
        """
        need(payload, 16, "log message")
        (bits,) = _BITS.unpack_from(payload, 0)
        sec, usec = _TIME.unpack_from(payload, 4)
        rest = payload[16:]
        first = rest.find(b"\0")
        if first < 0:
            raise ValueError("log message: the component is not NUL-terminated")
        second = rest.find(b"\0", first + 1)
        if second < 0:
            raise ValueError("log message: the message is not NUL-terminated")
        return cls(
            bits & 0xF,
            bool(bits & 0x10),
            sec,
            usec,
            rest[:first].decode("utf-8", errors="replace"),
            rest[first + 1 : second].decode("utf-8", errors="replace"),
        )
