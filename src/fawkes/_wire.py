"""The wire format of blackboard transports: binary data and message frames, JSON control.

Shared by the Zenoh network layer (:mod:`fawkes.net`, which re-exports it as
:mod:`fawkes.net.frames`) and the shared-memory blackboard's local channel, so it sits below
both (a codec only: no transport, no Zenoh).

Interface data and messages travel as their **C-layout block** (``Interface.to_bytes()``,
``Message.to_bytes()``: byte-compatible with C++ Fawkes, timestamps in the first 16 bytes)
behind a small little-endian header. Everything else (open/close/list requests and replies,
reader/writer events, observer events, log records, control requests) is UTF-8 JSON.

Data frame (``kind`` 1), 44 bytes of header::

    offset size  field
    0      2     magic  b"FK"
    2      1     version (1)
    3      1     kind (1 = data)
    4      1     flags (bit 0: the values changed with this write)
    5      1     length of the type name in bytes (1-48)
    6      1     length of the id in bytes (1-64)
    7      1     reserved (0)
    8      16    definition hash of the type
    24     16    serial of the writing instance (UUID bytes; zeros if unknown)
    40     4     block size in bytes (uint32)
    44     ...   type name, id, then the block (timestamp sec, usec as the first two int64)

Message frame (``kind`` 2), 84 bytes of header::

    0      2     magic  b"FK"
    2      1     version (1)
    3      1     kind (2 = message)
    4      1     hops so far (0 when sent by the enqueuing reader)
    5      1     length of the interface type name
    6      1     length of the interface id
    7      1     length of the message type name (with the Message suffix, 1-64)
    8      16    definition hash of the interface type
    24     16    target serial: the reader it is sent through, or the writer it is for
    40     16    sender serial (the enqueuing reader)
    56     16    source serial (the original sender)
    72     4     message id (uint32, per reader from 1)
    76     2     length of the sender thread name in bytes (0-255)
    78     2     reserved (0)
    80     4     block size (uint32)
    84     ...   type name, id, message type name, sender thread name, block

Decoders never trust the input: a frame with a bad magic, version or kind, lengths that do not
add up to the payload size, names outside their character sets, or a size over
:data:`MAX_FRAME_SIZE` raises :class:`~fawkes.errors.NetworkError` naming the problem; the
callers log it and drop the frame.
"""

from __future__ import annotations

import json
import re
import struct
import uuid
from typing import TYPE_CHECKING, NamedTuple

from fawkes.errors import NetworkError, UnknownTypeError
from fawkes.interface.binding import mark_relayed
from fawkes.interface.definition import MAX_DATA_SIZE

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message

__all__ = [
    "FLAG_CHANGED",
    "KIND_DATA",
    "KIND_MESSAGE",
    "MAGIC",
    "MAX_FRAME_SIZE",
    "MAX_JSON_SIZE",
    "MESSAGE_ID",
    "MESSAGE_ID_OFFSET",
    "VERSION",
    "ZERO_SERIAL",
    "DataFrame",
    "DataMatcher",
    "MessageFrame",
    "data_header",
    "decode_data",
    "decode_json",
    "decode_message",
    "encode_data",
    "encode_json",
    "encode_message",
    "encode_message_of",
    "message_from_frame",
    "message_parts",
]

MAGIC = b"FK"
VERSION = 1
KIND_DATA = 1
KIND_MESSAGE = 2
FLAG_CHANGED = 1
#: Largest binary frame accepted: the largest block plus room for the header and names.
MAX_FRAME_SIZE = MAX_DATA_SIZE + 1024
#: Largest JSON document accepted (requests, replies, events, log records).
MAX_JSON_SIZE = 4 << 20
#: The serial sent when there is none (no writer).
ZERO_SERIAL = uuid.UUID(int=0)

