"""The standard interface library against the Fawkes XML corpus, field by field."""

from __future__ import annotations

import importlib
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

import fawkes.interfaces
from _shared import INTERFACES, needs_interfaces, require_interfaces
from fawkes.interface import Interface, load_xml, registry
from fawkes.interface.definition import canonical_hash
from fawkes.interface.layout import compute_layout

REPO = Path(__file__).resolve().parents[2]
CORPUS = INTERFACES
PACKAGE = REPO / "src" / "fawkes" / "interfaces"

REQUIRED = [
    f"{n}Interface"
    for n in (
        "Test Position3D Motor Laser360 Laser720 Laser1080 Navigator NavPath Localization "
        "ObjectPosition Position2DTrack Skiller SkillerDebug Switch Battery Joystick Kicker Led "
        "IMU Joint KeyValue SpeechSynth SpeechRecognition Transform Gripper GameState "
        "VisualDisplay2D Heartbeat"
    ).split()
]
STDLIB = sorted(fawkes.interfaces.__all__)


@pytest.fixture(autouse=True)
def _clean_registry() -> Iterator[None]:
    registry._reset_for_tests()
    yield
    registry._reset_for_tests()


def _pair(name: str) -> tuple[type[Interface], type[Interface]]:
    ours = getattr(fawkes.interfaces, name)
    assert isinstance(ours, type) and issubclass(ours, Interface)
    require_interfaces()
    return ours, load_xml(CORPUS / f"{name}.xml")


def _fields(cls: type[Interface]) -> list[tuple[str, str, int]]:
    return [(f.name, f.type, f.length) for f in cls.fields()]


@needs_interfaces
def test_the_library_has_every_required_type() -> None:
    assert set(REQUIRED) <= set(STDLIB)
    assert STDLIB == sorted(set(STDLIB))
    for name in STDLIB:
        assert (CORPUS / f"{name}.xml").is_file(), f"{name} has no corpus XML to compare with"


@pytest.mark.parametrize("name", STDLIB)
def test_data_block_matches_the_xml(name: str) -> None:
    ours, xml = _pair(name)
    assert ours.type_name() == xml.type_name() == name
    assert _fields(ours) == _fields(xml)
    assert [f.is_array for f in ours.definition().fields] == [
        f.is_array for f in xml.definition().fields
    ]
    assert ours.data_size() == xml.data_size()
    ours_layout, _ = compute_layout(ours.definition().fields, ours.definition().enums)
    xml_layout, _ = compute_layout(xml.definition().fields, xml.definition().enums)
    assert [(fl.offset, fl.size) for fl in ours_layout] == [
        (fl.offset, fl.size) for fl in xml_layout
    ]


@pytest.mark.parametrize("name", STDLIB)
def test_messages_match_the_xml(name: str) -> None:
    ours, xml = _pair(name)
    assert [m.type_name() for m in ours.message_types()] == [
        m.type_name() for m in xml.message_types()
    ]
    for om, xm in zip(ours.message_types(), xml.message_types(), strict=True):
        assert [(f.name, f.type, f.length) for f in om.fields()] == [
            (f.name, f.type, f.length) for f in xm.fields()
        ], om.type_name()
        assert om.data_size() == xm.data_size(), om.type_name()
        assert getattr(ours, om.type_name()) is om


@pytest.mark.parametrize("name", STDLIB)
def test_enums_and_constants_match_the_xml(name: str) -> None:
    ours, xml = _pair(name)
    od, xd = ours.definition(), xml.definition()
    assert [e.name for e in od.enums] == [e.name for e in xd.enums]
    for e in xd.enums:
        enum = getattr(ours, e.name)
        assert [(m.name, int(m)) for m in enum] == [(i.name, i.value) for i in e.items]
    assert [(c.name, c.type) for c in od.constants] == [(c.name, c.type) for c in xd.constants]
    for c in xd.constants:
        assert getattr(ours, c.name) == getattr(xml, c.name), c.name
        assert type(getattr(ours, c.name)) is type(getattr(xml, c.name)), c.name


