"""Invalid interface definitions are rejected with a precise error (SPEC §2.1).

Every rejection is an :class:`InterfaceDefinitionError` whose message names the source (the
file path, ``<bytes>`` or the Python class), the line where one is known, and the problem.
"""

from __future__ import annotations

import re
from enum import IntEnum
from pathlib import Path
from typing import Any, ClassVar

import pytest

from fawkes.errors import FawkesError, InterfaceDefinitionError, InterfaceError
from fawkes.interface import Interface, Message, constant, field, load_xml, ref

FIELD = '<field type="int32" name="value">A value</field>'


def doc(
    data: str = FIELD,
    messages: str = "",
    constants: str = "",
    name: str = "BadInterface",
) -> bytes:
    """A small interface document, one element per line so lines are easy to find."""
    consts = f"  <constants>\n{constants}\n  </constants>\n" if constants else ""
    text = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<interface name="{name}" author="test" year="2026">\n'
        f"{consts}"
        "  <data>\n"
        "    <comment>Data.</comment>\n"
        f"{data}\n"
        "  </data>\n"
        f"{messages}\n"
        "</interface>\n"
    )
    return text.encode("utf-8")


def line_of(raw: bytes, marker: str, occurrence: int = 1) -> int:
    """The 1-based line of the ``occurrence``-th appearance of ``marker``."""
    pos = -1
    for _ in range(occurrence):
        pos = raw.index(marker.encode("utf-8"), pos + 1)
    return raw.count(b"\n", 0, pos) + 1


def rejects(raw: bytes, problem: str, line: int | None) -> InterfaceDefinitionError:
    """Load ``raw``; assert it fails naming ``<bytes>``, ``line`` and ``problem`` (a regex)."""
    with pytest.raises(InterfaceDefinitionError) as info:
        load_xml(raw)
    e = info.value
    assert isinstance(e, InterfaceError) and isinstance(e, FawkesError)
    assert e.source == "<bytes>"
    assert e.line == line
    assert re.search(problem, e.problem), e.problem
    where = f"<bytes>:{line}" if line is not None else "<bytes>"
    assert str(e) == f"{where}: {e.problem}"
    return e


def test_valid_base_document_loads() -> None:
    cls = load_xml(doc())
    assert cls.type_name() == "BadInterface"
    assert [f.name for f in cls.fields()] == ["value"]


# --------------------------------------------------------------------------- well-formedness


def test_truncated_xml() -> None:
    raw = doc()[:-30]
    e = rejects(raw, r"not well-formed", raw.count(b"\n") + 1)
    assert "no element found" in e.problem or "unclosed token" in e.problem


def test_mismatched_tag() -> None:
    raw = doc(data='<field type="int32" name="a">x</feld>')
    rejects(raw, r"not well-formed.*mismatched tag", line_of(raw, "</feld>"))


def test_empty_input() -> None:
    rejects(b"", r"not well-formed", 1)


def test_garbage_after_root() -> None:
    raw = doc() + b"<interface/>\n"
    rejects(raw, r"not well-formed.*junk after document element", raw.count(b"\n"))


def test_unknown_encoding() -> None:
    raw = doc().replace(b"UTF-8", b"X-NO-SUCH-ENCODING")
    rejects(raw, r"X-NO-SUCH-ENCODING|unknown encoding", 1)


def test_wrong_root_element() -> None:
    raw = b'<?xml version="1.0"?>\n<interfaces name="X">\n<data/>\n</interfaces>\n'
    rejects(raw, r"root element is <interfaces>, expected <interface>", 2)


def test_interface_without_name() -> None:
    raw = doc().replace(b'name="BadInterface" ', b"")
    rejects(raw, r"<interface> has no 'name' attribute", 2)


def test_no_data_element() -> None:
    raw = b'<interface name="NoDataInterface">\n  <message name="A"/>\n</interface>\n'
    rejects(raw, r"interface NoDataInterface has no <data> element", 1)


def test_no_fields() -> None:
    raw = doc(data="")
    rejects(raw, r"interface BadInterface has no data fields", 2)


def test_only_pseudomap_is_no_fields() -> None:
    raw = doc(
        data='<pseudomap name="pm" type="int32" keytype="int32"><comment>c</comment></pseudomap>'
    )
    rejects(raw, r"has no data fields", 2)


