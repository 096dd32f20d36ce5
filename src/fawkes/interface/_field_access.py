"""Value access by field name, shared by interface instances and messages.

Both hold their values in one C-layout ``bytearray`` (``_data``) reached through the class's
precomputed codecs (``_codecs``); this mixin adds the by-name forms of attribute access.
"""

from __future__ import annotations

from typing import Any, ClassVar

from fawkes.interface.codec import FieldCodec

__all__ = ["FieldAccess"]


class FieldAccess:
    """``get``/``set``/``get_element``/``set_element``/``to_dict``/``to_bytes`` by field name.

    Every successful set marks the object (``_set_called``), which interfaces use for
    ``refreshed()`` and time-stamping.
    """

    __slots__ = ()

    _codecs: ClassVar[dict[str, FieldCodec]] = {}
    _data: bytearray
    _set_called: bool
    #: An interface reader's last-read block (the private copy itself until a local edit,
    #: see ``Interface._unshare``); None for everything else (a slot in ``Interface``).
    _last: bytearray | None = None

    def _unshare(self) -> bytearray:
        """The private copy, made the object's own first (see ``Interface._unshare``)."""
        return self._data

    def _codec(self, name: str) -> FieldCodec:
        codec = type(self)._codecs.get(name)
        if codec is None:
            raise AttributeError(f"{type(self).__name__} has no field '{name}'")
        return codec

    def get(self, name: str) -> Any:
        """The value of the field ``name``.

        Raises:
            AttributeError: If there is no such field.
        """
        return self._codec(name).decode(self._data)

    def set(self, name: str, value: Any) -> None:
        """Set the field ``name`` (the same checks as attribute assignment).

        Raises:
            AttributeError: If there is no such field.
            TypeError: For a value of the wrong kind.
            ValueError: For a value out of range (the field is left unchanged).
        """
        self._codec(name).encode_into(self._unshare(), value)
        self._set_called = True  # type: ignore[misc]  # the slot is in Interface and Message

    def get_element(self, name: str, index: int) -> Any:
        """One element of the array field ``name``.

        Raises:
            IndexError: If ``index`` is out of range.
        """
        return self._codec(name).get_element(self._data, index)

    def set_element(self, name: str, index: int, value: Any) -> None:
        """Set one element of the array field ``name``.

        Raises:
            IndexError: If ``index`` is out of range.
        """
        self._codec(name).set_element(self._unshare(), index, value)
        self._set_called = True  # type: ignore[misc]  # the slot is in Interface and Message

    def to_dict(self) -> dict[str, object]:
        """Field values by name; enums as item names, arrays as lists."""
        data = self._data
        return {n: c.to_plain(c.decode(data)) for n, c in type(self)._codecs.items()}

    def to_bytes(self) -> bytes:
        """The raw C-layout block (``data_size()`` bytes, time header included)."""
        return bytes(self._data)
