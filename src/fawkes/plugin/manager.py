"""``PluginManager``: loading and unloading plugins at run time.

Loading is atomic per plugin: its threads are initialised in list order; if one fails,
every thread of the plugin initialised so far is finalised again, none is started, and
``PluginLoadError`` names the thread and the cause. Unloading asks every thread first
(``prepare_finalize_user()`` and the aspects); one refusal keeps the whole plugin loaded
(``PluginUnloadError`` names who refused). Dependencies (``Plugin.depends``) are loaded first,
and a plugin others depend on cannot be unloaded. Meta plugins (config
``/fawkes/meta_plugins/<name>`` = ``"a,b"`` or a list) load their members in order.

Nothing a plugin does can stall the main loop (SPEC §24): importing the plugin, its
``threads()`` and the threads' ``init()`` run outside the loop, which keeps running; only
starting the threads and stopping them happens between iterations. A load whose import,
``threads()`` or initialisation takes longer than ``/fawkes/plugins/init_timeout`` (seconds,
default 10, from 0.01 to 3600) fails with ``PluginLoadError`` and is rolled back (a thread
still in ``init()`` is abandoned and named in the log). An unload whose threads do not stop
within the thread manager's ``join_timeout`` fails with ``PluginUnloadError``: the plugin is
unloaded all the same, the threads still running are detached from every hook and listed as
abandoned in :meth:`PluginManager.statistics`.

An isolated plugin (``/fawkes/plugins/<name>/isolated: true``) gets its threads from
:attr:`PluginManager.isolation` (a :class:`fawkes.isolation.IsolationManager`): proxies of
threads that run in a worker process; the rest of loading and unloading is the same.

Plugin names are checked first (:func:`fawkes.plugin.loader.check_plugin_name`): a name that is
not a dotted Python identifier is ``PluginNotFoundError`` on every channel.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

from fawkes._logroute import LogRoute, current_route, routed_to
from fawkes._service import Service
from fawkes.core.thread import Thread
from fawkes.errors import (
    CannotFinalizeThreadError,
    CannotInitializeThreadError,
    FawkesError,
    PluginError,
    PluginLoadError,
    PluginNotFoundError,
    PluginUnloadError,
)
from fawkes.mainloop.mainloop import config_time
from fawkes.mainloop.thread_manager import AbandonedThread, ThreadManager
from fawkes.plugin.loader import PluginLoader, check_plugin_name
from fawkes.plugin.plugin import Plugin, PluginInfo

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = ["PluginListener", "PluginManager", "PluginManagerStatistics", "PluginStatus"]

_log = logging.getLogger("fawkes.plugin")

META_PREFIX = "/fawkes/meta_plugins/"

#: Config key of the time limit of one plugin load (seconds).
INIT_TIMEOUT_KEY = "/fawkes/plugins/init_timeout"
#: Default and range of ``/fawkes/plugins/init_timeout`` (seconds).
INIT_TIMEOUT_DEFAULT = 10.0
INIT_TIMEOUT_MIN = 0.01
INIT_TIMEOUT_MAX = 3600.0

R = TypeVar("R")


class IsolationHook(Protocol):
    """What the plugin manager asks about isolated plugins (``fawkes.isolation``)."""

    def is_isolated(self, name: str) -> bool:
        """True if ``name`` runs in a worker process."""
        ...

    def threads(self, name: str) -> list[Thread]:
        """Start the worker of ``name``; the proxy threads that stand in for its threads."""
        ...

    def info(self, name: str) -> dict[str, object] | None:
        """Worker pid and resources of a loaded isolated plugin, else None."""
        ...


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
    """Loaded plugins in load order, the last load failures by plugin name, and the threads
    given up on (an ``init()`` that did not return in time, a ``loop()`` that did not end at
    an unload), oldest first."""

    loaded: tuple[PluginStatus, ...]
    failures: tuple[tuple[str, str], ...]
    abandoned: tuple[AbandonedThread, ...] = ()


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
    for name in out:
        check_plugin_name(name)
    return out


class _Bounded:
    """Runs one step of a load in a worker thread; the caller waits at most a time limit."""

    def __init__(self, fn: Callable[[], object]) -> None:
        self.fn = fn
        self.result: Any = None
        self.error: BaseException | None = None
        self.finished = threading.Event()

    def run(self) -> None:
        try:
            self.result = self.fn()
        except BaseException as e:  # noqa: BLE001 - reported to the caller, who raises it
            self.error = e
        finally:
            self.finished.set()


class PluginManager:
    """Loads, unloads and lists plugins.

    Args:
        thread_manager: Initialises and finalises the plugins' threads.
        config: What it reads meta plugins from (a ``Configuration``), or None.
        gap: Runs a function between main-loop iterations.

    Attributes:
        log_route: The Logger that the framework records of every load, unload and reload
            go to, whichever thread asks for it (:mod:`fawkes._logroute`; the Application
            sets its own), or None.
    """

    def __init__(
        self,
        thread_manager: ThreadManager,
        config: ConfigReader | None = None,
        gap: Callable[[Callable[[], object]], object] | None = None,
    ) -> None:
        self._tm = thread_manager
        self._config = config
        self.log_route: LogRoute | None = None
        self._gap = gap or (lambda fn: fn())
        self._lock = threading.RLock()
        self._loaded: dict[str, _Loaded] = {}
        self._listeners: list[object] = []
        self._failures: dict[str, str] = {}
        self._op_lock = threading.RLock()
        self._op_workers: set[int] = set()
        self.loader = PluginLoader()
        #: Runs isolated plugins in worker processes (set by the Application).
        self.isolation: IsolationHook | None = None

    # ------------------------------------------------------------------ discovery

    def register(self, name: str, cls: type[Plugin]) -> None:
        """Make the plugin class ``cls`` loadable as ``name``."""
        self.loader.register(name, cls)

    def _meta_members(self, name: str) -> list[str] | None:
        if self._config is None:
            return None
        try:
            value = self._config.get_value(META_PREFIX + name, None)
        except (FawkesError, TypeError, ValueError):  # an unreadable key: no meta plugin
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
        if self._config is None:
            return []
        try:
            entries = self._config.search(META_PREFIX)
        except (FawkesError, TypeError, ValueError):  # an unreadable config: no meta plugins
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

    def isolation_info(self, name: str) -> dict[str, object] | None:
        """Worker pid, CPU time and memory of a loaded isolated plugin; None if not isolated."""
        if self.isolation is None or name not in self._loaded:
            return None
        return self.isolation.info(name)

    def mark_failed(self, name: str, reason: str) -> None:
        """``name`` failed while loaded (its worker process died): unload it, record why.

        Its dependents and meta plugins are unloaded too (as at an unload with force);
        ``load(name)`` starts it again.
        """
        with self._operation():
            if name in self._loaded:
                try:
                    self._unload(name, force=True)
                except PluginError as e:
                    _log.error("%s", e)
            self._failures[name] = reason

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
            return PluginManagerStatistics(
                loaded, tuple(sorted(self._failures.items())), tuple(self._tm.abandoned())
            )

    # ------------------------------------------------------------------ listeners

    def add_listener(self, listener: object) -> None:
        """Tell ``listener`` (``plugin_loaded(name)``/``plugin_unloaded(name)``) of changes."""
        with self._lock:
            self._listeners.append(listener)

    def remove_listener(self, listener: object) -> None:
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
            except Exception:  # noqa: BLE001 - listener boundary: logged, the others still hear it
                _log.exception("plugin listener %r raised in %s(%r)", li, what, name)

    # ------------------------------------------------------------------ operations

    @contextlib.contextmanager
    def _operation(self) -> Iterator[None]:
        """One load/unload/reload at a time (the workers of the running one pass through).

        A worker of the running operation (an ``init()`` that loads another plugin) passes.
        The operation logs for :attr:`log_route` (and the threads it starts inherit that).
        """
        route = self.log_route if self.log_route is not None else current_route()
        with routed_to(route):
            if threading.get_ident() in self._op_workers or self._tm.in_init_worker():
                yield
                return
            with self._op_lock:
                yield

    def init_timeout(self) -> float:
        """``/fawkes/plugins/init_timeout`` in seconds (range-checked, default 10)."""
        return config_time(
            self._config,
            INIT_TIMEOUT_KEY,
            INIT_TIMEOUT_DEFAULT,
            INIT_TIMEOUT_MAX,
            "s",
            minimum=INIT_TIMEOUT_MIN,
        )

    def _bounded(self, name: str, what: str, fn: Callable[[], R]) -> R:
        """Run ``fn`` (a step of loading ``name``) in a worker, within the init timeout.

        Raises:
            PluginLoadError: If it takes longer (the worker is left to finish on its own).
        """
        timeout = self.init_timeout()
        step = _Bounded(fn)

        def work() -> None:
            self._op_workers.add(threading.get_ident())
            try:
                step.run()
            finally:
                self._op_workers.discard(threading.get_ident())

        Service(f"fawkes-load-{name}", work).start()
        if not step.finished.wait(timeout):
            _log.error(
                "plugin %s: %s did not return within %g s (%s); the load is abandoned",
                name,
                what,
                timeout,
                INIT_TIMEOUT_KEY,
            )
            raise PluginLoadError(
                f"plugin {name!r}: {what} did not return within {timeout:g} s "
                f"({INIT_TIMEOUT_KEY}); the load was abandoned",
                plugin=name,
            )
        if step.error is not None:
            raise step.error
        return step.result  # type: ignore[no-any-return]

    # ------------------------------------------------------------------ loading

    def load(self, names: str | Sequence[str]) -> None:
        """Load plugins in order (a name, a comma-separated list, or a list of names).

        Loading a loaded plugin is a no-op. If one fails, those before it stay loaded. The
        main loop keeps running meanwhile; the threads start between two iterations.

        Raises:
            PluginNotFoundError: For an unknown name, or one that is not a dotted Python
                identifier (nothing is imported then).
            PluginLoadError: If importing it or initialising one of its threads failed, or
                took longer than ``/fawkes/plugins/init_timeout``.
        """
        for name in _split(names):
            with self._operation():
                self._load(name, ())

    def _load(self, name: str, chain: tuple[str, ...]) -> None:
        check_plugin_name(name)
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
        cls = self._bounded(name, "importing it", lambda: self.loader.find(name))
        for dep in cls.depends:
            try:
                self._load(dep, (*chain, name))
            except PluginError as e:
                raise PluginLoadError(
                    f"plugin {name!r}: dependency {dep!r} failed: {e}", plugin=name
                ) from e

        def create() -> tuple[Plugin, list[Thread]]:
            try:
                plugin = cls()
                plugin.name = name
                plugin.config = self._config
                if self.isolation is not None and self.isolation.is_isolated(name):
                    return plugin, self.isolation.threads(name)
                threads = list(plugin.threads())
                for t in threads:
                    if not isinstance(t, Thread):
                        raise TypeError(f"threads() returned {t!r}, not a fawkes.core.Thread")
                return plugin, threads
            except PluginLoadError:
                raise
            except (Exception, SystemExit) as e:
                raise PluginLoadError(
                    f"plugin {name!r}: creating its threads failed: {type(e).__name__}: {e}",
                    plugin=name,
                ) from e

        plugin, threads = self._bounded(name, "threads()", create)
        try:
            self._tm.initialize(threads, timeout=self.init_timeout(), owner=name)
        except CannotInitializeThreadError as e:
            limit = f" (the limit is {INIT_TIMEOUT_KEY})" if "did not return" in str(e) else ""
            # the thread manager's text names the thread already: say it once
            what = "" if f"thread {e.thread!r}" in str(e) else f"thread {e.thread!r} failed: "
            raise PluginLoadError(
                f"plugin {name!r}: {what}{e}{limit}",
                plugin=name,
                thread=e.thread,
            ) from e

        def commit() -> None:
            self._tm.start(threads)
            with self._lock:
                self._loaded[name] = _Loaded(name, plugin, threads, [])

        try:
            self._gap(commit)
        except BaseException:
            self._tm.discard(threads)
            raise
        _log.info("loaded plugin %s (%d threads)", name, len(threads))
        self._notify("plugin_loaded", name)

    # ------------------------------------------------------------------ unloading

    def unload(self, name: str) -> None:
        """Unload a plugin (a no-op if it is not loaded).

        Raises:
            PluginNotFoundError: If ``name`` is not a dotted Python identifier.
            PluginUnloadError: If a thread vetoes, a loaded plugin depends on it, or a thread
                did not stop in time (then the plugin is unloaded all the same and the thread
                abandoned: detached from the main loop, named in :meth:`statistics`).
        """
        check_plugin_name(name)
        with self._operation():
            self._unload(name, force=False)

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
            failure: PluginError | None = None
            for m in reversed(entry.members):
                if m in self._loaded:
                    try:
                        self._unload(m, force)
                    except PluginUnloadError as e:
                        if m in self._loaded:  # refused: nothing more is unloaded
                            raise
                        failure = failure or e  # unloaded, with abandoned threads
            self._drop(name)
            if failure is not None:
                raise failure
            return
        if not force:
            deps = self._dependents(name)
            if deps:
                raise PluginUnloadError(
                    f"cannot unload {name!r}: loaded plugin(s) {', '.join(deps)} depend on it",
                    plugin=name,
                )
            refusal = self._tm.prepare_finalize(entry.threads)  # outside the loop
            if refusal is not None:
                raise PluginUnloadError(f"cannot unload {name!r}: {refusal}", plugin=name)
        hung: CannotFinalizeThreadError | None = None
        try:
            self._tm.remove(entry.threads, owner=name)
        except CannotFinalizeThreadError as e:
            _log.error("unloading %s: %s", name, e)
            if e.abandoned:
                hung = e
        self._drop(name)
        for meta in [e.name for e in self._loaded.values() if name in e.members]:
            self._drop(meta)
        if hung is not None:
            raise PluginUnloadError(
                f"unloading {name!r} failed: thread(s) {', '.join(hung.abandoned)} did not stop "
                f"within {self._tm.join_timeout:g} s and were abandoned (detached from the main "
                "loop, not finalised); the plugin is no longer loaded",
                plugin=name,
            )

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
            PluginNotFoundError: If ``name`` is not a dotted Python identifier.
            PluginUnloadError: If the unload is refused (nothing changes then).
            PluginLoadError: If the new code fails to import or initialise.
        """
        check_plugin_name(name)
        with self._operation():
            metas = [e.name for e in self._loaded.values() if name in e.members]
            self._unload(name, force=False)
            members = self._meta_members(name)
            try:
                for n in members if members is not None else [name]:
                    if self._meta_members(n) is None:
                        self._bounded(
                            n,
                            "re-importing it",
                            functools.partial(self.loader.find, n, reload=True),
                        )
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

    def unload_all(self) -> None:
        """Unload everything in reverse load order, vetoes and dependencies notwithstanding."""
        with self._operation():
            for name in reversed(self.loaded()):
                if name in self._loaded:
                    try:
                        self._unload(name, force=True)
                    except PluginError as e:
                        _log.error("%s", e)
