"""``IsolationManager``: runs chosen plugins in worker processes (SPEC §16).

A plugin is isolated when its config says so (``/fawkes/plugins/<name>/isolated: true``;
``fawkes run --isolate NAME`` sets it for one run; a meta plugin's members are asked one by
one). The plugin manager asks :meth:`IsolationManager.is_isolated` at each load and, for an
isolated plugin, takes its threads from :meth:`IsolationManager.threads`: proxy threads in
this process that drive the plugin's real threads in a worker process (see
:mod:`fawkes.isolation.proxy`). Everything else about loading (atomic initialisation, the
init timeout, vetoes, dependencies, the gap between iterations) stays the plugin manager's.

The manager also keeps the workers' configuration copies current (a change handler on the
main configuration), re-emits their log records in the application's log, reports a dead
worker (log line with the exit code or signal, the plugin unloaded and recorded as failed),
and stops every worker at :meth:`shutdown_all`.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import sys
import threading
import weakref
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from fawkes.blackboard.shm import SharedMemoryHost
from fawkes.config.launch import ISOLATED_KEY
from fawkes.core.thread import Thread
from fawkes.errors import ConfigError, SharedMemoryError
from fawkes.isolation.channel import ChannelClosed
from fawkes.isolation.plugin_worker import IsolatedPlugin
from fawkes.isolation.process import IMPORT_ITEMS, MAX_SPARES, WorkerProcess
from fawkes.logging.level import LogLevel
from fawkes.mainloop.mainloop import config_time

__all__ = [
    "ISOLATED_KEY",
    "MAX_SPARES",
    "IsolationManager",
    "WorkerStatistics",
    "isolated_key",
]

_log = logging.getLogger("fawkes.isolation")


#: Seconds a worker has to finalise its threads and exit before it is killed.
STOP_TIMEOUT_KEY = "/fawkes/plugins/isolation/stop_timeout"
STOP_TIMEOUT_DEFAULT = 5.0


def isolated_key(name: str) -> str:
    """The config key that isolates plugin ``name``."""
    return ISOLATED_KEY.format(name=name)


@dataclass(frozen=True, slots=True)
class WorkerStatistics:
    """One worker process: its plugin, pid, liveness, CPU time (s), resident memory (bytes)."""

    plugin: str
    pid: int | None
    alive: bool
    cpu_time: float | None
    rss_bytes: int | None
    threads: tuple[str, ...]


class _ConfigForwarder:
    """Change handler on the main configuration: every change goes to every worker."""

    prefix = ""

    def __init__(self, manager: IsolationManager) -> None:
        self._manager = weakref.ref(manager)

    def config_value_changed(self, path: str, value: Any) -> None:
        manager = self._manager()
        if manager is None:
            return
        try:
            type_name = manager.config.get_type(path)
        except (ConfigError, KeyError, TypeError):  # erased meanwhile: the erase follows
            return
        manager.broadcast(("cfg", path, type_name, value))

    def config_value_erased(self, path: str) -> None:
        manager = self._manager()
        if manager is not None:
            manager.broadcast(("cfg_erase", path))


class IsolationManager:
    """Starts, watches and stops the worker processes of isolated plugins.

    Args:
        app: The application (config, clock, logger, blackboard, plugin manager). The
            manager registers itself as ``app.plugin_manager.isolation``.
    """

    def __init__(self, app: Any) -> None:
        self.app = app
        self.config = app.config
        self._lock = threading.Lock()
        self._plugins: dict[str, IsolatedPlugin] = {}
        self._forwarder: _ConfigForwarder | None = None
        self._shut = False
        self._host: SharedMemoryHost | None = None
        self._serial = itertools.count(1)
        self._spares: list[WorkerProcess] = []
        #: Workers importing one plugin ahead of its load (:meth:`prepare`), by plugin name.
        self._prepared: dict[str, WorkerProcess] = {}
        app.plugin_manager.isolation = self

    # ------------------------------------------------------------------ the plugin manager's calls

    def is_isolated(self, name: str) -> bool:
        """True if ``/fawkes/plugins/<name>/isolated`` is true."""
        try:
            return self.config.get_value(isolated_key(name), False) is True
        except (ConfigError, KeyError, TypeError):  # unreadable: not isolated
            return False

    def threads(self, name: str) -> list[Thread]:
        """Start the worker of plugin ``name``; its proxy threads for the plugin manager.

        Raises:
            PluginLoadError: If the worker cannot load the plugin (the reason from the worker:
                an import error, an aspect that cannot be isolated, ...).
        """
        if self._shut:
            raise RuntimeError("the application is stopping")
        self._watch_config()
        spare = self._take_worker(name)
        iso = IsolatedPlugin(self, name, spare)
        with self._lock:
            old = self._plugins.get(name)
            self._plugins[name] = iso
        if old is not None:
            old.stop()
        try:
            return iso.start()
        except BaseException:
            self.forget(iso)
            raise
        finally:
            self.prelaunch(loading=name)

    def _take_worker(self, name: str) -> WorkerProcess | None:
        """The worker for loading ``name``: the one prepared for it if its import items are
        still those of a load now, else a spare, else None (a new one is started)."""
        with self._lock:
            prepared = self._prepared.pop(name, None)
        if prepared is not None:
            if prepared.prepared == self.import_items(name) and prepared.alive():
                return prepared
            prepared.kill()  # imported under other paths: a fresh interpreter loads it
        with self._lock:
            return self._spares.pop(0) if self._spares else None

    def prepare(self, names: Sequence[str], workers: Sequence[WorkerProcess] = ()) -> None:
        """Have worker processes import the isolated plugins among ``names`` ahead of loading.

        ``fawkes run`` calls this with the plugins it is about to load (meta plugins given as
        their members), before it loads the first: each isolated one gets a worker (one of
        ``workers``, launched by the caller before it built the application, or a spare, or
        a new one; at most :data:`MAX_SPARES` in all) that imports the plugin's module while
        the main process loads the plugins before it, and then runs the plugin's warm-up on
        a snapshot of the configuration (:mod:`fawkes.isolation.worker`: what its threads'
        ``init()`` computes from the configuration alone, into caches ``init()`` reads). The
        load then finds it imported (:meth:`threads`) and its ``init()`` cheaper; what the
        load does and reports is unchanged. Workers of
        ``workers`` left over stay spares; :meth:`shutdown_all` ends those nobody took.
        """
        with self._lock:
            if self._shut:
                taken: list[WorkerProcess] = list(workers)
            else:
                taken = []
                for w in workers:
                    if len(self._spares) + len(self._prepared) < MAX_SPARES:
                        self._spares.append(w)
                    else:
                        taken.append(w)
        for w in taken:
            w.kill()
        pm = self.app.plugin_manager
        entries: list[tuple[str, str, object]] | None = None  # one snapshot for all of them
        for name in dict.fromkeys(names):
            if self._shut or not self.is_isolated(name) or pm.is_loaded(name):
                continue
            with self._lock:
                if name in self._prepared:
                    continue
                worker = self._spares.pop(0) if self._spares else None
                if worker is None and len(self._prepared) >= MAX_SPARES:
                    return
            if worker is None:
                worker = WorkerProcess("(spare)", lambda *_: None, lambda _: None)
                try:
                    worker.launch()
                except OSError as e:
                    _log.debug("no worker to prepare %s: %s", name, e)
                    return
            try:
                if entries is None:
                    entries = self._config_entries()
                worker.prepare(self.import_items(name), entries)
            except (ChannelClosed, ConfigError, OSError) as e:
                _log.debug("preparing %s failed: %s", name, e)
                worker.kill()
                continue
            with self._lock:
                keep = not self._shut
                if keep:
                    self._prepared[name] = worker
            if not keep:
                worker.kill()

    def _awaiting(self, loading: str = "") -> list[str]:
        """Plugins configured as isolated that are not loaded (nor being loaded)."""
        try:
            entries = self.config.search("/fawkes/plugins/")
        except (ConfigError, AttributeError):  # a config without search(): no spares
            return []
        pm = self.app.plugin_manager
        out = []
        for e in entries:
            name = e.path[len("/fawkes/plugins/") : -len("/isolated")]
            if (
                e.path.endswith("/isolated")
                and e.value is True
                and "/" not in name
                and name != loading
                and not pm.is_loaded(name)
            ):
                out.append(name)
        return out

    def prelaunch(self, loading: str = "") -> None:
        """Launch spare workers for the isolated plugins still to be loaded.

        A spare starts its interpreter and imports the framework while the application does
        other things (loads the plugins before), so an isolated plugin's load only imports
        the plugin itself; with one spare per awaiting plugin (at most :data:`MAX_SPARES`)
        the interpreters of a deployment's workers start side by side, on all cores.
        :meth:`shutdown_all` ends the spares nobody took.
        """
        if self._shut:
            return
        with self._lock:
            prepared = set(self._prepared)
        awaiting = len([n for n in self._awaiting(loading) if n not in prepared])
        with self._lock:
            room = MAX_SPARES - len(self._prepared)
            wanted = min(awaiting, room) - len(self._spares)
        for _ in range(max(0, wanted)):
            spare = WorkerProcess("(spare)", lambda *_: None, lambda _: None)
            try:
                spare.launch()
            except OSError as e:
                _log.debug("no spare worker: %s", e)
                return
            with self._lock:
                if not self._shut and len(self._spares) + len(self._prepared) < MAX_SPARES:
                    self._spares.append(spare)
                    continue
            spare.kill()
            return

    def info(self, name: str) -> dict[str, object] | None:
        """What listings show of a loaded isolated plugin (pid, CPU, memory), else None."""
        iso = self._plugins.get(name)
        return iso.info() if iso is not None else None

    def statistics(self) -> tuple[WorkerStatistics, ...]:
        """Every running worker, sorted by plugin name."""
        with self._lock:
            plugins = sorted(self._plugins.values(), key=lambda p: p.name)
        out = []
        for iso in plugins:
            res = iso.worker.resources()
            out.append(
                WorkerStatistics(
                    iso.name,
                    iso.worker.pid,
                    iso.worker.alive(),
                    res.cpu_time if res is not None else None,
                    res.rss_bytes if res is not None else None,
                    tuple(p.name for p in iso.proxies),
                )
            )
        return tuple(out)

    # ------------------------------------------------------------------ services for workers

    def init_timeout(self) -> float:
        """The plugin manager's init timeout (a worker's load and each thread's init)."""
        return float(self.app.plugin_manager.init_timeout())

    def stop_timeout(self) -> float:
        """``/fawkes/plugins/isolation/stop_timeout`` (s): a worker's time to exit cleanly."""
        return config_time(
            self.config, STOP_TIMEOUT_KEY, STOP_TIMEOUT_DEFAULT, 600.0, "s", minimum=0.1
        )

    def import_items(self, name: str) -> dict[str, object]:
        """What the import of plugin ``name`` in a worker depends on (``IMPORT_ITEMS``):
        ``sys.path``, the plugin and interface paths, a class registered under the name."""
        loader = self.app.plugin_manager.loader
        registered = {}
        cls = loader.registered(name)
        if cls is not None:
            registered[name] = (cls.__module__, cls.__qualname__)
        from fawkes.interface import registry

        items: dict[str, object] = {
            "plugin": name,
            "sys_path": list(sys.path),
            "plugin_paths": [str(p) for p in loader.paths],
            "interface_paths": self._interface_paths(registry.paths()),
            "registered": registered,
        }
        assert tuple(items) == IMPORT_ITEMS
        return items

    def _config_entries(self) -> list[tuple[str, str, object]]:
        """The configuration snapshot a worker gets: (path, type name, value) of each value."""
        return [(e.path, e.type, e.value) for e in self.config.search("")]

    def worker_setup(self, name: str) -> dict[str, object]:
        """The ``hello`` a new worker gets: paths, configuration snapshot, log level, clock."""
        return {
            **self.import_items(name),
            "config": self._config_entries(),
            "log_level": int(getattr(self.app.logger, "_level", LogLevel.INFO)),
            "follow_time": self.followed_time(),
        }

    def _interface_paths(self, shared: list[Any]) -> list[str]:
        """The XML directories of the process-wide registry and of the application's own."""
        own = getattr(self.app, "interface_types", None)
        extra = list(own.paths()) if own is not None and hasattr(own, "paths") else []
        return list(dict.fromkeys(str(p) for p in [*shared, *extra]))

    def blackboard_host(self) -> SharedMemoryHost:
        """The shared-memory host over the application's blackboard (made at first use).

        Raises:
            SharedMemoryError: If this machine cannot share blocks safely, or the host is
                closed (the application stops).
        """
        with self._lock:
            if self._host is None:
                if self._shut:
                    raise SharedMemoryError("the application is stopping")
                self._host = SharedMemoryHost(self.app.blackboard)
            return self._host

    def host_name(self, plugin: str) -> str:
        """A worker name for the host, unique in this application (plugin names may be
        longer and hold characters the host does not take)."""
        return f"{plugin[:48]}-{next(self._serial)}"

    def followed_time(self) -> float | None:
        """The application clock's time if it follows a time source, else None."""
        clock = self.app.clock
        if clock.time_source() is None:
            return None
        return float(clock.now().to_float())

    def log(self, level: int, component: str, text: str) -> None:
        """Put a worker's record into the application's log."""
        logger = self.app.logger
        if level >= LogLevel.ERROR:
            logger.log_error(component, "%s", text)
        elif level >= LogLevel.WARN:
            logger.log_warn(component, "%s", text)
        elif level >= LogLevel.INFO:
            logger.log_info(component, "%s", text)
        else:
            logger.log_debug(component, "%s", text)

    def broadcast(self, msg: tuple[Any, ...]) -> None:
        """Send a control message to every running worker."""
        with self._lock:
            plugins = list(self._plugins.values())
        for iso in plugins:
            iso.worker.send(msg)

    def _watch_config(self) -> None:
        if self._forwarder is not None or not hasattr(self.config, "add_change_handler"):
            return
        self._forwarder = _ConfigForwarder(self)
        self.config.add_change_handler(self._forwarder)

    # ------------------------------------------------------------------ worker events

    def forget(self, iso: IsolatedPlugin) -> None:
        """``iso`` stopped: no longer listed."""
        with self._lock:
            if self._plugins.get(iso.name) is iso:
                del self._plugins[iso.name]

    def worker_died(self, iso: IsolatedPlugin, description: str) -> None:
        """A worker died unasked: log it, then unload its plugin and record it as failed."""
        reason = f"worker process (pid {iso.worker.pid}) died: {description}"
        self.log(LogLevel.ERROR, iso.name, f"plugin {iso.name!r} failed: {reason}")
        self.forget(iso)
        pm = self.app.plugin_manager

        def unload() -> None:
            try:
                pm.mark_failed(iso.name, reason)
            except Exception:  # noqa: BLE001 - a background unload: logged, the app runs on
                _log.exception("unloading the failed plugin %s failed", iso.name)

        threading.Thread(target=unload, name=f"fawkes-failed-{iso.name}", daemon=True).start()

    # ------------------------------------------------------------------ shutdown

    def shutdown_all(self) -> None:
        """Stop every worker still running (after the plugins were unloaded)."""
        self._shut = True
        with self._lock:
            plugins = list(self._plugins.values())
        for iso in plugins:
            iso.stop()
        with self._lock:
            host, self._host = self._host, None
            spares, self._spares = self._spares, []
            spares += self._prepared.values()
            self._prepared = {}
        for spare in spares:
            spare.kill()
        if host is not None:
            host.close()
        if self._forwarder is not None and hasattr(self.config, "remove_change_handler"):
            with contextlib.suppress(ValueError, KeyError):  # removed already
                self.config.remove_change_handler(self._forwarder)
            self._forwarder = None
