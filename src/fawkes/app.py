"""``Application``: one fawkes instance, wiring every subsystem together.

The wiring goes config → clock → logging → blackboard → aspects → threads → plugins → main
loop, and ``stop()`` takes it apart in reverse. This is the one module that knows every
room; plugins only use the public API. Nothing here is process-global: two applications in
one process have their own clock, log, blackboard, threads and loop.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fawkes.aspect.aspect import AspectManager
from fawkes.aspect.aspect_provider import AspectProviderAspectIniFin
from fawkes.aspect.blackboard import BlackBoardAspectIniFin
from fawkes.aspect.blocked_timing import BlockedTimingAspectIniFin
from fawkes.aspect.clock import ClockAspectIniFin, TimeSourceAspectIniFin
from fawkes.aspect.configurable import ConfigurableAspectIniFin
from fawkes.aspect.logging import LoggingAspectIniFin
from fawkes.aspect.mainloop import MainLoopAspectIniFin
from fawkes.aspect.network import NetworkAspectIniFin
from fawkes.aspect.plugin_director import PluginDirectorAspectIniFin
from fawkes.aspect.syncpoint import SyncPointAspectIniFin, SyncPointManagerAspectIniFin
from fawkes.aspect.tf import TransformAspectIniFin
from fawkes.aspect.thread_producer import ThreadProducerAspectIniFin
from fawkes.aspect.vision import VisionAspectIniFin, VisionMasterAspectIniFin
from fawkes.aspect.webview import WebviewAspectIniFin
from fawkes.blackboard.blackboard import BlackBoard
from fawkes.blackboard.interface_info import BlackBoardStatistics
from fawkes.blackboard.local import LocalBlackBoard
from fawkes.clock.clock import Clock
from fawkes.config.configuration import Configuration
from fawkes.core.syncpoint_manager import SyncPointManager
from fawkes.core.thread import ThreadStatistics
from fawkes.errors import ConfigTypeMismatchError, ConfigValueError
from fawkes.interface import registry
from fawkes.isolation.manager import IsolationManager, WorkerStatistics
from fawkes.logging.logger import Logger
from fawkes.mainloop.mainloop import MainLoop
from fawkes.mainloop.statistics import MainLoopStatistics
from fawkes.mainloop.thread_manager import ThreadManager
from fawkes.plugin.manager import PluginManager, PluginManagerStatistics

if TYPE_CHECKING:
    from fawkes.net.hub import NetworkHub

__all__ = ["Application", "ApplicationStatistics"]

_log = logging.getLogger("fawkes.app")

_EXECUTOR_PATH = "/fawkes/mainapp/executor"
_EXECUTORS = ("threaded", "inline")


def _origin(config: Any, path: str) -> str:
    """Where ``config`` got the value at ``path`` (file:line, database), for error messages."""
    origin = getattr(config, "origin", None)
    if callable(origin):
        try:
            return str(origin(path))
        except Exception:  # a config object of another kind: name the key only
            pass
    return "configuration"


@dataclass(frozen=True, slots=True)
class ApplicationStatistics:
    """Everything an operator looks at, as data.

    Attributes:
        mainloop: The main loop's statistics (per hook and thread, period and jitter).
        blackboard: Counts of interfaces and instances.
        plugins: Loaded plugins and recent load failures.
        threads: Loop statistics of every managed thread.
        network: The network hub's counts (``NetworkHub.statistics()``: served remote
            instances, dropped ``forged`` frames, ``refused`` requests, ``errors``), or None
            when the hub is not running.
        workers: The worker processes of isolated plugins (pid, CPU time, memory).
    """

    mainloop: MainLoopStatistics
    blackboard: BlackBoardStatistics | None
    plugins: PluginManagerStatistics
    threads: tuple[ThreadStatistics, ...]
    network: dict[str, int] | None = None
    workers: tuple[WorkerStatistics, ...] = ()


class Application:
    """A fawkes instance: blackboard, main loop, threads, plugins, config, log and clock.

    Args:
        config: The configuration; None gives an empty in-memory ``Configuration()``.
        blackboard: The blackboard; None gives a new ``LocalBlackBoard`` on the app's clock.
        capture_log: Also take records of stdlib loggers (``fawkes.*`` internals and
            third-party libraries) into this application's log; ``fawkes run`` turns it on.
    """

    def __init__(
        self,
        config: Any = None,
        blackboard: BlackBoard | None = None,
        *,
        capture_log: bool = False,
    ) -> None:
        self.config: Any = config if config is not None else Configuration()
        # Values that would fail later with a raw exception are checked before anything
        # (log targets, threads, sockets) exists, so a bad file leaves nothing to clean up.
        self._check_executor()
        interface_paths = self._paths("/fawkes/interfaces/paths")
        plugin_paths = self._paths("/fawkes/plugins/paths")
        if isinstance(blackboard, LocalBlackBoard):
            self.clock = blackboard.clock
        else:
            self.clock = Clock()
        self.logger = Logger.from_config(self.config, clock=self.clock, capture_root=capture_log)
        self._own_blackboard = blackboard is None
        self.blackboard: BlackBoard = blackboard or LocalBlackBoard(self.clock)
        self.mainloop = MainLoop(self.config)
        self.aspect_manager = AspectManager()
        self.syncpoint_manager = SyncPointManager()
        gap = self.mainloop.run_between_iterations
        self.thread_manager = ThreadManager(self.aspect_manager, gap)
        self.plugin_manager = PluginManager(self.thread_manager, self.config, gap)
        self.isolation = IsolationManager(self)
        self._lock = threading.Lock()
        self._started = False
        self._stopped = False
        self._stepped = False
        self.network: NetworkHub | None = self._make_network()
        self._register_aspects()
        self._read_paths(interface_paths, plugin_paths)

    # ------------------------------------------------------------------ wiring

    def _make_network(self) -> NetworkHub | None:
        """The network hub if ``/fawkes/network/enable`` is true (started by ``start()``)."""
        try:
            if not self.config.get_value("/fawkes/network/enable", False):
                return None
            from fawkes.net.hub import NetworkHub  # lazy: Zenoh is an optional extra

            return NetworkHub(self)
        except Exception as e:  # unusable settings or Zenoh missing: run without the network
            self.logger.log_error("fawkes", f"network disabled: {e}")
            return None

    def _register_aspects(self) -> None:
        am = self.aspect_manager
        vision_master = VisionMasterAspectIniFin()
        for inifin in (
            BlackBoardAspectIniFin(self.blackboard),
            BlockedTimingAspectIniFin(self.mainloop),
            ConfigurableAspectIniFin(self.config),
            LoggingAspectIniFin(self.logger.for_component),
            ClockAspectIniFin(self.clock),
            TimeSourceAspectIniFin(self.clock),
            MainLoopAspectIniFin(self.mainloop),
            PluginDirectorAspectIniFin(self.plugin_manager),
            ThreadProducerAspectIniFin(self.thread_manager),
            vision_master,
            VisionAspectIniFin(vision_master),
            AspectProviderAspectIniFin(am),
            SyncPointManagerAspectIniFin(self.syncpoint_manager),
            SyncPointAspectIniFin(self.syncpoint_manager),
            WebviewAspectIniFin(self.statistics),
            NetworkAspectIniFin(lambda: self.network),
            TransformAspectIniFin(self.blackboard, self.config),
        ):
            am.register_inifin(inifin)

    def _paths(self, key: str) -> list[Path]:
        """The directories of a ``string``/``string[]`` config value (none if unset).

        Raises:
            ConfigTypeMismatchError: If the value is of another type; the message names
                the file (or database) and the key.
        """
        value = self.config.get_value(key, [])
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise ConfigTypeMismatchError(
                f"{_origin(self.config, key)}: {key}: expected a directory or a list of "
                f"directories (strings), got {value!r}",
                path=key,
            )
        return [Path(v).expanduser() for v in value]

    def _check_executor(self) -> None:
        """Refuse an unknown ``/fawkes/mainapp/executor`` before anything starts.

        Raises:
            ConfigValueError: Naming the file (or database), the key and the allowed names
                (also a ``ValueError``, as the main loop's own check).
        """
        name = self.config.get_value(_EXECUTOR_PATH, "threaded")
        if name not in _EXECUTORS:
            raise ConfigValueError(
                f"{_origin(self.config, _EXECUTOR_PATH)}: {_EXECUTOR_PATH}: unknown executor "
                f"{name!r} (one of: {', '.join(_EXECUTORS)})",
                path=_EXECUTOR_PATH,
            )

    def _read_paths(self, interface_paths: list[Path], plugin_paths: list[Path]) -> None:
        for d in interface_paths:
            try:
                registry.add_path(d)
            except Exception as e:
                self.logger.log_error("fawkes", f"interface path {d}: {e}")
        self.plugin_manager.loader.paths.extend(plugin_paths)

    # ------------------------------------------------------------------ life cycle

    def start(self) -> None:
        """Run the main loop in the background; returns once it is running.

        Raises:
            RuntimeError: If the application was stopped (applications are not restartable).
        """
        with self._lock:
            if self._stopped:
                raise RuntimeError("this Application was stopped; create a new one")
            if self._started:
                return
            self._started = True
        if self.network is not None:
            try:
                self.network.start()
            except Exception as e:  # e.g. the port is taken: run on, without the network
                self.logger.log_error("fawkes", f"network hub not started: {e}")
        self.isolation.prelaunch()  # a worker for the first isolated plugin, started early
        self.mainloop.configure()
        self.mainloop.start()
        self.logger.log_info("fawkes", "main loop running")

    def stop(self) -> None:
        """Unload every plugin (reverse order), remove all threads, stop the loop.

        Idempotent, and fine on a never-started application. Vetoes and dependencies do not
        keep plugins loaded here; every thread is stopped and joined before it is finalised.
        """
        with self._lock:
            if self._stopped:
                return
            self._stopped = True
        try:
            self.plugin_manager.unload_all()
        except Exception:
            _log.exception("unloading plugins failed")
        try:
            self.thread_manager.remove_all()
        except Exception:
            _log.exception("removing threads failed")
        self.isolation.shutdown_all()
        self.mainloop.stop()
        if self.network is not None:
            try:
                self.network.stop()
            except Exception:
                _log.exception("stopping the network hub failed")
        if self._own_blackboard:
            self.blackboard.close_all()
        self.logger.close()

    def step(self, n: int = 1) -> None:
        """Run ``n`` main-loop iterations back to back in the caller (for tests).

        Raises:
            RuntimeError: If the application is started (its loop runs in the background).
        """
        if self._started and not self._stopped:
            raise RuntimeError("step() is only for an application that is not started")
        if not self._stepped:  # read the config once (not a statistics snapshot per step)
            self._stepped = True
            self.mainloop.configure()
        self.mainloop.step(n)

    def is_running(self) -> bool:
        """True between ``start()`` and ``stop()``."""
        return self._started and not self._stopped

    def __enter__(self) -> Application:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # ------------------------------------------------------------------ introspection

    def statistics(self) -> ApplicationStatistics:
        """Main loop, blackboard, plugin and thread statistics as one frozen snapshot."""
        bb_stats: BlackBoardStatistics | None
        try:
            bb_stats = self.blackboard.statistics()
        except Exception:
            bb_stats = None
        return ApplicationStatistics(
            mainloop=self.mainloop.statistics(),
            blackboard=bb_stats,
            plugins=self.plugin_manager.statistics(),
            threads=tuple(t.statistics() for t in self.thread_manager.threads()),
            network=(
                self.network.statistics()
                if self.network is not None and self.network.is_running()
                else None
            ),
            workers=self.isolation.statistics(),
        )
