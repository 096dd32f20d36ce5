"""Every file of the Fawkes XML corpus loads and matches an independent reading (SPEC §2.1)."""

from __future__ import annotations

import hashlib
from enum import IntEnum
from pathlib import Path

import pytest

from _shared import require_interfaces
from fawkes.interface import FieldInfo, Interface, Message, load_xml

from ._support import CORPUS_FILES, CORPUS_PARAMS, XField, XInterface, corpus_file, read_xml


def test_corpus_is_complete() -> None:
    require_interfaces()
    assert len(CORPUS_FILES) == 69


@pytest.fixture(scope="module", params=CORPUS_PARAMS)
def loaded(request: pytest.FixtureRequest) -> tuple[Path, type[Interface], XInterface]:
    path: Path = request.param
    return path, load_xml(path), read_xml(path)


def _infos(fields: list[XField]) -> list[FieldInfo]:
    return [FieldInfo(f.name, f.type, f.length, f.comment) for f in fields]


def test_type_name(loaded: tuple[Path, type[Interface], XInterface]) -> None:
    path, cls, x = loaded
    assert issubclass(cls, Interface)
    assert cls.type_name() == x.name == path.stem
    assert cls.__name__ == x.name


def test_fields_in_order(loaded: tuple[Path, type[Interface], XInterface]) -> None:
    _, cls, x = loaded
    infos = cls.fields()
    assert [(f.name, f.type, f.length) for f in infos] == [
        (f.name, f.type, f.length) for f in x.fields
    ]
    assert infos == _infos(x.fields)
    assert all(isinstance(f, FieldInfo) for f in infos)


def test_messages_in_order(loaded: tuple[Path, type[Interface], XInterface]) -> None:
    _, cls, x = loaded
    mtypes = cls.message_types()
    assert [m.type_name() for m in mtypes] == [m.name for m in x.messages]
    for mcls, xm in zip(mtypes, x.messages, strict=True):
        assert issubclass(mcls, Message)
        assert mcls.__name__ == xm.name
        assert getattr(cls, xm.name) is mcls
        assert mcls.interface_type() is cls
        assert mcls.fields() == _infos(xm.fields)
        msg = cls.create_message(xm.name)
        assert type(msg) is mcls
        assert msg.type_name() == xm.name


def test_enums(loaded: tuple[Path, type[Interface], XInterface]) -> None:
    _, cls, x = loaded
    for ename, items in x.enums.items():
        enum = getattr(cls, ename)
        assert isinstance(enum, type) and issubclass(enum, IntEnum)
        assert enum.__name__ == ename
        assert [(m.name, m.value) for m in enum] == items
        for iname, value in items:
            assert getattr(enum, iname) == value
            assert cls.enum_tostring(ename, value) == iname


def test_enum_fields_use_enum_class(loaded: tuple[Path, type[Interface], XInterface]) -> None:
    _, cls, x = loaded
    iface = cls()
    for f in x.fields:
        if f.type in x.enums:
            zero = dict((v, n) for n, v in reversed(x.enums[f.type])).get(0)
            got = iface.get(f.name)
            if f.has_length:
                assert isinstance(got, tuple) and len(got) == f.length
                got = got[0]
            if zero is None:
                assert got == 0 and not isinstance(got, IntEnum)
            else:
                assert isinstance(got, getattr(cls, f.type)) and got.name == zero


def test_constants(loaded: tuple[Path, type[Interface], XInterface]) -> None:
    _, cls, x = loaded
    for name, (ctype, text) in x.constants.items():
        value = getattr(cls, name)
        if ctype in ("float", "double"):
            assert type(value) is float and value == float(text)
        elif ctype == "string":
            assert value == text
        else:
            assert type(value) is int and value == int(text, 0)


def test_hash_is_md5_of_file(loaded: tuple[Path, type[Interface], XInterface]) -> None:
    path, cls, _ = loaded
    digest = hashlib.md5(path.read_bytes()).digest()
    assert cls.hash() == digest
    assert len(cls.hash()) == 16
    assert cls.hash_printable() == digest.hex().upper()
    assert len(cls.hash_printable()) == 32


def test_loading_bytes_gives_same_definition(
    loaded: tuple[Path, type[Interface], XInterface],
) -> None:
    path, cls, _ = loaded
    other = load_xml(path.read_bytes())
    assert other is not cls
    assert other.hash() == cls.hash()
    assert other.fields() == cls.fields()
    assert other.data_size() == cls.data_size()
    assert [m.fields() for m in other.message_types()] == [m.fields() for m in cls.message_types()]


def test_new_instance_is_all_zero(loaded: tuple[Path, type[Interface], XInterface]) -> None:
    _, cls, x = loaded
    iface = cls()
    assert iface.to_bytes() == bytes(cls.data_size())
    for f in x.fields:
        v = iface.get(f.name)
        if f.type == "string":
            assert v == ""
        elif f.has_length:
            assert isinstance(v, tuple) and len(v) == f.length and not any(v)
        else:
            assert v == 0
    for mcls in cls.message_types():
        assert mcls().to_bytes() == bytes(mcls.data_size())


def test_known_hashes() -> None:
    test = load_xml(corpus_file("TestInterface"))
    pos = load_xml(str(corpus_file("Position3DInterface")))
    assert test.hash().hex() == "e4e201a9c8878d3da3abc9cdf30f5a33"
    assert test.hash_printable() == "E4E201A9C8878D3DA3ABC9CDF30F5A33"
    assert pos.hash().hex() == "d6193f5862bc72d62236d30755b53a48"
    assert pos.hash_printable() == "D6193F5862BC72D62236D30755B53A48"


def test_test_interface_known_facts() -> None:
    cls = load_xml(corpus_file("TestInterface"))
    assert cls.type_name() == "TestInterface"
    assert [m.type_name() for m in cls.message_types()] == [
        "SetTestIntMessage",
        "SetTestStringMessage",
        "CalculateMessage",
    ]
    assert cls.fields()[3] == FieldInfo("test_string", "string", 30, "A test sring")
    assert cls.TEST_CONSTANT == 5  # type: ignore[attr-defined]
    assert cls.TEST_FLOAT_CONSTANT == 1.2  # type: ignore[attr-defined]
    assert cls.TestEnum.TEST_ENUM_2 == 1  # type: ignore[attr-defined]
    assert [f.name for f in cls.SetTestIntMessage.fields()] == ["test_int"]  # type: ignore[attr-defined]
    assert [f.name for f in cls.CalculateMessage.fields()] == ["summand", "addend"]  # type: ignore[attr-defined]


def test_message_suffix_kept_when_present(tmp_path: Path) -> None:
    xml = (
        b'<interface name="SuffixInterface"><data><field type="int32" name="a">A</field></data>'
        b'<message name="Foo"><ref>a</ref></message>'
        b'<message name="BarMessage"><field type="bool" name="b">B</field></message>'
        b"</interface>"
    )
    cls = load_xml(xml)
    assert [m.type_name() for m in cls.message_types()] == ["FooMessage", "BarMessage"]
    assert cls.FooMessage.fields() == [FieldInfo("a", "int32", 1, "A")]  # type: ignore[attr-defined]
    p = tmp_path / "SuffixInterface.xml"
    p.write_bytes(xml)
    assert [m.type_name() for m in load_xml(p).message_types()] == ["FooMessage", "BarMessage"]


def test_default_and_validfor_are_ignored() -> None:
    cls = load_xml(corpus_file("TestInterface"))
    assert cls().test_string == ""  # type: ignore[attr-defined]  # XML default="testing default"
