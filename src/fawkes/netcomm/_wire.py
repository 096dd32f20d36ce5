"""Payload building blocks shared by the component codecs: fixed strings and dynamic lists.

Fixed-size strings are NUL-padded ``char[N]`` arrays. C++ writes at most ``N-1`` characters and
always a terminator, but reads up to ``N`` (``strncpy`` into an ``N+1`` buffer), so the decoder
accepts a full field without terminator and the encoder writes one only when it fits.

A dynamic list (``dynamic_list_t``) is ``u32 BE size`` (bytes after this 8-byte header),
``u32 BE num_elements``, then per element ``u16 BE length`` and the bytes.
"""

from __future__ import annotations

import struct

__all__ = [
    "decode_dynamic_list",
    "encode_dynamic_list",
    "get_fixed",
    "need",
    "put_fixed",
]

_DL_HEADER = struct.Struct(">II")
_DL_LEN = struct.Struct(">H")


def need(payload: bytes | memoryview, size: int, what: str, exact: bool = False) -> None:
    """Check that ``payload`` has at least (or exactly) ``size`` bytes.

    Raises:
        ValueError: Naming ``what`` and both sizes.
    """
    n = len(payload)
    if n < size or (exact and n != size):
        rel = "exactly" if exact else "at least"
        raise ValueError(f"{what}: payload of {n} bytes, expected {rel} {size}")


def put_fixed(value: str, size: int, what: str) -> bytes:
    """``value`` UTF-8 encoded and NUL-padded to ``size`` bytes.

    Raises:
        ValueError: If the encoded value is longer than ``size`` bytes or contains a NUL.
    """
    raw = value.encode("utf-8")
    if len(raw) > size:
        raise ValueError(f"{what} {value!r} is longer than {size} bytes and cannot be sent")
    if b"\0" in raw:
        raise ValueError(f"{what} {value!r} contains a NUL character")
    return raw.ljust(size, b"\0")


def get_fixed(buf: bytes | memoryview, offset: int, size: int) -> str:
    """The string in the ``size``-byte field at ``offset`` (up to the first NUL).

    Bytes that are not UTF-8 decode with replacement characters.
    """
    field = bytes(buf[offset : offset + size])
    end = field.find(b"\0")
    if end >= 0:
        field = field[:end]
    return field.decode("utf-8", errors="replace")


def encode_dynamic_list(items: list[bytes]) -> bytes:
    """A ``dynamic_list_t`` holding ``items``.

    Raises:
        ValueError: If an element is longer than 65535 bytes.
    """
    parts = []
    size = 0
    for item in items:
        if len(item) > 0xFFFF:
            raise ValueError(f"dynamic list element of {len(item)} bytes is too long")
        parts.append(_DL_LEN.pack(len(item)))
        parts.append(item)
        size += 2 + len(item)
    return _DL_HEADER.pack(size, len(items)) + b"".join(parts)


def decode_dynamic_list(payload: bytes | memoryview, what: str) -> list[bytes]:
    """The elements of the ``dynamic_list_t`` that makes up ``payload``.

    Raises:
        ValueError: If the header, an element length or the total size is inconsistent.
    """
    need(payload, _DL_HEADER.size, what)
    size, num = _DL_HEADER.unpack_from(payload, 0)
    if size != len(payload) - _DL_HEADER.size:
        raise ValueError(
            f"{what}: dynamic list announces {size} bytes of elements, "
            f"payload holds {len(payload) - _DL_HEADER.size}"
        )
    out: list[bytes] = []
    pos = _DL_HEADER.size
    end = len(payload)
    for i in range(num):
        if pos + 2 > end:
            raise ValueError(f"{what}: dynamic list element {i} of {num} is cut off")
        (length,) = _DL_LEN.unpack_from(payload, pos)
        pos += 2
        if pos + length > end:
            raise ValueError(f"{what}: dynamic list element {i} of {length} bytes is cut off")
        out.append(bytes(payload[pos : pos + length]))
        pos += length
    if pos != end:
        raise ValueError(f"{what}: {end - pos} bytes after the last dynamic list element")
    return out
