"""``PluginManager``: loading and unloading plugins at run time.

Loading is atomic per plugin: its threads are initialised in list order; if one fails,
every thread of the plugin initialised so far is finalised again, none is started, and
``PluginLoadError`` names the thread and the cause. Unloading asks every thread first
(``prepare_finalize_user()`` and the aspects); one refusal keeps the whole plugin loaded
(``PluginUnloadError`` names who refused). Dependencies (``Plugin.depends``) are loaded first,
and a plugin others depend on cannot be unloaded. Meta plugins (config
``/fawkes/meta_plugins/<name>`` = ``"a,b"`` or a list) load their members in order. All
changes happen between main-loop iterations.
"""

from __future__ import annotations

import functools
import logging
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from fawkes.core.thread import Thread
from fawkes.errors import (
    CannotFinalizeThreadError,
    CannotInitializeThreadError,
    PluginError,
    PluginLoadError,
    PluginNotFoundError,
    PluginUnloadError,
)
from fawkes.mainloop.thread_manager import ThreadManager
from fawkes.plugin.loader import PluginLoader
from fawkes.plugin.plugin import Plugin, PluginInfo

__all__ = ["PluginListener", "PluginManager", "PluginManagerStatistics", "PluginStatus"]

_log = logging.getLogger("fawkes.plugin")

META_PREFIX = "/fawkes/meta_plugins/"


class PluginListener(Protocol):
    """Gets told when plugins are loaded and unloaded (implement either or both)."""

    def plugin_loaded(self, name: str) -> None:
        """``name`` was loaded."""
        ...

    def plugin_unloaded(self, name: str) -> None:
        """``name`` was unloaded."""
        ...


@dataclass(frozen=True, slots=True)
class PluginStatus:
    """One loaded plugin: its name, whether it is a meta plugin, and its threads' names."""

    name: str
    meta: bool
    threads: tuple[str, ...]
    members: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class PluginManagerStatistics:
    """Loaded plugins in load order, and the last load failures by plugin name."""

    loaded: tuple[PluginStatus, ...]
    failures: tuple[tuple[str, str], ...]


class _Loaded:
    __slots__ = ("members", "name", "plugin", "threads")

    def __init__(
        self, name: str, plugin: Plugin | None, threads: list[Thread], members: list[str]
    ) -> None:
        self.name = name
        self.plugin = plugin
        self.threads = threads
        self.members = members


def _split(names: str | Sequence[str]) -> list[str]:
    if isinstance(names, str):
        parts = names.split(",")
    else:
        parts = list(names)
    out = [p.strip() for p in parts if isinstance(p, str) and p.strip()]
    if not out:
        raise PluginNotFoundError(f"no plugin name given in {names!r}")
    return out