_DATA = struct.Struct("<2sBBBBBx16s16sI")
_DATA_PREFIX = MAGIC + bytes((VERSION, KIND_DATA))
_MSG = struct.Struct("<2sBBBBBB16s16s16s16sIHxxI")
_MSG_HEAD = struct.Struct("<2sBBBBBB16s16s16s16s")  # _MSG up to the message id
_MSG_TAIL = struct.Struct("<HxxI")  # _MSG after the message id
#: The message id of a message frame (uint32 at :data:`MESSAGE_ID_OFFSET`).
MESSAGE_ID = struct.Struct("<I")
#: Where the message id sits in a message frame: everything before it and everything after
#: it but the block repeat from message to message of one reader (see :func:`message_parts`).
MESSAGE_ID_OFFSET = _MSG_HEAD.size
_TYPE_RE = re.compile(rb"[A-Za-z0-9]{1,48}")
_ID_RE = re.compile(rb"[A-Za-z0-9 _/.\-]{1,64}")
_MSG_TYPE_RE = re.compile(rb"[A-Za-z][A-Za-z0-9_]{0,63}")
_U32_MAX = 0xFFFFFFFF

Buffer = bytes | bytearray | memoryview

#: Entries each codec cache below holds at most (cleared when full: bounded memory for a
#: peer that sends ever new names).
_CACHE_MAX = 4096
#: (type, id, message type, thread) -> (lengths..., encoded names) of sent message frames.
_encoded_names: dict[tuple[str, str, str, str], tuple[int, int, int, int, bytes]] = {}
#: Names region of received message frames -> ((lengths), (decoded names)), valid ones only.
_decoded_names: dict[bytes, tuple[tuple[int, int, int], tuple[str, str, str, str]]] = {}
#: Serial bytes -> UUID.
_serials: dict[bytes, uuid.UUID] = {}


class DataFrame(NamedTuple):
    """A decoded data frame (immutable; a named tuple: built on every received frame, so
    it must be cheap - a frozen dataclass costs about five times as much to build).

    Attributes:
        type_name: The interface type name.
        id: The interface id.
        hash: The 16-byte definition hash.
        serial: The serial of the writing instance (:data:`ZERO_SERIAL` if unknown).
        changed: True if the write changed values.
        block: The C-layout data block (a view into the payload).
    """

    type_name: str
    id: str
    hash: bytes
    serial: uuid.UUID
    changed: bool
    block: memoryview


class MessageFrame(NamedTuple):
    """A decoded message frame (immutable; a named tuple, as :class:`DataFrame`).

    Attributes:
        type_name: The interface type name.
        id: The interface id.
        hash: The interface's 16-byte definition hash.
        message_type: The message type name (``"SetTestIntMessage"``).
        target: The serial of the instance the frame is sent through or delivered to.
        sender: The serial of the enqueuing reader.
        source: The serial of the original sender.
        msgid: The message id.
        hops: Network hops so far.
        sender_thread: The name of the thread that made the message.
        block: The message's C-layout block (time enqueued in the first 16 bytes).
    """

    type_name: str
    id: str
    hash: bytes
    message_type: str
    target: uuid.UUID
    sender: uuid.UUID
    source: uuid.UUID
    msgid: int
    hops: int
    sender_thread: str
    block: memoryview


def _name(raw: Buffer, pattern: re.Pattern[bytes], what: str) -> str:
    b = bytes(raw)
    if not pattern.fullmatch(b):
        raise NetworkError(f"malformed frame: bad {what} {b[:80]!r}")
    return b.decode("ascii")


def _check_frame(buf: Buffer, header: int, kind: int) -> memoryview:
    size = len(buf)
    if size > MAX_FRAME_SIZE:
        raise NetworkError(f"oversized frame: {size} bytes (at most {MAX_FRAME_SIZE})")
    if size < header:
        raise NetworkError(f"truncated frame: {size} bytes, the header alone has {header}")
    view = memoryview(buf).cast("B") if isinstance(buf, memoryview) else memoryview(buf)
    if view[0:2] != MAGIC:
        raise NetworkError(f"malformed frame: bad magic {bytes(view[0:2])!r}")
    if view[2] != VERSION:
        raise NetworkError(f"unsupported frame version {view[2]} (this side speaks {VERSION})")
    if view[3] != kind:
        raise NetworkError(f"unexpected frame kind {view[3]} (expected {kind})")
    return view


