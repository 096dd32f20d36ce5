"""Field values, introspection and messages (SPEC §2.2 value rules, §2.3 class API)."""

from __future__ import annotations

import struct
import uuid
from enum import IntEnum
from fractions import Fraction
from typing import Any

import pytest

from fawkes._context import acting_as
from fawkes.errors import InterfaceInvalidError, UnknownTypeError
from fawkes.interface import FieldInfo, Interface, Message, load_xml

from ._support import corpus_file

ALL_TYPES_XML = b"""<?xml version="1.0"?>
<interface name="AllTypesInterface" author="test" year="2026">
  <constants>
    <constant type="int32" value="-7" name="MINUS_SEVEN">c</constant>
    <constant type="double" value="2.5" name="TWO_AND_A_HALF">c</constant>
    <constant type="string" value="hi there" name="GREETING">c</constant>
    <enum name="Color">
      <comment>Colours</comment>
      <item name="RED">r</item>
      <item name="GREEN" value="5">g</item>
      <item name="BLUE">b</item>
    </enum>
  </constants>
  <data>
    <comment>Every type once.</comment>
    <field type="bool" name="b">b</field>
    <field type="int8" name="i8">i8</field>
    <field type="uint8" name="u8">u8</field>
    <field type="int16" name="i16">i16</field>
    <field type="uint16" name="u16">u16</field>
    <field type="int32" name="i32">i32</field>
    <field type="uint32" name="u32">u32</field>
    <field type="int64" name="i64">i64</field>
    <field type="uint64" name="u64">u64</field>
    <field type="float" name="f">f</field>
    <field type="double" name="d">d</field>
    <field type="byte" name="by">by</field>
    <field type="string" length="8" name="s">s</field>
    <field type="Color" name="color">c</field>
    <field type="bool" length="3" name="bools">bs</field>
    <field type="int16" length="4" name="shorts">ss</field>
    <field type="float" length="2" name="floats">fs</field>
    <field type="byte" length="5" name="bytes_">bys</field>
    <field type="Color" length="2" name="colors">cs</field>
  </data>
  <message name="Paint">
    <comment>Paint.</comment>
    <field type="Color" name="new_color">n</field>
    <field type="string" length="4" name="note">n</field>
    <ref>floats</ref>
  </message>
</interface>
"""

AllTypes: Any = load_xml(ALL_TYPES_XML)
TEST: Any = load_xml(corpus_file("TestInterface"))

RANGES = {
    "i8": (-128, 127),
    "u8": (0, 255),
    "i16": (-(1 << 15), (1 << 15) - 1),
    "u16": (0, (1 << 16) - 1),
    "i32": (-(1 << 31), (1 << 31) - 1),
    "u32": (0, (1 << 32) - 1),
    "i64": (-(1 << 63), (1 << 63) - 1),
    "u64": (0, (1 << 64) - 1),
    "by": (0, 255),
    "color": (-(1 << 31), (1 << 31) - 1),
}


def f32(x: float) -> float:
    return float(struct.unpack("=f", struct.pack("=f", x))[0])


@pytest.fixture
def a() -> Any:
    return AllTypes()


# --------------------------------------------------------------------------- wrong kind


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("i32", "5"),
        ("i32", 5.0),
        ("i32", None),
        ("i32", b"\x05"),
        ("i32", True),
        ("u8", [1]),
        ("by", b"a"),
        ("color", b"RED"),
        ("color", 1.0),
        ("f", "1.5"),
        ("f", None),
        ("f", True),
        ("f", b"1.5"),
        ("f", bytearray(b"1.5")),
        ("d", 1j),
        ("d", [1.0]),
        ("s", 5),
        ("s", b"abc"),
        ("s", None),
        ("b", "yes"),
        ("b", 2),
        ("b", 1.0),
        ("b", None),
        ("shorts", 5),
        ("shorts", "abcd"),
        ("shorts", {1: 1, 2: 2, 3: 3, 4: 4}),
        ("shorts", (x for x in range(4))),
        ("shorts", [1, 2, 3, "4"]),
        ("floats", [1.0, "2"]),
        ("colors", [0, None]),
    ],
)
def test_wrong_kind_raises_type_error(a: Any, name: str, value: Any) -> None:
    before = a.to_bytes()
    with pytest.raises(TypeError, match=rf"AllTypesInterface\.{name}\b"):
        setattr(a, name, value)
    with pytest.raises(TypeError, match=rf"AllTypesInterface\.{name}\b"):
        a.set(name, value)
    assert a.to_bytes() == before


