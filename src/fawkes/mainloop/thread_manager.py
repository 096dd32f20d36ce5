"""``ThreadManager``: adds threads with all their aspects, and removes them again.

``add()`` is atomic: every thread's aspects and ``init()`` run in list order; if one fails,
the threads initialised before it are finalised again (their ``finalize()`` and aspects) and
none is started. Then all are started. ``remove()`` stops the threads in reverse order, joins
them, and only then runs ``finalize()`` and finalises the aspects, so ``finalize()`` never runs
while that thread's ``loop()`` does. Changes happen between main-loop iterations.

Names are unique across all threads of one application (plugin threads and threads added
directly); a clash fails to initialise with a clear error.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

from fawkes.aspect.aspect import AspectManager
from fawkes.core.thread import Thread
from fawkes.errors import CannotFinalizeThreadError, CannotInitializeThreadError

__all__ = ["ThreadManager"]

_log = logging.getLogger("fawkes.thread_manager")
R = TypeVar("R")

#: How long ``remove()`` waits for a thread's current loop to end.
JOIN_TIMEOUT = 5.0


def _as_list(threads: Thread | Sequence[Thread]) -> list[Thread]:
    if isinstance(threads, Thread):
        return [threads]
    lst = list(threads)
    for t in lst:
        if not isinstance(t, Thread):
            raise TypeError(f"expected fawkes.core.Thread objects, got {t!r}")
    return lst


class ThreadManager:
    """Initialises, starts, stops and finalises threads.

    Args:
        aspects: The application's aspect manager.
        gap: Runs a function between main-loop iterations (``MainLoop.run_between_iterations``).
    """

    def __init__(
        self, aspects: AspectManager, gap: Callable[[Callable[[], Any]], Any] | None = None
    ) -> None:
        self._aspects = aspects
        self._gap = gap or (lambda fn: fn())
        self._lock = threading.RLock()
        self._threads: list[Thread] = []
        self.join_timeout = JOIN_TIMEOUT

    # ------------------------------------------------------------------ queries

    def threads(self) -> list[Thread]:
        """Every managed thread, in the order they were added."""
        with self._lock:
            return list(self._threads)

    def names(self) -> set[str]:
        """The names of every managed thread."""
        with self._lock:
            return {t.name for t in self._threads}

    def __contains__(self, thread: object) -> bool:
        with self._lock:
            return any(t is thread for t in self._threads)

    # ------------------------------------------------------------------ add

    def add(self, threads: Thread | Sequence[Thread]) -> None:
        """Initialise every aspect and ``init()`` of the threads, then start them.

        Raises:
            CannotInitializeThreadError: If a thread fails (none of them is started then).
        """
        lst = _as_list(threads)
        self._gap(lambda: self._add(lst))

    def initialize(self, threads: Sequence[Thread]) -> None:
        """Initialise (aspects and ``init()``) without starting; all or none.

        Raises:
            CannotInitializeThreadError: Naming the thread; the others are rolled back.
        """
        with self._lock:
            self._check_names(threads)
            done: list[Thread] = []
            for t in threads:
                try:
                    self._init_one(t)
                except CannotInitializeThreadError:
                    for d in reversed(done):
                        self._finalize_one(d, log_only=True)
                    raise
                done.append(t)

    def start(self, threads: Sequence[Thread]) -> None:
        """Start initialised threads and take them under management."""
        with self._lock:
            for t in threads:
                self._threads.append(t)
                t.start()

    def _add(self, lst: list[Thread]) -> None:
        self.initialize(lst)
        self.start(lst)

    def _check_names(self, threads: Sequence[Thread]) -> None:
        taken = self.names()
        for t in threads:
            if any(t is x for x in self._threads):
                raise CannotInitializeThreadError(
                    f"thread {t.name!r} was added already", thread=t.name
                )
            if t.name in taken:
                raise CannotInitializeThreadError(
                    f"a thread named {t.name!r} exists already (thread names are unique "
                    "within one application)",
                    thread=t.name,
                )
            taken.add(t.name)

    def _init_one(self, t: Thread) -> None:
        if t.started():
            raise CannotInitializeThreadError(
                f"thread {t.name!r} was started before; threads cannot be reused",
                thread=t.name,
            )
        self._aspects.init_thread(t)
        try:
            t._run_init()
        except Exception as e:
            self._aspects_finalize(t)
            raise CannotInitializeThreadError(
                f"thread {t.name!r}: init() failed: {type(e).__name__}: {e}", thread=t.name
            ) from e

    # ------------------------------------------------------------------ remove

    def prepare_finalize(self, threads: Sequence[Thread]) -> str | None:
        """None if every thread agrees to go, else a text naming who refused."""
        for t in threads:
            try:
                ok = t._run_prepare_finalize()
            except Exception as e:
                _log.exception("prepare_finalize_user() of %r raised", t.name)
                return f"thread {t.name!r} raised in prepare_finalize_user(): {e}"
            if not ok:
                return f"thread {t.name!r} refused (prepare_finalize_user() returned False)"
            refusing = self._aspects.prepare_finalize(t)
            if refusing is not None:
                return f"thread {t.name!r}: aspect {refusing} refused (still in use)"
        return None

    def remove(self, threads: Thread | Sequence[Thread]) -> None:
        """Stop (reverse order), join, finalise and finalise the aspects of the threads.

        Raises:
            CannotFinalizeThreadError: If a ``finalize()`` or aspect finaliser raised (every
                thread is still removed and the others finalised).
        """
        lst = _as_list(threads)
        self._gap(lambda: self._remove(lst))

    def _remove(self, lst: list[Thread]) -> None:
        with self._lock:
            lst = [t for t in lst if any(t is x for x in self._threads)]
            for t in reversed(lst):
                t.cancel()
            errors: list[str] = []
            for t in reversed(lst):
                self._threads = [x for x in self._threads if x is not t]
                if not t.join(self.join_timeout):
                    errors.append(
                        f"thread {t.name!r} did not stop within {self.join_timeout:.1f} s "
                        "(hangs in loop()); not finalised"
                    )
                    _log.error("%s", errors[-1])
                    continue
                err = self._finalize_one(t)
                if err:
                    errors.append(err)
        if errors:
            raise CannotFinalizeThreadError("; ".join(errors))

    def _finalize_one(self, t: Thread, log_only: bool = False) -> str | None:
        error: str | None = None
        try:
            t._run_finalize()
        except Exception as e:
            _log.exception("finalize() of thread %r raised", t.name)
            error = f"thread {t.name!r}: finalize() failed: {type(e).__name__}: {e}"
        try:
            self._aspects.finalize_thread(t)
        except CannotFinalizeThreadError as e:
            error = error or str(e)
        return None if log_only else error

    def _aspects_finalize(self, t: Thread) -> None:
        try:
            self._aspects.finalize_thread(t)
        except CannotFinalizeThreadError:
            _log.exception("rolling back the aspects of %r failed", t.name)

    def remove_all(self) -> None:
        """Stop and join every thread, then finalise them newest first (errors are logged)."""
        try:
            self.remove(self.threads())
        except CannotFinalizeThreadError as e:
            _log.error("%s", e)
