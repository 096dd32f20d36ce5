"""Payloads of the blackboard component (component 2).

Layouts as recorded from Fawkes 1.3 (``fawkes-wire/PROTOCOL-NOTES.md`` §7): names are
fixed-size NUL-padded fields (type ``char[48]``, id ``char[64]``, message type ``char[64]``),
instance serials are 16 raw UUID bytes (RFC 4122 order), counters and sizes are big endian,
and the data chunks are the raw C structs (host order) — exactly ``Interface.to_bytes()`` /
``Message.to_bytes()``. The timestamps inside an ``INTERFACE_LIST`` entry are little endian
(host order), unlike everything else in that entry.

Release 1.3.0 (the ``1.3`` :class:`~fawkes.netcomm.dialect.Dialect`, PROTOCOL-NOTES §8) has
``u32`` serials (big endian) where the newer dialect has UUIDs, and no ``source`` in
``INTERFACE_MESSAGE``. The messages carrying serials take a ``dialect`` in ``encode``/``decode``;
a 1.3 serial ``n`` is represented by the UUID :func:`~fawkes.netcomm.dialect.serial_from_u32`
gives (one-to-one), a decoded 1.3 ``INTERFACE_MESSAGE`` has the nil UUID as ``source``.
"""

from __future__ import annotations

import struct
import uuid
from dataclasses import dataclass

from fawkes.netcomm._wire import (
    decode_dynamic_list,
    encode_dynamic_list,
    get_fixed,
    need,
    put_fixed,
)
from fawkes.netcomm.dialect import Dialect, bb_msgid_to_wire, serial_from_u32, serial_to_u32
from fawkes.netcomm.frame import HEADER
from fawkes.netcomm.ids import ComponentId

__all__ = [
    "HASH_SIZE",
    "ID_SIZE",
    "MSGTYPE_SIZE",
    "TYPE_SIZE",
    "DataMessage",
    "EventSerialMessage",
    "InterfaceEventMessage",
    "InterfaceInfoEntry",
    "InterfaceListMessage",
    "InterfaceMessageMessage",
    "ListRequestMessage",
    "OpenFailureMessage",
    "OpenMessage",
    "OpenSuccessMessage",
    "SerialMessage",
    "data_frame_prefix",
    "serial_size",
]

#: Size of the interface type field.
TYPE_SIZE = 48
#: Size of the interface id field.
ID_SIZE = 64
#: Size of the hash field.
HASH_SIZE = 16
#: Size of the message type field of ``INTERFACE_MESSAGE``.
MSGTYPE_SIZE = 64

_U32 = struct.Struct(">I")
_WR_SIZE = struct.Struct(">II")
_MSG_TAIL = struct.Struct(">III")
_INFO_WR = struct.Struct(">II")
_INFO_TS = struct.Struct("<qq")
_INFO_SIZE = TYPE_SIZE + ID_SIZE + HASH_SIZE + 8 + 16
_WRITER_BIT = 0x80000000


def _writer_readers(has_writer: bool, num_readers: int) -> int:
    if not 0 <= num_readers <= 0x7FFFFFFF:
        raise ValueError(f"reader count {num_readers} does not fit 31 bits")
    return (_WRITER_BIT if has_writer else 0) | num_readers


_M = Dialect.MASTER
_NIL = uuid.UUID(int=0)


def serial_size(dialect: Dialect) -> int:
    """Bytes of an instance serial on the wire: 16 (UUID) or 4 (``u32``, release 1.3.0)."""
    return 16 if dialect is _M else 4


def _serial(buf: bytes, offset: int, dialect: Dialect = _M) -> uuid.UUID:
    if dialect is _M:
        return uuid.UUID(bytes=bytes(buf[offset : offset + 16]))
    return serial_from_u32(_U32.unpack_from(buf, offset)[0])


def _put_serial(serial: uuid.UUID, dialect: Dialect) -> bytes:
    if dialect is _M:
        return serial.bytes
    n = serial_to_u32(serial)
    if n is None:
        raise ValueError(f"serial {serial} has no 1.3 (u32) number")
    return _U32.pack(n)