@pytest.mark.parametrize("name", sorted(RANGES))
def test_integer_range(a: Any, name: str) -> None:
    lo, hi = RANGES[name]
    a.set(name, lo)
    assert a.get(name) == lo
    a.set(name, hi)
    assert a.get(name) == hi
    before = a.to_bytes()
    for bad in (lo - 1, hi + 1, 1 << 200):
        with pytest.raises(ValueError, match=rf"AllTypesInterface\.{name}.*out of range"):
            setattr(a, name, bad)
        assert a.to_bytes() == before
        assert a.get(name) == hi


def test_integer_like_values_are_accepted(a: Any) -> None:
    class Idx:
        def __index__(self) -> int:
            return 42

    a.i32 = Idx()
    assert a.i32 == 42 and type(a.i32) is int
    a.color = AllTypes.Color.BLUE
    assert a.i32 == 42


def test_enum_item_names_are_accepted(a: Any) -> None:
    """Enum fields take item names (as to_dict() and JSON recordings give them)."""
    a.set("color", "BLUE")
    assert a.color is AllTypes.Color.BLUE
    a.colors = ["BLUE", AllTypes.Color.RED]
    assert a.to_dict()["colors"] == ["BLUE", "RED"]
    msg = AllTypes.PaintMessage(new_color="BLUE")
    assert msg.new_color is AllTypes.Color.BLUE
    before = a.to_bytes()
    with pytest.raises(
        ValueError,
        match=r"AllTypesInterface\.color': 'PURPLE' is not an item "
        r"of Color \(one of RED, ",
    ):
        a.color = "PURPLE"
    assert a.to_bytes() == before


def test_bool_field(a: Any) -> None:
    a.b = True
    assert a.b is True
    a.b = 0
    assert a.b is False
    a.b = 1
    assert a.b is True


def test_string_limit_counts_utf8_bytes(a: Any) -> None:
    a.s = "1234567"  # L-1 = 7 bytes
    assert a.s == "1234567"
    a.s = "ééé1"  # 7 bytes
    assert a.s == "ééé1"
    before = a.to_bytes()
    for bad in ("12345678", "éééé", "€€€"):  # 8, 8 and 9 bytes
        with pytest.raises(ValueError, match=r"AllTypesInterface\.s.*UTF-8 bytes exceed"):
            a.s = bad
        assert a.to_bytes() == before
    a.s = ""
    assert a.s == ""


def test_string_rejects_nul_and_surrogates(a: Any) -> None:
    a.s = "ok"
    before = a.to_bytes()
    with pytest.raises(ValueError, match=r"AllTypesInterface\.s.*NUL"):
        a.s = "a\0b"
    with pytest.raises(ValueError, match=r"AllTypesInterface\.s.*UTF-8"):
        a.s = "\ud800"
    assert a.to_bytes() == before


def test_shorter_string_clears_the_rest(a: Any) -> None:
    a.s = "abcdefg"
    a.s = "xy"
    off = AllTypes.s.offset
    assert a.to_bytes()[off : off + 8] == b"xy" + bytes(6)


def test_non_utf8_bytes_decode_with_replacement(a: Any) -> None:
    raw = bytearray(a.to_bytes())
    off = AllTypes.s.offset
    raw[off : off + 5] = b"\xffa\xc3\0z"
    a.from_bytes(bytes(raw))
    assert a.s == "\ufffda\ufffd"
    full = bytearray(a.to_bytes())
    full[off : off + 8] = b"abcdefgh"  # no NUL at all: reads all L bytes
    a.from_bytes(full)
    assert a.s == "abcdefgh"