# ====================================================================== data frames


def data_header(
    type_name: str, ident: str, hash_: bytes, serial: bytes, size: int, changed: bool = True
) -> bytes:
    """Everything of a data frame before the block (senders cache it per writer serial)."""
    t = type_name.encode("ascii")
    i = ident.encode("ascii")
    flags = FLAG_CHANGED if changed else 0
    return _DATA.pack(MAGIC, VERSION, KIND_DATA, flags, len(t), len(i), hash_, serial, size) + t + i


def encode_data(
    type_name: str,
    ident: str,
    hash_: bytes,
    serial: uuid.UUID,
    block: Buffer,
    changed: bool = True,
) -> bytes:
    """A data frame for the block of ``type_name::ident``."""
    head = data_header(type_name, ident, hash_, serial.bytes, len(block), changed)
    return b"".join((head, block))


class DataMatcher:
    """Recognises the data frames of one interface fast (the receivers' hot path).

    :meth:`match` checks a payload against the known type, id, hash and size and returns
    ``(changed, writer serial bytes, block)``; anything else (including every malformed
    frame) returns None, and the caller decodes it with :func:`decode_data` for a precise
    error. A sender sends the same few headers over and over (one per writer serial and
    *changed* flag), so a header that passed the full check once is remembered (up to
    :attr:`KEEP` of them) and later frames with it are recognised with one prefix compare.
    """

    __slots__ = ("end", "heads", "mid", "off", "tail")

    #: How many checked headers are remembered (two per writer: changed or not).
    KEEP = 4

    def __init__(self, type_name: str, ident: str, hash_: bytes, size: int) -> None:
        head = data_header(type_name, ident, hash_, bytes(16), size)
        self.mid = head[5:24]  # lengths, reserved, hash
        self.tail = head[40:]  # size, type, id
        self.off = len(head)
        self.end = self.off + size
        # (header, changed, serial) of headers that passed the full check, newest first
        self.heads: tuple[tuple[bytes, bool, bytes], ...] = ()

    def match(self, buf: bytes) -> tuple[bool, bytes, memoryview] | None:
        """``(changed, serial, block)`` if ``buf`` is a well-formed frame of this interface."""
        if len(buf) != self.end:
            return None
        for head, changed, serial in self.heads:
            if buf.startswith(head):
                return changed, serial, memoryview(buf)[self.off :]
        if (
            buf[0:4] != _DATA_PREFIX
            or buf[5:24] != self.mid
            or buf[40 : self.off] != self.tail
            or buf[4] & ~FLAG_CHANGED
        ):
            return None
        changed, serial = bool(buf[4] & FLAG_CHANGED), buf[24:40]
        self.heads = ((buf[: self.off], changed, serial), *self.heads[: self.KEEP - 1])
        return changed, serial, memoryview(buf)[self.off :]


def decode_data(buf: Buffer) -> DataFrame:
    """Decode a data frame.

    Raises:
        NetworkError: If the frame is malformed, truncated or oversized.
    """
    view = _check_frame(buf, _DATA.size, KIND_DATA)
    _, _, _, flags, tlen, ilen, hash_, serial, size = _DATA.unpack_from(view, 0)
    if size > MAX_DATA_SIZE:
        raise NetworkError(f"oversized data block: {size} bytes (at most {MAX_DATA_SIZE})")
    end = _DATA.size + tlen + ilen + size
    if end != len(view):
        raise NetworkError(
            f"malformed data frame: header announces {end} bytes, payload has {len(view)}"
        )
    if size < 16:
        raise NetworkError(f"malformed data frame: block of {size} bytes has no timestamp")
    off = _DATA.size
    type_name = _name(view[off : off + tlen], _TYPE_RE, "type name")
    off += tlen
    ident = _name(view[off : off + ilen], _ID_RE, "interface id")
    off += ilen
    return DataFrame(
        type_name, ident, hash_, uuid.UUID(bytes=serial), bool(flags & FLAG_CHANGED), view[off:]
    )


