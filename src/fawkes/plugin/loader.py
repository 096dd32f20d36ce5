"""Finding plugin classes: registered ones, entry points, and plugin directories.

Sources, in lookup order: classes given to ``PluginManager.register``; Python files or
packages ``<name>.py`` / ``<name>/__init__.py`` in the directories of ``/fawkes/plugins/paths``;
entry points of the group ``fawkes.plugins`` (name = plugin name, value = module:Class or a
module exposing ``PLUGIN``/one ``Plugin`` subclass); and the bundled plugins
``fawkes.plugins.<name>``. A module that fails to import gives ``PluginLoadError`` with the
traceback.

A plugin name is a dotted Python identifier (``[A-Za-z_][A-Za-z0-9_]*``, parts joined by
``.``, at most :data:`MAX_PLUGIN_NAME_LENGTH` characters; SPEC §24), so a name can never be a
path: ``a.b`` is ``<dir>/a/b.py`` (or ``<dir>/a/b/__init__.py``) inside a plugin directory, the
entry point ``a.b``, or the bundled ``fawkes.plugins.a.b``. :func:`check_plugin_name` is the one
check every channel passes (the loader and the plugin manager call it); anything else is
``PluginNotFoundError`` naming the rule, before any file is looked at.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import logging
import sys
import traceback
from importlib import metadata
from pathlib import Path
from types import ModuleType

from fawkes._entry_points import entry_points
from fawkes._names import MAX_PLUGIN_NAME_LENGTH, PLUGIN_NAME_RULE, is_plugin_name
from fawkes.errors import PluginLoadError, PluginNotFoundError
from fawkes.plugin.plugin import Plugin

__all__ = [
    "MAX_PLUGIN_NAME_LENGTH",
    "PLUGIN_NAME_RULE",
    "PluginLoader",
    "check_plugin_name",
    "is_plugin_name",
    "plugin_class_of",
]

_log = logging.getLogger("fawkes.plugin")

ENTRY_POINT_GROUP = "fawkes.plugins"


def _plugin_entry_points() -> tuple[metadata.EntryPoint, ...]:
    """The entry points of :data:`ENTRY_POINT_GROUP`, from the process's shared scan (at
    most :data:`fawkes._entry_points.CACHE_S` old, of the same ``sys.path``)."""
    return entry_points(ENTRY_POINT_GROUP)


BUNDLED_PACKAGE = "fawkes.plugins"


def check_plugin_name(name: object) -> str:
    """Return ``name`` if it is a valid plugin name.

    This is the one check of plugin names; every channel (API, control socket, Zenoh remote
    control, fawkesnet, web view) reaches it through the plugin manager before anything is
    imported.

    Raises:
        PluginNotFoundError: Naming the rule, if ``name`` is not a dotted Python identifier.
    """
    if not is_plugin_name(name):
        shown = name[:80] + "..." if isinstance(name, str) and len(name) > 80 else name
        raise PluginNotFoundError(
            f"invalid plugin name {shown!r}: {PLUGIN_NAME_RULE}",
            plugin=name if isinstance(name, str) else None,
        )
    assert isinstance(name, str)
    return name


def _module_name(name: str) -> str:
    """The ``sys.modules`` name of a plugin loaded from a plugin directory.

    Dotted names use ``-`` (never part of an identifier), so no two plugin names share a
    module and the module is no submodule of another.
    """
    return "fawkes_plugin_" + name.replace(".", "-")


def plugin_class_of(module: ModuleType, name: str) -> type[Plugin]:
    """The plugin class a module provides: ``PLUGIN``, or its one ``Plugin`` subclass.

    Raises:
        PluginLoadError: If the module has no (or more than one) plugin class.
    """
    explicit = getattr(module, "PLUGIN", None)
    if isinstance(explicit, type) and issubclass(explicit, Plugin):
        return explicit
    found = [
        obj
        for obj in vars(module).values()
        if inspect.isclass(obj)
        and issubclass(obj, Plugin)
        and obj is not Plugin
        and obj.__module__ == module.__name__
    ]
    if len(found) != 1:
        raise PluginLoadError(
            f"plugin {name!r}: module {module.__name__} defines {len(found)} Plugin classes; "
            "set PLUGIN = <the class>",
            plugin=name,
        )
    return found[0]


def _submodules(modname: str) -> list[str]:
    """The imported submodules of ``modname`` (a plugin package's own modules)."""
    return [m for m in list(sys.modules) if m.startswith(modname + ".")]


def _forget_bytecode(modules: list[ModuleType]) -> None:
    """Delete the cached bytecode of the modules' source files before a re-import.

    The ``.pyc`` check compares the source's mtime in whole seconds and its size, so an edit
    within the same second that keeps the size would otherwise re-import the old code.
    """
    for module in modules:
        source = getattr(module, "__file__", None)
        if not source or not source.endswith(".py"):
            continue
        try:
            Path(importlib.util.cache_from_source(source)).unlink(missing_ok=True)
        except (OSError, ValueError, NotImplementedError):
            pass


class PluginLoader:
    """Resolves plugin names to classes and remembers which modules each came from."""

    def __init__(self) -> None:
        self._registered: dict[str, type[Plugin]] = {}
        self.paths: list[Path] = []
        self._modules: dict[str, list[str]] = {}

    def register(self, name: str, cls: type[Plugin]) -> None:
        """Make ``cls`` loadable as ``name``.

        Raises:
            PluginNotFoundError: If ``name`` is not a valid plugin name.
            TypeError: If ``cls`` is not a ``Plugin`` subclass.
        """
        check_plugin_name(name)
        if not (isinstance(cls, type) and issubclass(cls, Plugin)):
            raise TypeError(f"register({name!r}, ...): expected a Plugin subclass, got {cls!r}")
        self._registered[name] = cls

    def unregister(self, name: str) -> None:
        """Forget a registered class."""
        self._registered.pop(name, None)

    def registered(self, name: str) -> type[Plugin] | None:
        """The class registered as ``name`` (None if ``name`` is found by other means)."""
        return self._registered.get(name)

    def modules_of(self, name: str) -> list[str]:
        """The module names the plugin was imported from (for reloading and watching).

        For a registered class this is its module, if that module can be re-imported.
        """
        if name in self._registered:
            modname = self._registered[name].__module__
            module = sys.modules.get(modname)
            if module is None or getattr(module, "__spec__", None) is None:
                return []
            return [modname]
        return list(self._modules.get(name, []))

    def source_files(self, name: str) -> list[Path]:
        """The source files of the plugin's modules (for watching)."""
        files: list[Path] = []
        for mod in self.modules_of(name):
            m = sys.modules.get(mod)
            f = getattr(m, "__file__", None)
            if f:
                files.append(Path(f))
        return files

    def names(self) -> list[str]:
        """Every plugin name this loader can find (without importing anything)."""
        found = set(self._registered)
        for d in self.paths:
            if d.is_dir():
                for p in d.iterdir():
                    if p.suffix == ".py" and p.stem != "__init__":
                        found.add(p.stem)
                    elif p.is_dir() and (p / "__init__.py").exists():
                        found.add(p.name)
        try:
            found.update(ep.name for ep in _plugin_entry_points())
        except Exception:  # noqa: BLE001 - broken metadata must not break listing  # pragma: no cover
            _log.warning("plugin entry points unreadable (listing the others)", exc_info=True)
        bundled = importlib.util.find_spec(BUNDLED_PACKAGE)
        if bundled is not None and bundled.submodule_search_locations:
            for loc in bundled.submodule_search_locations:
                for p in Path(loc).iterdir():
                    if p.is_dir() and (p / "__init__.py").exists() and not p.name.startswith("_"):
                        found.add(p.name)
        # a file such as "my-plugin.py" cannot be loaded by name, so it is not listed
        return sorted(n for n in found if is_plugin_name(n))

    def find(self, name: str, reload: bool = False) -> type[Plugin]:
        """The plugin class of ``name``.

        Args:
            name: The plugin name.
            reload: Re-import the plugin's modules (for ``PluginManager.reload``).

        Raises:
            PluginNotFoundError: If ``name`` is not a valid plugin name, or no source knows it.
            PluginLoadError: If its module fails to import (with the traceback).
        """
        check_plugin_name(name)
        if name in self._registered:
            return self._reload_registered(name) if reload else self._registered[name]
        if reload and name in self._modules:
            return self._reimport(name)
        parts = name.split(".")
        for d in self.paths:
            base = d.joinpath(*parts)
            for candidate in (base.with_name(parts[-1] + ".py"), base / "__init__.py"):
                if candidate.is_file():
                    return self._from_file(name, candidate)
        for ep in _plugin_entry_points():
            if ep.name == name:
                return self._from_entry_point(name, ep)
        modname = f"{BUNDLED_PACKAGE}.{name}"
        if importlib.util.find_spec(BUNDLED_PACKAGE) is not None:
            try:
                spec = importlib.util.find_spec(modname)
            except (ImportError, ValueError):
                spec = None
            if spec is not None:
                module = self._import(name, modname)
                return plugin_class_of(module, name)
        raise PluginNotFoundError(
            f"unknown plugin {name!r} (not registered, not in the plugin paths, no entry point "
            f"in group {ENTRY_POINT_GROUP!r}, not bundled)",
            plugin=name,
        )

    def _import(self, name: str, modname: str) -> ModuleType:
        try:
            module = importlib.import_module(modname)
        except (Exception, SystemExit) as e:  # sys.exit() at import too
            raise PluginLoadError(
                f"plugin {name!r}: importing {modname} failed: {type(e).__name__}: {e}\n"
                f"{traceback.format_exc()}",
                plugin=name,
            ) from e
        self._modules[name] = [modname, *_submodules(modname)]
        return module

    def _from_file(self, name: str, path: Path) -> type[Plugin]:
        modname = _module_name(name)
        current = sys.modules.get(modname)
        current_file = getattr(current, "__file__", None)
        if current is not None and current_file and Path(current_file) == path:
            # imported before (a listing, an earlier load): reuse it; reload() re-imports
            self._modules[name] = [modname, *_submodules(modname)]
            return plugin_class_of(current, name)
        spec = importlib.util.spec_from_file_location(
            modname,
            path,
            submodule_search_locations=[str(path.parent)] if path.name == "__init__.py" else None,
        )
        if spec is None or spec.loader is None:
            raise PluginLoadError(f"plugin {name!r}: cannot import {path}", plugin=name)
        module = importlib.util.module_from_spec(spec)
        sys.modules[modname] = module
        try:
            spec.loader.exec_module(module)
        except (Exception, SystemExit) as e:  # sys.exit() at import too
            for m in [modname, *_submodules(modname)]:
                sys.modules.pop(m, None)
            raise PluginLoadError(
                f"plugin {name!r}: importing {path} failed: {type(e).__name__}: {e}\n"
                f"{traceback.format_exc()}",
                plugin=name,
            ) from e
        self._modules[name] = [modname, *_submodules(modname)]
        return plugin_class_of(module, name)

    def _from_entry_point(self, name: str, ep: metadata.EntryPoint) -> type[Plugin]:
        try:
            obj = ep.load()
        except (Exception, SystemExit) as e:  # sys.exit() at import too
            raise PluginLoadError(
                f"plugin {name!r}: loading entry point {ep.value} failed: "
                f"{type(e).__name__}: {e}\n{traceback.format_exc()}",
                plugin=name,
            ) from e
        self._modules[name] = [ep.module, *_submodules(ep.module)]
        if isinstance(obj, ModuleType):
            return plugin_class_of(obj, name)
        if isinstance(obj, type) and issubclass(obj, Plugin):
            return obj
        raise PluginLoadError(
            f"plugin {name!r}: entry point {ep.value} is not a Plugin class", plugin=name
        )

    def _reload_registered(self, name: str) -> type[Plugin]:
        cls = self._registered[name]
        module = sys.modules.get(cls.__module__)
        if module is None or getattr(module, "__spec__", None) is None:
            return cls
        _forget_bytecode([module])
        try:
            module = importlib.reload(module)
        except (Exception, SystemExit) as e:  # sys.exit() at import too
            raise PluginLoadError(
                f"plugin {name!r}: re-importing {cls.__module__} failed: "
                f"{type(e).__name__}: {e}\n{traceback.format_exc()}",
                plugin=name,
            ) from e
        new = getattr(module, cls.__name__, None)
        if isinstance(new, type) and issubclass(new, Plugin):
            self._registered[name] = new
            return new
        return cls

    def _reimport(self, name: str) -> type[Plugin]:
        mods = self._modules.get(name, [])
        _forget_bytecode([m for m in (sys.modules.get(mod) for mod in mods) if m is not None])
        for mod in reversed(mods):
            sys.modules.pop(mod, None)
        importlib.invalidate_caches()
        self._modules.pop(name, None)
        return self.find(name)
