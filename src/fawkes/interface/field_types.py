"""The Fawkes field types: their C sizes, alignments and ``struct`` codes.

A field's Fawkes type name (``"int32"``, ``"string"``, an enum's name) maps to a
:class:`FieldType`. Enums are ``int32`` on the wire; ``byte`` is ``uint8``; ``bool`` is one byte;
``string`` is ``char[length]``. All data is in host byte order (little-endian on the machines
fawkes-py runs on), with the natural x86-64 alignment of each type.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = ["BASIC_TYPES", "FieldType", "Kind", "basic_type"]

Kind = Literal["bool", "int", "float", "string", "enum", "byte"]


@dataclass(frozen=True, slots=True)
class FieldType:
    """A primitive Fawkes field type.

    Attributes:
        name: The Fawkes type name (``"uint32"``).
        code: The ``struct`` format character of one element (``"I"``).
        size: Size of one element in bytes.
        align: Natural alignment in bytes.
        kind: What Python values it holds: ``bool``, ``int``, ``float``, ``string``, ``enum``
            or ``byte`` (an ``uint8`` that is also accepted from ``bytes``).
        min: Smallest integer value (integers only).
        max: Largest integer value (integers only).
    """

    name: str
    code: str
    size: int
    align: int
    kind: Kind
    min: int = 0
    max: int = 0


def _int(name: str, code: str, size: int, signed: bool) -> FieldType:
    bits = size * 8
    lo = -(1 << (bits - 1)) if signed else 0
    hi = (1 << (bits - 1)) - 1 if signed else (1 << bits) - 1
    return FieldType(name, code, size, size, "int", lo, hi)


#: Every primitive type by its Fawkes name. Enum fields use :data:`ENUM_TYPE`'s layout.
BASIC_TYPES: dict[str, FieldType] = {
    "bool": FieldType("bool", "?", 1, 1, "bool", 0, 1),
    "int8": _int("int8", "b", 1, True),
    "uint8": _int("uint8", "B", 1, False),
    "int16": _int("int16", "h", 2, True),
    "uint16": _int("uint16", "H", 2, False),
    "int32": _int("int32", "i", 4, True),
    "uint32": _int("uint32", "I", 4, False),
    "int64": _int("int64", "q", 8, True),
    "uint64": _int("uint64", "Q", 8, False),
    "float": FieldType("float", "f", 4, 4, "float"),
    "double": FieldType("double", "d", 8, 8, "float"),
    "byte": FieldType("byte", "B", 1, 1, "byte", 0, 255),
    "string": FieldType("string", "s", 1, 1, "string"),
}

#: The layout of every enum field: a C ``int32``.
ENUM_TYPE = FieldType("enum", "i", 4, 4, "enum", -(1 << 31), (1 << 31) - 1)


def basic_type(name: str) -> FieldType | None:
    """The primitive type of that Fawkes name, or None if it is not a primitive type."""
    return BASIC_TYPES.get(name)