# --------------------------------------------------------------------------- floats


def test_float32_rounding(a: Any) -> None:
    a.f = 0.1
    assert a.f == f32(0.1) != 0.1
    a.d = 0.1
    assert a.d == 0.1
    a.f = 3
    assert a.f == 3.0 and type(a.f) is float
    a.f = Fraction(1, 3)
    assert a.f == f32(1 / 3)
    a.floats = [0.1, 0.2]
    assert a.floats == (f32(0.1), f32(0.2))


def test_float_limits(a: Any) -> None:
    a.f = 3.4028234663852886e38
    assert a.f == 3.4028234663852886e38
    a.f = -3.4028235e38  # C's FLT_MAX as usually written: rounds to it
    assert a.f == -3.4028234663852886e38
    with pytest.raises(ValueError, match="out of range for float32"):
        a.f = 3.4028235677973366e38  # half an ulp above FLT_MAX would round to inf
    a.f = float("inf")
    assert a.f == float("inf")
    a.f = float("nan")
    assert a.f != a.f
    a.f = 1.5
    before = a.to_bytes()
    for bad in (1e39, -1e39, 10**39):
        with pytest.raises(ValueError, match=r"AllTypesInterface\.f.*out of range"):
            a.f = bad
    with pytest.raises(ValueError, match=r"AllTypesInterface\.d.*out of range"):
        a.d = 10**400
    with pytest.raises(ValueError, match=r"AllTypesInterface\.floats\[1\].*out of range"):
        a.floats = [1.0, 1e40]
    assert a.to_bytes() == before


# --------------------------------------------------------------------------- enums


def test_enum_accepts_member_or_int(a: Any) -> None:
    Color = AllTypes.Color
    assert issubclass(Color, IntEnum)
    assert [(m.name, m.value) for m in Color] == [("RED", 0), ("GREEN", 5), ("BLUE", 6)]
    assert a.color is Color.RED
    a.color = Color.BLUE
    assert a.color is Color.BLUE
    a.color = 5
    assert a.color is Color.GREEN
    a.colors = [6, Color.RED]
    assert a.colors == (Color.BLUE, Color.RED)
    assert all(type(c) is Color for c in a.colors)


def test_unknown_enum_value_reads_as_int(a: Any) -> None:
    a.color = 3
    assert a.color == 3
    assert type(a.color) is int
    a.set_element("colors", 1, -1)
    assert a.colors == (AllTypes.Color.RED, -1)
    assert type(a.colors[1]) is int
    assert a.to_dict()["color"] == 3
    assert a.to_dict()["colors"] == ["RED", -1]


def test_enum_tostring() -> None:
    assert AllTypes.enum_tostring("Color", 5) == "GREEN"
    assert AllTypes.enum_tostring("Color", AllTypes.Color.BLUE) == "BLUE"
    assert AllTypes.enum_tostring("Color", 1) == "UNKNOWN"
    assert TEST.enum_tostring("TestEnum", 1) == "TEST_ENUM_2"
    with pytest.raises(UnknownTypeError, match="NoSuchEnum"):
        AllTypes.enum_tostring("NoSuchEnum", 0)


# --------------------------------------------------------------------------- arrays


def test_arrays_read_as_tuples(a: Any) -> None:
    assert a.shorts == (0, 0, 0, 0)
    assert a.bools == (False, False, False)
    assert a.bytes_ == (0, 0, 0, 0, 0)
    assert a.floats == (0.0, 0.0)
    a.shorts = [1, -2, 3, -4]
    assert a.shorts == (1, -2, 3, -4)
    a.shorts = range(4)
    assert a.shorts == (0, 1, 2, 3)
    a.bytes_ = b"\x01\x02\x03\x04\xff"
    assert a.bytes_ == (1, 2, 3, 4, 255)
    a.bools = (True, False, True)
    assert a.bools == (True, False, True)
    assert type(a.bytes_) is tuple and type(a.bools) is tuple


