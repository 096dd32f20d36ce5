"""The declarative Python form defines the same kind of class as the XML (SPEC §2.1, §2.3)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from enum import IntEnum
from pathlib import Path
from typing import Any, ClassVar

import pytest

from fawkes.interface import Interface, Message, constant, field, load_xml, ref

from ._support import corpus_file

XML_TEST: Any = load_xml(corpus_file("TestInterface"))


def make_test_interface(
    *,
    int_type: str = "int32",
    string_length: int = 30,
    enum_items: tuple[str, ...] = ("TEST_ENUM_1", "TEST_ENUM_2"),
    enum_start: int = 0,
    constant_value: int = 5,
    result_name: str = "result",
    calc_second: str = "addend",
    extra_message: bool = False,
    uint_array: int | None = None,
    int_comment: str = "Test integer",
    doc: str = "Test interface.",
) -> Any:
    """A Python TestInterface; the keywords vary one aspect of the definition each."""

    class TestInterface(Interface):
        __doc__ = doc

        TEST_CONSTANT: ClassVar[int] = constant("int32", constant_value, "Just a test constant")
        TEST_FLOAT_CONSTANT: ClassVar[float] = constant("float", 1.2, "Another test constant")

        TestEnum = IntEnum(  # type: ignore[misc]
            "TestEnum", [(n, enum_start + i) for i, n in enumerate(enum_items)]
        )

        test_bool: bool = field("bool", "Test Bool")
        test_int: int = field(int_type, int_comment)
        flags: int = field("byte", "Flags spit down by the writer")
        test_string: str = field("string", "A test sring", length=string_length)
        locals()[result_name] = field(
            "int32", "Result of operation add operation from Calculate message."
        )
        test_uint: int = field("uint32", "Test uint32", length=uint_array)

        class SetTestIntMessage(Message):
            """Set the test int to the given value."""

            test_int: int = ref()

        class SetTestStringMessage(Message):
            """Set test string to this value."""

            test_string: str = ref()

        class CalculateMessage(Message):
            """Adds Summand and Addend. Result is put into Result field."""

            summand: int = field("int32", "Summand")
            locals()[calc_second] = field("int32", "Addend")

        if extra_message:

            class ExtraMessage(Message):
                """One more."""

    return TestInterface


PyTest: Any = make_test_interface()


def test_same_fields_as_xml() -> None:
    assert PyTest.type_name() == XML_TEST.type_name() == "TestInterface"
    assert PyTest.fields() == XML_TEST.fields()


def test_same_layout_as_xml() -> None:
    assert PyTest.data_size() == XML_TEST.data_size() == 64
    for f in XML_TEST.fields():
        xc, pc = getattr(XML_TEST, f.name), getattr(PyTest, f.name)
        assert (pc.offset, pc.size) == (xc.offset, xc.size), f.name
    p, x = PyTest(), XML_TEST()
    for obj in (p, x):
        obj.test_bool = True
        obj.test_int = -12345
        obj.flags = 0xA5
        obj.test_string = "layout"
        obj.result = 99
        obj.test_uint = 0xDEADBEEF
    assert p.to_bytes() == x.to_bytes()
    p2 = PyTest()
    p2.from_bytes(x.to_bytes())
    assert p2.to_dict() == x.to_dict()


def test_same_messages_as_xml() -> None:
    assert [m.type_name() for m in PyTest.message_types()] == [
        m.type_name() for m in XML_TEST.message_types()
    ]
    for pm, xm in zip(PyTest.message_types(), XML_TEST.message_types(), strict=True):
        assert pm.fields() == xm.fields()
        assert pm.data_size() == xm.data_size()
        assert pm.interface_type() is PyTest
        assert pm.__doc__ == xm.__doc__
    m = PyTest.CalculateMessage(summand=2, addend=3)
    x = XML_TEST.CalculateMessage(summand=2, addend=3)
    assert m.to_bytes() == x.to_bytes()
    assert PyTest.create_message("SetTestStringMessage", test_string="a").test_string == "a"


def test_constants_and_enums() -> None:
    assert PyTest.TEST_CONSTANT == 5 and type(PyTest.TEST_CONSTANT) is int
    assert PyTest.TEST_FLOAT_CONSTANT == 1.2
    assert [(m.name, m.value) for m in PyTest.TestEnum] == [
        (m.name, m.value) for m in XML_TEST.TestEnum
    ]
    assert PyTest.enum_tostring("TestEnum", 1) == "TEST_ENUM_2"
    assert PyTest.__doc__ == "Test interface."


def test_nested_enum_class_is_kept() -> None:
    class EnumIface(Interface):
        class Mode(IntEnum):
            """Modes."""

            OFF = 0
            ON = 3

        mode: Mode = field(Mode, "Mode field given as the class")
        modes: tuple[Mode, ...] = field("Mode", "Mode array given by name", length=2)

    e: Any = EnumIface()
    assert EnumIface.fields()[0].type == "Mode"
    assert EnumIface.fields()[1].type == "Mode"
    e.mode = EnumIface.Mode.ON
    assert e.mode is EnumIface.Mode.ON
    e.mode = 0
    assert e.mode is EnumIface.Mode.OFF
    assert e.to_dict() == {"mode": "OFF", "modes": ["OFF", "OFF"]}


def test_python_instance_values_follow_the_same_rules() -> None:
    p = PyTest()
    with pytest.raises(TypeError, match="test_int"):
        p.test_int = "1"
    with pytest.raises(ValueError, match="test_string"):
        p.test_string = "x" * 30
    p.test_string = "x" * 29
    assert p.test_string == "x" * 29


# --------------------------------------------------------------------------- hash


def test_hash_is_deterministic() -> None:
    a, b = make_test_interface(), make_test_interface()
    assert a is not b
    assert len(a.hash()) == 16
    assert a.hash() == b.hash()
    assert a.hash_printable() == a.hash().hex().upper()
    assert a.hash() != XML_TEST.hash()  # not the MD5 of an XML file


def test_hash_is_stable_across_processes(tmp_path: Path) -> None:
    module = tmp_path / "hash_probe_iface.py"
    module.write_text(
        textwrap.dedent(
            """
            from __future__ import annotations
            from enum import IntEnum
            from fawkes.interface import Interface, Message, field, ref

            class ProbeInterface(Interface):
                class Mode(IntEnum):
                    A = 0
                    B = 1
                mode: Mode = field("Mode", "mode")
                names: str = field("string", "names", length=12)
                values: tuple[float, ...] = field("double", "values", length=3)

                class SetModeMessage(Message):
                    mode: Mode = ref()
            """
        )
    )
    code = "import hash_probe_iface as m; print(m.ProbeInterface.hash_printable())"
    outs = set()
    for seed in ("1", "2"):
        proc = subprocess.run(
            [sys.executable, "-c", code],
            cwd=tmp_path,
            env={**os.environ, "PYTHONHASHSEED": seed, "PYTHONPATH": str(tmp_path)},
            capture_output=True,
            text=True,
            timeout=30,
            check=False,
        )
        assert proc.returncode == 0, proc.stderr
        outs.add(proc.stdout.strip())
    assert len(outs) == 1
    (printable,) = outs
    assert len(printable) == 32 and printable == printable.upper()


@pytest.mark.parametrize(
    "change",
    [
        {"int_type": "int64"},
        {"int_type": "uint32"},
        {"string_length": 31},
        {"enum_items": ("TEST_ENUM_1", "TEST_ENUM_2", "TEST_ENUM_3")},
        {"enum_items": ("TEST_ENUM_1", "TEST_ENUM_TWO")},
        {"enum_start": 1},
        {"constant_value": 6},
        {"result_name": "outcome"},
        {"calc_second": "augend"},
        {"extra_message": True},
        {"uint_array": 1},
        {"uint_array": 2},
    ],
    ids=str,
)
def test_hash_changes_with_the_definition(change: dict[str, Any]) -> None:
    assert make_test_interface(**change).hash() != PyTest.hash()


def test_hash_ignores_comments() -> None:
    other = make_test_interface(int_comment="Another comment", doc="Other documentation.")
    assert other.fields()[1].comment == "Another comment"
    assert other.__doc__ == "Other documentation."
    assert other.hash() == PyTest.hash()


def test_hash_changes_with_message_fields_and_names() -> None:
    def with_message(msg_field: str, msg_type: str, msg_name: str) -> Any:
        ns: dict[str, Any] = {"value": field("int32", "v")}
        mcls = type(msg_name, (Message,), {msg_field: field(msg_type, "m")})
        ns[msg_name] = mcls
        return type("MsgHashInterface", (Interface,), ns)

    base = with_message("a", "int32", "SetMessage")
    assert with_message("a", "int32", "SetMessage").hash() == base.hash()
    assert with_message("b", "int32", "SetMessage").hash() != base.hash()
    assert with_message("a", "int16", "SetMessage").hash() != base.hash()
    assert with_message("a", "int32", "PutMessage").hash() != base.hash()


def test_mistyped_field_name_is_an_error() -> None:
    p = PyTest()
    with pytest.raises(AttributeError):
        p.tset_int = 3
    m = PyTest.SetTestIntMessage()
    with pytest.raises(AttributeError):
        m.test_integer = 3
    assert not hasattr(p, "__dict__")


def test_own_slots_are_respected() -> None:
    class SlotIface(Interface):
        __slots__ = ("extra",)
        value: int = field("int32", "v")

    s: Any = SlotIface()
    s.extra = "kept"
    s.value = 2
    assert (s.extra, s.value) == ("kept", 2)


def test_enum_aliases_are_part_of_the_definition() -> None:
    def make(with_alias: bool) -> Any:
        class AliasIface(Interface):
            class Mode(IntEnum):
                OFF = 0
                ON = 1
                if with_alias:
                    DISABLED = 0

            mode: int = field("Mode", "m")

        return AliasIface

    a, b = make(True), make(False)
    assert [i.name for i in a.definition().enums[0].items] == ["OFF", "ON", "DISABLED"]
    assert a.hash() != b.hash()
    assert a.Mode.DISABLED is a.Mode.OFF
