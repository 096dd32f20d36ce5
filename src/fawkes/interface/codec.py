"""Precomputed field codecs: one descriptor per field, built once when a class is created.

A :class:`FieldCodec` knows its field's offset in the C-layout block, its ``struct`` format,
its value checks and how to turn bytes into Python values and back. Interface and message
classes install one codec per field as a class attribute (a data descriptor), so
``iface.test_int`` is one ``struct.unpack_from`` on the instance's private ``bytearray`` and
``iface.test_int = 5`` is one check plus one ``struct.pack_into``; no dictionary of the
definition is consulted at run time.

Value rules (SPEC §2.2): a value of the wrong kind raises ``TypeError``, an out-of-range
integer, an over-long string or an array of the wrong length raises ``ValueError``; both name
the field, and a rejected assignment leaves the field unchanged.
"""

from __future__ import annotations

import ctypes
import math
import operator
import struct
import weakref
from collections.abc import Sequence
from enum import IntEnum
from operator import attrgetter
from typing import Any

from fawkes.interface.field_types import ENUM_TYPE, FieldType

__all__ = ["FieldCodec", "field_view_type", "guarded_view", "make_codec", "scalar_fast_path"]

_F32_MAX = 3.4028234663852886e38
#: Finite values below this magnitude round to a finite float32 (at most FLT_MAX), as in C.
_F32_ROUND_MAX = 3.4028235677973366e38