def test_array_wrong_length_and_bad_element(a: Any) -> None:
    a.shorts = [1, 2, 3, 4]
    before = a.to_bytes()
    for bad in ([1, 2, 3], [1, 2, 3, 4, 5], []):
        with pytest.raises(ValueError, match=r"AllTypesInterface\.shorts.*expected 4 values"):
            a.shorts = bad
    with pytest.raises(ValueError, match=r"AllTypesInterface\.shorts\[3\].*out of range"):
        a.shorts = [9, 9, 9, 1 << 15]
    with pytest.raises(ValueError, match=r"AllTypesInterface\.bytes_"):
        a.bytes_ = b"\x01\x02"
    assert a.to_bytes() == before
    assert a.shorts == (1, 2, 3, 4)


def test_set_and_get_element(a: Any) -> None:
    a.set_element("shorts", 2, -5)
    assert a.get_element("shorts", 2) == -5
    assert a.shorts == (0, 0, -5, 0)
    a.set_element("colors", 0, AllTypes.Color.GREEN)
    assert a.get_element("colors", 0) is AllTypes.Color.GREEN
    a.set_element("floats", 1, 0.1)
    assert a.get_element("floats", 1) == f32(0.1)
    assert a.get_element("i32", 0) == 0  # a scalar has element 0 only
    before = a.to_bytes()
    for i in (4, -1, 100):
        with pytest.raises(IndexError, match=r"AllTypesInterface\.shorts"):
            a.set_element("shorts", i, 1)
        with pytest.raises(IndexError, match=r"AllTypesInterface\.shorts"):
            a.get_element("shorts", i)
    with pytest.raises(IndexError):
        a.get_element("i32", 1)
    with pytest.raises(TypeError):
        a.get_element("shorts", "1")
    with pytest.raises(TypeError):
        a.get_element("s", 0)
    with pytest.raises(ValueError, match=r"shorts\[1\]"):
        a.set_element("shorts", 1, 1 << 16)
    with pytest.raises(TypeError, match=r"shorts\[1\]"):
        a.set_element("shorts", 1, 1.0)
    assert a.to_bytes() == before


def test_get_and_set_by_name(a: Any) -> None:
    a.set("u16", 65535)
    assert a.get("u16") == a.u16 == 65535
    a.set("s", "name")
    assert a.get("s") == "name"
    with pytest.raises(AttributeError, match="no_such"):
        a.get("no_such")
    with pytest.raises(AttributeError, match="no_such"):
        a.set("no_such", 1)
    with pytest.raises(AttributeError, match="no_such"):
        a.set_element("no_such", 0, 1)


def test_unknown_attribute_cannot_be_set(a: Any) -> None:
    with pytest.raises(AttributeError):
        a.i33 = 5


def test_to_dict(a: Any) -> None:
    a.i8 = -3
    a.s = "x"
    a.color = AllTypes.Color.BLUE
    a.colors = [5, 0]
    a.shorts = [1, 2, 3, 4]
    d = a.to_dict()
    assert list(d) == [f.name for f in AllTypes.fields()]
    assert d["i8"] == -3 and d["s"] == "x" and d["b"] is False
    assert d["color"] == "BLUE"
    assert d["colors"] == ["GREEN", "RED"]
    assert d["shorts"] == [1, 2, 3, 4] and type(d["shorts"]) is list
    assert d["floats"] == [0.0, 0.0]
    assert d["bytes_"] == [0, 0, 0, 0, 0]


# --------------------------------------------------------------------------- blocks


def test_to_bytes_from_bytes_round_trip(a: Any) -> None:
    a.i64 = -(1 << 40)
    a.u64 = (1 << 64) - 1
    a.d = -2.5
    a.s = "ab"
    a.colors = [6, 5]
    raw = a.to_bytes()
    assert type(raw) is bytes and len(raw) == AllTypes.data_size()
    b = AllTypes()
    b.from_bytes(raw)
    assert b.to_bytes() == raw
    assert b.to_dict() == a.to_dict()
    c = AllTypes()
    c.from_bytes(memoryview(bytearray(raw)))
    assert c.to_dict() == a.to_dict()
    raw2 = bytearray(raw)
    raw2[0:16] = struct.pack("=qq", 12, 34)
    c.from_bytes(raw2)
    assert (c.timestamp().sec, c.timestamp().usec) == (12, 34)


