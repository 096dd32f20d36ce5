"""``FieldInfo``: introspection record of one field, as returned by ``fields()``."""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["FieldInfo"]


class FieldInfo(NamedTuple):
    """One field of an interface or message, in definition order.

    Attributes:
        name: The field name.
        type: The Fawkes type name (``"int32"``, ``"string"``) or, for an enum field, the
            enum's name as written in the definition.
        length: Number of elements; 1 for scalars, the buffer size for strings.
        comment: The field's documentation.
    """

    name: str
    type: str
    length: int
    comment: str