def _hash(value: bytes) -> bytes:
    if len(value) != HASH_SIZE:
        raise ValueError(f"interface hash must have {HASH_SIZE} bytes, got {len(value)}")
    return bytes(value)


@dataclass(frozen=True, slots=True)
class OpenMessage:
    """``OPEN_FOR_READING`` / ``OPEN_FOR_WRITING``: ``type[48] id[64] hash[16]``."""

    type: str
    id: str
    hash: bytes

    SIZE = TYPE_SIZE + ID_SIZE + HASH_SIZE

    def encode(self) -> bytes:
        """The 128-byte payload."""
        return (
            put_fixed(self.type, TYPE_SIZE, "interface type")
            + put_fixed(self.id, ID_SIZE, "interface id")
            + _hash(self.hash)
        )

    @classmethod
    def decode(cls, payload: bytes) -> OpenMessage:
        """Decode an open request (exactly 128 bytes)."""
        need(payload, cls.SIZE, "open request", exact=True)
        return cls(
            get_fixed(payload, 0, TYPE_SIZE),
            get_fixed(payload, TYPE_SIZE, ID_SIZE),
            bytes(payload[TYPE_SIZE + ID_SIZE : cls.SIZE]),
        )


@dataclass(frozen=True, slots=True)
class ListRequestMessage:
    """``LIST``: shell-style patterns ``type_pattern[48] id_pattern[64]``."""

    type_pattern: str
    id_pattern: str

    SIZE = TYPE_SIZE + ID_SIZE

    def encode(self) -> bytes:
        """The 112-byte payload."""
        return put_fixed(self.type_pattern, TYPE_SIZE, "type pattern") + put_fixed(
            self.id_pattern, ID_SIZE, "id pattern"
        )

    @classmethod
    def decode(cls, payload: bytes) -> ListRequestMessage:
        """Decode a list request (exactly 112 bytes)."""
        need(payload, cls.SIZE, "list request", exact=True)
        return cls(get_fixed(payload, 0, TYPE_SIZE), get_fixed(payload, TYPE_SIZE, ID_SIZE))


@dataclass(frozen=True, slots=True)
class InterfaceEventMessage:
    """``INTERFACE_CREATED`` / ``INTERFACE_DESTROYED``: ``type[48] id[64]``."""

    type: str
    id: str

    SIZE = TYPE_SIZE + ID_SIZE

    def encode(self) -> bytes:
        """The 112-byte payload."""
        return put_fixed(self.type, TYPE_SIZE, "interface type") + put_fixed(
            self.id, ID_SIZE, "interface id"
        )

    @classmethod
    def decode(cls, payload: bytes) -> InterfaceEventMessage:
        """Decode an interface event (exactly 112 bytes)."""
        need(payload, cls.SIZE, "interface event", exact=True)
        return cls(get_fixed(payload, 0, TYPE_SIZE), get_fixed(payload, TYPE_SIZE, ID_SIZE))


@dataclass(frozen=True, slots=True)
class OpenSuccessMessage:
    """``OPEN_SUCCESS``: serial, writer/readers word, data size and the current data."""

    serial: uuid.UUID
    has_writer: bool
    num_readers: int
    data: bytes

    def encode(self, dialect: Dialect = _M) -> bytes:
        """The payload (24 bytes + data; 1.3: 12 bytes + data)."""
        return (
            _put_serial(self.serial, dialect)
            + _WR_SIZE.pack(_writer_readers(self.has_writer, self.num_readers), len(self.data))
            + self.data
        )

    @classmethod
    def decode(cls, payload: bytes, dialect: Dialect = _M) -> OpenSuccessMessage:
        """Decode an open success; the data size must match the rest of the payload."""
        ss = serial_size(dialect)
        hs = ss + 8
        need(payload, hs, "open success")
        wr, size = _WR_SIZE.unpack_from(payload, ss)
        if size != len(payload) - hs:
            raise ValueError(
                f"open success: data size {size}, but {len(payload) - hs} data bytes follow"
            )
        return cls(
            _serial(payload, 0, dialect), bool(wr & _WRITER_BIT), wr & 0x7FFFFFFF, payload[hs:]
        )


