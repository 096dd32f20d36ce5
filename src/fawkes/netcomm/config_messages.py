"""Payloads of the configuration component (component 3).

A config message starts with a 132-byte descriptor: ``char path[128]``, a ``u16`` bit field
with ``is_default`` in bit 0, and ``u16 num_values`` (0 for a scalar, N for a list of N). The
values follow in **host order (little endian)** — the config component never converts to
network order: ``uint`` as ``u32``, ``int`` as ``i32``, ``float`` as IEEE-754 ``float32``,
``bool`` as ``i32`` (0/1), ``string`` as ``u16 length, u16 reserved, bytes`` (the server adds a
NUL after each string that the length does not count; a client's ``SET_STRING`` has none).
An empty list is ``num_values`` 0 with no value bytes at all (C++ sends it so in ``LIST``).

``LIST`` is a dynamic list whose elements are a descriptor, a ``u32`` whose low 8 bits are the
``*_VALUE`` message id of the element's type, and the value bytes as in that message.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import Any

from fawkes.netcomm._wire import (
    decode_dynamic_list,
    encode_dynamic_list,
    get_fixed,
    need,
    put_fixed,
)
from fawkes.netcomm.ids import ConfigMsg

__all__ = [
    "DESCRIPTOR_SIZE",
    "PATH_SIZE",
    "SET_MSGID",
    "SET_TYPE",
    "VALUE_MSGID",
    "VALUE_TYPE",
    "ConfigDescriptorMessage",
    "ConfigListMessage",
    "ConfigValueMessage",
    "check_representable",
]

#: Size of the path field.
PATH_SIZE = 128
#: Size of the descriptor (path, flags, number of values).
DESCRIPTOR_SIZE = PATH_SIZE + 4

_DESC_TAIL = struct.Struct("<HH")
_U32 = struct.Struct("<I")
_STR_HEAD = struct.Struct("<HH")
_SCALAR: dict[str, struct.Struct] = {
    "uint": struct.Struct("<I"),
    "int": struct.Struct("<i"),
    "float": struct.Struct("<f"),
    "bool": struct.Struct("<i"),
}

#: ``*_VALUE`` message id per value type.
VALUE_MSGID: dict[str, int] = {
    "float": ConfigMsg.FLOAT_VALUE,
    "uint": ConfigMsg.UINT_VALUE,
    "int": ConfigMsg.INT_VALUE,
    "bool": ConfigMsg.BOOL_VALUE,
    "string": ConfigMsg.STRING_VALUE,
}
#: Value type per ``*_VALUE`` message id.
VALUE_TYPE: dict[int, str] = {v: k for k, v in VALUE_MSGID.items()}
#: ``SET_*`` message id per value type (``SET_DEFAULT_*`` is 6 more).
SET_MSGID: dict[str, int] = {
    "float": ConfigMsg.SET_FLOAT,
    "uint": ConfigMsg.SET_UINT,
    "int": ConfigMsg.SET_INT,
    "bool": ConfigMsg.SET_BOOL,
    "string": ConfigMsg.SET_STRING,
}
#: (value type, is_default) per ``SET_*`` / ``SET_DEFAULT_*`` message id.
SET_TYPE: dict[int, tuple[str, bool]] = {
    **{v: (k, False) for k, v in SET_MSGID.items()},
    **{v + 6: (k, True) for k, v in SET_MSGID.items()},
}


def _descriptor(path: str, is_default: bool, num_values: int) -> bytes:
    raw = put_fixed(path, PATH_SIZE - 1, "config path").ljust(PATH_SIZE, b"\0")
    return raw + _DESC_TAIL.pack(1 if is_default else 0, num_values)


def _read_descriptor(payload: bytes, what: str) -> tuple[str, bool, int]:
    need(payload, DESCRIPTOR_SIZE, what)
    flags, num = _DESC_TAIL.unpack_from(payload, PATH_SIZE)
    return get_fixed(payload, 0, PATH_SIZE), bool(flags & 1), num


def check_representable(type_name: str, value: Any) -> str | None:
    """Why ``value`` of ``type_name`` (``"uint"``, ``"int[]"``, ...) cannot be sent, or None.

    The wire has 32-bit integers and floats, at most 65535 list elements and strings of at
    most 65535 bytes.
    """
    base = type_name[:-2] if type_name.endswith("[]") else type_name
    if base not in VALUE_MSGID:
        return f"unknown value type {type_name!r}"
    if type_name.endswith("[]"):
        items = list(value)
        if len(items) > 0xFFFF:
            return f"a list of {len(items)} values is too long (at most 65535)"
    else:
        items = [value]
    for v in items:
        if base == "uint" and not 0 <= v <= 0xFFFFFFFF:
            return f"uint value {v} does not fit 32 bits"
        if base == "int" and not -(2**31) <= v < 2**31:
            return f"int value {v} does not fit 32 bits"
        if base == "float" and math.isfinite(v) and abs(v) > 3.4028234663852886e38:
            return f"float value {v} does not fit a float32"
        if base == "string" and len(str(v).encode("utf-8")) > 0xFFFF:
            return "a string longer than 65535 bytes cannot be sent"
    return None


def _encode_values(base: str, values: list[object], nul: bool) -> bytes:
    if base == "string":
        parts = []
        for v in values:
            raw = str(v).encode("utf-8")
            parts.append(_STR_HEAD.pack(len(raw), 0) + raw + (b"\0" if nul else b""))
        return b"".join(parts)
    st = _SCALAR[base]
    if base == "bool":
        return b"".join(st.pack(1 if v else 0) for v in values)
    return b"".join(st.pack(v) for v in values)


def _decode_values(
    base: str, body: bytes, count: int, is_list: bool, what: str
) -> tuple[list[object], int]:
    """Values of ``base`` from ``body``; returns them and the number of bytes used."""
    if base == "string":
        out: list[object] = []
        pos = 0
        for i in range(count):
            if pos + 4 > len(body):
                raise ValueError(f"{what}: string value {i} is cut off")
            (length, _reserved) = _STR_HEAD.unpack_from(body, pos)
            pos += 4
            if pos + length > len(body):
                raise ValueError(f"{what}: string value {i} of {length} bytes is cut off")
            out.append(body[pos : pos + length].decode("utf-8", errors="replace"))
            pos += length
            if is_list or i < count - 1:
                if pos >= len(body):
                    raise ValueError(f"{what}: string list element {i} lacks its NUL")
                pos += 1
            elif pos < len(body) and body[pos] == 0:
                pos += 1  # the server's terminator after a scalar string
        return out, pos
    st = _SCALAR[base]
    size = st.size * count
    if len(body) < size:
        raise ValueError(f"{what}: {count} {base} values need {size} bytes, got {len(body)}")
    vals = [st.unpack_from(body, i * st.size)[0] for i in range(count)]
    if base == "bool":
        vals = [v != 0 for v in vals]
    return vals, size


@dataclass(frozen=True, slots=True)
class ConfigDescriptorMessage:
    """A descriptor alone: ``GET_*``, ``ERASE_VALUE``, ``INV_VALUE``, ``VALUE_ERASED``."""

    path: str
    is_default: bool = False
    num_values: int = 0

    def encode(self) -> bytes:
        """The 132-byte payload."""
        return _descriptor(self.path, self.is_default, self.num_values)

    @classmethod
    def decode(cls, payload: bytes) -> ConfigDescriptorMessage:
        """Decode a descriptor-only payload (exactly 132 bytes)."""
        need(payload, DESCRIPTOR_SIZE, "config descriptor", exact=True)
        return cls(*_read_descriptor(payload, "config descriptor"))


@dataclass(frozen=True, slots=True)
class ConfigValueMessage:
    """A typed value with its path: ``*_VALUE`` replies, ``SET_*`` requests, list elements.

    Attributes:
        path: The configuration path.
        type: The value type: ``float``, ``uint``, ``int``, ``bool`` or ``string``.
        value: The value; a tuple of values for a list.
        is_list: True for a list (``num_values`` > 0 on the wire).
        is_default: The descriptor's ``is_default`` bit.
    """

    path: str
    type: str
    value: Any
    is_list: bool = False
    is_default: bool = False

    def type_name(self) -> str:
        """The fawkes-py config type name (``"uint"``, ``"string[]"``, ...)."""
        return f"{self.type}[]" if self.is_list else self.type

    def _values(self) -> list[object]:
        return list(self.value) if self.is_list else [self.value]

    def encode(self, string_nul: bool = True) -> bytes:
        """The payload: descriptor and values.

        Args:
            string_nul: Append a NUL after a scalar string (as the C++ server does; the C++
                client's ``SET_STRING`` has none). List strings always get one.

        Raises:
            ValueError: If the value cannot be represented (see :func:`check_representable`).
        """
        problem = check_representable(self.type_name(), self.value)
        if problem is not None:
            raise ValueError(f"config value {self.path}: {problem}")
        values = self._values()
        num = len(values) if self.is_list else 0
        nul = string_nul or self.is_list
        return _descriptor(self.path, self.is_default, num) + _encode_values(self.type, values, nul)

    def encode_entity(self) -> bytes:
        """The element of a ``LIST``: descriptor, type word, value (strings with NUL)."""
        raw = self.encode(string_nul=True)
        return raw[:DESCRIPTOR_SIZE] + _U32.pack(VALUE_MSGID[self.type]) + raw[DESCRIPTOR_SIZE:]

    @classmethod
    def decode_typed(cls, payload: bytes, type_name: str, what: str) -> ConfigValueMessage:
        """Decode a value payload of the known type ``type_name`` (from the message id)."""
        path, is_default, num = _read_descriptor(payload, what)
        body = payload[DESCRIPTOR_SIZE:]
        if num == 0 and not body:
            # An empty list: C++ sends num_values 0 and no value bytes (a scalar has some).
            return cls(path, type_name, (), True, is_default)
        is_list = num > 0
        values, used = _decode_values(type_name, body, num if is_list else 1, is_list, what)
        if used != len(body):
            raise ValueError(f"{what}: {len(body) - used} bytes after the value(s)")
        value = tuple(values) if is_list else values[0]
        return cls(path, type_name, value, is_list, is_default)

    @classmethod
    def decode(cls, msgid: int, payload: bytes) -> ConfigValueMessage:
        """Decode a ``*_VALUE`` or ``SET_*`` payload; the message id gives the type.

        Raises:
            ValueError: If ``msgid`` is no value message or the payload is malformed.
        """
        if msgid in VALUE_TYPE:
            return cls.decode_typed(payload, VALUE_TYPE[msgid], "config value")
        if msgid in SET_TYPE:
            return cls.decode_typed(payload, SET_TYPE[msgid][0], "config set")
        raise ValueError(f"config message {msgid} carries no value")

    @classmethod
    def decode_entity(cls, raw: bytes) -> ConfigValueMessage:
        """Decode one ``LIST`` element."""
        need(raw, DESCRIPTOR_SIZE + 4, "config list entity")
        (word,) = _U32.unpack_from(raw, DESCRIPTOR_SIZE)
        type_name = VALUE_TYPE.get(word & 0xFF)
        if type_name is None:
            raise ValueError(f"config list entity: unknown value type {word & 0xFF}")
        return cls.decode_typed(
            raw[:DESCRIPTOR_SIZE] + raw[DESCRIPTOR_SIZE + 4 :], type_name, "config list entity"
        )


@dataclass(frozen=True, slots=True)
class ConfigListMessage:
    """``LIST``: every configuration value (the reply to ``SUBSCRIBE``)."""

    entries: tuple[ConfigValueMessage, ...]

    def encode(self) -> bytes:
        """The dynamic list payload."""
        return encode_dynamic_list([e.encode_entity() for e in self.entries])

    @classmethod
    def decode(cls, payload: bytes) -> ConfigListMessage:
        """Decode a config list."""
        items = decode_dynamic_list(payload, "config list")
        return cls(tuple(ConfigValueMessage.decode_entity(i) for i in items))