class FieldCodec(property):
    """A data descriptor that reads and writes one field of a C-layout block.

    A ``property`` subclass so that the scalar number fields of interfaces
    (:class:`_ViewCodec`) can be plain C-level properties; every other codec defines its own
    ``__get__``/``__set__`` in Python.

    The owning object must have a ``_data`` ``bytearray`` and a ``_set_called`` flag (set to
    True by every successful assignment; the interface uses it for ``refreshed()`` and time
    stamping).

    Attributes:
        name: The field name.
        type_name: The Fawkes type name (an enum's name for enum fields).
        offset: Byte offset in the block.
        length: Number of elements (string: buffer size).
        size: Bytes the field occupies.
        is_array: True for array fields.
        ftype: The primitive layout type.
        enum: The enum class of enum fields, else None.
    """

    __slots__ = (
        "_elem",
        "_hi",
        "_lo",
        "_members",
        "_pack",
        "_struct",
        "_unpack",
        "enum",
        "ftype",
        "is_array",
        "length",
        "name",
        "offset",
        "owner_name",
        "size",
        "type_name",
    )

    def __init__(
        self,
        name: str,
        type_name: str,
        ftype: FieldType,
        offset: int,
        length: int,
        is_array: bool,
        enum: type[IntEnum] | None,
        owner_name: str,
    ) -> None:
        self.name = name
        self.type_name = type_name
        self.ftype = ftype
        self.offset = offset
        self.length = length
        self.is_array = is_array
        self.enum = enum
        self.owner_name = owner_name
        self._members: dict[int, IntEnum] = {int(m): m for m in enum} if enum else {}
        if ftype.kind == "string":
            self.size = length
            self._struct = struct.Struct(f"={length}s")
        else:
            self.size = ftype.size * length
            self._struct = struct.Struct(f"={length}{ftype.code}")
        self._elem = struct.Struct(f"={ftype.code}")
        self._pack = self._elem.pack_into
        self._unpack = self._elem.unpack_from
        self._lo: float = ftype.min
        self._hi: float = ftype.max
        if ftype.kind == "float":
            self._hi = _F32_MAX if ftype.size == 4 else math.inf
            self._lo = -self._hi

    # ------------------------------------------------------------------ descriptor protocol

    def __set_name__(self, owner: type, name: str) -> None:
        self.owner_name = owner.__name__

    def __get__(self, obj: Any, objtype: type | None = None) -> Any:
        if obj is None:
            return self
        return self.decode(obj._data)

    def __set__(self, obj: Any, value: Any) -> None:
        data = obj._data
        if data is obj._last:  # a reader's last-read block: edit its own copy
            data = obj._unshare()
        self.encode_into(data, value)
        obj._set_called = True

    # ------------------------------------------------------------------ whole-field access

    def decode(self, data: bytearray | memoryview | bytes) -> Any:
        """The Python value of this field in ``data``."""
        kind = self.ftype.kind
        if kind == "string":
            raw: bytes = self._struct.unpack_from(data, self.offset)[0]
            return raw.split(b"\0", 1)[0].decode("utf-8", "replace")
        if self.is_array:
            vals = self._struct.unpack_from(data, self.offset)
            if kind == "enum":
                members = self._members
                return tuple(members.get(v, v) for v in vals)
            return vals
        v = self._elem.unpack_from(data, self.offset)[0]
        if kind == "enum":
            return self._members.get(v, v)
        return v

    def encode_into(self, data: bytearray | memoryview, value: Any) -> None:
        """Check ``value`` and store it into ``data``; on error ``data`` is unchanged."""
        if self.ftype.kind == "string":
            data[self.offset : self.offset + self.size] = self._encode_string(value)
        elif self.is_array:
            if isinstance(value, (str, dict, set, frozenset)) or not hasattr(value, "__len__"):
                raise TypeError(
                    f"{self._where()}: expected a sequence of {self.length} "
                    f"{self.type_name} values, got {type(value).__name__}"
                )
            items = list(value)
            if len(items) != self.length:
                raise ValueError(
                    f"{self._where()}: expected {self.length} values, got {len(items)}"
                )
            data[self.offset : self.offset + self.size] = self._pack_array(items)
        else:
            self._elem.pack_into(data, self.offset, self._check(value, None))

    def _pack_array(self, items: list[Any]) -> bytes:
        """Pack array items; all of the field's exact Python type in range: one bulk pack."""
        kind = self.ftype.kind
        if kind == "float" and all(type(v) is float for v in items):
            if self.ftype.size == 8 or max(map(abs, items)) <= _F32_MAX:
                return self._struct.pack(*items)
        elif kind in ("int", "byte") and all(type(v) is int for v in items):
            if self._lo <= min(items) and max(items) <= self._hi:
                return self._struct.pack(*items)
        return self._struct.pack(*[self._check(v, i) for i, v in enumerate(items)])

    def default(self) -> Any:
        """The value of an all-zero block for this field."""
        return self.decode(bytes(self.offset + self.size))

    def to_plain(self, value: Any) -> Any:
        """The JSON-friendly form of a value: enum item names, arrays as lists."""
        if self.enum is not None:
            if self.is_array:
                return [v.name if isinstance(v, IntEnum) else v for v in value]
            return value.name if isinstance(value, IntEnum) else value
        if self.is_array:
            return list(value)
        return value

    # ------------------------------------------------------------------ element access

    def get_element(self, data: bytearray | memoryview | bytes, index: int) -> Any:
        """One element of an array field (a scalar field has only index 0)."""
        index = self._index(index)
        v = self._elem.unpack_from(data, self.offset + index * self.ftype.size)[0]
        if self.ftype.kind == "enum":
            return self._members.get(v, v)
        return v

    def set_element(self, data: bytearray | memoryview, index: int, value: Any) -> None:
        """Check and store one element of an array field."""
        index = self._index(index)
        self._elem.pack_into(data, self.offset + index * self.ftype.size, self._check(value, index))

    def _index(self, index: int) -> int:
        if self.ftype.kind == "string":
            raise TypeError(f"{self._where()}: a string field has no elements")
        if isinstance(index, bool) or not isinstance(index, int):
            raise TypeError(f"{self._where()}: index must be int, got {index!r}")
        if not 0 <= index < self.length:
            raise IndexError(f"{self._where()}: index {index} out of range (length {self.length})")
        return index

    # ------------------------------------------------------------------ value checks

    def _where(self, index: int | None = None) -> str:
        at = f"[{index}]" if index is not None else ""
        return f"field '{self.owner_name}.{self.name}{at}'"

    def _check(self, value: Any, index: int | None) -> Any:
        kind = self.ftype.kind
        if kind == "float":
            if type(value) is float:
                v = value
            elif isinstance(value, (str, bytes, bytearray, memoryview, bool)) or value is None:
                raise TypeError(
                    f"{self._where(index)}: expected a number, got {type(value).__name__} {value!r}"
                )
            else:
                try:
                    v = float(value)
                except (TypeError, ValueError):
                    raise TypeError(
                        f"{self._where(index)}: expected a number, got {type(value).__name__}"
                    ) from None
                except OverflowError:
                    raise ValueError(
                        f"{self._where(index)}: {value!r} is out of range for {self.type_name}"
                    ) from None
            if self.ftype.size == 4 and math.isfinite(v) and abs(v) >= _F32_ROUND_MAX:
                raise ValueError(f"{self._where(index)}: {v!r} is out of range for float32")
            return v
        if kind == "bool":
            if value is True or value is False:
                return value
            if isinstance(value, int) and not isinstance(value, bool) and value in (0, 1):
                return bool(value)
            if type(value).__name__ == "bool_":  # numpy.bool_
                return bool(value)
            raise TypeError(
                f"{self._where(index)}: expected a bool, got {type(value).__name__} {value!r}"
            )
        # int, byte, enum
        if type(value) is int:
            v = value
        elif self.enum is not None and isinstance(value, str):
            # an item name, as to_dict() and JSON recordings give enum values
            member = self.enum.__members__.get(value)
            if member is None:
                names = ", ".join(self.enum.__members__)
                raise ValueError(
                    f"{self._where(index)}: {value!r} is not an item of {self.type_name} "
                    f"(one of {names})"
                )
            v = int(member)
        elif isinstance(value, (str, bytes, float, bool)) or value is None:
            raise TypeError(
                f"{self._where(index)}: expected an integer, got {type(value).__name__} {value!r}"
            )
        else:
            try:
                v = operator.index(value)
            except TypeError:
                raise TypeError(
                    f"{self._where(index)}: expected an integer, got {type(value).__name__}"
                ) from None
        ft = self.ftype
        if not ft.min <= v <= ft.max:
            raise ValueError(
                f"{self._where(index)}: {v} is out of range for {self.type_name} "
                f"({ft.min}..{ft.max})"
            )
        return v

    def _encode_string(self, value: Any) -> bytes:
        if not isinstance(value, str):
            raise TypeError(
                f"{self._where()}: expected a str, got {type(value).__name__} {value!r}"
            )
        try:
            raw = value.encode("utf-8")
        except UnicodeEncodeError as e:
            raise ValueError(f"{self._where()}: not encodable as UTF-8 ({e.reason})") from None
        if len(raw) > self.length - 1:
            raise ValueError(
                f"{self._where()}: {len(raw)} UTF-8 bytes exceed the limit of "
                f"{self.length - 1} (length {self.length})"
            )
        if b"\0" in raw:
            raise ValueError(f"{self._where()}: a string may not contain NUL characters")
        return raw.ljust(self.length, b"\0")