# --------------------------------------------------------------------------- fields


def test_unknown_type() -> None:
    raw = doc(data=FIELD + '\n<field type="int33" name="weird">W</field>')
    rejects(raw, r"data field 'weird' has unknown type 'int33'", line_of(raw, "int33"))


def test_unknown_type_in_message() -> None:
    raw = doc(messages='<message name="Set">\n<field type="Nope" name="x">X</field>\n</message>')
    rejects(raw, r"field of SetMessage 'x' has unknown type 'Nope'", line_of(raw, '"Nope"'))


def test_field_without_type() -> None:
    raw = doc(data='<field name="typeless">T</field>')
    rejects(raw, r"data field 'typeless' has no 'type' attribute", line_of(raw, "typeless"))


def test_field_without_name() -> None:
    raw = doc(data='<field type="int32">T</field>')
    rejects(raw, r"data field has no 'name' attribute", line_of(raw, 'type="int32"'))


def test_string_without_length() -> None:
    raw = doc(data='<field type="string" name="text">T</field>')
    rejects(raw, r"data field 'text': a string field needs a length", line_of(raw, "text"))


def test_string_of_length_one_has_no_room() -> None:
    raw = doc(data='<field type="string" length="1" name="text">T</field>')
    rejects(raw, r"string needs length >= 2 \(got 1\)", line_of(raw, "text"))


@pytest.mark.parametrize(
    ("length", "problem"),
    [
        ("0", r"bad length 0 \(must be >= 1\)"),
        ("-1", r"bad length -1 \(must be >= 1\)"),
        ("abc", r"bad length 'abc' \(not an integer\)"),
        ("1.5", r"bad length '1.5' \(not an integer\)"),
        ("", r"has no 'length' attribute"),
        ("99999999999", r"needs 400000000016 bytes, more than the limit .*field 'arr'"),
    ],
)
def test_bad_length(length: str, problem: str) -> None:
    raw = doc(data=f'<field type="int32" length="{length}" name="arr">A</field>')
    rejects(raw, problem, line_of(raw, "arr"))


def test_bad_string_length() -> None:
    raw = doc(data='<field type="string" length="-5" name="text">T</field>')
    rejects(raw, r"bad length -5", line_of(raw, "text"))


def test_huge_string_is_refused_before_allocation() -> None:
    raw = doc(data=FIELD + '\n<field type="string" length="5000000000" name="big">B</field>')
    rejects(raw, r"more than the limit of 1048576 \(field 'big'", line_of(raw, "big"))


def test_huge_message_is_refused() -> None:
    raw = doc(
        messages='<message name="Big">\n<field type="double" length="200000" name="d">D</field>\n'
        "</message>"
    )
    rejects(raw, r"BigMessage needs 1600016 bytes", line_of(raw, '"d"'))


def test_duplicate_field() -> None:
    raw = doc(data=FIELD + '\n<field type="float" name="value">again</field>')
    rejects(raw, r"duplicate data field name 'value'", line_of(raw, 'name="value"', 2))


def test_duplicate_message_field() -> None:
    raw = doc(
        messages='<message name="M">\n<field type="int32" name="value">own</field>\n'
        "<ref>value</ref>\n</message>"
    )
    rejects(raw, r"duplicate field of MMessage name 'value'", line_of(raw, "<ref>"))


def test_duplicate_message() -> None:
    raw = doc(messages='<message name="Stop"/>\n<message name="StopMessage"/>')
    rejects(raw, r"duplicate message name 'StopMessage'", line_of(raw, "StopMessage"))


def test_message_without_name() -> None:
    raw = doc(messages="<message>\n<ref>value</ref>\n</message>")
    rejects(raw, r"<message> has no 'name' attribute", line_of(raw, "<message>"))


def test_duplicate_enum() -> None:
    enum = '<enum name="Mode"><comment>c</comment><item name="A">a</item></enum>'
    raw = doc(constants=f"{enum}\n{enum}")
    rejects(raw, r"duplicate enum name 'Mode'", line_of(raw, "<enum", 2))


