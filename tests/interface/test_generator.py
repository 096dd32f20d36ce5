"""Tests of the Python source generator (``fawkes iface gen``) against the XML corpus."""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
import uuid
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

from _shared import INTERFACES, corpus_params, require_interfaces
from fawkes.errors import InterfaceDefinitionError
from fawkes.interface import Interface, load_xml
from fawkes.interface.definition import PseudoMapDef, canonical_hash
from fawkes.interface.generator import LINE_LENGTH, comment_keys, generate_python
from fawkes.interface.layout import compute_layout
from fawkes.interface.xml_loader import parse_xml

CORPUS = INTERFACES
XML_FILES = sorted(CORPUS.glob("*.xml"))


def _test_xml() -> bytes:
    """The corpus' TestInterface XML; skips the test without the corpus."""
    require_interfaces()
    return (CORPUS / "TestInterface.xml").read_bytes()


REPO = Path(__file__).resolve().parents[2]


def _tool(name: str) -> list[str]:
    exe = Path(sys.executable).with_name(name)
    if exe.exists():
        return [str(exe)]
    found = shutil.which(name)
    assert found is not None, f"{name} is not installed"
    return [found]


def import_source(source: str, tmp_path: Path, stem: str) -> ModuleType:
    """Write ``source`` to ``tmp_path`` and import it as a fresh module."""
    path = tmp_path / f"{stem}.py"
    path.write_text(source, encoding="utf-8")
    name = f"_gen_{stem}_{uuid.uuid4().hex}"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def generated_class(defn_source: str, tmp_path: Path, type_name: str) -> type[Interface]:
    module = import_source(defn_source, tmp_path, type_name.lower())
    cls = getattr(module, type_name)
    assert isinstance(cls, type) and issubclass(cls, Interface)
    assert module.__all__ == [type_name]
    return cls


def structure(cls: type[Interface]) -> dict[str, Any]:
    """Everything but the hash and the comments that fixes an interface's vocabulary."""
    d = cls.definition()
    layout, size = compute_layout(d.fields, d.enums)
    messages = []
    for m in cls.message_types():
        md = next(x for x in d.messages if x.name == m.__name__)
        mlayout, msize = compute_layout(md.fields, d.enums)
        messages.append(
            {
                "name": m.type_name(),
                "fields": [(f.name, f.type, f.length) for f in m.fields()],
                "offsets": [(fl.field.name, fl.offset, fl.size) for fl in mlayout],
                "data_size": m.data_size(),
                "computed_size": msize,
                "attribute": getattr(cls, m.__name__) is m,
            }
        )
    enums = {e.name: [(item.name, int(item)) for item in getattr(cls, e.name)] for e in d.enums}
    return {
        "type": cls.type_name(),
        "fields": [(f.name, f.type, f.length) for f in cls.fields()],
        "arrays": [f.is_array for f in d.fields],
        "offsets": [(fl.field.name, fl.offset, fl.size) for fl in layout],
        "data_size": cls.data_size(),
        "computed_size": size,
        "messages": messages,
        "enums": enums,
        "constants": {c.name: (c.type, getattr(cls, c.name)) for c in d.constants},
    }


@pytest.mark.parametrize("xml", corpus_params(XML_FILES))
def test_generated_class_equals_xml_class(xml: Path, tmp_path: Path) -> None:
    defn = parse_xml(xml.read_bytes(), str(xml))
    source = generate_python(defn)
    cls = generated_class(source, tmp_path, defn.type_name)
    from_xml = load_xml(xml)
    assert structure(cls) == structure(from_xml)
    # Comments survive generation (items of enums are the exception: IntEnum members have
    # no docstrings, the generator writes them as #: comments).
    assert [f.comment for f in cls.fields()] == [f.comment for f in from_xml.fields()]
    for gm, xm in zip(cls.message_types(), from_xml.message_types(), strict=True):
        assert [f.comment for f in gm.fields()] == [f.comment for f in xm.fields()]
    assert cls.hash() == canonical_hash(cls.definition()) != from_xml.hash()
    assert all(len(line) <= LINE_LENGTH for line in source.splitlines())


