"""``Service``: one background activity of the framework, in one daemon thread.

Fawkes threads (:class:`fawkes.core.Thread`) are the plugins' units with a life cycle the
thread manager drives. Everything else that runs in the background — a network server's
selector loop, a worker that runs queued jobs, the web server's event loop, a file watcher,
one connection's handler — is a *service*: it is started once, asked to stop once, and joined
with a bounded wait. Before this class each of them invented its own start/stop, its own
unnamed join timeout and its own way (or none) of saying that a thread would not end.

A service is used either by composition (``Service(name, target)``, like
:class:`threading.Thread`) or by subclassing and overriding :meth:`Service.run`. Its rules:

- The thread is a daemon thread unless asked otherwise, so a service that hangs never keeps
  the interpreter alive.
- :meth:`Service.stop` sets the stop flag (read it with :attr:`Service.stopping` or sleep on it
  with :meth:`Service.wait`), calls the ``wake`` callable so a thread blocked elsewhere (a
  queue, a selector) notices, then joins.
- :meth:`Service.join` waits at most the given timeout (default: the service's
  ``join_timeout``, :data:`JOIN_TIMEOUT` unless given) and logs a warning naming the thread
  if it is still alive; called from the service's own thread it returns at once (a thread
  cannot join itself).
- An exception escaping the target is logged with its traceback and counted; the service is
  then stopped.
- The thread logs for the application that starts it (:func:`fawkes._logroute.hand_down`):
  framework records of a network loop reach that application's ``Logger``.

It is a private top-level module (floor ``_service`` of the import contract: above
``logging``, below every room that starts a thread); :mod:`fawkes.core` re-exports it.
"""

from __future__ import annotations

import enum
import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass

from fawkes._logroute import hand_down
from fawkes.errors import ThreadError

__all__ = ["JOIN_TIMEOUT", "Service", "ServiceState", "ServiceStatistics"]

_log = logging.getLogger("fawkes.service")

#: Default bound of :meth:`Service.join`, in seconds. Every service's loop wakes at least this
#: often (its ``wake`` callable or its poll interval is far shorter), so a thread still alive
#: after it is stuck in user code or a blocking call, which is worth a warning.
JOIN_TIMEOUT = 5.0


class ServiceState(enum.Enum):
    """Where a service is in its life; the states exclude each other and only go forward."""

    NEW = "new"
    """Created, not started."""
    RUNNING = "running"
    """Started, no stop requested."""
    STOPPING = "stopping"
    """Stop requested, the thread may still run."""
    STOPPED = "stopped"
    """The thread has ended (or the service was stopped before it started)."""


@dataclass(frozen=True, slots=True)
class ServiceStatistics:
    """A snapshot of a service.

    Attributes:
        name: The service's (and its thread's) name.
        state: Where the service is in its life.
        daemon: Whether its thread is a daemon thread.
        failures: How many exceptions escaped its target (0 or 1: the service ends on one).
    """

    name: str
    state: ServiceState
    daemon: bool
    failures: int