def test_duplicate_constant() -> None:
    c = '<constant type="int32" value="1" name="ONE">1</constant>'
    raw = doc(constants=f"{c}\n{c}")
    rejects(raw, r"duplicate constant name 'ONE'", line_of(raw, "<constant ", 2))


def test_duplicate_enum_item() -> None:
    raw = doc(
        constants='<enum name="Mode"><comment>c</comment>\n<item name="A">a</item>\n'
        '<item name="A">b</item>\n</enum>'
    )
    rejects(raw, r"duplicate item 'A' in enum 'Mode'", line_of(raw, '<item name="A"', 2))


def test_empty_enum() -> None:
    raw = doc(constants='<enum name="Mode"><comment>c</comment></enum>')
    rejects(raw, r"enum 'Mode' has no items", line_of(raw, "<enum"))


RESERVED_DATA = ["id", "type", "uid", "serial", "hash", "read", "write", "changed", "timestamp"]
RESERVED_DATA += ["owner", "fields", "to_dict", "msgq_foo", "msgq_enqueue", "_private", "__init__"]
RESERVED_DATA += ["definition"]


@pytest.mark.parametrize("name", RESERVED_DATA)
def test_reserved_data_field_name(name: str) -> None:
    raw = doc(data=f'<field type="int32" name="{name}">R</field>')
    rejects(raw, rf"data field name '{re.escape(name)}' is reserved", line_of(raw, name))


def test_every_public_interface_method_is_reserved() -> None:
    public = {n for n in dir(Interface) if not n.startswith("_") and not n.startswith("msgq_")}
    for name in sorted(public):
        with pytest.raises(InterfaceDefinitionError, match="is reserved"):
            load_xml(doc(data=f'<field type="int32" name="{name}">R</field>'))


@pytest.mark.parametrize(
    "name", ["id", "type", "enqueued", "hops", "clone", "fields", "to_bytes", "sender_id"]
)
def test_reserved_message_field_name(name: str) -> None:
    raw = doc(
        messages=f'<message name="M">\n<field type="int32" name="{name}">R</field>\n</message>'
    )
    rejects(raw, rf"field of MMessage name '{name}' is reserved", line_of(raw, f'"{name}"'))


def test_every_public_message_method_is_reserved() -> None:
    public = {n for n in dir(Message) if not n.startswith("_")}
    for name in sorted(public):
        m = f'<message name="M"><field type="int32" name="{name}">R</field></message>'
        with pytest.raises(InterfaceDefinitionError, match="is reserved"):
            load_xml(doc(messages=m))


def test_message_field_timestamp_is_allowed() -> None:
    raw = doc(
        messages='<message name="Stamp"><field type="int64" name="timestamp">T</field></message>'
    )
    cls = load_xml(raw)
    msg = cls.create_message("StampMessage", timestamp=7)
    assert msg.get("timestamp") == 7


def test_message_field_may_have_data_method_names() -> None:
    # `read`, `write`, `owner` are interface methods, not message methods.
    m = (
        '<message name="M"><field type="int32" name="read">R</field>'
        '<field type="bool" name="owner">O</field></message>'
    )
    cls = load_xml(doc(messages=m))
    assert [f.name for f in cls.MMessage.fields()] == ["read", "owner"]  # type: ignore[attr-defined]


def test_unknown_ref() -> None:
    raw = doc(messages='<message name="Set">\n<ref>no_such_field</ref>\n</message>')
    rejects(raw, r"SetMessage: <ref> to unknown data field 'no_such_field'", line_of(raw, "<ref>"))


def test_empty_ref() -> None:
    raw = doc(messages='<message name="Set">\n<ref> </ref>\n</message>')
    rejects(raw, r"<ref> to unknown data field ''", line_of(raw, "<ref>"))


def test_type_name_too_long() -> None:
    assert load_xml(doc(name="T" * 48)).type_name() == "T" * 48
    rejects(doc(name="T" * 49), r"must have 1 to 48 characters \(has 49\)", 2)


@pytest.mark.parametrize("name", ["9Lives", "Bad-Name", "Bad Name", "Täst", "A:B", "_Hidden"])
def test_bad_type_name(name: str) -> None:
    rejects(doc(name=name), r"interface type name .* must be a letter followed by", 2)


