"""The interface type registry: finding an interface class by its type name.

Lookup order of :func:`get`: classes given to :func:`register`, then XML files found in the
directories given to :func:`add_path`, then the standard library :mod:`fawkes.interfaces`.
Registering XML directories therefore lets a robot use the exact XML files of its C++ Fawkes
peers (same hashes) instead of the bundled Python definitions.

The module-level functions work on the process-wide registry (:func:`default`): what a
plugin module registers at import time, and the paths that code outside any application
adds (``fawkes iface --path``). Each ``Application`` has its own :class:`InterfaceRegistry`
layered over it, holding the XML directories of its config key ``/fawkes/interfaces/paths``;
its blackboard resolves type names there (``BlackBoard.interface_types``). So two
applications in one process with different XML directories each see their own definition of
a type, and neither changes what the module-level functions answer.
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

__all__ = [
    "InterfaceRegistry",
    "add_path",
    "default",
    "get",
    "names",
    "paths",
    "register",
    "resolve",
    "unregister",
]


def _stdlib_class(name: str) -> type[Interface] | None:
    """The class of the standard library :mod:`fawkes.interfaces` named ``name``, or None."""
    try:
        stdlib = importlib.import_module("fawkes.interfaces")
    except ImportError:  # pragma: no cover - the standard library is part of the package
        return None
    found = getattr(stdlib, name, None)
    from fawkes.interface.interface import Interface

    if isinstance(found, type) and issubclass(found, Interface) and found.type_name() == name:
        return found
    return None


def _stdlib_names() -> set[str]:
    try:
        stdlib = importlib.import_module("fawkes.interfaces")
    except ImportError:  # pragma: no cover
        return set()
    return {n for n in getattr(stdlib, "__all__", []) if n.endswith("Interface")}


class InterfaceRegistry:
    """A table of interface types by name: registered classes, then XML directories.

    With a ``parent``, this registry is a layer over it: a lookup asks the registered classes
    of this layer, then those of the parent, then this layer's XML directories, then the
    parent's, and last the standard library. A class registered in Python therefore wins over
    XML, as in one registry, and this layer's XML directories win over the parent's. Adding to
    a layer never changes its parent.

    Args:
        parent: The registry below this one (an Application passes :func:`default`), or None
            for a registry of its own over the standard library only.
    """

    def __init__(self, parent: InterfaceRegistry | None = None) -> None:
        self.parent = parent
        self._lock = threading.RLock()
        self._registered: dict[str, type[Interface]] = {}
        self._from_paths: dict[str, type[Interface]] = {}
        self._paths: list[Path] = []

    def register(self, cls: type[Interface], replace: bool = False) -> type[Interface]:
        """Register ``cls`` under its type name in this layer; returns ``cls``.

        Raises:
            TypeError: If ``cls`` is not an ``Interface`` subclass.
            ValueError: If another class has that name in this layer already and ``replace``
                is False.
        """
        from fawkes.interface.interface import Interface

        if not (isinstance(cls, type) and issubclass(cls, Interface)):
            raise TypeError(f"register() expects an Interface subclass, got {cls!r}")
        name = cls.type_name()
        with self._lock:
            old = self._registered.get(name)
            if old is not None and old is not cls and not replace:
                raise ValueError(
                    f"interface type {name} is registered already (hash "
                    f"{old.hash_printable()}); pass replace=True to replace it"
                )
            self._registered[name] = cls
        return cls

    def unregister(self, name: str) -> None:
        """Forget the class registered under ``name`` in this layer (no-op if none)."""
        with self._lock:
            self._registered.pop(name, None)

    def add_path(self, directory: str | os.PathLike[str]) -> list[str]:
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
        with self._lock:
            if d not in self._paths:
                self._paths.append(d)
            self._from_paths.update(loaded)
        return sorted(loaded)

    def paths(self) -> list[Path]:
        """The XML directories of this layer, then those of the layers below."""
        with self._lock:
            own = list(self._paths)
        below = self.parent.paths() if self.parent is not None else []
        return own + [p for p in below if p not in own]

    def _registered_class(self, name: str) -> type[Interface] | None:
        with self._lock:
            cls = self._registered.get(name)
        if cls is None and self.parent is not None:
            return self.parent._registered_class(name)
        return cls

    def _path_class(self, name: str) -> type[Interface] | None:
        with self._lock:
            cls = self._from_paths.get(name)
        if cls is None and self.parent is not None:
            return self.parent._path_class(name)
        return cls

    def resolve(self, name: str) -> type[Interface] | None:
        """The class for ``name``, or None if no source knows it."""
        return self._registered_class(name) or self._path_class(name) or _stdlib_class(name)

    def get(self, name: str) -> type[Interface]:
        """The class for the type ``name``.

        Raises:
            TypeError: If ``name`` is not a string.
            InterfaceNotFoundError: If no registered class, XML path or the standard library
                knows the name.
        """
        if not isinstance(name, str):
            raise TypeError(f"interface type name must be a str, got {name!r}")
        cls = self.resolve(name)
        if cls is None:
            raise InterfaceNotFoundError(
                f"unknown interface type {name!r} (not registered, not in the interface paths "
                "and not in fawkes.interfaces)",
                type_name=name,
            )
        return cls

    def _own_names(self) -> set[str]:
        with self._lock:
            own = set(self._registered) | set(self._from_paths)
        if self.parent is not None:
            own |= self.parent._own_names()
        return own

    def names(self) -> list[str]:
        """Every type name known: registered, from XML paths (all layers), standard library."""
        return sorted(self._own_names() | _stdlib_names())

    def __repr__(self) -> str:
        layer = "process-wide" if self is _default else "layer"
        return f"<InterfaceRegistry {layer}, {len(self._own_names())} types besides the stdlib>"


_default = InterfaceRegistry()
# The process-wide tables, by their historic names (the test suite saves and restores them).
_lock = _default._lock
_registered = _default._registered
_from_paths = _default._from_paths
_paths = _default._paths


def default() -> InterfaceRegistry:
    """The process-wide registry that the module-level functions use."""
    return _default


def register(cls: type[Interface], replace: bool = False) -> type[Interface]:
    """Register ``cls`` under its type name; returns ``cls`` (usable as a decorator).

    Raises:
        ValueError: If another class has that name already and ``replace`` is False.
    """
    return _default.register(cls, replace)


def unregister(name: str) -> None:
    """Forget the class registered under ``name`` (a no-op if there is none)."""
    _default.unregister(name)


def add_path(directory: str | os.PathLike[str]) -> list[str]:
    """Load every ``*.xml`` interface file of ``directory``; returns the type names found.

    Raises:
        NotADirectoryError: If ``directory`` is not a directory.
        InterfaceDefinitionError: If a file in it is invalid (nothing is added then).
    """
    return _default.add_path(directory)


def paths() -> list[Path]:
    """The directories added with :func:`add_path`."""
    return _default.paths()


def resolve(name: str) -> type[Interface] | None:
    """The class for ``name``, or None if no source knows it."""
    return _default.resolve(name)


def get(name: str) -> type[Interface]:
    """The class registered for the type ``name``.

    Raises:
        InterfaceNotFoundError: If no registered class, XML path or the standard library
            knows the name.
    """
    return _default.get(name)


def names() -> list[str]:
    """Every type name known: registered, from XML paths, and the standard library."""
    return _default.names()


def _reset_for_tests() -> None:
    """Drop every registration and path (test isolation)."""
    with _lock:
        _registered.clear()
        _from_paths.clear()
        _paths.clear()