class _ScalarNumberCodec(FieldCodec):
    """Fast path for scalar numbers: one type and range check, one pack.

    A value of exactly the field's Python type (``int``, or ``float`` for float/double) that
    is in range is packed directly; anything else takes the general, checking path. Messages
    use this one; interfaces the :class:`_ViewCodec` below.
    """

    __slots__ = ("_get", "_pytype")

    def __init__(self, *args: Any) -> None:
        super().__init__(*args)
        self._pytype: Any = float if self.ftype.kind == "float" else int
        # The field's offset as pad bytes of the format: a get passes only the block.
        self._get = struct.Struct(f"={self.offset}x{self.ftype.code}").unpack_from

    def __get__(self, obj: Any, objtype: type | None = None) -> Any:
        if obj is None:
            return self
        return self._get(obj._data)[0]

    def __set__(self, obj: Any, value: Any) -> None:
        data = obj._data
        if data is obj._last:  # a reader's last-read block: edit its own copy
            data = obj._unshare()
        if type(value) is self._pytype and self._lo <= value <= self._hi:
            self._pack(data, self.offset, value)
        else:
            self.encode_into(data, value)
        obj._set_called = True

    def encode_into(self, data: bytearray | memoryview, value: Any) -> None:
        """As :meth:`FieldCodec.encode_into`, with the same fast path as ``__set__``."""
        if type(value) is self._pytype and self._lo <= value <= self._hi:
            self._pack(data, self.offset, value)
        else:
            super().encode_into(data, value)


