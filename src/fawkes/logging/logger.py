"""``Logger``: the log of one Application (Fawkes' MultiLogger), and ``ComponentLogger``.

Design: every ``Logger`` owns a *private* stdlib ``logging.Logger`` named ``fawkes.app<N>``
that is not registered with ``logging.getLogger`` (no entry in the global logger tree, no
parent, ``propagate`` off). Its handlers are the Logger's targets. So two Loggers in one
process never see each other's records, and a closed Logger leaves nothing behind in the
stdlib module. The Logger filters by its level itself, builds stdlib records (caller file
and line included, so any stdlib handler can be a target) with the fawkes component and
clock time as the record attributes ``fawkes_component``/``fawkes_time``, and hands them to
its targets.

Framework records (the stdlib loggers ``fawkes.*``: a thread's loop exception, a failing
listener, a main-loop failure) reach a Logger whenever they are emitted in a Python thread
that routes to it (:mod:`fawkes._logroute`: the Application's fawkes threads, its main loop,
its ``start()/stop()/step()``), with or without ``capture_root``.

Third-party libraries log to the stdlib root logger. With ``capture_root`` the Logger adds one
handler to the root logger that copies records reaching it (at or above the Logger's level;
records also pass the root logger's own level, WARNING by default) into the Logger's targets,
with the stdlib logger name as component: the records of Python threads routed to this
Logger, and those of threads routed to no Logger at all, never those of another Logger's
threads. ``close()`` removes that handler again.
"""

from __future__ import annotations

import itertools
import logging as _stdlog
import threading
import weakref
from collections.abc import Iterable
from types import TracebackType
from typing import TYPE_CHECKING, Any

from fawkes._context import current_fawkes_thread_name
from fawkes._logroute import current_route, is_framework_record
from fawkes.clock import Clock, Time
from fawkes.logging._configure import read_logging_config
from fawkes.logging._methods import ExcInfo, _exc_info_tuple, _LogMethods
from fawkes.logging.level import LogLevel
from fawkes.logging.record import _CACHE_ATTR, COMPONENT_ATTR, TIME_ATTR
from fawkes.logging.targets import CacheLogTarget, LogListener, NetworkLogTarget

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = ["DEFAULT_COMPONENT", "ComponentLogger", "ExcInfo", "Logger"]

#: Component of stdlib-style calls made outside any fawkes thread.
DEFAULT_COMPONENT = "fawkes"

_numbers = itertools.count(1)


class _RootCapture(_stdlog.Handler):
    """The handler on the root logger that feeds third-party records into one Logger."""

    def __init__(self, owner: Logger) -> None:
        super().__init__(int(owner.loglevel()))
        self._owner = weakref.ref(owner)

    def handle(self, record: _stdlog.LogRecord) -> bool:
        # No handler lock: emit keeps no state, and the Logger's targets lock themselves.
        if record.levelno < self.level or not self.filter(record):
            return False
        route = current_route()
        if route is not None and (route is not self._owner() or is_framework_record(record)):
            # Another application's thread, or a framework record its route delivers.
            return False
        self.emit(record)
        return True

    def emit(self, record: _stdlog.LogRecord) -> None:
        owner = self._owner()
        if owner is not None:
            owner._capture(record)


def _remove_from_root(handler: _stdlog.Handler) -> None:
    _stdlog.getLogger().removeHandler(handler)