@dataclass(frozen=True, slots=True)
class OpenFailureMessage:
    """``OPEN_FAILURE``: ``u32 error_code`` (see :class:`fawkes.netcomm.ids.BBError`)."""

    error: int

    def encode(self) -> bytes:
        """The 4-byte payload."""
        return _U32.pack(self.error)

    @classmethod
    def decode(cls, payload: bytes) -> OpenFailureMessage:
        """Decode an open failure (exactly 4 bytes)."""
        need(payload, 4, "open failure", exact=True)
        return cls(_U32.unpack_from(payload, 0)[0])


@dataclass(frozen=True, slots=True)
class SerialMessage:
    """``CLOSE``: the serial of the instance to close (16 bytes; 1.3: 4)."""

    serial: uuid.UUID

    def encode(self, dialect: Dialect = _M) -> bytes:
        """The 16-byte (1.3: 4-byte) payload."""
        return _put_serial(self.serial, dialect)

    @classmethod
    def decode(cls, payload: bytes, dialect: Dialect = _M) -> SerialMessage:
        """Decode a serial message (exactly 16 bytes; 1.3: 4)."""
        need(payload, serial_size(dialect), "close", exact=True)
        return cls(_serial(payload, 0, dialect))


@dataclass(frozen=True, slots=True)
class EventSerialMessage:
    """``READER_ADDED``/``_REMOVED``, ``WRITER_ADDED``/``_REMOVED``: own and event serial."""

    serial: uuid.UUID
    event_serial: uuid.UUID

    def encode(self, dialect: Dialect = _M) -> bytes:
        """The 32-byte (1.3: 8-byte) payload."""
        return _put_serial(self.serial, dialect) + _put_serial(self.event_serial, dialect)

    @classmethod
    def decode(cls, payload: bytes, dialect: Dialect = _M) -> EventSerialMessage:
        """Decode an event serial message (exactly 32 bytes; 1.3: 8)."""
        ss = serial_size(dialect)
        need(payload, 2 * ss, "reader/writer event", exact=True)
        return cls(_serial(payload, 0, dialect), _serial(payload, ss, dialect))


def data_frame_prefix(
    msgid: int, serial: uuid.UUID, data_size: int, dialect: Dialect = _M
) -> bytes:
    """Frame header + serial + size of a ``DATA_*`` frame: append the data to send it.

    ``msgid`` is a :class:`~fawkes.netcomm.ids.BBMsg`; it is translated to ``dialect``.
    """
    head = _put_serial(serial, dialect) + _U32.pack(data_size)
    wire = bb_msgid_to_wire(msgid, dialect)
    return HEADER.pack(ComponentId.BLACKBOARD, wire, len(head) + data_size) + head


@dataclass(frozen=True, slots=True)
class DataMessage:
    """``DATA_REFRESHED`` / ``DATA_CHANGED``: serial, data size, data chunk."""

    serial: uuid.UUID
    data: bytes

    def encode(self, dialect: Dialect = _M) -> bytes:
        """The payload (20 bytes + data; 1.3: 8 bytes + data)."""
        return _put_serial(self.serial, dialect) + _U32.pack(len(self.data)) + self.data

    @classmethod
    def decode(cls, payload: bytes, dialect: Dialect = _M) -> DataMessage:
        """Decode a data message; the data size must match the rest of the payload."""
        ss = serial_size(dialect)
        hs = ss + 4
        need(payload, hs, "interface data")
        (size,) = _U32.unpack_from(payload, ss)
        if size != len(payload) - hs:
            raise ValueError(
                f"interface data: data size {size}, but {len(payload) - hs} data bytes follow"
            )
        return cls(_serial(payload, 0, dialect), payload[hs:])


