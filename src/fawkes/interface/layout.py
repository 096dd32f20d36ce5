"""C struct layout of interface data blocks and messages.

Fawkes generates one C struct per interface (and per message): two ``int64`` fields first
(timestamp seconds and microseconds, or the time a message was enqueued), then the fields in
definition order, each at its natural x86-64 alignment, and trailing padding to the largest
alignment. :func:`compute_layout` reproduces exactly that, so a block is byte-compatible with
C++ Fawkes.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

from fawkes.interface.definition import EnumDef, FieldDef
from fawkes.interface.field_types import BASIC_TYPES, ENUM_TYPE, FieldType

__all__ = ["HEADER_SIZE", "TIMESTAMP", "FieldLayout", "compute_layout", "layout_type"]

#: The two leading int64 time fields (seconds, microseconds) of every block, native order.
TIMESTAMP = struct.Struct("=qq")
#: Size of the two leading int64 time fields.
HEADER_SIZE = TIMESTAMP.size


@dataclass(frozen=True, slots=True)
class FieldLayout:
    """Where one field lives in a block: its offset and size in bytes."""

    field: FieldDef
    ftype: FieldType
    offset: int
    size: int


def layout_type(f: FieldDef, enums: Sequence[EnumDef]) -> FieldType:
    """The primitive layout type of a field (enums are int32)."""
    ft = BASIC_TYPES.get(f.type)
    if ft is not None:
        return ft
    if any(e.name == f.type for e in enums):
        return ENUM_TYPE
    raise KeyError(f.type)


def compute_layout(
    fields: Sequence[FieldDef], enums: Sequence[EnumDef]
) -> tuple[list[FieldLayout], int]:
    """Offsets of ``fields`` after the 16-byte time header, and the total (padded) size."""
    offset = HEADER_SIZE
    max_align = 8  # the int64 header
    out: list[FieldLayout] = []
    for f in fields:
        ft = layout_type(f, enums)
        size = f.length if ft.kind == "string" else ft.size * f.length
        align = ft.align
        offset = (offset + align - 1) // align * align
        out.append(FieldLayout(f, ft, offset, size))
        offset += size
        max_align = max(max_align, align)
    total = (offset + max_align - 1) // max_align * max_align
    return out, total
