"""The interface type registry: finding an interface class by its type name.

Lookup order of :func:`get`: classes given to :func:`register`, then XML files found in the
directories given to :func:`add_path` (or the config key ``/fawkes/interfaces/paths``), then
the standard library :mod:`fawkes.interfaces`. Registering XML directories therefore lets a
robot use the exact XML files of its C++ Fawkes peers (same hashes) instead of the bundled
Python definitions.

The registry is a table of *types*, like Python's module table; it holds no blackboard or
application state, so two applications in one process share it harmlessly.
"""

from __future__ import annotations

import importlib
import os
import threading
from pathlib import Path
from typing import TYPE_CHECKING

from fawkes.errors import InterfaceNotFoundError

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface

__all__ = ["add_path", "get", "names", "paths", "register", "resolve", "unregister"]

_lock = threading.RLock()
_registered: dict[str, type[Interface]] = {}
_from_paths: dict[str, type[Interface]] = {}
_paths: list[Path] = []


def register(cls: type[Interface], replace: bool = False) -> type[Interface]:
    """Register ``cls`` under its type name; returns ``cls`` (usable as a decorator).

    Raises:
        ValueError: If another class has that name already and ``replace`` is False.
    """
    from fawkes.interface.interface import Interface

    if not (isinstance(cls, type) and issubclass(cls, Interface)):
        raise TypeError(f"register() expects an Interface subclass, got {cls!r}")
    name = cls.type_name()
    with _lock:
        old = _registered.get(name)
        if old is not None and old is not cls and not replace:
            raise ValueError(
                f"interface type {name} is registered already (hash {old.hash_printable()}); "
                "pass replace=True to replace it"
            )
        _registered[name] = cls
    return cls


def unregister(name: str) -> None:
    """Forget the class registered under ``name`` (a no-op if there is none)."""
    with _lock:
        _registered.pop(name, None)


def add_path(directory: str | os.PathLike[str]) -> list[str]:
    """Load every ``*.xml`` interface file of ``directory``; returns the type names found.

    Raises:
        NotADirectoryError: If ``directory`` is not a directory.
        InterfaceDefinitionError: If a file in it is invalid (nothing is added then).
    """
    from fawkes.interface.xml_loader import load_xml

    d = Path(directory)
    if not d.is_dir():
        raise NotADirectoryError(f"interface path {str(d)!r} is not a directory")
    loaded: dict[str, type[Interface]] = {}
    for f in sorted(d.glob("*.xml")):
        cls = load_xml(f)
        loaded[cls.type_name()] = cls
    with _lock:
        if d not in _paths:
            _paths.append(d)
        _from_paths.update(loaded)
    return sorted(loaded)


def paths() -> list[Path]:
    """The directories added with :func:`add_path`."""
    with _lock:
        return list(_paths)


def resolve(name: str) -> type[Interface] | None:
    """The class for ``name``, or None if no source knows it."""
    with _lock:
        cls = _registered.get(name) or _from_paths.get(name)
    if cls is not None:
        return cls
    try:
        stdlib = importlib.import_module("fawkes.interfaces")
    except ImportError:  # pragma: no cover - the standard library is part of the package
        return None
    found = getattr(stdlib, name, None)
    from fawkes.interface.interface import Interface

    if isinstance(found, type) and issubclass(found, Interface) and found.type_name() == name:
        return found
    return None


def get(name: str) -> type[Interface]:
    """The class registered for the type ``name``.

    Raises:
        InterfaceNotFoundError: If no registered class, XML path or the standard library
            knows the name.
    """
    if not isinstance(name, str):
        raise TypeError(f"interface type name must be a str, got {name!r}")
    cls = resolve(name)
    if cls is None:
        raise InterfaceNotFoundError(
            f"unknown interface type {name!r} (not registered, not in the interface paths "
            "and not in fawkes.interfaces)",
            type_name=name,
        )
    return cls


def names() -> list[str]:
    """Every type name known: registered, from XML paths, and the standard library."""
    try:
        stdlib = importlib.import_module("fawkes.interfaces")
        std = list(getattr(stdlib, "__all__", []))
    except ImportError:  # pragma: no cover
        std = []
    with _lock:
        return sorted(
            set(_registered) | set(_from_paths) | {n for n in std if n.endswith("Interface")}
        )


def _reset_for_tests() -> None:
    """Drop every registration and path (test isolation)."""
    with _lock:
        _registered.clear()
        _from_paths.clear()
        _paths.clear()