@dataclass(frozen=True, slots=True)
class InterfaceMessageMessage:
    """``INTERFACE_MESSAGE``: an interface message travelling reader → server → writer.

    Layout: ``serial[16] source[16] msg_type[64] u32 msgid, u32 hops, u32 data_size`` (108
    bytes), then the message's data chunk. Release 1.3.0: ``u32 serial, msg_type[64], u32
    msgid, u32 hops, u32 data_size`` (80 bytes), no source (decoded as the nil UUID).
    """

    serial: uuid.UUID
    source: uuid.UUID
    msg_type: str
    msgid: int
    hops: int
    data: bytes

    HEADER_SIZE = 32 + MSGTYPE_SIZE + 12

    def encode(self, dialect: Dialect = _M) -> bytes:
        """The payload (108 bytes + data; 1.3: 80 bytes + data)."""
        serials = (
            self.serial.bytes + self.source.bytes
            if dialect is _M
            else _put_serial(self.serial, dialect)
        )
        return (
            serials
            + put_fixed(self.msg_type, MSGTYPE_SIZE, "message type")
            + _MSG_TAIL.pack(self.msgid & 0xFFFFFFFF, self.hops & 0xFFFFFFFF, len(self.data))
            + self.data
        )

    @classmethod
    def decode(cls, payload: bytes, dialect: Dialect = _M) -> InterfaceMessageMessage:
        """Decode an interface message; the data size must match the rest of the payload."""
        ss = 32 if dialect is _M else 4
        hs = ss + MSGTYPE_SIZE + 12
        need(payload, hs, "interface message")
        msgid, hops, size = _MSG_TAIL.unpack_from(payload, ss + MSGTYPE_SIZE)
        if size != len(payload) - hs:
            raise ValueError(
                f"interface message: data size {size}, but {len(payload) - hs} bytes follow"
            )
        return cls(
            _serial(payload, 0, dialect),
            _serial(payload, 16) if dialect is _M else _NIL,
            get_fixed(payload, ss, MSGTYPE_SIZE),
            msgid,
            hops,
            payload[hs:],
        )


@dataclass(frozen=True, slots=True)
class InterfaceInfoEntry:
    """One element of ``INTERFACE_LIST`` (``bb_iinfo_msg_t``, 152 bytes).

    Attributes:
        type: Interface type name.
        id: Interface id.
        hash: The 16-byte definition hash.
        mem_serial: The interface's memory serial (not an instance serial).
        has_writer: True if a writer is open.
        num_readers: Number of readers.
        timestamp_sec: Seconds of the data timestamp (0 if never written).
        timestamp_usec: Microseconds of the data timestamp.
    """

    type: str
    id: str
    hash: bytes
    mem_serial: int
    has_writer: bool
    num_readers: int
    timestamp_sec: int
    timestamp_usec: int

    SIZE = _INFO_SIZE

    def encode(self) -> bytes:
        """The 152-byte element."""
        return (
            put_fixed(self.type, TYPE_SIZE, "interface type")
            + put_fixed(self.id, ID_SIZE, "interface id")
            + _hash(self.hash)
            + _INFO_WR.pack(
                self.mem_serial & 0xFFFFFFFF, _writer_readers(self.has_writer, self.num_readers)
            )
            + _INFO_TS.pack(self.timestamp_sec, self.timestamp_usec)
        )

    @classmethod
    def decode(cls, raw: bytes) -> InterfaceInfoEntry:
        """Decode one 152-byte element."""
        need(raw, cls.SIZE, "interface info", exact=True)
        off = TYPE_SIZE + ID_SIZE + HASH_SIZE
        serial, wr = _INFO_WR.unpack_from(raw, off)
        sec, usec = _INFO_TS.unpack_from(raw, off + 8)
        return cls(
            get_fixed(raw, 0, TYPE_SIZE),
            get_fixed(raw, TYPE_SIZE, ID_SIZE),
            bytes(raw[TYPE_SIZE + ID_SIZE : off]),
            serial,
            bool(wr & _WRITER_BIT),
            wr & 0x7FFFFFFF,
            sec,
            usec,
        )


@dataclass(frozen=True, slots=True)
class InterfaceListMessage:
    """``INTERFACE_LIST``: a dynamic list of :class:`InterfaceInfoEntry`."""

    entries: tuple[InterfaceInfoEntry, ...]

    def encode(self) -> bytes:
        """The dynamic list payload."""
        return encode_dynamic_list([e.encode() for e in self.entries])

    @classmethod
    def decode(cls, payload: bytes) -> InterfaceListMessage:
        """Decode an interface list."""
        items = decode_dynamic_list(payload, "interface list")
        return cls(tuple(InterfaceInfoEntry.decode(i) for i in items))