class Service:
    """A named background activity running in one (daemon) thread.

    Args:
        name: The service's name, also its Python thread's name.
        target: What the thread runs; None to run :meth:`run` of a subclass.
        wake: Called by :meth:`stop` after the stop flag is set, to wake a thread blocked
            elsewhere (put a sentinel in its queue, wake its selector). Must not block.
        daemon: Whether the thread is a daemon thread (the default: library threads never
            keep the interpreter alive).
        join_timeout: How long :meth:`join` waits when not told; seconds.
        log: Where a thread that would not stop and a failing target are reported.
    """

    def __init__(
        self,
        name: str,
        target: Callable[[], object] | None = None,
        *,
        wake: Callable[[], object] | None = None,
        daemon: bool = True,
        join_timeout: float = JOIN_TIMEOUT,
        log: logging.Logger | None = None,
    ) -> None:
        if not name:
            raise ThreadError("a service needs a name")
        if join_timeout < 0:
            raise ThreadError(
                f"join_timeout of service {name!r} is negative: {join_timeout}", thread=name
            )
        self._name = name
        self._target = target
        self._wake = wake
        self._join_timeout = join_timeout
        self._log = log if log is not None else _log
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._state = ServiceState.NEW
        self._failures = 0
        self._thread = threading.Thread(target=self._main, name=name, daemon=daemon)

    # ------------------------------------------------------------------ properties

    @property
    def name(self) -> str:
        """The service's name (its thread's name)."""
        return self._name

    @property
    def state(self) -> ServiceState:
        """Where the service is in its life."""
        with self._lock:
            return self._state

    @property
    def stopping(self) -> bool:
        """True once a stop was requested (the loop of a service checks this)."""
        return self._stop.is_set()

    def is_alive(self) -> bool:
        """True while the thread runs."""
        return self._thread.is_alive()

    def is_current(self) -> bool:
        """True if called from the service's own thread."""
        return threading.current_thread() is self._thread

    def statistics(self) -> ServiceStatistics:
        """A snapshot of the service's state."""
        state = self.state
        return ServiceStatistics(self._name, state, self._thread.daemon, self._failures)

    # ------------------------------------------------------------------ life cycle

    def start(self) -> None:
        """Start the thread.

        Raises:
            ThreadError: If the service was started (or stopped) before.
        """
        with self._lock:
            if self._state is not ServiceState.NEW:
                raise ThreadError(
                    f"service {self._name!r} cannot be started: it is {self._state.value}",
                    thread=self._name,
                )
            self._state = ServiceState.RUNNING
        hand_down(self._thread)
        self._thread.start()

    def wait(self, timeout: float | None) -> bool:
        """Sleep until a stop is requested or ``timeout`` passes; True if stopping."""
        return self._stop.wait(timeout)

    def request_stop(self) -> None:
        """Set the stop flag and wake the thread, without joining it (idempotent)."""
        with self._lock:
            if self._state is ServiceState.NEW:
                self._state = ServiceState.STOPPED
            elif self._state is ServiceState.RUNNING:
                self._state = ServiceState.STOPPING
        first = not self._stop.is_set()
        self._stop.set()
        if first and self._wake is not None:
            self._wake()

    def stop(self, timeout: float | None = None) -> bool:
        """Request a stop, wake the thread and join it; True if it has ended.

        Args:
            timeout: Bound of the join in seconds; None for the service's ``join_timeout``.
        """
        self.request_stop()
        return self.join(timeout)

    def join(self, timeout: float | None = None, *, warn: bool = True) -> bool:
        """Wait for the thread to end; True if it has (or never started).

        Logs a warning naming the thread when it is still alive after ``timeout`` (None: the
        service's ``join_timeout``), unless ``warn`` is False (a first, short wait that is
        followed by a harder measure). Called from the service's own thread it does not wait
        and returns False.
        """
        if self._thread.ident is None:
            return True
        if self.is_current():
            return False
        bound = self._join_timeout if timeout is None else max(0.0, timeout)
        self._thread.join(bound)
        if self._thread.is_alive():
            if not warn:
                return False
            self._log.warning(
                "background thread %s did not stop within %.1f s; left running (daemon=%s)",
                self._name,
                bound,
                self._thread.daemon,
            )
            return False
        return True

    def run(self) -> None:
        """What the thread runs: the ``target`` given; subclasses may override it instead."""
        if self._target is not None:
            self._target()

    def _main(self) -> None:
        try:
            self.run()
        except Exception:  # noqa: BLE001 - service boundary: logged and counted, the thread ends
            self._failures += 1
            self._log.exception("background thread %s failed", self._name)
        finally:
            self._stop.set()
            with self._lock:
                self._state = ServiceState.STOPPED

    def __repr__(self) -> str:
        return f"<Service {self._name!r} {self.state.value}>"