@pytest.mark.parametrize(
    ("ctype", "value", "problem"),
    [
        ("uint8", "300", r"value 300 does not fit type uint8 \(0..255\)"),
        ("int8", "-129", r"value -129 does not fit type int8 \(-128..127\)"),
        ("uint32", "-1", r"value -1 does not fit type uint32"),
        ("int64", str(1 << 63), r"does not fit type int64"),
        ("int32", "abc", r"value 'abc' is not a valid int32"),
        ("int32", "1.5", r"value '1.5' is not a valid int32"),
        ("bool", "2", r"value 2 does not fit type bool"),
        ("float", "x", r"value 'x' is not a valid float"),
        ("float", "1e39", r"value '1e39' does not fit type float"),
        ("float", "3.5e38", r"value '3.5e38' does not fit type float"),
        ("double", "1e999", r"value '1e999' does not fit type double"),
        ("complex", "1", r"constant 'C' has unknown type 'complex'"),
    ],
)
def test_constant_value_does_not_fit(ctype: str, value: str, problem: str) -> None:
    raw = doc(constants=f'<constant type="{ctype}" value="{value}" name="C">c</constant>')
    rejects(raw, problem, line_of(raw, "<constant "))


def test_constant_without_value() -> None:
    raw = doc(constants='<constant type="int32" name="C">c</constant>')
    rejects(raw, r"constant 'C' has no 'value' attribute", line_of(raw, "<constant "))


def test_constant_values_that_fit() -> None:
    consts = "\n".join(
        [
            '<constant type="uint8" value="255" name="U8">c</constant>',
            '<constant type="int8" value="-128" name="I8">c</constant>',
            '<constant type="uint32" value="0xFFFFFFFF" name="HEX">c</constant>',
            '<constant type="int32" value="010" name="LEADING_ZERO">c</constant>',
            '<constant type="bool" value="true" name="YES">c</constant>',
            '<constant type="float" value="1.2" name="F">c</constant>',
            '<constant type="float" value="3.4028235e38" name="FLT_MAX">c</constant>',
            '<constant type="double" value="-inf" name="NEG_INF">c</constant>',
            '<constant type="string" value="hello" name="S">c</constant>',
        ]
    )
    cls: Any = load_xml(doc(constants=consts))
    assert (cls.U8, cls.I8, cls.HEX, cls.LEADING_ZERO) == (255, -128, 0xFFFFFFFF, 10)
    assert cls.YES is True
    assert cls.F == 1.2 and type(cls.F) is float
    assert cls.FLT_MAX == 3.4028235e38  # the float of the text, not rounded to float32
    assert cls.NEG_INF == float("-inf")
    assert cls.S == "hello"


@pytest.mark.parametrize(
    ("value", "problem"),
    [
        ("abc", r"enum item 'Mode.B': bad value 'abc' \(not an integer\)"),
        ("1.0", r"bad value '1.0' \(not an integer\)"),
        ("4294967296", r"enum item 'Mode.B' value 4294967296 is not an int32"),
        ("", r"has no 'value' attribute"),
    ],
)
def test_bad_enum_item_value(value: str, problem: str) -> None:
    raw = doc(
        constants='<enum name="Mode"><comment>c</comment>\n<item name="A">a</item>\n'
        f'<item name="B" value="{value}">b</item>\n</enum>'
    )
    rejects(raw, problem, line_of(raw, '<item name="B"'))


@pytest.mark.parametrize("item", ["_sunder_", "_x", "mro", "1st", "class", "a-b"])
def test_bad_enum_item_name(item: str) -> None:
    raw = doc(
        constants=f'<enum name="Mode"><comment>c</comment>\n<item name="{item}">a</item>\n</enum>'
    )
    rejects(raw, r"item .*enum 'Mode'", line_of(raw, "<item"))


@pytest.mark.parametrize("name", ["1abc", "foo-bar", "a b", "class", "None", "ünïcode"])
def test_bad_field_identifier(name: str) -> None:
    raw = doc(data=f'<field type="int32" name="{name}">B</field>')
    rejects(raw, r"data field name .* is not a valid identifier", line_of(raw, "<field"))


def test_bad_enum_identifier() -> None:
    raw = doc(constants='<enum name="my-enum"><comment>c</comment><item name="A">a</item></enum>')
    rejects(raw, r"enum name 'my-enum' is not a valid identifier", line_of(raw, "<enum"))