class PluginManager:
    """Loads, unloads and lists plugins.

    Args:
        thread_manager: Initialises and finalises the plugins' threads.
        config: The configuration (``get_value``; meta plugins and plugin paths).
        gap: Runs a function between main-loop iterations.
    """

    def __init__(
        self,
        thread_manager: ThreadManager,
        config: Any = None,
        gap: Callable[[Callable[[], Any]], Any] | None = None,
    ) -> None:
        self._tm = thread_manager
        self._config = config
        self._gap = gap or (lambda fn: fn())
        self._lock = threading.RLock()
        self._loaded: dict[str, _Loaded] = {}
        self._listeners: list[Any] = []
        self._failures: dict[str, str] = {}
        self.loader = PluginLoader()

    # ------------------------------------------------------------------ discovery

    def register(self, name: str, cls: type[Plugin]) -> None:
        """Make the plugin class ``cls`` loadable as ``name``."""
        self.loader.register(name, cls)

    def _meta_members(self, name: str) -> list[str] | None:
        if self._config is None:
            return None
        try:
            value = self._config.get_value(META_PREFIX + name, None)
        except Exception:
            return None
        if value is None:
            return None
        if isinstance(value, str):
            members = [p.strip() for p in value.split(",") if p.strip()]
        elif isinstance(value, (list, tuple)):
            members = [str(p).strip() for p in value if str(p).strip()]
        else:
            raise PluginLoadError(
                f"meta plugin {name!r}: {META_PREFIX}{name} must be a string or a list, "
                f"got {value!r}",
                plugin=name,
            )
        if not members:
            raise PluginLoadError(
                f"meta plugin {name!r}: {META_PREFIX}{name} is empty", plugin=name
            )
        return members

    def _meta_names(self) -> list[str]:
        if self._config is None or not hasattr(self._config, "search"):
            return []
        try:
            entries = self._config.search(META_PREFIX)
        except Exception:
            return []
        return [
            e.path[len(META_PREFIX) :] for e in entries if "/" not in e.path[len(META_PREFIX) :]
        ]

    def available(self) -> list[PluginInfo]:
        """Every plugin that can be loaded (and the loaded ones), sorted by name."""
        infos: dict[str, PluginInfo] = {}
        for name in self.loader.names():
            desc = ""
            try:
                desc = self.loader.find(name).description
            except PluginError as e:
                desc = f"(cannot be imported: {str(e).splitlines()[0]})"
            infos[name] = PluginInfo(name, desc, self.is_loaded(name))
        for name in self._meta_names():
            try:
                members = self._meta_members(name) or []
            except PluginLoadError:
                members = []
            infos[name] = PluginInfo(
                name, f"meta plugin: {', '.join(members)}", self.is_loaded(name), meta=True
            )
        for name in self.loaded():
            if name not in infos:
                infos[name] = PluginInfo(name, "", True)
        return [infos[n] for n in sorted(infos)]

    def loaded(self) -> list[str]:
        """Names of the loaded plugins in load order (meta plugins included)."""
        with self._lock:
            return list(self._loaded)

    def is_loaded(self, name: str) -> bool:
        """True if ``name`` is loaded."""
        return name in self._loaded

    def threads_of(self, name: str) -> list[Thread]:
        """The threads of a loaded plugin (empty for meta plugins and unknown names)."""
        entry = self._loaded.get(name)
        return list(entry.threads) if entry is not None else []

    def last_failure(self, name: str) -> str | None:
        """Why the last load of ``name`` failed, or None."""
        return self._failures.get(name)

    def statistics(self) -> PluginManagerStatistics:
        """Loaded plugins with their threads, and the last failures."""
        with self._lock:
            loaded = tuple(
                PluginStatus(
                    e.name,
                    e.plugin is None,
                    tuple(t.name for t in e.threads),
                    tuple(e.members),
                )
                for e in self._loaded.values()
            )
            return PluginManagerStatistics(loaded, tuple(sorted(self._failures.items())))

    # ------------------------------------------------------------------ listeners

    def add_listener(self, listener: Any) -> None:
        """Tell ``listener`` (``plugin_loaded(name)``/``plugin_unloaded(name)``) of changes."""
        with self._lock:
            self._listeners.append(listener)

    def remove_listener(self, listener: Any) -> None:
        """Stop telling ``listener``."""
        with self._lock:
            self._listeners = [li for li in self._listeners if li is not listener]

    def _notify(self, what: str, name: str) -> None:
        for li in list(self._listeners):
            fn = getattr(li, what, None)
            if fn is None:
                continue
            try:
                fn(name)
            except Exception:
                _log.exception("plugin listener %r raised in %s(%r)", li, what, name)

    # ------------------------------------------------------------------ loading

    def load(self, names: str | Sequence[str]) -> None:
        """Load plugins in order (a name, a comma-separated list, or a list of names).

        Loading a loaded plugin is a no-op. If one fails, those before it stay loaded.

        Raises:
            PluginNotFoundError: For an unknown name.
            PluginLoadError: If importing it or initialising one of its threads failed.
        """
        for name in _split(names):
            self._gap(functools.partial(self._load, name, ()))

    def _load(self, name: str, chain: tuple[str, ...]) -> None:
        if name in self._loaded:
            return
        if name in chain:
            raise PluginLoadError(
                f"plugin {name!r}: circular dependency {' -> '.join((*chain, name))}",
                plugin=name,
            )
        try:
            self._load_unchecked(name, chain)
            self._failures.pop(name, None)
        except PluginError as e:
            self._failures[name] = str(e).splitlines()[0]
            raise

    def _load_unchecked(self, name: str, chain: tuple[str, ...]) -> None:
        members = self._meta_members(name)
        if members is not None:
            for m in members:
                try:
                    self._load(m, (*chain, name))
                except PluginError as e:
                    raise PluginLoadError(
                        f"meta plugin {name!r}: member {m!r} failed: {e}", plugin=name
                    ) from e
            with self._lock:
                self._loaded[name] = _Loaded(name, None, [], members)
            _log.info("loaded meta plugin %s (%s)", name, ", ".join(members))
            self._notify("plugin_loaded", name)
            return
        cls = self.loader.find(name)
        for dep in cls.depends:
            try:
                self._load(dep, (*chain, name))
            except PluginError as e:
                raise PluginLoadError(
                    f"plugin {name!r}: dependency {dep!r} failed: {e}", plugin=name
                ) from e
        try:
            plugin = cls()
            plugin.name = name
            plugin.config = self._config
            threads = list(plugin.threads())
        except Exception as e:
            raise PluginLoadError(
                f"plugin {name!r}: creating its threads failed: {type(e).__name__}: {e}",
                plugin=name,
            ) from e
        try:
            self._tm.initialize(threads)
        except CannotInitializeThreadError as e:
            raise PluginLoadError(
                f"plugin {name!r}: thread {e.thread!r} failed to initialise: {e}",
                plugin=name,
                thread=e.thread,
            ) from e
        self._tm.start(threads)
        with self._lock:
            self._loaded[name] = _Loaded(name, plugin, threads, [])
        _log.info("loaded plugin %s (%d threads)", name, len(threads))
        self._notify("plugin_loaded", name)

    # ------------------------------------------------------------------ unloading

    def unload(self, name: str) -> None:
        """Unload a plugin (a no-op if it is not loaded).

        Raises:
            PluginUnloadError: If a thread vetoes, or a loaded plugin depends on it.
        """
        self._gap(lambda: self._unload(name, force=False))

    def _dependents(self, name: str) -> list[str]:
        out = []
        for e in self._loaded.values():
            if e.plugin is not None and name in type(e.plugin).depends:
                out.append(e.name)
        return out

    def _unload(self, name: str, force: bool) -> None:
        entry = self._loaded.get(name)
        if entry is None:
            return
        if entry.plugin is None:  # meta plugin
            for m in reversed(entry.members):
                if m in self._loaded:
                    self._unload(m, force)
            self._drop(name)
            return
        if not force:
            deps = self._dependents(name)
            if deps:
                raise PluginUnloadError(
                    f"cannot unload {name!r}: loaded plugin(s) {', '.join(deps)} depend on it",
                    plugin=name,
                )
            refusal = self._tm.prepare_finalize(entry.threads)
            if refusal is not None:
                raise PluginUnloadError(f"cannot unload {name!r}: {refusal}", plugin=name)
        try:
            self._tm.remove(entry.threads)
        except CannotFinalizeThreadError as e:
            _log.error("unloading %s: %s", name, e)
        self._drop(name)
        for meta in [e.name for e in self._loaded.values() if name in e.members]:
            self._drop(meta)

    def _drop(self, name: str) -> None:
        with self._lock:
            if self._loaded.pop(name, None) is None:
                return
        _log.info("unloaded plugin %s", name)
        self._notify("plugin_unloaded", name)

    def reload(self, name: str) -> None:
        """Unload, re-import the plugin's modules, and load it again.

        A meta plugin re-imports each of its members. Meta plugins that counted as loaded
        before and whose members are all loaded again count as loaded again afterwards.

        Raises:
            PluginUnloadError: If the unload is refused (nothing changes then).
            PluginLoadError: If the new code fails to import or initialise.
        """

        def run() -> None:
            metas = [e.name for e in self._loaded.values() if name in e.members]
            self._unload(name, force=False)
            members = self._meta_members(name)
            try:
                for n in members if members is not None else [name]:
                    if self._meta_members(n) is None:
                        self.loader.find(n, reload=True)
            except PluginError as e:
                self._failures[name] = str(e).splitlines()[0]
                raise
            self._load(name, ())
            for meta in metas:
                members = self._meta_members(meta) or []
                if meta not in self._loaded and all(m in self._loaded for m in members):
                    with self._lock:
                        self._loaded[meta] = _Loaded(meta, None, [], members)
                    self._notify("plugin_loaded", meta)

        self._gap(run)

    def unload_all(self) -> None:
        """Unload everything in reverse load order, vetoes and dependencies notwithstanding."""

        def run() -> None:
            for name in reversed(self.loaded()):
                if name in self._loaded:
                    try:
                        self._unload(name, force=True)
                    except PluginError as e:
                        _log.error("%s", e)

        self._gap(run)
