"""Tests of ``fawkes iface`` (list, show, check, gen) and of the ``fawkes`` entry point."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

from _shared import INTERFACES, needs_interfaces
from fawkes.cli.main import TOOLS, build_parser, main
from fawkes.interface import Interface, load_xml, registry

CORPUS = INTERFACES
TEST_XML = CORPUS / "TestInterface.xml"
TEST_HASH = "E4E201A9C8878D3DA3ABC9CDF30F5A33"

BAD_TYPE_XML = b"""<?xml version="1.0"?>
<interface name="BrokenInterface" author="x" year="2026">
  <data>
    <comment>Broken.</comment>
    <field type="int32" name="fine">ok</field>
    <field type="int33" name="wrong">no such type</field>
  </data>
</interface>
"""


@pytest.fixture(autouse=True)
def _clean_registry() -> Iterator[None]:
    registry._reset_for_tests()
    yield
    registry._reset_for_tests()


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


# ------------------------------------------------------------------------------ entry point


def test_every_tool_registers_a_subcommand_with_a_handler() -> None:
    parser = build_parser()
    assert TOOLS[0] == "fawkes.cli.iface"
    args = parser.parse_args(["iface", "list"])
    assert callable(args.handler)


def test_version_and_help(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--version"]) == 0
    assert "fawkes-py" in capsys.readouterr().out
    assert main(["iface", "--help"]) == 0
    out = capsys.readouterr().out
    for command in ("list", "show", "check", "gen"):
        assert command in out


def test_usage_errors_are_one_line_with_status_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["iface", "frobnicate"]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert line.startswith("fawkes iface: error:") and "frobnicate" in line
    assert main(["iface"]) == 2
    assert "required" in _one_error_line(capsys.readouterr().err)
    assert main([]) == 2
    _one_error_line(capsys.readouterr().err)


# ------------------------------------------------------------------------------ check


@needs_interfaces
def test_check_prints_ok_with_type_hash_and_size(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["iface", "check", str(TEST_XML)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("OK ")
    assert "TestInterface" in out and TEST_HASH in out
    assert f"data size {load_xml(TEST_XML).data_size()} bytes" in out
    assert "3 message types" in out


@needs_interfaces
def test_check_the_whole_corpus(capsys: pytest.CaptureFixture[str]) -> None:
    files = sorted(str(p) for p in CORPUS.glob("*.xml"))
    assert main(["iface", "check", *files]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == len(files) and all(line.startswith("OK ") for line in out)


def test_check_names_file_line_and_problem(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "Broken.xml"
    bad.write_bytes(BAD_TYPE_XML)
    assert main(["iface", "check", str(bad)]) == 1
    line = _one_error_line(capsys.readouterr().err)
    assert f"{bad}:6:" in line and "unknown type 'int33'" in line


def test_check_malformed_and_missing_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "Bad.xml"
    bad.write_bytes(b'<?xml version="1.0"?>\n<interface name="X">\n<data>\n</interface>\n')
    assert main(["iface", "check", str(bad)]) == 1
    line = _one_error_line(capsys.readouterr().err)
    assert str(bad) in line and "not well-formed" in line and ":4:" in line
    missing = tmp_path / "Missing.xml"
    assert main(["iface", "check", str(missing)]) == 1
    line = _one_error_line(capsys.readouterr().err)
    assert str(missing) in line and "cannot read" in line


@needs_interfaces
def test_check_goes_on_after_a_bad_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "Broken.xml"
    bad.write_bytes(BAD_TYPE_XML)
    assert main(["iface", "check", str(bad), str(TEST_XML)]) == 1
    captured = capsys.readouterr()
    assert "int33" in _one_error_line(captured.err)
    assert captured.out.startswith("OK ") and "TestInterface" in captured.out


# ------------------------------------------------------------------------------ gen


def _import(path: Path, type_name: str) -> type[Interface]:
    spec = importlib.util.spec_from_file_location(f"_cli_gen_{uuid.uuid4().hex}", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    cls = getattr(module, type_name)
    assert isinstance(cls, type) and issubclass(cls, Interface)
    return cls


@needs_interfaces
def test_gen_prints_python_for_the_xml(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["iface", "gen", str(TEST_XML)]) == 0
    source = capsys.readouterr().out
    assert "class TestInterface(Interface):" in source
    path = tmp_path / "test_iface.py"
    path.write_text(source)
    cls = _import(path, "TestInterface")
    xml_cls = load_xml(TEST_XML)
    assert cls.fields() == xml_cls.fields()
    assert cls.data_size() == xml_cls.data_size()
    assert [m.type_name() for m in cls.message_types()] == [
        m.type_name() for m in xml_cls.message_types()
    ]


@needs_interfaces
def test_gen_writes_a_file_with_comments(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    comments = tmp_path / "c.json"
    comments.write_text(json.dumps({"@interface": "Mine.", "test_int": "An integer."}))
    out = tmp_path / "out.py"
    assert main(["iface", "gen", str(TEST_XML), "-o", str(out), "--comments", str(comments)]) == 0
    assert "TestInterface" in capsys.readouterr().out
    cls = _import(out, "TestInterface")
    assert cls.__doc__ == "Mine."
    assert next(f for f in cls.fields() if f.name == "test_int").comment == "An integer."


@needs_interfaces
def test_gen_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "Broken.xml"
    bad.write_bytes(BAD_TYPE_XML)
    assert main(["iface", "gen", str(bad)]) == 1
    assert "int33" in _one_error_line(capsys.readouterr().err)

    assert main(["iface", "gen", str(tmp_path / "nope.xml")]) == 1
    assert "nope.xml" in _one_error_line(capsys.readouterr().err)

    comments = tmp_path / "c.json"
    comments.write_text(json.dumps({"no_such_field": "x"}))
    assert main(["iface", "gen", str(TEST_XML), "--comments", str(comments)]) == 1
    assert "no_such_field" in _one_error_line(capsys.readouterr().err)

    comments.write_text("{not json")
    assert main(["iface", "gen", str(TEST_XML), "--comments", str(comments)]) == 1
    assert "not valid JSON" in _one_error_line(capsys.readouterr().err)

    out = tmp_path / "no" / "such" / "dir" / "out.py"
    assert main(["iface", "gen", str(TEST_XML), "-o", str(out)]) == 1
    assert "out.py" in _one_error_line(capsys.readouterr().err)


# ------------------------------------------------------------------------------ list / show


@needs_interfaces
def test_list_with_path_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["iface", "list", "--path", str(CORPUS), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    by_type = {r["type"]: r for r in rows}
    assert by_type["TestInterface"]["hash"] == TEST_HASH
    assert by_type["TestInterface"]["source"].endswith("TestInterface.xml")
    assert by_type["TestInterface"]["messages"] == 3
    assert "KatanaInterface" in by_type  # only the XML path knows it
    assert [r["type"] for r in rows] == sorted(by_type)


@needs_interfaces
def test_list_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["iface", "list", "--path", str(CORPUS)]) == 0
    out = capsys.readouterr().out
    assert "KatanaInterface" in out and TEST_HASH in out
    assert "\x1b[" not in out  # no colour codes into a pipe


def test_list_with_a_bad_path(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["iface", "list", "--path", str(tmp_path / "missing")]) == 1
    assert "missing" in _one_error_line(capsys.readouterr().err)


@needs_interfaces
def test_show_xml_file_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["iface", "show", str(TEST_XML), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["type"] == "TestInterface" and info["hash"] == TEST_HASH
    assert [f["name"] for f in info["fields"]] == [f.name for f in load_xml(TEST_XML).fields()]
    assert info["fields"][0] == {
        "name": "test_bool",
        "type": "bool",
        "length": 1,
        "offset": 16,
        "size": 1,
        "comment": "Test Bool",
    }
    assert {c["name"]: c["value"] for c in info["constants"]} == {
        "TEST_CONSTANT": 5,
        "TEST_FLOAT_CONSTANT": 1.2,
    }
    assert info["enums"][0]["name"] == "TestEnum"
    assert [(i["name"], i["value"]) for i in info["enums"][0]["items"]] == [
        ("TEST_ENUM_1", 0),
        ("TEST_ENUM_2", 1),
    ]
    calc = next(m for m in info["messages"] if m["name"] == "CalculateMessage")
    assert [f["name"] for f in calc["fields"]] == ["summand", "addend"]
    assert calc["data_size"] == load_xml(TEST_XML).CalculateMessage.data_size()  # type: ignore[attr-defined]


@needs_interfaces
def test_show_registered_type_by_name_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["iface", "show", "KatanaInterface", "--path", str(CORPUS)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("KatanaInterface  hash ")
    for word in ("Fields", "Constants", "Message LinearGotoMessage", "x", "Offset"):
        assert word in out


def test_list_shows_the_standard_library(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["iface", "list", "--json"]) == 0
    rows = {r["type"]: r for r in json.loads(capsys.readouterr().out)}
    for name in ("TestInterface", "Position3DInterface", "MotorInterface", "HeartbeatInterface"):
        assert rows[name]["source"] == "fawkes.interfaces"
        assert rows[name]["hash"] == registry.get(name).hash_printable()


@needs_interfaces
def test_show_standard_type(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["iface", "show", "Position3DInterface"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("Position3DInterface  hash ")
    assert "source: fawkes.interfaces" in out
    for name in ("frame", "visibility_history", "rotation", "translation", "covariance"):
        assert name in out
    assert "No message types" in out
    assert main(["iface", "show", "TestInterface", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["source"] == "fawkes.interfaces"
    assert info["data_size"] == load_xml(TEST_XML).data_size()
    assert info["hash"] != TEST_HASH  # the Python definition has its own hash


def test_show_unknown_type(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["iface", "show", "NoSuchInterface"]) == 1
    line = _one_error_line(capsys.readouterr().err)
    assert line.startswith("fawkes: error:") and "NoSuchInterface" in line


# ------------------------------------------------------------------------------ subprocess


@needs_interfaces
def test_module_runs_as_a_program(tmp_path: Path) -> None:
    bad = tmp_path / "Broken.xml"
    bad.write_bytes(BAD_TYPE_XML)
    result = subprocess.run(
        [sys.executable, "-m", "fawkes.cli.main", "iface", "check", str(TEST_XML), str(bad)],
        capture_output=True,
        text=True,
        timeout=50,
    )
    assert result.returncode == 1
    assert result.stdout.startswith("OK ") and TEST_HASH in result.stdout
    assert "int33" in _one_error_line(result.stderr)  # no warnings, no traceback