def test_bad_message_identifier() -> None:
    raw = doc(messages='<message name="Set Value"/>')
    rejects(
        raw, r"message name 'Set ValueMessage' is not a valid identifier", line_of(raw, "<message")
    )


def test_enum_named_like_basic_type() -> None:
    raw = doc(constants='<enum name="int32"><comment>c</comment><item name="A">a</item></enum>')
    rejects(raw, r"enum name 'int32' is a basic type name", line_of(raw, "<enum"))


def test_names_share_one_namespace() -> None:
    enum = '<enum name="Mode"><comment>c</comment><item name="A">a</item></enum>'
    raw = doc(constants=enum, data='<field type="Mode" name="Mode">m</field>')
    rejects(
        raw, r"data field name 'Mode' clashes with the enum 'Mode'", line_of(raw, 'name="Mode"', 2)
    )
    raw = doc(
        constants='<constant type="int32" value="1" name="value">c</constant>',
    )
    rejects(
        raw, r"data field name 'value' clashes with the constant 'value'", line_of(raw, "<field")
    )
    raw = doc(
        data=FIELD + '\n<field type="int32" name="SetMessage">x</field>',
        messages='<message name="Set"/>',
    )
    rejects(raw, r"message name 'SetMessage' clashes with the data field", line_of(raw, "<message"))


def test_reserved_constant_and_enum_names() -> None:
    raw = doc(constants='<constant type="int32" value="1" name="fields">c</constant>')
    rejects(raw, r"constant name 'fields' is reserved", line_of(raw, "<constant "))
    raw = doc(constants='<enum name="read"><comment>c</comment><item name="A">a</item></enum>')
    rejects(raw, r"enum name 'read' is reserved", line_of(raw, "<enum"))


def test_pseudomap_to_unknown_field() -> None:
    raw = doc(
        data=FIELD + '\n<pseudomap name="pm" type="int32" keytype="int32"><comment>c</comment>'
        '<mapref key="1">nope</mapref></pseudomap>'
    )
    rejects(raw, r"pseudomap 'pm' refers to unknown field 'nope'", None)


# --------------------------------------------------------------------------- file sources


def test_error_names_the_file(tmp_path: Path) -> None:
    raw = doc(data='<field type="int33" name="weird">W</field>')
    p = tmp_path / "WeirdInterface.xml"
    p.write_bytes(raw)
    for source in (p, str(p)):
        with pytest.raises(InterfaceDefinitionError) as info:
            load_xml(source)
        assert info.value.source == str(p)
        assert info.value.line == line_of(raw, "weird")
        assert str(info.value).startswith(f"{p}:{info.value.line}: ")
        assert "unknown type 'int33'" in str(info.value)


def test_malformed_file_names_file_and_line(tmp_path: Path) -> None:
    p = tmp_path / "Broken.xml"
    p.write_bytes(b"<interface name='B'>\n<data>\n<field type='int32' name='a'>\n</data>\n")
    with pytest.raises(InterfaceDefinitionError) as info:
        load_xml(p)
    assert info.value.source == str(p)
    assert info.value.line == 4
    assert "not well-formed" in info.value.problem


def test_missing_file(tmp_path: Path) -> None:
    p = tmp_path / "NoSuchInterface.xml"
    with pytest.raises(InterfaceDefinitionError) as info:
        load_xml(p)
    assert info.value.source == str(p)
    assert info.value.line is None
    assert "cannot read file" in info.value.problem
    assert str(p) in str(info.value)


def test_directory_is_not_a_file(tmp_path: Path) -> None:
    with pytest.raises(InterfaceDefinitionError, match="cannot read file"):
        load_xml(tmp_path)


# --------------------------------------------------------------------------- Python form


def _python_error(body: Any) -> InterfaceDefinitionError:
    with pytest.raises(InterfaceDefinitionError) as info:
        body()
    return info.value


def test_python_bad_type() -> None:
    def define() -> None:
        class PyBadType(Interface):
            value: int = field("int33")

    e = _python_error(define)
    assert "PyBadType" in e.source
    assert "data field 'value' has unknown type 'int33'" in e.problem
    assert e.line == define.__code__.co_firstlineno + 2  # the line of the field


