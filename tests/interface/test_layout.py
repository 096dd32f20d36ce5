"""Data blocks are laid out exactly like the C structs Fawkes generates (SPEC §2.2).

The expected layout is a ``ctypes.Structure`` built here from the XML text and the C rules
(two ``int64`` first, then the fields in order; bool -> c_bool, intN -> c_intN, float ->
c_float, double -> c_double, byte -> c_uint8, string -> c_char*L, enum -> c_int32, arrays
-> type*L). The block a class encodes is compared with the bytes of the C struct holding the
same values, which checks every offset, every size and the padding at once.
"""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Any

import pytest

from fawkes.interface import Interface, Message, load_xml
from fawkes.interface.codec import FieldCodec

from ._support import (
    CORPUS_PARAMS,
    XField,
    XInterface,
    c_struct,
    c_value,
    corpus_file,
    read_xml,
    sample_value,
)

KNOWN_SIZES = {
    "TestInterface": 64,
    "Position3DInterface": 400,
    "Laser360Interface": 1496,
    "MotorInterface": 144,
    "NavigatorInterface": 152,
}


def _fill(
    target: Interface | Message, cstruct: ctypes.Structure, fields: list[XField], x: XInterface
) -> None:
    for i, f in enumerate(fields):
        v = sample_value(f, i + 1, x.enums)
        target.set(f.name, v)
        setattr(cstruct, f.name, c_value(f, v))


def _check_block(
    owner: type[Interface] | type[Message],
    make: Any,
    fields: list[XField],
    x: XInterface,
) -> None:
    cs = c_struct(owner.__name__, fields)
    assert owner.data_size() == ctypes.sizeof(cs)
    for f in fields:
        codec = owner.__dict__[f.name]
        assert isinstance(codec, FieldCodec)
        assert getattr(owner, f.name) is codec  # class access gives the codec itself
        cfield = getattr(cs, f.name)
        assert (codec.offset, codec.size) == (cfield.offset, cfield.size), f.name
    obj = make()
    assert obj.to_bytes() == bytes(cs())  # all zero
    c_obj = cs()
    _fill(obj, c_obj, fields, x)
    assert obj.to_bytes() == bytes(c_obj)
    # and the other way round: a C block decodes to the values
    other = make()
    other.from_bytes(bytes(c_obj))
    assert other.to_dict() == obj.to_dict()


def _check_interface(path: Path) -> None:
    cls = load_xml(path)
    x = read_xml(path)
    _check_block(cls, cls, x.fields, x)
    for mcls, xm in zip(cls.message_types(), x.messages, strict=True):
        _check_block(mcls, mcls, xm.fields, x)


@pytest.mark.parametrize("name", sorted(KNOWN_SIZES))
def test_known_interface_layout(name: str) -> None:
    cls = load_xml(corpus_file(name))
    assert cls.data_size() == KNOWN_SIZES[name]
    _check_interface(corpus_file(name))


@pytest.mark.parametrize("path", CORPUS_PARAMS)
def test_corpus_layout(path: Path) -> None:
    _check_interface(path)


def test_test_interface_offsets_by_hand() -> None:
    cls: Any = load_xml(corpus_file("TestInterface"))
    offsets = {name: getattr(cls, name).offset for name in cls._codecs}
    # 16 header; bool@16; int32@20; byte@24; char[30]@25; int32@56; uint32@60; size 64
    assert offsets == {
        "test_bool": 16,
        "test_int": 20,
        "flags": 24,
        "test_string": 25,
        "result": 56,
        "test_uint": 60,
    }
    assert cls.CalculateMessage.data_size() == 24
    assert cls.SetTestStringMessage.data_size() == 48
    t = cls()
    t.test_int = 0x01020304
    t.test_uint = 0xA1B2C3D4
    t.test_string = "abc"
    b = t.to_bytes()
    assert b[20:24] == (0x01020304).to_bytes(4, "little")
    assert b[60:64] == (0xA1B2C3D4).to_bytes(4, "little")
    assert b[25:29] == b"abc\0"


def test_message_layout_own_fields_then_refs() -> None:
    xml = (
        b'<interface name="OrderInterface"><data>'
        b'<field type="bool" name="flag">F</field><field type="double" name="d">D</field>'
        b"</data>"
        b'<message name="Mixed"><ref>flag</ref><field type="int8" name="small">S</field>'
        b'<ref>d</ref><field type="int64" name="big">B</field></message>'
        b"</interface>"
    )
    cls: Any = load_xml(xml)
    m = cls.MixedMessage
    assert [f.name for f in m.fields()] == ["small", "big", "flag", "d"]
    # int8@16, int64@24, bool@32, double@40 -> 48
    assert [getattr(m, n).offset for n in ("small", "big", "flag", "d")] == [16, 24, 32, 40]
    assert m.data_size() == 48


def test_trailing_padding_to_largest_alignment() -> None:
    cls = load_xml(
        b'<interface name="PadInterface"><data><field type="bool" name="b">B</field></data>'
        b"</interface>"
    )
    assert cls.data_size() == 24  # 16 + 1, padded to 8 (the int64 header)