# ====================================================================== message frames


def _message_names(
    type_name: str, ident: str, message_type: str, sender_thread: str
) -> tuple[int, int, int, int, bytes]:
    """The encoded names of a message frame (lengths at offsets 5-7, 76): cached, as the
    same few interfaces, message types and threads send over and over."""
    key = (type_name, ident, message_type, sender_thread)
    names = _encoded_names.get(key)
    if names is None:
        t = type_name.encode("ascii")
        i = ident.encode("ascii")
        m = message_type.encode("ascii")
        th = sender_thread.encode("utf-8")[:255]
        names = (len(t), len(i), len(m), len(th), b"".join((t, i, m, th)))
        if len(_encoded_names) >= _CACHE_MAX:
            _encoded_names.clear()
        _encoded_names[key] = names
    return names


def encode_message(
    type_name: str,
    ident: str,
    hash_: bytes,
    message_type: str,
    target: uuid.UUID,
    sender: uuid.UUID | None,
    source: uuid.UUID | None,
    msgid: int,
    hops: int,
    sender_thread: str,
    block: Buffer,
) -> bytes:
    """A message frame (see the module documentation for the layout)."""
    head, tail = message_parts(
        type_name,
        ident,
        hash_,
        message_type,
        target,
        sender,
        source,
        hops,
        sender_thread,
        len(block),
    )
    return b"".join((head, MESSAGE_ID.pack(msgid & _U32_MAX), tail, block))


def message_parts(
    type_name: str,
    ident: str,
    hash_: bytes,
    message_type: str,
    target: uuid.UUID,
    sender: uuid.UUID | None,
    source: uuid.UUID | None,
    hops: int,
    sender_thread: str,
    size: int,
) -> tuple[bytes, bytes]:
    """A message frame without its message id and block: ``(head, tail)``.

    ``head + MESSAGE_ID.pack(msgid) + tail + block`` is :func:`encode_message` of the same
    arguments (for a block of ``size`` bytes). A sender whose messages share everything but
    id and block (one reader, one message type, one thread) keeps the parts and joins them.
    """
    tlen, ilen, mlen, thlen, names = _message_names(type_name, ident, message_type, sender_thread)
    head = _MSG_HEAD.pack(
        MAGIC,
        VERSION,
        KIND_MESSAGE,
        max(0, min(255, hops)),
        tlen,
        ilen,
        mlen,
        hash_,
        target.bytes,
        (sender or ZERO_SERIAL).bytes,
        (source or sender or ZERO_SERIAL).bytes,
    )
    return head, _MSG_TAIL.pack(thlen, size) + names


def _serial(raw: bytes) -> uuid.UUID:
    """``uuid.UUID(bytes=raw)``, cached: frames carry the same few serials over and over."""
    u = _serials.get(raw)
    if u is None:
        if len(_serials) >= _CACHE_MAX:
            _serials.clear()
        u = _serials[raw] = uuid.UUID(bytes=raw)
    return u


