"""The interface type registry (SPEC §2.1): register, replace, add_path, lookup."""

from __future__ import annotations

import hashlib
from collections.abc import Iterator
from pathlib import Path

import pytest

from fawkes.errors import InterfaceDefinitionError, InterfaceNotFoundError
from fawkes.interface import Interface, field, load_xml, registry

from ._support import corpus_file


def probe_xml(name: str, field_type: str = "int32") -> bytes:
    return (
        f'<interface name="{name}"><data><comment>c</comment>'
        f'<field type="{field_type}" name="value">v</field></data></interface>'
    ).encode()


@pytest.fixture(autouse=True)
def clean_registry() -> Iterator[None]:
    """An empty registry for the test; what was registered before comes back afterwards."""
    saved = (dict(registry._registered), dict(registry._from_paths), list(registry._paths))
    registry._reset_for_tests()
    yield
    registry._reset_for_tests()
    registry._registered.update(saved[0])
    registry._from_paths.update(saved[1])
    registry._paths.extend(saved[2])


def test_register_and_get() -> None:
    cls = load_xml(probe_xml("RegProbeInterface"))
    assert registry.register(cls) is cls
    assert registry.get("RegProbeInterface") is cls
    assert registry.resolve("RegProbeInterface") is cls
    assert "RegProbeInterface" in registry.names()
    assert registry.register(cls) is cls  # the same class again is fine


def test_register_as_decorator() -> None:
    @registry.register
    class RegDecoratedInterface(Interface):
        value: int = field("int32", "v")

    assert registry.get("RegDecoratedInterface") is RegDecoratedInterface


def test_register_other_class_under_taken_name() -> None:
    first = load_xml(probe_xml("RegProbeInterface"))
    second = load_xml(probe_xml("RegProbeInterface", "int64"))
    registry.register(first)
    with pytest.raises(ValueError, match=r"RegProbeInterface is registered already.*replace=True"):
        registry.register(second)
    assert registry.get("RegProbeInterface") is first
    assert registry.register(second, replace=True) is second
    assert registry.get("RegProbeInterface") is second


def test_register_rejects_non_interfaces() -> None:
    for bad in (object, 5, "RegProbeInterface", int):
        with pytest.raises(TypeError, match="Interface subclass"):
            registry.register(bad)  # type: ignore[arg-type]


def test_unknown_type_name() -> None:
    with pytest.raises(InterfaceNotFoundError) as info:
        registry.get("NoSuchRegistryProbeInterface")
    assert info.value.type_name == "NoSuchRegistryProbeInterface"
    assert "NoSuchRegistryProbeInterface" in str(info.value)
    assert registry.resolve("NoSuchRegistryProbeInterface") is None
    with pytest.raises(TypeError):
        registry.get(5)  # type: ignore[arg-type]


def test_unregister() -> None:
    cls = load_xml(probe_xml("RegProbeInterface"))
    registry.register(cls)
    registry.unregister("RegProbeInterface")
    with pytest.raises(InterfaceNotFoundError):
        registry.get("RegProbeInterface")
    registry.unregister("RegProbeInterface")  # a no-op now


def test_load_xml_gives_distinct_unregistered_classes() -> None:
    raw = probe_xml("RegProbeInterface")
    a, b = load_xml(raw), load_xml(raw)
    assert a is not b
    assert a.hash() == b.hash() == hashlib.md5(raw).digest()
    assert a.fields() == b.fields()
    assert a().to_bytes() == b().to_bytes()
    with pytest.raises(InterfaceNotFoundError):
        registry.get("RegProbeInterface")
    path = corpus_file("TestInterface")
    c, d = load_xml(path), load_xml(path)
    assert c is not d and c.hash() == d.hash()
    assert c.SetTestIntMessage is not d.SetTestIntMessage  # type: ignore[attr-defined]


def test_two_versions_coexist() -> None:
    v1 = load_xml(probe_xml("RegProbeInterface"))
    v2 = load_xml(probe_xml("RegProbeInterface", "double"))
    assert v1.type_name() == v2.type_name()
    assert v1.hash() != v2.hash()
    assert v1.fields()[0].type == "int32" and v2.fields()[0].type == "double"


def test_add_path(tmp_path: Path) -> None:
    (tmp_path / "RegOneInterface.xml").write_bytes(probe_xml("RegOneInterface"))
    (tmp_path / "RegTwoInterface.xml").write_bytes(probe_xml("RegTwoInterface", "bool"))
    test_xml = corpus_file("TestInterface").read_bytes()
    (tmp_path / "TestInterface.xml").write_bytes(test_xml)
    (tmp_path / "notes.txt").write_text("not an interface")
    assert registry.add_path(tmp_path) == ["RegOneInterface", "RegTwoInterface", "TestInterface"]
    assert registry.paths() == [tmp_path]
    one = registry.get("RegOneInterface")
    assert one.fields()[0].type == "int32"
    assert registry.get("RegTwoInterface").fields()[0].type == "bool"
    # an XML path wins over the bundled standard library: the C++ peer's exact hash
    assert registry.get("TestInterface").hash() == hashlib.md5(test_xml).digest()
    assert {"RegOneInterface", "RegTwoInterface", "TestInterface"} <= set(registry.names())
    # adding the same directory again keeps one entry
    registry.add_path(str(tmp_path))
    assert registry.paths() == [tmp_path]


def test_registered_class_wins_over_path(tmp_path: Path) -> None:
    (tmp_path / "RegOneInterface.xml").write_bytes(probe_xml("RegOneInterface"))
    registry.add_path(tmp_path)
    mine = load_xml(probe_xml("RegOneInterface", "uint8"))
    registry.register(mine)
    assert registry.get("RegOneInterface") is mine
    registry.unregister("RegOneInterface")
    assert registry.get("RegOneInterface") is not mine
    assert registry.get("RegOneInterface").fields()[0].type == "int32"


def test_add_path_with_invalid_file_adds_nothing(tmp_path: Path) -> None:
    (tmp_path / "AGoodInterface.xml").write_bytes(probe_xml("AGoodInterface"))
    bad = tmp_path / "BadInterface.xml"
    bad.write_bytes(probe_xml("BadInterface", "int33"))
    with pytest.raises(InterfaceDefinitionError) as info:
        registry.add_path(tmp_path)
    assert info.value.source == str(bad)
    assert registry.paths() == []
    with pytest.raises(InterfaceNotFoundError):
        registry.get("AGoodInterface")


def test_add_path_needs_a_directory(tmp_path: Path) -> None:
    with pytest.raises(NotADirectoryError):
        registry.add_path(tmp_path / "missing")
    f = tmp_path / "file.xml"
    f.write_bytes(probe_xml("RegOneInterface"))
    with pytest.raises(NotADirectoryError):
        registry.add_path(f)


def test_reset_for_tests_forgets_everything(tmp_path: Path) -> None:
    (tmp_path / "RegOneInterface.xml").write_bytes(probe_xml("RegOneInterface"))
    registry.add_path(tmp_path)
    registry.register(load_xml(probe_xml("RegProbeInterface")))
    registry._reset_for_tests()
    assert registry.paths() == []
    for name in ("RegOneInterface", "RegProbeInterface"):
        with pytest.raises(InterfaceNotFoundError):
            registry.get(name)