class Logger(_LogMethods):
    """The log of one Application: one level, several targets at once (Fawkes' MultiLogger).

    Args:
        clock: The clock that stamps records (None: the system time).
        level: Records below this level are dropped (``set_loglevel`` changes it).
        targets: Targets (stdlib ``logging.Handler`` objects) to add right away.
        capture_root: Also take the records of the stdlib root logger, i.e. of third-party
            libraries (see :meth:`set_capture_root`).
        name: The name of the private stdlib logger (default ``fawkes.app<N>``).
    """

    def __init__(
        self,
        clock: Clock | None = None,
        *,
        level: LogLevel | str | int = LogLevel.INFO,
        targets: Iterable[_stdlog.Handler] = (),
        capture_root: bool = False,
        name: str | None = None,
    ) -> None:
        self._sink = self
        self._bound = None
        self._clock = clock
        self._level = LogLevel.parse(level)
        self._name = name if name is not None else f"fawkes.app{next(_numbers)}"
        # Not logging.getLogger(): private to this instance, outside the global tree.
        self._std = _stdlog.Logger(self._name)
        self._std.propagate = False
        self._std.addHandler(_stdlog.NullHandler())  # never stdlib's lastResort output
        self._lock = threading.RLock()
        self._targets: list[_stdlog.Handler] = []
        self._local = threading.local()
        self._closed = False
        self._root_handler: _RootCapture | None = None
        self._root_finalizer: weakref.finalize[Any, Any] | None = None
        for target in targets:
            self.add_target(target)
        if capture_root:
            self.set_capture_root(True)

    @classmethod
    def from_config(
        cls,
        config: ConfigReader | None,
        *,
        clock: Clock | None = None,
        capture_root: bool = False,
        name: str | None = None,
    ) -> Logger:
        """A Logger with the level and targets that ``config`` names (see :meth:`configure`).

        Raises:
            ConfigError: If a logging value in ``config`` is unusable.
        """
        logger = cls(clock, capture_root=capture_root, name=name)
        try:
            logger.configure(config)
        except BaseException:
            logger.close()
            raise
        return logger

    def configure(self, config: ConfigReader | None) -> None:
        """Set the level and add the targets from ``config`` (``/fawkes/logging/...``).

        ``config`` is a :class:`~fawkes.config.ConfigReader`; None uses the defaults
        (targets console and cache, level info). See ``docs/logging.md`` for the keys.

        Raises:
            ConfigError: If a value is unusable (the Logger is then unchanged).
        """
        level, targets = read_logging_config(config)
        self.set_loglevel(level)
        for target in targets:
            self.add_target(target)

    # ------------------------------------------------------------------ properties

    @property
    def name(self) -> str:
        """The name of the private stdlib logger (``fawkes.app<N>``)."""
        return self._name

    @property
    def clock(self) -> Clock | None:
        """The clock that stamps records (None: system time)."""
        return self._clock

    @property
    def closed(self) -> bool:
        """True once :meth:`close` ran."""
        return self._closed

    @property
    def captures_root(self) -> bool:
        """Whether the records of the stdlib root logger are taken in."""
        return self._root_handler is not None

    def set_loglevel(self, level: LogLevel | str | int) -> None:
        """Drop records below ``level`` from now on (``LogLevel.NONE``: drop all).

        Raises:
            ValueError: If ``level`` names no log level.
        """
        parsed = LogLevel.parse(level)
        with self._lock:
            self._level = parsed
            if self._root_handler is not None:
                self._root_handler.setLevel(int(parsed))

    def for_component(self, component: str) -> ComponentLogger:
        """A view of this Logger whose stdlib-style calls log as ``component``."""
        return ComponentLogger(self, component)

    # ------------------------------------------------------------------ targets

    def add_target(self, target: _stdlog.Handler) -> None:
        """Send records to ``target`` too (any stdlib handler); adding it twice is a no-op.

        Raises:
            TypeError: If ``target`` is not a ``logging.Handler``.
            ValueError: If the Logger is closed.
        """
        if not isinstance(target, _stdlog.Handler):
            raise TypeError(f"log target must be a logging.Handler, got {target!r}")
        with self._lock:
            if self._closed:
                raise ValueError(f"logger {self._name} is closed")
            if target not in self._targets:
                self._targets.append(target)
                self._std.addHandler(target)

    def remove_target(self, target: _stdlog.Handler) -> None:
        """Stop sending records to ``target`` (not closed; the caller owns it again)."""
        with self._lock:
            if target in self._targets:
                self._targets.remove(target)
                self._std.removeHandler(target)

    def targets(self) -> list[_stdlog.Handler]:
        """The targets, in the order they were added."""
        with self._lock:
            return list(self._targets)

    @property
    def cache_target(self) -> CacheLogTarget | None:
        """The first :class:`CacheLogTarget`, or None."""
        return next((t for t in self.targets() if isinstance(t, CacheLogTarget)), None)

    @property
    def network_target(self) -> NetworkLogTarget | None:
        """The first :class:`NetworkLogTarget`, or None."""
        return next((t for t in self.targets() if isinstance(t, NetworkLogTarget)), None)

    def add_listener(self, callback: LogListener) -> None:
        """Call ``callback(record)`` for every record (via the network target, added if none)."""
        with self._lock:
            target = self.network_target
            if target is None:
                target = NetworkLogTarget()
                self.add_target(target)
        target.add_listener(callback)

    def remove_listener(self, callback: LogListener) -> None:
        """Stop calling ``callback``; unknown callbacks are ignored."""
        target = self.network_target
        if target is not None:
            target.remove_listener(callback)

    def set_capture_root(self, enabled: bool) -> None:
        """Take in (or stop taking in) the records of the stdlib root logger.

        Raises:
            ValueError: If enabling on a closed Logger.
        """
        with self._lock:
            if enabled and self._root_handler is None:
                if self._closed:
                    raise ValueError(f"logger {self._name} is closed")
                handler = _RootCapture(self)
                _stdlog.getLogger().addHandler(handler)
                self._root_handler = handler
                # A Logger dropped without close() still leaves the root logger clean.
                self._root_finalizer = weakref.finalize(self, _remove_from_root, handler)
            elif not enabled and self._root_handler is not None:
                finalizer, self._root_finalizer = self._root_finalizer, None
                self._root_handler = None
                if finalizer is not None:
                    finalizer()

    def close(self) -> None:
        """Detach from the root logger, remove and close every target. Idempotent.

        Afterwards all logging calls are silently ignored.
        """
        with self._lock:
            if self._closed:
                return
            self.set_capture_root(False)
            self._closed = True
            targets, self._targets = self._targets, []
        for target in targets:
            self._std.removeHandler(target)
            try:
                target.close()
            except Exception:  # noqa: BLE001 - a target's close: reported by its handleError, the rest still close
                target.handleError(_stdlog.makeLogRecord({"msg": "closing a log target"}))

    def __enter__(self) -> Logger:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else f"{len(self._targets)} targets"
        return f"<Logger {self._name} {self._level.name} {state}>"

    # ------------------------------------------------------------------ record flow

    def _now(self) -> Time:
        clock = self._clock
        if clock is not None:
            try:
                return clock.now()
            except Exception:  # noqa: BLE001 - a broken time source (plugin code) must not stop logging
                return Time.now_system()
        return Time.now_system()

    def _emit(
        self,
        level: LogLevel,
        component: str | None,
        msg: object,
        args: tuple[object, ...],
        exc_info: ExcInfo,
    ) -> None:
        """Make and dispatch one record. Called exactly two frames below the user's call."""
        if level < self._level or level >= LogLevel.NONE or self._closed:
            return
        if getattr(self._local, "busy", False):
            return  # a target that logs into this Logger again: dropped, not a loop
        if component is None:
            component = current_fawkes_thread_name() or DEFAULT_COMPONENT
        try:
            # frames: findCaller <- _emit (1) <- public method (2) <- the caller (3)
            fn, lno, func, sinfo = self._std.findCaller(False, 3)
        except ValueError:
            fn, lno, func, sinfo = "(unknown file)", 0, "(unknown function)", None
        record = self._std.makeRecord(
            self._name,
            int(level),
            fn,
            lno,
            msg,
            args,
            _exc_info_tuple(exc_info),
            func,
            {COMPONENT_ATTR: str(component), TIME_ATTR: self._now()},
            sinfo,
        )
        self._dispatch(record)

    def _route_record(self, record: _stdlog.LogRecord) -> None:
        """Take in a framework record of a Python thread routed here (``fawkes._logroute``)."""
        if record.levelno >= self._level:
            self._capture(record)

    def _capture(self, record: _stdlog.LogRecord) -> None:
        """Take in a record from the root logger (a copy: other handlers see it unchanged)."""
        if self._closed or getattr(self._local, "busy", False):
            return
        data = dict(record.__dict__)
        data.pop(_CACHE_ATTR, None)
        if not isinstance(data.get(COMPONENT_ATTR), str):
            data[COMPONENT_ATTR] = record.name
        data[TIME_ATTR] = self._now()
        self._dispatch(_stdlog.makeLogRecord(data))

    def _dispatch(self, record: _stdlog.LogRecord) -> None:
        self._local.busy = True
        try:
            self._std.handle(record)
        finally:
            self._local.busy = False


class ComponentLogger(_LogMethods):
    """A :class:`Logger` seen by one component: what ``LoggingAspect`` gives a thread.

    ``log_info(component, message)`` and the other Fawkes-style calls name their component
    explicitly, as in Fawkes; the stdlib-style ``info(msg, *args)`` and friends log as the
    bound ``component``.

    Args:
        logger: The Logger records go to.
        component: The component of stdlib-style calls (usually the thread's name).
    """

    __slots__ = ("_bound", "_sink")

    def __init__(self, logger: Logger, component: str) -> None:
        self._sink = logger
        self._bound = component

    @property
    def component(self) -> str:
        """The bound component."""
        assert self._bound is not None
        return self._bound

    @property
    def logger(self) -> Logger:
        """The Logger records go to."""
        return self._sink

    def __repr__(self) -> str:
        return f"<ComponentLogger {self._bound!r} of {self._sink!r}>"