#: The ``ctypes`` type of each ``struct`` code of a scalar number field (standard sizes).
_CTYPES: dict[str, Any] = {
    "b": ctypes.c_int8,
    "B": ctypes.c_uint8,
    "h": ctypes.c_int16,
    "H": ctypes.c_uint16,
    "i": ctypes.c_int32,
    "I": ctypes.c_uint32,
    "q": ctypes.c_int64,
    "Q": ctypes.c_uint64,
    "f": ctypes.c_float,
    "d": ctypes.c_double,
}


def _view_name(offset: int) -> str:
    """The name of the field at ``offset`` in a class's view structure (unique per offset)."""
    return f"f{offset}"


class _ViewCodec(_ScalarNumberCodec):
    """A scalar number field of an interface: a property whose getter is all C.

    Every interface instance has a ``ctypes`` structure over its private copy (``_cv``, see
    :func:`field_view_type`); the getter is ``operator.attrgetter("_cv.f<offset>")``, so
    ``iface.x`` runs no Python frame: the property calls the attrgetter, which reads the
    structure's field, which converts the bytes. The setter is one small generated Python
    function: the same exact-type and range test as :class:`_ScalarNumberCodec` (anything
    else takes the general, checking path, so the value rules are unchanged), then one store
    into the structure and the ``_set_called`` mark. The ``ctypes`` types have the fields'
    sizes and host byte order, as the ``struct`` formats do.
    """

    __slots__ = ("__dict__",)  # property.__init__ of a subclass sets __doc__ on the instance

    # The C slots of property, not the Python methods inherited from FieldCodec.
    __get__ = property.__get__  # type: ignore[assignment]
    __set__ = property.__set__  # type: ignore[assignment]

    def __init__(self, *args: Any) -> None:
        super().__init__(*args)
        view = _view_name(self.offset)
        env: dict[str, Any] = {
            "_t": self._pytype,
            "_lo": self._lo,
            "_hi": self._hi,
            "_slow": _ScalarNumberCodec.__set__,
            "_codec": self,
            "_type": type,
        }
        # The source is built from the offset only (an int): no name from a definition.
        src = (
            "def fset(obj, value, _type=_type, _t=_t, _lo=_lo, _hi=_hi):\n"
            "    if _type(value) is _t and _lo <= value <= _hi:\n"
            f"        obj._cv.{view} = value\n"
            "        obj._set_called = True\n"
            "    else:\n"
            "        _slow(_codec, obj, value)\n"
        )
        ns: dict[str, Any] = {}
        exec(src, env, ns)
        fset = ns["fset"]
        fset.__qualname__ = f"{self.owner_name}.{self.name}.fset"
        property.__init__(self, attrgetter(f"_cv.{view}"), fset, None, None)


