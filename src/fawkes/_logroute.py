"""Which application's log a framework record belongs to: the log route of a Python thread.

Framework code logs to module-level stdlib loggers (``fawkes.thread``, ``fawkes.blackboard``,
``fawkes.mainloop`` ...), which know nothing of applications. So that a loop exception or a
failing listener reaches the log of *its* Application (web view log, ``fawkes log``, network
log) and no other, every Python thread an Application runs carries a *route*: that
Application's ``Logger``. One process-wide handler on the stdlib logger ``fawkes`` (installed
the first time a route is set) hands each framework record to the route of the Python thread
that emitted it.

Where a route comes from, first match wins:

- :func:`routed_to` — the caller acts for an application for the length of a block
  (``Application.start()/stop()/step()`` wrap themselves in it);
- the route stamped on the ``threading.Thread`` object before it started (:func:`hand_down`):
  a fawkes thread gets the route its application's aspect manager gave it (:func:`assign`),
  the main-loop thread and the framework's helper threads get their starter's route.

A Python thread with no route (a test's main thread writing an interface, a third-party
callback thread) is nobody's: its framework records take the stdlib path as before, and a
Logger that captures the root logger (``capture_root``) takes them in. Records that reached an
application's log are not printed again by stdlib's "last resort" handler; records without a
route still are, exactly when stdlib would print them.

This module sits below ``fawkes.core`` and imports nothing of fawkes.
"""

from __future__ import annotations

import logging
import threading
import weakref
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Protocol

__all__ = [
    "LogRoute",
    "assign",
    "current_route",
    "hand_down",
    "is_framework_record",
    "routed_to",
]

#: Attribute holding a weak reference to the route, on a ``threading.Thread`` or fawkes thread.
ROUTE_ATTR = "fawkes_log_route"

#: The stdlib logger tree the framework logs to.
FRAMEWORK_LOGGER = "fawkes"

_local = threading.local()
_install_lock = threading.Lock()
_installed = False


class LogRoute(Protocol):
    """Where framework records of a Python thread go: an Application's ``Logger``."""

    def _route_record(self, record: logging.LogRecord) -> None:
        """Take in ``record`` (filtered by the route's own level)."""


def is_framework_record(record: logging.LogRecord) -> bool:
    """True for a record of the stdlib logger ``fawkes`` or one below it."""
    name = record.name
    return name == FRAMEWORK_LOGGER or name.startswith("fawkes.")


def _deref(ref: object) -> LogRoute | None:
    if isinstance(ref, weakref.ref):
        route: LogRoute | None = ref()
        return route
    return None


def current_route() -> LogRoute | None:
    """The route of the calling Python thread, or None if it works for no application."""
    route: LogRoute | None = getattr(_local, "route", None)
    if route is not None:
        return route
    return _deref(getattr(threading.current_thread(), ROUTE_ATTR, None))


@contextmanager
def routed_to(route: LogRoute | None) -> Iterator[None]:
    """Within the block, the calling Python thread's framework records go to ``route``."""
    if route is not None:
        _install()
    previous: LogRoute | None = getattr(_local, "route", None)
    _local.route = route
    try:
        yield
    finally:
        _local.route = previous


def assign(owner: object, route: LogRoute | None) -> None:
    """Stamp ``route`` on ``owner`` (a fawkes thread), for :func:`hand_down` at its start."""
    if route is None:
        return
    _install()
    try:
        setattr(owner, ROUTE_ATTR, weakref.ref(route))
    except AttributeError:  # an object with __slots__: it runs with its starter's route
        return


def hand_down(thread: threading.Thread, owner: object = None) -> None:
    """Give ``thread`` (not started yet) the route of ``owner``, else the caller's route.

    Call it right before ``thread.start()``: the new Python thread then logs for the same
    application as the fawkes thread it runs (``owner``) or as the code starting it.
    """
    route = _deref(getattr(owner, ROUTE_ATTR, None)) if owner is not None else None
    if route is None:
        route = current_route()
    if route is not None:
        setattr(thread, ROUTE_ATTR, weakref.ref(route))


class _Router(logging.Handler):
    """The one handler on the stdlib logger ``fawkes``: framework records to their route."""

    def handle(self, record: logging.LogRecord) -> bool:
        # No handler lock: routing keeps no state, the routes lock themselves.
        route = current_route()
        if route is not None:
            route._route_record(record)
        elif _last_resort_applies(record, self):
            last = logging.lastResort
            if last is not None and record.levelno >= last.level:
                last.handle(record)
        return True

    def emit(self, record: logging.LogRecord) -> None:
        self.handle(record)


def _last_resort_applies(record: logging.LogRecord, router: logging.Handler) -> bool:
    """Whether stdlib would use its last-resort handler for ``record`` but for ``router``.

    That is: no other handler on the record's logger or the ancestors it propagates to.
    """
    logger: logging.Logger | None = logging.getLogger(record.name)
    while logger is not None:
        if any(h is not router for h in logger.handlers):
            return False
        if not logger.propagate:
            break
        parent = logger.parent
        logger = parent if isinstance(parent, logging.Logger) else None
    return True


def _install() -> None:
    """Add the router to the stdlib logger ``fawkes`` (once per process)."""
    global _installed
    if _installed:
        return
    with _install_lock:
        if not _installed:
            logging.getLogger(FRAMEWORK_LOGGER).addHandler(_Router())
            _installed = True