def test_python_type_not_a_str() -> None:
    e = _python_error(lambda: field(42))  # type: ignore[arg-type]
    assert "field type must be a str" in e.problem


def test_python_string_without_length() -> None:
    def define() -> None:
        class PyNoLength(Interface):
            text: str = field("string")

    e = _python_error(define)
    assert "PyNoLength" in e.source
    assert "'text': string needs a length" in e.problem
    assert e.line == define.__code__.co_firstlineno + 2


@pytest.mark.parametrize("length", [0, -1, "abc", True, 2.5])
def test_python_bad_length(length: Any) -> None:
    def define() -> None:
        class PyBadLength(Interface):
            arr: tuple[int, ...] = field("int32", length=length)

    e = _python_error(define)
    assert "'arr' has bad length" in e.problem


@pytest.mark.parametrize("name", ["id", "serial", "read", "timestamp", "msgq_x", "_hidden"])
def test_python_reserved_data_field(name: str) -> None:
    def define() -> None:
        type("PyReserved", (Interface,), {name: field("int32"), "ok": field("bool")})

    e = _python_error(define)
    assert f"data field name '{name}' is reserved" in e.problem


def test_python_reserved_message_field() -> None:
    def define() -> None:
        class PyReservedMsg(Interface):
            value: int = field("int32")

            class SetMessage(Message):
                hops: int = field("int32")  # type: ignore[assignment]

    e = _python_error(define)
    assert "field of SetMessage name 'hops' is reserved" in e.problem
    assert e.line == define.__code__.co_firstlineno + 5


def test_python_message_timestamp_allowed() -> None:
    class PyStampInterface(Interface):
        value: int = field("int32")

        class StampMessage(Message):
            timestamp: int = field("int64")

    assert PyStampInterface.StampMessage(timestamp=3).get("timestamp") == 3


def test_python_duplicate_field() -> None:
    def define() -> None:
        class PyDuplicate(Interface):
            value: int = field("int32")
            value: float = field("float")  # type: ignore[no-redef]

    e = _python_error(define)
    assert e.source == "<class test_python_duplicate_field.<locals>.define.<locals>.PyDuplicate>"
    assert "duplicate name 'value'" in e.problem
    assert e.line is not None and e.line > 0


def test_python_duplicate_message_field() -> None:
    def define() -> None:
        class PyDupMsg(Interface):
            value: int = field("int32")

            class SetMessage(Message):
                value: int = ref()
                value: int = field("int32")  # type: ignore[no-redef]

    e = _python_error(define)
    assert "SetMessage" in e.source and "duplicate name 'value'" in e.problem


def test_python_duplicate_enum() -> None:
    def define() -> None:
        class PyDupEnum(Interface):
            class Mode(IntEnum):
                A = 0

            class Mode(IntEnum):  # type: ignore[no-redef]  # noqa: F811
                B = 0

            mode: int = field("Mode")

    assert "duplicate name 'Mode'" in _python_error(define).problem


def test_python_redefining_plain_attributes_still_works() -> None:
    class PyPlain(Interface):
        value: int = field("int32")

        def helper(self) -> int:
            return 1

        def helper(self) -> int:  # type: ignore[no-redef]  # noqa: F811
            return 2

    assert PyPlain().helper() == 2


def test_python_unknown_ref() -> None:
    def define() -> None:
        class PyBadRef(Interface):
            value: int = field("int32")

            class SetMessage(Message):
                other: int = ref()

    e = _python_error(define)
    assert "ref to unknown data field 'other'" in e.problem
    assert e.line == define.__code__.co_firstlineno + 5


def test_python_ref_outside_message() -> None:
    def define() -> None:
        class PyRefInData(Interface):
            value: int = ref()

    assert "only allowed in messages" in _python_error(define).problem


def test_python_message_name_needs_suffix() -> None:
    def define() -> None:
        class PySuffix(Interface):
            value: int = field("int32")

            class Stop(Message):
                pass

    assert "message name 'Stop' must end with 'Message'" in _python_error(define).problem