def decode_message(buf: Buffer) -> MessageFrame:
    """Decode a message frame.

    Names already seen in a valid frame (the same bytes at the same lengths) and serials
    are taken from small caches instead of being checked and converted again.

    Raises:
        NetworkError: If the frame is malformed, truncated or oversized.
    """
    view = _check_frame(buf, _MSG.size, KIND_MESSAGE)
    (_, _, _, hops, tlen, ilen, mlen, hash_, target, sender, source, msgid, thlen, size) = (
        _MSG.unpack_from(view, 0)
    )
    if size > MAX_DATA_SIZE:
        raise NetworkError(f"oversized message block: {size} bytes (at most {MAX_DATA_SIZE})")
    end = _MSG.size + tlen + ilen + mlen + thlen + size
    if end != len(view):
        raise NetworkError(
            f"malformed message frame: header announces {end} bytes, payload has {len(view)}"
        )
    if size < 16 or thlen > 255:
        raise NetworkError("malformed message frame: bad block or thread name size")
    off = _MSG.size
    raw = bytes(view[off : end - size])
    known = _decoded_names.get(raw)
    if known is not None and known[0] == (tlen, ilen, mlen):
        type_name, ident, message_type, thread = known[1]
    else:
        type_name = _name(view[off : off + tlen], _TYPE_RE, "type name")
        off += tlen
        ident = _name(view[off : off + ilen], _ID_RE, "interface id")
        off += ilen
        message_type = _name(view[off : off + mlen], _MSG_TYPE_RE, "message type name")
        off += mlen
        thread = bytes(view[off : off + thlen]).decode("utf-8", errors="replace")
        if len(_decoded_names) >= _CACHE_MAX:
            _decoded_names.clear()
        _decoded_names[raw] = ((tlen, ilen, mlen), (type_name, ident, message_type, thread))
    return MessageFrame(
        type_name,
        ident,
        hash_,
        message_type,
        _serial(target),
        _serial(sender),
        _serial(source),
        msgid,
        hops,
        thread,
        view[end - size :],
    )


# ====================================================================== JSON


def encode_json(obj: object) -> bytes:
    """``obj`` as compact UTF-8 JSON."""
    return json.dumps(obj, separators=(",", ":"), ensure_ascii=False).encode("utf-8")


def decode_json(buf: Buffer | None, what: str = "request") -> dict[str, object]:
    """Decode a JSON object (requests, replies, events, log records).

    Raises:
        NetworkError: If ``buf`` is missing, oversized, not UTF-8 JSON, or not an object.
    """
    if buf is None:
        raise NetworkError(f"malformed {what}: no payload")
    if len(buf) > MAX_JSON_SIZE:
        raise NetworkError(f"oversized {what}: {len(buf)} bytes (at most {MAX_JSON_SIZE})")
    try:
        obj = json.loads(bytes(buf).decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as e:
        raise NetworkError(f"malformed {what}: {e}") from None
    if not isinstance(obj, dict):
        raise NetworkError(f"malformed {what}: expected a JSON object, got {type(obj).__name__}")
    return obj


def encode_message_of(iface: Interface, msg: Message) -> bytes:
    """The message frame of ``msg``, enqueued already (numbered and stamped) on ``iface``."""
    return encode_message(
        iface.type_name(),
        iface.id(),
        iface.hash(),
        msg.type_name(),
        iface.serial(),
        msg.sender_id(),
        msg.source_id(),
        msg.id(),
        msg.hops(),
        msg.sender_thread_name(),
        msg.to_bytes(),
    )


def message_from_frame(cls: type[Interface], uid: str, frame: MessageFrame) -> Message:
    """The message a frame carries for ``uid`` (an interface of ``cls``), one hop further.

    Raises:
        NetworkError: If the frame's hash, message type or block size does not fit ``cls``.
    """
    if frame.hash != cls.hash():
        raise NetworkError(f"message frame for {uid} has a wrong hash")
    try:
        msg = cls.create_message(frame.message_type)  # a dict lookup and a fresh message
    except UnknownTypeError:
        raise NetworkError(f"unknown message type {frame.message_type} for {uid}") from None
    if len(frame.block) != msg.data_size():
        raise NetworkError(
            f"{frame.message_type} frame has {len(frame.block)} bytes, expected {msg.data_size()}"
        )
    msg.from_bytes(frame.block)
    mark_relayed(msg, min(255, frame.hops + 1), frame.sender_thread)
    return msg