def test_from_bytes_checks_size(a: Any) -> None:
    a.i32 = 1
    before = a.to_bytes()
    size = AllTypes.data_size()
    for n in (0, size - 1, size + 1):
        with pytest.raises(ValueError, match=f"expected {size} bytes, got {n}"):
            a.from_bytes(bytes(n))
    assert a.to_bytes() == before


def test_to_bytes_is_a_copy(a: Any) -> None:
    raw = a.to_bytes()
    a.i32 = 77
    assert raw != a.to_bytes()


def test_instances_are_independent() -> None:
    x, y = AllTypes(), AllTypes()
    x.i32 = 5
    assert y.i32 == 0
    assert x.serial() != y.serial() and isinstance(x.serial(), uuid.UUID)


def test_unbound_instance() -> None:
    t = TEST()
    assert (t.id(), t.uid(), t.owner()) == ("", "", "")
    assert t.is_valid() is False and t.is_writer() is False
    with pytest.raises(InterfaceInvalidError):
        t.read()


# --------------------------------------------------------------------------- class API


def test_class_introspection() -> None:
    assert AllTypes.type_name() == "AllTypesInterface"
    assert AllTypes.fields()[12] == FieldInfo("s", "string", 8, "s")
    assert AllTypes.fields()[13] == FieldInfo("color", "Color", 1, "c")
    assert AllTypes.fields()[18] == FieldInfo("colors", "Color", 2, "cs")
    assert AllTypes.fields() is not AllTypes.fields()  # a fresh list each time
    assert [m.__name__ for m in AllTypes.message_types()] == ["PaintMessage"]
    assert AllTypes.message_types()[0] is AllTypes.PaintMessage


def test_constants_and_nested_enums() -> None:
    assert TEST.TEST_CONSTANT == 5 and type(TEST.TEST_CONSTANT) is int
    assert TEST.TEST_FLOAT_CONSTANT == 1.2
    assert type(TEST.TEST_FLOAT_CONSTANT) is float
    assert TEST.TestEnum.TEST_ENUM_1 == 0
    assert TEST.TestEnum.TEST_ENUM_2 == 1
    assert TEST.TestEnum.__qualname__ == "TestInterface.TestEnum"
    assert issubclass(TEST.TestEnum, IntEnum)
    assert AllTypes.MINUS_SEVEN == -7
    assert AllTypes.TWO_AND_A_HALF == 2.5
    assert AllTypes.GREETING == "hi there"


def test_create_message() -> None:
    m = TEST.create_message("SetTestIntMessage", test_int=5)
    assert isinstance(m, TEST.SetTestIntMessage)
    assert m.test_int == 5
    with pytest.raises(UnknownTypeError, match="SetTestInt'"):
        TEST.create_message("SetTestInt")  # the name needs the suffix
    with pytest.raises(UnknownTypeError, match="NoSuchMessage"):
        TEST.create_message("NoSuchMessage")


# --------------------------------------------------------------------------- messages


def test_message_construction() -> None:
    M = AllTypes.PaintMessage
    m = M(new_color=AllTypes.Color.GREEN, note="abc", floats=[0.5, 0.1])
    assert m.new_color is AllTypes.Color.GREEN
    assert m.note == "abc"
    assert m.floats == (0.5, f32(0.1))
    assert m.type_name() == "PaintMessage"
    assert M.fields() == [
        FieldInfo("new_color", "Color", 1, "n"),
        FieldInfo("note", "string", 4, "n"),
        FieldInfo("floats", "float", 2, "fs"),
    ]
    assert M.data_size() == 32  # 16 + int32@16 + char[4]@20 + float[2]@24
    assert M.interface_type() is AllTypes
    with pytest.raises(TypeError, match="no field 'colour'"):
        M(colour=1)
    with pytest.raises(ValueError, match=r"PaintMessage\.note"):
        M(note="abcd")
    assert M(new_color="GREEN").new_color is AllTypes.Color.GREEN  # item names work too
    with pytest.raises(TypeError, match=r"PaintMessage\.new_color"):
        M(new_color=b"GREEN")