def test_python_constant_does_not_fit() -> None:
    def define() -> None:
        class PyConst(Interface):
            SMALL: ClassVar[int] = constant("uint8", 300)
            value: int = field("int32")

    e = _python_error(define)
    assert "value 300 does not fit type uint8" in e.problem
    assert e.line == define.__code__.co_firstlineno + 2
    assert str(e).startswith(f"{e.source}:{e.line}: ")


def test_python_enum_bound_to_other_name() -> None:
    class Outside(IntEnum):
        A = 0

    def define() -> None:
        type("PyAlias", (Interface,), {"Mode": Outside, "value": field("int32")})

    assert "enum class Outside is bound to the name 'Mode'" in _python_error(define).problem


def test_python_message_of_other_interface() -> None:
    class PyOwner(Interface):
        value: int = field("int32")

        class SetMessage(Message):
            value: int = ref()

    def define() -> None:
        type(
            "PyThief",
            (Interface,),
            {"value": field("int32"), "SetMessage": PyOwner.SetMessage},
        )

    assert "belongs to" in _python_error(define).problem
    assert PyOwner.SetMessage.interface_type() is PyOwner
    assert PyOwner.SetMessage(value=2).value == 2


def test_python_no_fields() -> None:
    def define() -> None:
        class PyEmpty(Interface):
            pass

    assert "has no data fields" in _python_error(define).problem


def test_python_constant_and_field_of_one_name() -> None:
    def define() -> None:
        class PyConstField(Interface):
            LIMIT: ClassVar[int] = constant("int32", 3)
            LIMIT: int = field("int32")  # type: ignore[no-redef]

    e = _python_error(define)
    assert "duplicate name 'LIMIT'" in e.problem


# --------------------------------------------------------------------------- hostile input


def test_entity_declarations_are_refused() -> None:
    lol = "".join(f'<!ENTITY l{i} "{f"&l{i - 1};" * 10}">' for i in range(1, 10))
    bomb = (
        f'<?xml version="1.0"?>\n<!DOCTYPE interface [\n<!ENTITY l0 "lol">{lol}]>\n'
        '<interface name="Bomb"><data><comment>&l9;</comment>'
        '<field type="int32" name="a">a</field></data></interface>'
    ).encode()
    rejects(bomb, r"entity declarations are not supported \(entity 'l0'\)", 3)
    external = (
        b'<!DOCTYPE interface [<!ENTITY e SYSTEM "/etc/hostname">]>\n'
        b'<interface name="Ext"><data><comment>&e;</comment>'
        b'<field type="int32" name="a">a</field></data></interface>'
    )
    rejects(external, r"entity declarations are not supported \(entity 'e'\)", 1)


def test_undefined_entity() -> None:
    raw = doc(data='<field type="int32" name="a">&nope;</field>')
    rejects(raw, r"not well-formed: undefined entity", line_of(raw, "&nope;"))


@pytest.mark.parametrize("length", ["\u0663", "1_0", "0x", "5 5", "five", "++5"])
def test_length_is_an_ascii_integer(length: str) -> None:
    raw = doc(data=f'<field type="int32" length="{length}" name="arr">A</field>')
    rejects(raw, r"bad length .* \(not an integer\)", line_of(raw, "arr"))


@pytest.mark.parametrize(("length", "size"), [("0x4", 32), ("+4", 32), (" 4 ", 32), ("04", 32)])
def test_lenient_integer_forms(length: str, size: int) -> None:
    raw = doc(data=f'<field type="int32" length="{length}" name="arr">A</field>')
    cls = load_xml(raw)
    assert cls.fields()[0].length == 4
    assert cls.data_size() == size


def test_python_names_must_be_plain_identifiers() -> None:
    e = _python_error(lambda: type("PyNewline", (Interface,), {"value\n": field("int32")}))
    assert "is not a valid identifier" in e.problem
    e = _python_error(lambda: type("Bad\n", (Interface,), {"value": field("int32")}))
    assert "must be a letter followed by" in e.problem


def test_source_kinds() -> None:
    raw = doc()
    assert load_xml(bytearray(raw)).type_name() == "BadInterface"
    assert load_xml(memoryview(raw)).hash() == load_xml(raw).hash()
    with pytest.raises(TypeError, match="expects a path or the XML as bytes"):
        load_xml(123)  # type: ignore[arg-type]
