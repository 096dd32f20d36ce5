"""``Application``: one fawkes instance, wiring every subsystem together.

The wiring goes config → clock → logging → blackboard → aspects → threads → plugins → main
loop, and ``stop()`` takes it apart in reverse. This is the one module that knows every
room; plugins only use the public API. Nothing here is process-global: two applications in
one process have their own clock, log, blackboard, threads and loop.
"""

from __future__ import annotations

import enum
import logging
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from fawkes._logroute import routed_to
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
from fawkes.blackboard.core import BlackBoardCore
from fawkes.blackboard.interface_info import BlackBoardStatistics
from fawkes.blackboard.local import LocalBlackBoard
from fawkes.clock.clock import Clock
from fawkes.config.configuration import Configuration
from fawkes.core.syncpoint_manager import SyncPointManager
from fawkes.core.thread import ThreadStatistics
from fawkes.errors import (
    ApplicationStateError,
    ConfigTypeMismatchError,
    ConfigValueError,
    FawkesError,
)
from fawkes.interface import registry
from fawkes.interface.registry import InterfaceRegistry
from fawkes.isolation.manager import IsolationManager, WorkerStatistics
from fawkes.logging.logger import Logger
from fawkes.mainloop.mainloop import MainLoop
from fawkes.mainloop.statistics import MainLoopStatistics
from fawkes.mainloop.thread_manager import ThreadManager
from fawkes.plugin.manager import PluginManager, PluginManagerStatistics

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader
    from fawkes.net.hub import NetworkHub

__all__ = ["Application", "ApplicationState", "ApplicationStatistics"]

_log = logging.getLogger("fawkes.app")

_EXECUTOR_PATH = "/fawkes/mainapp/executor"
_EXECUTORS = ("threaded", "inline")


def _origin(config: ConfigReader, path: str) -> str:
    """Where ``config`` got the value at ``path`` (file:line, database), for error messages."""
    origin = getattr(config, "origin", None)
    if callable(origin):
        try:
            return str(origin(path))
        except (FawkesError, LookupError, TypeError, ValueError, OSError):
            return "configuration"  # a config object of another kind: name the key only
    return "configuration"