@pytest.mark.parametrize("name", STDLIB)
def test_same_bytes_give_the_same_values(name: str) -> None:
    ours, xml = _pair(name)
    block = bytes((i * 37 + 11) % 251 for i in range(ours.data_size()))
    a, b = ours(), xml()
    a.from_bytes(block)
    b.from_bytes(block)
    assert a.to_dict() == b.to_dict()
    assert a.to_bytes() == b.to_bytes() == block
    for om, xm in zip(ours.message_types(), xml.message_types(), strict=True):
        mblock = bytes((i * 13 + 5) % 251 for i in range(om.data_size()))
        ma, mb = om(), xm()
        ma.from_bytes(mblock)
        mb.from_bytes(mblock)
        assert ma.to_dict() == mb.to_dict(), om.type_name()


@pytest.mark.parametrize("name", STDLIB)
def test_documentation_is_our_own(name: str) -> None:
    ours, xml = _pair(name)
    od, xd = ours.definition(), xml.definition()
    module = sys.modules[ours.__module__]
    assert module.__doc__ and module.__doc__.strip()
    assert od.comment and od.comment != xd.comment
    for of, xf in zip(od.fields, xd.fields, strict=True):
        assert of.comment, f"{name}.{of.name} has no comment"
        assert of.comment != xf.comment, f"{name}.{of.name} has the upstream comment"
    for om, xm in zip(od.messages, xd.messages, strict=True):
        assert om.comment and om.comment != xm.comment, om.name
        data = {f.name for f in xd.fields}
        for of, xf in zip(om.fields, xm.fields, strict=True):
            assert of.comment, f"{om.name}.{of.name} has no comment"
            if of.name not in data or xf.comment != next(
                d.comment for d in xd.fields if d.name == of.name
            ):
                assert of.comment != xf.comment, f"{om.name}.{of.name} has the upstream comment"
    for oc, xc in zip(od.constants, xd.constants, strict=True):
        assert oc.comment and oc.comment != xc.comment, oc.name
    for oe, xe in zip(od.enums, xd.enums, strict=True):
        assert oe.comment and oe.comment != xe.comment, oe.name
    # Enum items are documented by "#:" comments in the source.
    source = Path(module.__file__ or "").read_text(encoding="utf-8")
    for xe in xd.enums:
        for item in xe.items:
            assert f"#: {item.comment}\n" not in source, f"{xe.name}.{item.name}"
            assert f"\n        {item.name} = {item.value}\n" in source


@pytest.mark.parametrize("name", STDLIB)
def test_python_definitions_use_the_canonical_hash(name: str) -> None:
    ours, xml = _pair(name)
    assert ours.hash() == canonical_hash(ours.definition())
    assert ours.hash() != xml.hash()
    assert ours.__module__.startswith("fawkes.interfaces.")


def test_registry_resolves_standard_types() -> None:
    from fawkes.interfaces import TestInterface

    assert registry.get("TestInterface") is TestInterface
    assert set(REQUIRED) <= set(registry.names())
    for name in STDLIB:
        assert registry.get(name) is getattr(fawkes.interfaces, name)


@needs_interfaces
def test_xml_paths_take_precedence_over_the_library() -> None:
    registry.add_path(CORPUS)
    from_path = registry.get("TestInterface")
    assert from_path is not fawkes.interfaces.TestInterface
    assert from_path.hash_printable() == "E4E201A9C8878D3DA3ABC9CDF30F5A33"


def test_each_module_defines_exactly_its_class() -> None:
    for path in sorted(PACKAGE.glob("*.py")):
        if path.name == "__init__.py":
            continue
        module = importlib.import_module(f"fawkes.interfaces.{path.stem}")
        assert len(module.__all__) == 1
        cls = getattr(module, module.__all__[0])
        assert getattr(fawkes.interfaces, cls.__name__) is cls


def _tool(name: str) -> str:
    exe = Path(sys.executable).with_name(name)
    assert exe.exists(), f"{name} is not installed next to {sys.executable}"
    return str(exe)


@pytest.mark.multiprocess
def test_library_is_ruff_and_mypy_strict_clean(tmp_path: Path) -> None:
    ruff = subprocess.run(
        [_tool("ruff"), "check", str(PACKAGE)], capture_output=True, text=True, cwd=REPO
    )
    assert ruff.returncode == 0, ruff.stdout
    fmt = subprocess.run(
        [_tool("ruff"), "format", "--check", str(PACKAGE)], capture_output=True, text=True, cwd=REPO
    )
    assert fmt.returncode == 0, fmt.stdout
    mypy = subprocess.run(
        [_tool("mypy"), "--strict", "--cache-dir", str(tmp_path / "cache"), str(PACKAGE)],
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    assert mypy.returncode == 0, mypy.stdout
