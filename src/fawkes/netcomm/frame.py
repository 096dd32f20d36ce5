"""Frames of the Fawkes network protocol and the stream decoder that reassembles them.

Every message on a Fawkes network connection is one frame: an 8-byte header in network byte
order (``u16 component_id``, ``u16 message_id``, ``u32 payload_size``) followed by
``payload_size`` bytes of payload. There is no handshake and no batching: the first bytes on a
connection are the first frame (SPEC §15.1, ``fawkes-wire/PROTOCOL-NOTES.md`` §1).

TCP delivers a byte stream, so a frame may arrive in any number of pieces and one read may hold
the end of one frame and the start of the next: :class:`FrameDecoder` copes with any
segmentation. :func:`encode_frame` gives header and payload as one ``bytes`` object, so a sender
hands both to the kernel in one write (the C++ transceiver writes them separately, which costs
a Nagle/delayed-ACK round on every small reply).
"""

from __future__ import annotations

import struct
from typing import NamedTuple

__all__ = [
    "DEFAULT_MAX_PAYLOAD",
    "HEADER",
    "HEADER_SIZE",
    "Frame",
    "FrameDecoder",
    "encode_frame",
]

#: The frame header: component id, message id, payload size (big endian).
HEADER = struct.Struct(">HHI")
#: Size of the frame header in bytes.
HEADER_SIZE = HEADER.size
#: Largest payload a decoder accepts by default (64 MiB); bigger announcements are malformed.
DEFAULT_MAX_PAYLOAD = 64 * 1024 * 1024


class Frame(NamedTuple):
    """One frame: component id, message id and payload (a named tuple: cheap to make).

    Attributes:
        cid: The component id (1 plugin manager, 2 blackboard, 3 config, 4 network logger).
        msgid: The message id within the component.
        payload: The payload bytes (may be empty).
    """

    cid: int
    msgid: int
    payload: bytes = b""

    def encode(self) -> bytes:
        """The frame as it goes on the wire (header and payload in one ``bytes``)."""
        return encode_frame(self.cid, self.msgid, self.payload)


def encode_frame(cid: int, msgid: int, payload: bytes | bytearray | memoryview = b"") -> bytes:
    """Header and payload of one frame as a single ``bytes`` object.

    Raises:
        ValueError: If ``cid`` or ``msgid`` do not fit 16 bits or the payload 32 bits.
    """
    if not 0 <= cid <= 0xFFFF or not 0 <= msgid <= 0xFFFF:
        raise ValueError(f"component id {cid} / message id {msgid} do not fit 16 bits")
    size = len(payload)
    if size > 0xFFFFFFFF:
        raise ValueError(f"payload of {size} bytes does not fit a frame")
    return HEADER.pack(cid, msgid, size) + bytes(payload)


# Builds a Frame in one C call (Frame(...) runs the named tuple's Python-level __new__).
_new_frame = tuple.__new__


class FrameDecoder:
    """Reassembles frames from stream data arriving in arbitrary pieces.

    Args:
        max_payload: The largest payload accepted; a header announcing more is malformed.

    Example::

        dec = FrameDecoder()
        for frame in dec.feed(sock.recv(65536)):
            handle(frame)
    """

    __slots__ = ("_buf", "_max", "_need")

    def __init__(self, max_payload: int = DEFAULT_MAX_PAYLOAD) -> None:
        self._buf = bytearray()  # the start of an incomplete frame (empty between frames)
        self._max = max_payload
        self._need = HEADER_SIZE  # bytes the incomplete frame needs at least

    @property
    def buffered(self) -> int:
        """Bytes received but not yet part of a complete frame."""
        return len(self._buf)

    @property
    def max_payload(self) -> int:
        """The largest payload accepted."""
        return self._max

    def begin(self, data: bytes | bytearray | memoryview) -> bytes | None:
        """The bytes to cut frames from now, or None if ``data`` completes no frame yet.

        The kept start of an incomplete frame is joined to ``data`` once ``data`` completes it
        (so a big frame arriving in many reads is copied once, not once per read); until then
        ``data`` is kept and None returned. After cutting, hand the rest to :meth:`keep`.
        """
        buf = self._buf
        if buf:
            buf += data
            if len(buf) < self._need:
                return None
            chunk = bytes(buf)
            buf.clear()
            return chunk
        if len(data) < self._need:
            buf += data
            return None
        return data if type(data) is bytes else bytes(data)

    def keep(self, chunk: bytes, pos: int, need: int) -> None:
        """Keep ``chunk[pos:]``, the start of a frame of at least ``need`` bytes."""
        self._need = need
        if pos < len(chunk):
            self._buf += memoryview(chunk)[pos:]

    def oversized(self, cid: int, msgid: int, size: int) -> ValueError:
        """The error for a header announcing ``size`` payload bytes, above the limit."""
        return ValueError(
            f"frame (component {cid}, message {msgid}) announces a payload of {size} "
            f"bytes, more than the limit of {self._max}"
        )

    def feed(self, data: bytes | bytearray | memoryview) -> list[Frame]:
        """Add received bytes; return the frames completed by them, in order.

        Complete frames are cut straight out of ``data`` (one copy per payload); only the
        incomplete frame at the end is kept (see :meth:`begin`).

        Raises:
            ValueError: If a header announces a payload larger than ``max_payload`` (the
                stream cannot be resynchronised: close the connection).
        """
        chunk = self.begin(data)
        if chunk is None:
            return []
        frames: list[Frame] = []
        append = frames.append
        pos = 0
        end = len(chunk)
        unpack = HEADER.unpack_from
        limit = self._max
        need = HEADER_SIZE
        while end - pos >= HEADER_SIZE:
            cid, msgid, size = unpack(chunk, pos)
            if size > limit:
                raise self.oversized(cid, msgid, size)
            stop = pos + HEADER_SIZE + size
            if stop > end:
                need = stop - pos
                break
            append(_new_frame(Frame, (cid, msgid, chunk[pos + HEADER_SIZE : stop])))
            pos = stop
        self.keep(chunk, pos, need)
        return frames