class ApplicationState(enum.Enum):
    """Where an :class:`Application` is in its life cycle; exactly one state at a time.

    ``NEW`` --step()--> ``STEPPING`` --start()--> ``RUNNING`` --stop()--> ``STOPPED``; ``start()``
    and ``stop()`` may also come straight from ``NEW``. ``STOPPED`` is final (applications
    are not restartable), and ``step()`` is refused while ``RUNNING`` (the loop runs in the
    background then) and once ``STOPPED``.
    """

    NEW = "new"
    """Created; neither started nor stepped."""
    STEPPING = "stepping"
    """``step()`` ran the loop in the caller at least once; not started."""
    RUNNING = "running"
    """``start()`` runs the main loop in the background."""
    STOPPED = "stopped"
    """``stop()`` ran: plugins unloaded, threads removed, loop stopped. Final."""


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
        capture_log: Also take the records of third-party libraries (stdlib loggers) into
            this application's log; ``fawkes run`` turns it on. Framework records
            (``fawkes.*``) of this application's threads reach its log either way, and the
            records of another application's threads never do.

    Attributes:
        interface_types: This application's interface types: the XML directories of
            ``/fawkes/interfaces/paths``, layered over the process-wide registry. Its
            blackboard resolves type names there (a given blackboard too, unless it has a
            registry of its own), so another application's directories never change them.
    """

    def __init__(
        self,
        config: Configuration | None = None,
        blackboard: BlackBoard | None = None,
        *,
        capture_log: bool = False,
    ) -> None:
        self.config: Configuration = config if config is not None else Configuration()
        # Values that would fail later with a raw exception are checked before anything
        # (log targets, threads, sockets) exists, so a bad file leaves nothing to clean up.
        self._check_executor()
        interface_paths = self._paths("/fawkes/interfaces/paths")
        plugin_paths = self._paths("/fawkes/plugins/paths")
        if isinstance(blackboard, BlackBoardCore):  # one clock stamps writes and the loop
            self.clock = blackboard.clock
        else:
            self.clock = Clock()
        self.logger = Logger.from_config(self.config, clock=self.clock, capture_root=capture_log)
        self._own_blackboard = blackboard is None
        self.blackboard: BlackBoard = blackboard or LocalBlackBoard(self.clock)
        # This application's interface types: its XML directories over the process-wide ones.
        self.interface_types = InterfaceRegistry(parent=registry.default())
        if self.blackboard.interface_types is registry.default():
            self.blackboard.interface_types = self.interface_types
        self.mainloop = MainLoop(self.config)
        self.aspect_manager = AspectManager()
        self.aspect_manager.log_route = self.logger  # framework records of its threads
        self.syncpoint_manager = SyncPointManager()
        gap = self.mainloop.run_between_iterations
        self.thread_manager = ThreadManager(self.aspect_manager, gap)
        self.plugin_manager = PluginManager(self.thread_manager, self.config, gap)
        self.plugin_manager.log_route = self.logger  # loads asked for from any thread
        self.isolation = IsolationManager(self)
        self._lock = threading.Lock()
        self._state = ApplicationState.NEW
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
        except Exception as e:  # noqa: BLE001 - the network is optional: any failure to build it is logged, the app runs without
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
        value: object = self.config.get_value(key, [])
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise ConfigTypeMismatchError(
                f"{_origin(self.config, key)}: {key}: expected a directory or a list of "
                f"directories (strings), got {value!r}",
                path=key,
            )
        return [Path(v).expanduser() for v in value if isinstance(v, str)]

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
                self.interface_types.add_path(d)
            except (FawkesError, OSError) as e:  # not a directory, an invalid XML file
                self.logger.log_error("fawkes", f"interface path {d}: {e}")
        self.plugin_manager.loader.paths.extend(plugin_paths)

    # ------------------------------------------------------------------ life cycle

    def start(self) -> None:
        """Run the main loop in the background; returns once it is running.

        The main-loop thread (and every thread of this application) logs framework records
        (``fawkes.*`` stdlib loggers) into :attr:`logger`.

        Raises:
            ApplicationStateError: If the application was stopped (applications are not
                restartable); also a ``RuntimeError``.
        """
        with self._lock:
            if self._state is ApplicationState.STOPPED:
                raise ApplicationStateError(
                    "this Application was stopped; create a new one", state=self._state.value
                )
            if self._state is ApplicationState.RUNNING:
                return
            self._state = ApplicationState.RUNNING
        with routed_to(self.logger):
            self._start()

    def _start(self) -> None:
        if self.network is not None:
            try:
                self.network.start()
            except Exception as e:  # noqa: BLE001 - e.g. the port is taken: logged, the app runs on without the network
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
            if self._state is ApplicationState.STOPPED:
                return
            self._state = ApplicationState.STOPPED
        with routed_to(self.logger):
            self._stop()

    def _stop(self) -> None:
        try:
            self.plugin_manager.unload_all()
        except Exception:  # noqa: BLE001 - stop() takes everything apart: logged, the rest still stops
            _log.exception("unloading plugins failed")
        try:
            self.thread_manager.remove_all()
        except Exception:  # noqa: BLE001 - stop() takes everything apart: logged, the rest still stops
            _log.exception("removing threads failed")
        self.isolation.shutdown_all()
        self.mainloop.stop()
        if self.network is not None:
            try:
                self.network.stop()
            except Exception:  # noqa: BLE001 - stop() takes everything apart: logged, the rest still stops
                _log.exception("stopping the network hub failed")
        if self._own_blackboard:
            self.blackboard.close_all()
        self.logger.close()

    def step(self, n: int = 1) -> None:
        """Run ``n`` main-loop iterations back to back in the caller (for tests).

        Raises:
            ApplicationStateError: If the application is started (its loop runs in the
                background) or stopped; also a ``RuntimeError``.
        """
        with self._lock:
            state = self._state
            if state is ApplicationState.RUNNING:
                raise ApplicationStateError(
                    "step() is only for an application that is not started", state=state.value
                )
            if state is ApplicationState.STOPPED:
                raise ApplicationStateError(
                    "step() on a stopped Application; create a new one", state=state.value
                )
            self._state = ApplicationState.STEPPING
        with routed_to(self.logger):
            if state is ApplicationState.NEW:  # read the config once (not per step)
                self.mainloop.configure()
            self.mainloop.step(n)

    @property
    def state(self) -> ApplicationState:
        """The life-cycle state (see :class:`ApplicationState`)."""
        return self._state

    def is_running(self) -> bool:
        """True between ``start()`` and ``stop()``."""
        return self._state is ApplicationState.RUNNING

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
        except (FawkesError, OSError):  # a remote blackboard that is not reachable now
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