def field_view_type(name: str, size: int, codecs: Sequence[FieldCodec]) -> type[ctypes.Structure]:
    """The ``ctypes`` structure of a ``size``-byte block with the view fields of ``codecs``.

    Its ``ts_sec`` and ``ts_usec`` are the two int64 of the time header (bytes 0..15); the
    fields are named ``f<offset>``.

    Packed, with padding arrays between the fields, so each field sits at its codec's offset
    (checked). Built once per interface class; each instance lays one over its private copy.
    """
    # The time header (two int64: seconds, microseconds): write() stamps through the view.
    fields: list[tuple[str, Any]] = [("ts_sec", ctypes.c_int64), ("ts_usec", ctypes.c_int64)]
    at = 16
    for c in sorted((c for c in codecs if type(c) is _ViewCodec), key=lambda c: c.offset):
        if c.offset > at:
            fields.append((f"_pad{at}", ctypes.c_char * (c.offset - at)))
        fields.append((_view_name(c.offset), _CTYPES[c.ftype.code]))
        at = c.offset + c.size
    if size > at:
        fields.append((f"_pad{at}", ctypes.c_char * (size - at)))
    # type() hands the class to ctypes' own metaclass (that of Structure).
    view: type[ctypes.Structure] = type(
        f"{name}View", (ctypes.Structure,), {"_pack_": 1, "_fields_": fields}
    )
    if ctypes.sizeof(view) != size or any(
        getattr(view, _view_name(c.offset)).offset != c.offset
        for c in codecs
        if type(c) is _ViewCodec
    ):
        raise AssertionError(f"the field view of {name} does not match its layout")
    return view


def guarded_view(view: type[ctypes.Structure], buf: bytearray, owner: Any) -> ctypes.Structure:
    """A field view of ``view`` over ``buf`` whose stores go to ``owner``'s own copy.

    A reader without local edits has its last-read block as its private copy; a scalar
    setter stores through the instance's view (``obj._cv.f<offset> = v``), so that view of
    the shared-with-read() block must not take the store itself: it asks ``owner`` for its
    own copy (``owner._unshare()``, which also replaces ``owner._cv``) and stores there.
    Reads are the plain ctypes fields (no Python frame). ``owner`` is held weakly.
    """
    gcls: type[ctypes.Structure] | None = view.__dict__.get("_guarded")
    if gcls is None:
        gcls = type(f"{view.__name__}Guarded", (view,), {"__setattr__": _guarded_setattr})
        view._guarded = gcls  # type: ignore[attr-defined]  # cached on the view class
    cv = _view_from_buffer(gcls, buf)
    cv.__dict__["_owner"] = weakref.ref(owner)
    return cv


def _guarded_setattr(self: ctypes.Structure, name: str, value: Any) -> None:
    """``__setattr__`` of guarded views: store into the owner's own copy (see above)."""
    owner = self.__dict__["_owner"]()
    if owner is None:  # the instance is gone: nothing reads this block any more
        _plain_setattr(self, name, value)
        return
    owner._unshare()
    setattr(owner._cv, name, value)


# ctypes' from_buffer called through the metaclass: a field may be named "from_buffer".
_view_from_buffer = type(ctypes.Structure).from_buffer
_plain_setattr = ctypes.Structure.__setattr__


def scalar_fast_path(codec: FieldCodec) -> tuple[type, float, float, Any, int] | None:
    """``(python_type, lo, hi, pack_into, offset)`` of a scalar number field, else None.

    A value ``v`` with ``type(v) is python_type and lo <= v <= hi`` may be stored with
    ``pack_into(data, offset, v)`` without further checks (what ``__set__`` does first);
    generated message constructors inline this test.
    """
    if not isinstance(codec, _ScalarNumberCodec):
        return None
    return codec._pytype, codec._lo, codec._hi, codec._pack, codec.offset


def make_codec(
    name: str,
    type_name: str,
    ftype: FieldType | None,
    offset: int,
    length: int,
    is_array: bool,
    enum: type[IntEnum] | None,
    owner_name: str,
    view: bool = False,
) -> FieldCodec:
    """Build the codec of one field (enum fields get the ``int32`` layout).

    With ``view`` (an interface's field), a scalar number field gets the codec that reads
    through the instance's ``ctypes`` view (:func:`field_view_type`).
    """
    ft = ftype or ENUM_TYPE
    cls: type[FieldCodec] = FieldCodec
    if not is_array and enum is None:
        if ft.kind in ("int", "byte", "float"):
            cls = _ViewCodec if view else _ScalarNumberCodec
    return cls(name, type_name, ft, offset, length, is_array, enum, owner_name)
