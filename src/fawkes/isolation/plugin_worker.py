"""``IsolatedPlugin``: one loaded isolated plugin: its worker process and its proxy threads.

Life cycle: :meth:`IsolatedPlugin.start` spawns the worker, which loads the plugin and
reports its threads; one proxy thread per worker thread is made (:mod:`fawkes.isolation.proxy`)
and handed to the plugin manager, which initialises, starts and finalises them like any
threads. The worker stops when its last initialised thread was finalised, or at once when an
initialisation failed (so a failed load leaves no process); an unasked death is reported to
the :class:`~fawkes.isolation.manager.IsolationManager`, which unloads the plugin and records
it as failed.
"""

from __future__ import annotations

import logging
import threading
from typing import TYPE_CHECKING

from fawkes.aspect.blocked_timing import WakeupHook
from fawkes.blackboard.shm import SharedMemoryHost
from fawkes.core.thread import Thread
from fawkes.errors import PluginLoadError, SharedMemoryError
from fawkes.isolation.channel import ChannelClosed
from fawkes.isolation.process import WorkerProcess
from fawkes.isolation.proxy import HookProxyThread, ProxyThread
from fawkes.logging.level import LogLevel

if TYPE_CHECKING:
    from fawkes.isolation.manager import IsolationManager

__all__ = ["IsolatedPlugin"]

_log = logging.getLogger("fawkes.isolation")


class IsolatedPlugin:
    """One isolated plugin: a worker process and the proxies of its threads.

    Args:
        manager: The isolation manager (application services, setup of the worker).
        name: The plugin name.
        worker: A worker process launched ahead (a spare), or None to start one.
    """

    def __init__(
        self, manager: IsolationManager, name: str, worker: WorkerProcess | None = None
    ) -> None:
        self.manager = manager
        self.name = name
        self.init_timeout = manager.init_timeout()
        self.stop_timeout = manager.stop_timeout()
        self.proxies: list[ProxyThread] = []
        self._initialised: set[int] = set()
        self._lock = threading.Lock()
        self._stopped = False
        self.host: SharedMemoryHost | None = None
        self.host_name = ""
        if worker is None:
            worker = WorkerProcess(name, self._forward_log, self._died)
        else:
            worker.adopt(name, self._forward_log, self._died)
        self.worker = worker

    # ------------------------------------------------------------------ start

    def start(self) -> list[Thread]:
        """Spawn the worker, load the plugin there, and make the proxy threads.

        Raises:
            PluginLoadError: Saying why the worker could not load the plugin.
        """
        setup = self.manager.worker_setup(self.name)
        try:
            self.host = self.manager.blackboard_host()
            if self.host is not None:
                self.host_name = self.manager.host_name(self.name)
                setup["blackboard"] = self.host.accept_worker(self.host_name)
        except (ValueError, SharedMemoryError) as e:
            raise PluginLoadError(
                f"plugin {self.name!r} (isolated): no shared-memory blackboard: {e}",
                plugin=self.name,
            ) from None
        try:
            specs = self.worker.spawn(setup, self.init_timeout)
        except (RuntimeError, OSError) as e:
            self._release_host()
            raise PluginLoadError(
                f"plugin {self.name!r} (isolated): {e}", plugin=self.name
            ) from None
        try:
            for index, (thread_name, hook, _waits) in enumerate(specs):
                channel = self.worker.attach(index)
                if hook is None:
                    self.proxies.append(ProxyThread(self, thread_name, channel))
                else:
                    proxy = HookProxyThread(self, thread_name, channel, WakeupHook(hook))
                    self.proxies.append(proxy)
        except ChannelClosed:
            self.stop()
            raise PluginLoadError(
                f"plugin {self.name!r} (isolated): {self.describe_death()}", plugin=self.name
            ) from None
        _log.debug("plugin %s runs isolated in pid %s", self.name, self.worker.pid)
        return list(self.proxies)

    # ------------------------------------------------------------------ proxies' calls

    def followed_time(self) -> float | None:
        """The main clock's time in seconds if it follows a time source (else None)."""
        return self.manager.followed_time()

    def alive(self) -> bool:
        """True while the worker runs."""
        return self.worker.alive()

    def describe_death(self) -> str:
        """Why the worker is gone (empty while it runs)."""
        desc = self.worker.exit_description
        if desc is None:
            return "" if self.worker.alive() else "the worker process is gone"
        return f"the worker process (pid {self.worker.pid}) died ({desc})"

    def thread_initialised(self, proxy: ProxyThread) -> None:
        """``proxy``'s worker thread is initialised."""
        with self._lock:
            self._initialised.add(id(proxy))

    def thread_finalised(self, proxy: ProxyThread) -> None:
        """``proxy``'s worker thread is finalised; the last one stops the worker."""
        with self._lock:
            self._initialised.discard(id(proxy))
            last = not self._initialised
        if last:
            self.stop()

    def init_failed(self) -> None:
        """An initialisation failed: the load is rolled back, the worker is not needed."""
        threading.Thread(target=self.stop, name=f"fawkes-stop-{self.name}", daemon=True).start()

    def log_error(self, text: str) -> None:
        """Log an error about this plugin in the application's log."""
        self.manager.log(LogLevel.ERROR, self.name, text)

    # ------------------------------------------------------------------ worker events

    def _forward_log(self, level: int, component: str, text: str) -> None:
        self.manager.log(level, component, text)

    def _died(self, description: str) -> None:
        for proxy in self.proxies:  # a proxy waiting for its loop's answer stops waiting
            if isinstance(proxy, HookProxyThread):
                proxy.release()
        self._release_host()
        self.manager.worker_died(self, description)

    # ------------------------------------------------------------------ stop

    def stop(self) -> None:
        """Stop the worker (finalising what is left in it), kill it after the timeout."""
        with self._lock:
            if self._stopped:
                return
            self._stopped = True
        clean = self.worker.stop(self.stop_timeout)
        for proxy in self.proxies:  # also those never initialised (a failed load)
            proxy.close_channel()
        self._release_host()
        self.manager.forget(self)
        if not clean and self.worker.exit_description is None:
            _log.debug("worker of plugin %s was killed at its stop", self.name)

    def _release_host(self) -> None:
        """Undo what the worker had open on the blackboard: its interfaces lose their writer."""
        host = self.host
        if host is None:
            return
        self.host = None
        try:
            host.worker_gone(self.host_name)
        except Exception:  # noqa: BLE001 - cleanup at a stop or crash: logged, the stop goes on
            _log.exception("releasing the shared-memory blackboard of %s failed", self.name)

    def info(self) -> dict[str, object]:
        """Worker pid, liveness, CPU time (s) and resident memory (bytes), for listings."""
        res = self.worker.resources()
        return {
            "isolated": True,
            "pid": self.worker.pid,
            "alive": self.worker.alive(),
            "cpu_time": res.cpu_time if res is not None else None,
            "rss_bytes": res.rss_bytes if res is not None else None,
        }
