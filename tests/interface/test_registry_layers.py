"""``InterfaceRegistry`` layers: an application's types over the process-wide registry."""

from __future__ import annotations

from pathlib import Path

import pytest

from fawkes import interfaces
from fawkes.errors import InterfaceNotFoundError
from fawkes.interface import load_xml, registry
from fawkes.interface.registry import InterfaceRegistry


def probe_xml(name: str, field_type: str) -> bytes:
    return (
        f'<interface name="{name}"><data><comment>c</comment>'
        f'<field type="{field_type}" name="value">v</field></data></interface>'
    ).encode()


def _dir(root: Path, sub: str, name: str, field_type: str) -> Path:
    d = root / sub
    d.mkdir()
    (d / f"{name}.xml").write_bytes(probe_xml(name, field_type))
    return d


def test_a_layer_sees_its_paths_and_leaves_its_parent_alone(tmp_path: Path) -> None:
    layer = InterfaceRegistry(parent=registry.default())
    d = _dir(tmp_path, "a", "LayerOnlyInterface", "int32")
    assert layer.add_path(d) == ["LayerOnlyInterface"]
    assert layer.get("LayerOnlyInterface").fields()[0].type == "int32"
    assert "LayerOnlyInterface" in layer.names()
    assert d in layer.paths()
    assert registry.resolve("LayerOnlyInterface") is None
    assert "LayerOnlyInterface" not in registry.names()
    assert d not in registry.paths()
    with pytest.raises(InterfaceNotFoundError, match="LayerOnlyInterface"):
        registry.get("LayerOnlyInterface")


def test_lookup_order_registered_then_paths_layer_before_parent(tmp_path: Path) -> None:
    parent = InterfaceRegistry()
    layer = InterfaceRegistry(parent=parent)
    parent.add_path(_dir(tmp_path, "p", "OrderInterface", "bool"))
    assert layer.get("OrderInterface").fields()[0].type == "bool"  # the parent's path
    layer.add_path(_dir(tmp_path, "l", "OrderInterface", "uint8"))
    assert layer.get("OrderInterface").fields()[0].type == "uint8"  # own path first
    assert parent.get("OrderInterface").fields()[0].type == "bool"
    mine = load_xml(probe_xml("OrderInterface", "double"))
    parent.register(mine)
    assert layer.get("OrderInterface") is mine  # a registered class wins over XML, as before
    layer.unregister("OrderInterface")  # not registered in the layer: no-op
    assert layer.get("OrderInterface") is mine
    # the standard library is the last source of every layer
    assert layer.get("Position3DInterface") is interfaces.Position3DInterface
    assert "Position3DInterface" in layer.names()


def test_two_applications_each_see_their_own_definition(tmp_path: Path) -> None:
    from fawkes.app import Application
    from fawkes.config import Configuration

    apps = []
    for sub, field_type in (("one", "int32"), ("two", "bool")):
        d = _dir(tmp_path, sub, "SameNameInterface", field_type)
        config = Configuration()
        config.set_value("/fawkes/logging/targets", ["cache"])
        config.set_value("/fawkes/interfaces/paths", [str(d)])
        apps.append(Application(config))
    one, two = apps
    try:
        for app, field_type in ((one, "int32"), (two, "bool")):
            cls = app.interface_types.get("SameNameInterface")
            assert cls.fields()[0].type == field_type
            iface = app.blackboard.open_for_writing("SameNameInterface", "x")
            assert type(iface).fields()[0].type == field_type
            (info,) = app.blackboard.list("SameNameInterface", "x")
            assert info.hash == cls.hash()
            app.blackboard.close(iface)
            # a thread's blackboard view resolves with its application's types too
            assert app.blackboard.with_owner("t").interface_types is app.interface_types
        assert (
            one.interface_types.get("SameNameInterface").hash()
            != two.interface_types.get("SameNameInterface").hash()
        )
        # code outside the applications sees neither
        assert registry.resolve("SameNameInterface") is None
    finally:
        one.stop()
        two.stop()