@pytest.mark.multiprocess
def test_corpus_output_is_ruff_and_mypy_clean(tmp_path: Path) -> None:
    require_interfaces()
    for xml in XML_FILES:
        defn = parse_xml(xml.read_bytes(), str(xml))
        (tmp_path / f"{defn.type_name.lower()}.py").write_text(generate_python(defn))
    config = ["--config", str(REPO / "pyproject.toml")]
    ruff = subprocess.run(
        [*_tool("ruff"), "check", *config, str(tmp_path)], capture_output=True, text=True
    )
    assert ruff.returncode == 0, ruff.stdout + ruff.stderr
    fmt = subprocess.run(
        [*_tool("ruff"), "format", "--check", *config, str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert fmt.returncode == 0, fmt.stdout + fmt.stderr
    mypy = subprocess.run(
        [
            *_tool("mypy"),
            "--strict",
            "--python-version",
            "3.11",
            "--cache-dir",
            str(tmp_path / ".mypy_cache"),
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert mypy.returncode == 0, mypy.stdout + mypy.stderr


def _mypy(tmp_path: Path, *files: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [
            *_tool("mypy"),
            "--strict",
            "--python-version",
            "3.11",
            "--cache-dir",
            str(tmp_path / ".mypy_cache"),
            *map(str, files),
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )


@pytest.mark.multiprocess
def test_mypy_sees_the_python_types_of_generated_fields(tmp_path: Path) -> None:
    defn = parse_xml(_test_xml())
    (tmp_path / "testiface.py").write_text(generate_python(defn))
    use = tmp_path / "use.py"
    use.write_text(
        "from testiface import TestInterface\n"
        "\n"
        "\n"
        "def f(i: TestInterface, m: TestInterface.CalculateMessage) -> None:\n"
        "    ok_int: int = i.test_int + m.summand\n"
        "    ok_str: str = i.test_string\n"
        "    ok_const: int = TestInterface.TEST_CONSTANT\n"
        "    ok_enum: TestInterface.TestEnum = TestInterface.TestEnum.TEST_ENUM_2\n"
        "    i.test_int = 5\n"
        "    m.addend = 7\n"
        '    i.test_string = "text"\n'
        "    print(ok_int, ok_str, ok_const, ok_enum)\n"
        "    bad: str = i.test_int\n"
        '    i.test_int = "no"\n'
        "    print(bad)\n"
    )
    result = _mypy(tmp_path, use)
    assert result.returncode == 1
    errors = [ln for ln in result.stdout.splitlines() if ": error:" in ln]
    assert [e.split(":")[1] for e in errors] == ["13", "14"], result.stdout


XML_HEAD = '<?xml version="1.0"?>\n<interface name="{name}" author="x" year="2026">\n'


def _xml(name: str, body: str) -> bytes:
    return (XML_HEAD.format(name=name) + body + "</interface>\n").encode()


def test_comments_mapping_replaces_every_text(tmp_path: Path) -> None:
    defn = parse_xml(_test_xml())
    keys = comment_keys(defn)
    assert keys[:2] == ["@module", "@interface"]
    assert "TestEnum.TEST_ENUM_1" in keys and "CalculateMessage.summand" in keys
    # A <ref>-ed field keeps the comment of its data field, so it has no key of its own.
    assert "SetTestIntMessage.test_int" not in keys
    comments = {k: f"Own words for {k}." for k in keys}
    source = generate_python(defn, comments)
    assert '"""Own words for @module."""' in source
    assert "#: Own words for TestEnum.TEST_ENUM_2." in source
    cls = generated_class(source, tmp_path, "TestInterface")
    assert cls.__doc__ == "Own words for @interface."
    assert [f.comment for f in cls.fields()] == [f"Own words for {f.name}." for f in cls.fields()]
    calc = cls.CalculateMessage  # type: ignore[attr-defined]
    assert calc.__doc__ == "Own words for CalculateMessage."
    assert [f.comment for f in calc.fields()] == [
        "Own words for CalculateMessage.summand.",
        "Own words for CalculateMessage.addend.",
    ]
    set_int = cls.SetTestIntMessage  # type: ignore[attr-defined]
    assert set_int.fields()[0].comment == "Own words for test_int."
    assert cls.definition().constants[0].comment == "Own words for TEST_CONSTANT."
    assert cls.TestEnum.__doc__ == "Own words for TestEnum."  # type: ignore[attr-defined]


def test_comments_mapping_with_unknown_key_is_rejected() -> None:
    defn = parse_xml(_test_xml())
    with pytest.raises(ValueError, match="unknown keys: test_integer"):
        generate_python(defn, {"test_integer": "typo"})


def test_partial_comments_keep_the_definition_text() -> None:
    defn = parse_xml(_test_xml())
    source = generate_python(defn, {"test_int": "Replaced."})
    assert 'field("int32", "Replaced.")' in source
    assert 'field("uint32", "Test uint32")' in source


@pytest.mark.multiprocess
def test_names_that_shadow_helpers_are_aliased(tmp_path: Path) -> None:
    xml = _xml(
        "ShadowInterface",
        '<constants><constant type="int32" value="1" name="ClassVar">c</constant>'
        '<enum name="IntEnum"><item name="A">a</item></enum></constants>\n'
        "<data><comment>Names everywhere.</comment>\n"
        '<field type="int32" name="field">f</field>\n'
        '<field type="float" name="float">f</field>\n'
        '<field type="bool" name="int">i</field>\n'
        '<field type="IntEnum" name="tuple" length="2">t</field>\n'
        '<field type="string" name="str" length="8">s</field>\n'
        '<field type="uint8" name="ref">r</field>\n'
        "</data>\n"
        '<message name="Message"><field type="bool" name="bool">b</field><ref>field</ref>'
        "<ref>ref</ref></message>\n",
    )
    defn = parse_xml(xml)
    source = generate_python(defn)
    assert "Message as _Message" in source and "field as _field" in source
    assert "from builtins import bool as _bool" in source
    cls = generated_class(source, tmp_path, "ShadowInterface")
    assert structure(cls) == structure(load_xml(xml))
    path = tmp_path / "shadowinterface.py"
    ruff = subprocess.run(
        [*_tool("ruff"), "check", "--config", str(REPO / "pyproject.toml"), str(path)],
        capture_output=True,
        text=True,
    )
    assert ruff.returncode == 0, ruff.stdout
    result = _mypy(tmp_path, path)
    assert result.returncode == 0, result.stdout


def test_constants_of_every_kind(tmp_path: Path) -> None:
    xml = _xml(
        "ConstInterface",
        "<constants>"
        '<constant type="uint32" value="0x10" name="HEX">hex</constant>'
        '<constant type="int8" value="-5" name="NEG">negative</constant>'
        '<constant type="double" value="2.5e-3" name="SMALL">float</constant>'
        '<constant type="float" value="inf" name="FOREVER">infinite</constant>'
        '<constant type="bool" value="1" name="YES">bool</constant>'
        '<constant type="string" value="a &quot;b&quot; \\c" name="TEXT">str</constant>'
        "</constants>\n"
        '<data><field type="int32" name="x">x</field></data>\n',
    )
    source = generate_python(parse_xml(xml))
    assert 'HEX: ClassVar[int] = constant("uint32", 0x10, "hex")' in source
    assert 'FOREVER: ClassVar[float] = constant("float", float("inf"), "infinite")' in source
    assert 'YES: ClassVar[bool] = constant("bool", True, "bool")' in source
    assert 'TEXT: ClassVar[str] = constant("string", \'a "b" \\\\c\', "str")' in source
    cls = generated_class(source, tmp_path, "ConstInterface")
    assert structure(cls) == structure(load_xml(xml))
    assert (cls.HEX, cls.NEG, cls.SMALL, cls.TEXT) == (16, -5, 2.5e-3, 'a "b" \\c')  # type: ignore[attr-defined]
    assert cls.FOREVER == float("inf") and bool(cls.YES)  # type: ignore[attr-defined]


def test_long_and_quoted_comments_wrap_and_survive(tmp_path: Path) -> None:
    long = " ".join(["A very long comment with words"] * 12) + ' and "quotes" and \\ too.'
    xml = _xml(
        "LongInterface",
        f"<data><comment>{long} {long}</comment>\n"
        f'<field type="float" name="values" length="3">{long}</field>\n'
        f'<field type="string" name="s" length="9">short</field></data>\n'
        f'<message name="Go"><comment>{long}</comment>'
        f'<field type="int64" name="quite_a_long_field_name_here">{long}</field></message>\n',
    )
    source = generate_python(parse_xml(xml))
    assert all(len(line) <= LINE_LENGTH for line in source.splitlines())
    cls = generated_class(source, tmp_path, "LongInterface")
    assert cls.fields()[0].comment == long
    go = cls.GoMessage  # type: ignore[attr-defined]
    assert go.fields()[0].comment == long
    assert " ".join((go.__doc__ or "").split()) == long


def test_refs_come_after_own_fields_as_in_the_xml_layout(tmp_path: Path) -> None:
    xml = _xml(
        "OrderInterface",
        '<data><field type="bool" name="flag">f</field>'
        '<field type="double" name="value">v</field></data>\n'
        '<message name="Mixed"><ref>value</ref><field type="int8" name="small">s</field>'
        '<ref>flag</ref><field type="int64" name="big">b</field></message>\n',
    )
    source = generate_python(parse_xml(xml))
    body = source[source.index("class MixedMessage") :]
    assert body.index("small:") < body.index("big:") < body.index("value:") < body.index("flag:")
    cls = generated_class(source, tmp_path, "OrderInterface")
    mixed = cls.MixedMessage  # type: ignore[attr-defined]
    assert [f.name for f in mixed.fields()] == ["small", "big", "value", "flag"]
    assert structure(cls) == structure(load_xml(xml))


def test_pseudomaps_cannot_be_generated() -> None:
    defn = parse_xml(_xml("MapInterface", '<data><field type="int32" name="a">a</field></data>'))
    from dataclasses import replace

    with_map = replace(defn, pseudomaps=(PseudoMapDef("m", "int32", "uint8", (("1", "a"),)),))
    with pytest.raises(InterfaceDefinitionError, match="pseudo maps"):
        generate_python(with_map)


def test_invalid_definition_is_rejected() -> None:
    from dataclasses import replace

    defn = parse_xml(_xml("BadInterface", '<data><field type="int32" name="a">a</field></data>'))
    with pytest.raises(InterfaceDefinitionError, match="has no data fields"):
        generate_python(replace(defn, fields=()))
