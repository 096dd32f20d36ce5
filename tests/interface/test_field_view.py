"""The scalar number fields of interfaces read and write through a ctypes view (SPEC §23 P1/P2).

An interface instance lays a ``ctypes`` structure over its private copy, and its scalar number
fields are C-level properties on it. These tests pin that the view agrees byte for byte with
the ``struct`` layout of every type, at the range ends, that the value rules are the same as
the general codec's (bad values rejected, the field left unchanged), and that a change of the
private copy by any other path (``from_bytes``, ``read()``) is what the getter sees.
"""

from __future__ import annotations

import math
import struct
from typing import Any

import pytest

from fawkes.blackboard import LocalBlackBoard
from fawkes.interface import Interface, Message, field
from fawkes.interface.codec import FieldCodec
from fawkes.interface.field_types import BASIC_TYPES

_NUMBER_TYPES = [n for n, t in BASIC_TYPES.items() if t.kind in ("int", "byte", "float")]


class AllNumbersInterface(Interface):
    """One scalar field of every number type, in an order that needs padding."""

    a_int8: int = field("int8", "int8")
    a_double: float = field("double", "double")
    a_uint8: int = field("uint8", "uint8")
    a_int16: int = field("int16", "int16")
    a_uint16: int = field("uint16", "uint16")
    a_byte: int = field("byte", "byte")
    a_int32: int = field("int32", "int32")
    a_uint32: int = field("uint32", "uint32")
    a_float: float = field("float", "float")
    a_int64: int = field("int64", "int64")
    a_uint64: int = field("uint64", "uint64")
    from_buffer: int = field("int32", "a name that ctypes structures have as a method")

    class PokeMessage(Message):
        """A message: its fields keep the general codec (no view)."""

        a_int32: int = field("int32", "int32")


def _name(type_name: str) -> str:
    return "from_buffer" if type_name == "from_buffer" else f"a_{type_name}"


def _struct_of(iface: Any, name: str) -> tuple[struct.Struct, int]:
    codec = type(iface)._codecs[name]
    return struct.Struct(f"={codec.ftype.code}"), codec.offset


def _extremes(type_name: str) -> list[Any]:
    t = BASIC_TYPES[type_name]
    if t.kind == "float":
        return [0.0, -1.5, 1e-30, 3.4028234663852886e38, -3.4028234663852886e38, math.inf]
    return [t.min, t.max, 0, 1, t.max - 1]


@pytest.mark.parametrize("type_name", _NUMBER_TYPES)
def test_view_matches_struct_layout(type_name: str) -> None:
    iface: Any = AllNumbersInterface()
    name = _name(type_name)
    st, off = _struct_of(iface, name)
    for v in _extremes(type_name):
        setattr(iface, name, v)
        raw = iface.to_bytes()
        assert raw[off : off + st.size] == st.pack(v), (name, v)
        got = getattr(iface, name)
        assert got == st.unpack(st.pack(v))[0], (name, v)
        assert type(got) is (float if BASIC_TYPES[type_name].kind == "float" else int)
        assert iface.get(name) == got
    # the other way round: bytes stored by another path are what the getter reads
    for v in _extremes(type_name):
        block = bytearray(AllNumbersInterface.data_size())
        st.pack_into(block, off, v)
        iface.from_bytes(block)
        assert getattr(iface, name) == st.unpack(st.pack(v))[0]


def test_float32_rounds_as_struct() -> None:
    iface: Any = AllNumbersInterface()
    for v in (0.1, 1 / 3, -2.7182818, 3.4028235e38, 1e-45, 5e-324):
        iface.a_float = v
        assert iface.a_float == struct.unpack("=f", struct.pack("=f", v))[0]


@pytest.mark.parametrize(
    ("name", "value", "error"),
    [
        ("a_int8", 128, ValueError),
        ("a_int8", -129, ValueError),
        ("a_uint8", -1, ValueError),
        ("a_uint64", 1 << 64, ValueError),
        ("a_int64", -(1 << 63) - 1, ValueError),
        ("a_int32", True, TypeError),
        ("a_int32", 1.0, TypeError),
        ("a_int32", "1", TypeError),
        ("a_int32", None, TypeError),
        ("a_float", 1e39, ValueError),
        ("a_double", "x", TypeError),
        ("a_double", True, TypeError),
    ],
)
def test_bad_values_are_rejected_and_leave_the_field(name: str, value: Any, error: type) -> None:
    iface: Any = AllNumbersInterface()
    setattr(iface, name, 7)
    before = iface.to_bytes()
    with pytest.raises(error, match=name):
        setattr(iface, name, value)
    assert iface.to_bytes() == before
    assert getattr(iface, name) == 7


def test_other_accepted_values_take_the_general_path() -> None:
    iface: Any = AllNumbersInterface()

    class Index:
        def __index__(self) -> int:
            return 42

    iface.a_int16 = Index()
    assert iface.a_int16 == 42
    iface.a_double = 3  # an int for a double field
    assert iface.a_double == 3.0 and type(iface.a_double) is float
    iface.a_float = math.nan
    assert math.isnan(iface.a_float)


def test_a_set_marks_the_instance_and_stamps_the_write() -> None:
    bb = LocalBlackBoard()
    try:
        w: Any = bb.open_for_writing(AllNumbersInterface, "x", owner="w")
        r: Any = bb.open_for_reading(AllNumbersInterface, "x", owner="r")
        assert not w.refreshed()
        w.from_buffer = 5
        assert w.refreshed()
        w.write()
        assert not w.refreshed()
        assert not w.timestamp().is_zero()
        r.read()
        assert r.from_buffer == 5 and r.refreshed() and r.changed()
        r.a_int32 = 9  # a reader's local edit; the next read() discards it
        assert r.a_int32 == 9
        r.read()
        assert r.a_int32 == 0
    finally:
        bb.close_all()


def test_class_access_gives_the_codec_and_messages_keep_theirs() -> None:
    codec = AllNumbersInterface.a_int32
    assert isinstance(codec, FieldCodec)
    assert AllNumbersInterface._codecs["a_int32"] is codec
    assert (codec.name, codec.offset, codec.size) == ("a_int32", codec.offset, 4)
    msg: Any = AllNumbersInterface.PokeMessage(a_int32=3)
    assert msg.a_int32 == 3
    msg.a_int32 = 4
    assert msg.a_int32 == 4
    assert not hasattr(msg, "_cv")
    with pytest.raises(AttributeError):
        del AllNumbersInterface().a_int32
