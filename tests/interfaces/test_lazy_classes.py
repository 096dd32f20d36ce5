"""The standard interface classes are built at their first use (PEP 562), and every way of
reaching one (attribute, ``from ... import``, the registry by name, ``dir()``, ``import *``)
still finds it."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

import fawkes.interfaces as std
from fawkes.interface import Interface, registry


def test_importing_the_package_builds_no_class_and_a_use_builds_only_that_one() -> None:
    code = textwrap.dedent(
        """
        import sys
        import fawkes.interfaces
        built = lambda: sorted(m for m in sys.modules if m.startswith("fawkes.interfaces."))
        assert built() == [], built()
        from fawkes.interfaces import MotorInterface
        assert built() == ["fawkes.interfaces.motor"], built()
        from fawkes.interface import registry
        assert registry.get("NavPathInterface").type_name() == "NavPathInterface"
        assert built() == ["fawkes.interfaces.motor", "fawkes.interfaces.nav_path"], built()
        """
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


def test_every_name_resolves_to_its_class() -> None:
    assert len(std.__all__) == 28
    for name in std.__all__:
        cls = getattr(std, name)
        assert isinstance(cls, type) and issubclass(cls, Interface)
        assert cls.type_name() == name
        assert registry.get(name) is cls
        assert name in dir(std)
    namespace: dict[str, object] = {}
    exec("from fawkes.interfaces import *", namespace)
    assert {n for n in namespace if n != "__builtins__"} == set(std.__all__)


def test_an_unknown_name_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="NoSuchInterface"):
        std.NoSuchInterface  # noqa: B018
    with pytest.raises(ImportError):
        exec("from fawkes.interfaces import NoSuchInterface", {})