def test_message_without_values_is_zero() -> None:
    m = TEST.CalculateMessage()
    assert m.to_bytes() == bytes(TEST.CalculateMessage.data_size())
    assert (m.summand, m.addend) == (0, 0)
    assert m.id() == 0 and m.enqueued() is False and m.hops() == 0
    assert m.sender_id() is None and m.source_id() is None
    assert (m.time_enqueued().sec, m.time_enqueued().usec) == (0, 0)


def test_message_access_like_interface() -> None:
    m = AllTypes.PaintMessage()
    m.set("note", "xyz")
    assert m.get("note") == "xyz"
    m.set_element("floats", 1, 2.0)
    assert m.get_element("floats", 1) == 2.0
    with pytest.raises(IndexError):
        m.get_element("floats", 2)
    before = m.to_bytes()
    with pytest.raises(TypeError):
        m.floats = 1.0
    with pytest.raises(ValueError):
        m.set("floats", [1.0])
    assert m.to_bytes() == before
    with pytest.raises(AttributeError, match="no field 'nope'"):
        m.get("nope")
    assert m.to_dict() == {"new_color": "RED", "note": "xyz", "floats": [0.0, 2.0]}


def test_message_clone() -> None:
    m = TEST.CalculateMessage(summand=3, addend=4)
    m._id = 17  # as a blackboard stamps it at enqueue
    m._enqueued = True
    c = m.clone()
    assert type(c) is type(m)
    assert c.id() == 0 and c.enqueued() is False
    assert (c.summand, c.addend) == (3, 4)
    assert c.to_bytes() == m.to_bytes()
    c.summand = 9
    assert m.summand == 3  # the copy has its own block
    assert m.id() == 17 and m.enqueued() is True


def test_message_bytes_round_trip() -> None:
    M = TEST.SetTestStringMessage
    m = M(test_string="hello")
    raw = m.to_bytes()
    assert len(raw) == M.data_size() == 48
    n = M()
    n.from_bytes(raw)
    assert n.test_string == "hello"
    for bad in (b"", raw[:-1], raw + b"\0"):
        with pytest.raises(ValueError, match="expected 48 bytes"):
            n.from_bytes(bad)
    assert n.to_bytes() == raw


def test_sender_thread_name() -> None:
    assert TEST.SetTestIntMessage().sender_thread_name() == "Unknown"
    with acting_as("MotorThread"):
        m = TEST.SetTestIntMessage(test_int=1)
    assert m.sender_thread_name() == "MotorThread"
    assert m.clone().sender_thread_name() == "MotorThread"


def test_message_class_needs_its_interface() -> None:
    class Loose(Message):
        pass

    with pytest.raises(TypeError, match="not part of a finished interface"):
        Loose()


def test_base_classes_cannot_be_instantiated() -> None:
    with pytest.raises(TypeError):
        Interface()


def test_enum_aliases() -> None:
    cls: Any = load_xml(
        b'<interface name="AliasInterface"><constants><enum name="E"><comment>c</comment>'
        b'<item name="OFF">o</item><item name="NONE" value="0">n</item><item name="ON">o</item>'
        b'</enum></constants><data><field type="E" name="e">e</field></data></interface>'
    )
    assert list(cls.E.__members__) == ["OFF", "NONE", "ON"]
    assert cls.E.NONE is cls.E.OFF
    assert cls.E.ON == 1
    assert cls.enum_tostring("E", 0) == "OFF"
    i = cls()
    i.e = cls.E.NONE
    assert i.e is cls.E.OFF
