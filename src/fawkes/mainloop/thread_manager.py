"""``ThreadManager``: adds threads with all their aspects, and removes them again.

``add()`` is atomic: every thread's aspects and ``init()`` run in list order; if one fails,
the threads initialised before it are finalised again (their ``finalize()`` and aspects) and
none is started. Then all are started. ``remove()`` stops the threads in reverse order, joins
them, and only then runs ``finalize()`` and finalises the aspects, so ``finalize()`` never runs
while that thread's ``loop()`` does.

The main loop is never held up by a thread (SPEC §24): initialisation (aspects and
``init()``) runs outside the loop, which goes on meanwhile; only starting the threads (and
stopping them) happens between iterations. A thread registered with a hook but not started
yet is not woken. With a time limit (``initialize(..., timeout=...)``, the plugin manager's
``/fawkes/plugins/init_timeout``), an ``init()`` that does not return in time fails the whole
list: the threads initialised before it are finalised, the late one is detached from the main
loop (its aspects finalised) and *abandoned*. A thread that does not stop within
:attr:`ThreadManager.join_timeout` at ``remove()`` is abandoned too: detached from every hook,
no longer managed, not finalised (its ``loop()`` still runs), and :meth:`ThreadManager.abandoned`
names it. Waiting for the join happens outside the loop as well.

Names are unique across all threads of one application (plugin threads and threads added
directly); a clash fails to initialise with a clear error.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

from fawkes._service import Service
from fawkes.aspect.aspect import AspectManager
from fawkes.core.thread import Thread
from fawkes.errors import CannotFinalizeThreadError, CannotInitializeThreadError

__all__ = ["AbandonedThread", "ThreadManager"]

_log = logging.getLogger("fawkes.thread_manager")
R = TypeVar("R")

#: How long ``remove()`` waits for a thread's current loop to end.
JOIN_TIMEOUT = 5.0

#: At most this many abandoned threads are remembered (the oldest are forgotten).
MAX_ABANDONED = 1000


@dataclass(frozen=True, slots=True)
class AbandonedThread:
    """A thread the framework gave up on: it is detached from the main loop, not managed.

    Attributes:
        name: The thread's name.
        plugin: The plugin it belonged to, if any.
        reason: What happened (``init()`` did not return in time, ``loop()`` did not end).
        since: When it was abandoned (``time.time()``).
    """

    name: str
    plugin: str | None
    reason: str
    since: float


def _as_list(threads: Thread | Sequence[Thread]) -> list[Thread]:
    if isinstance(threads, Thread):
        return [threads]
    lst = list(threads)
    for t in lst:
        if not isinstance(t, Thread):
            raise TypeError(f"expected fawkes.core.Thread objects, got {t!r}")
    return lst


class _InitRun:
    """One initialisation of a list of threads, run by a worker the caller may give up on.

    The worker initialises thread after thread; everything shared with the caller is guarded
    by ``lock``. When the caller's time is up it sets ``abandoned`` and takes over the
    rollback of what was done; the worker then stops at its next step (and undoes what it did
    after the caller took over).
    """

    def __init__(self, tm: ThreadManager, threads: Sequence[Thread]) -> None:
        self.tm = tm
        self.threads = list(threads)
        self.lock = threading.Lock()
        self.done: list[Thread] = []
        self.current: Thread | None = None
        self.aspects_ready = False
        self.abandoned = False
        self.error: BaseException | None = None
        self.finished = threading.Event()

    def run(self) -> None:
        try:
            for t in self.threads:
                with self.lock:
                    if self.abandoned:
                        return
                    self.current = t
                    self.aspects_ready = False
                self._init_one(t)
                with self.lock:
                    if not self.abandoned:
                        self.done.append(t)
                        self.current = None
                        continue
                # the caller gave up while init() ran, and finalised the aspects already
                _log.warning(
                    "init() of thread %r returned after its initialisation was abandoned; "
                    "it is not started",
                    t.name,
                )
                self.tm._finalize_quietly(t)
                return
        except BaseException as e:  # noqa: BLE001 - SystemExit in init() too: handed to the caller as a failed init
            self.error = e
        finally:
            self.finished.set()

    def _init_one(self, t: Thread) -> None:
        tm = self.tm
        if t.started():
            raise CannotInitializeThreadError(
                f"thread {t.name!r} was started before; threads cannot be reused",
                thread=t.name,
            )
        tm._aspects.init_thread(t)
        with self.lock:
            if self.abandoned:
                tm._aspects_finalize(t)
                raise CannotInitializeThreadError("abandoned", thread=t.name)
            self.aspects_ready = True
        try:
            t._run_init()
        except BaseException as e:
            if isinstance(e, KeyboardInterrupt) and (
                threading.current_thread() is threading.main_thread()
            ):
                tm._aspects_finalize(t)  # a real Ctrl-C of the caller: let it through
                raise
            with self.lock:
                late = self.abandoned
                self.current = None
            if not late:
                tm._aspects_finalize(t)
            raise CannotInitializeThreadError(
                f"thread {t.name!r}: init() failed: {type(e).__name__}: {e}", thread=t.name
            ) from e


class ThreadManager:
    """Initialises, starts, stops and finalises threads.

    Args:
        aspects: The application's aspect manager.
        gap: Runs a function between main-loop iterations (``MainLoop.run_between_iterations``).

    Attributes:
        join_timeout: Seconds ``remove()`` waits for the threads to stop before it abandons
            those still running.
        init_timeout: Seconds ``add()`` gives the threads' initialisation (None: no limit; the
            plugin manager passes its own limit to :meth:`initialize`).
    """

    def __init__(
        self, aspects: AspectManager, gap: Callable[[Callable[[], Any]], Any] | None = None
    ) -> None:
        self._aspects = aspects
        self._gap = gap or (lambda fn: fn())
        self._lock = threading.RLock()
        self._threads: list[Thread] = []
        self._reserved: set[str] = set()
        self._abandoned: list[AbandonedThread] = []
        self._init_workers: set[int] = set()
        self._stray: list[Thread] = []  # abandoned at remove(), not finalised yet
        self.join_timeout = JOIN_TIMEOUT
        self.init_timeout: float | None = None

    # ------------------------------------------------------------------ queries

    def threads(self) -> list[Thread]:
        """Every managed thread, in the order they were added."""
        with self._lock:
            return list(self._threads)

    def names(self) -> set[str]:
        """The names of every managed thread."""
        with self._lock:
            return {t.name for t in self._threads}

    def abandoned(self) -> list[AbandonedThread]:
        """The threads given up on (oldest first): detached from the loop, not managed."""
        with self._lock:
            return list(self._abandoned)

    def in_init_worker(self) -> bool:
        """True if the caller is a worker thread initialising threads (an ``init()``)."""
        return threading.get_ident() in self._init_workers

    def __contains__(self, thread: object) -> bool:
        with self._lock:
            return any(t is thread for t in self._threads)

    # ------------------------------------------------------------------ add

    def add(self, threads: Thread | Sequence[Thread]) -> None:
        """Initialise every aspect and ``init()`` of the threads, then start them.

        The initialisation runs in the caller (outside the main loop, bounded by
        :attr:`init_timeout` if set); the threads start between two iterations.

        Raises:
            CannotInitializeThreadError: If a thread fails (none of them is started then).
        """
        lst = _as_list(threads)
        self.initialize(lst, timeout=self.init_timeout)
        try:
            self._gap(lambda: self.start(lst))
        except BaseException:
            self.discard(lst)
            raise

    def initialize(
        self,
        threads: Sequence[Thread],
        timeout: float | None = None,
        owner: str | None = None,
    ) -> None:
        """Initialise (aspects and ``init()``) without starting; all or none.

        The names are reserved until :meth:`start` (or :meth:`discard`). Nothing of this runs
        in the main loop, and the manager's lock is not held meanwhile (statistics and other
        callers are answered while an ``init()`` takes its time).

        Args:
            threads: The threads, initialised in list order.
            timeout: Seconds the whole initialisation may take (None: no limit). When it is
                exceeded the threads initialised so far are finalised again, the late thread
                is detached and abandoned, and the call fails.
            owner: The plugin the threads belong to (for :meth:`abandoned` and the log).

        Raises:
            CannotInitializeThreadError: Naming the thread; the others are rolled back.
        """
        lst = _as_list(threads)
        with self._lock:
            self._check_names(lst)
            self._reserved.update(t.name for t in lst)
        run = _InitRun(self, lst)
        try:
            if timeout is None:
                run.run()
            else:

                def work() -> None:
                    self._init_workers.add(threading.get_ident())
                    try:
                        run.run()
                    finally:
                        self._init_workers.discard(threading.get_ident())

                Service(f"fawkes-init-{owner or lst[0].name}", work).start()
                if not run.finished.wait(timeout):
                    self._give_up(run, timeout, owner)
            if run.error is not None:
                for d in reversed(run.done):
                    self._finalize_one(d, log_only=True)
                if isinstance(run.error, (CannotInitializeThreadError, KeyboardInterrupt)):
                    raise run.error
                raise CannotInitializeThreadError(
                    f"initialising the threads failed: {type(run.error).__name__}: {run.error}"
                ) from run.error
        except BaseException:
            with self._lock:
                self._reserved.difference_update(t.name for t in lst)
            raise

    def _give_up(self, run: _InitRun, timeout: float, owner: str | None) -> None:
        """The initialisation took longer than ``timeout``: roll back, abandon the late one."""
        with run.lock:
            if run.finished.is_set():
                return  # it just made it
            run.abandoned = True
            done = list(run.done)
            late = run.current
            ready = run.aspects_ready
        for d in reversed(done):
            self._finalize_one(d, log_only=True)
        name = late.name if late is not None else "?"
        reason = f"init() did not return within {timeout:g} s"
        if late is not None and ready:
            self._aspects_finalize(late)  # detached from every hook and resource
        self._remember(AbandonedThread(name, owner, reason, time.time()))
        _log.error(
            "thread %r%s: %s; its initialisation is rolled back and the thread abandoned",
            name,
            f" of plugin {owner!r}" if owner else "",
            reason,
        )
        raise CannotInitializeThreadError(
            f"thread {name!r}: {reason} (abandoned; the threads before it were finalised)",
            thread=name,
        )

    def start(self, threads: Sequence[Thread]) -> None:
        """Start initialised threads and take them under management."""
        with self._lock:
            for t in threads:
                self._reserved.discard(t.name)
                self._threads.append(t)
                t.start()

    def discard(self, threads: Sequence[Thread]) -> None:
        """Finalise initialised threads that will not be started (errors are logged)."""
        with self._lock:
            self._reserved.difference_update(t.name for t in threads)
        for t in reversed(list(threads)):
            if not t.started():
                self._finalize_one(t, log_only=True)

    def _check_names(self, threads: Sequence[Thread]) -> None:
        taken = self.names() | self._reserved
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

    def _remember(self, entry: AbandonedThread) -> None:
        with self._lock:
            self._abandoned.append(entry)
            del self._abandoned[:-MAX_ABANDONED]

    # ------------------------------------------------------------------ remove

    def prepare_finalize(self, threads: Sequence[Thread]) -> str | None:
        """None if every thread agrees to go, else a text naming who refused."""
        for t in threads:
            try:
                ok = t._run_prepare_finalize()
            except (Exception, SystemExit) as e:  # noqa: BLE001 - plugin code: logged and reported as a veto
                _log.exception("prepare_finalize_user() of %r raised", t.name)
                return f"thread {t.name!r} raised in prepare_finalize_user(): {e}"
            if not ok:
                return f"thread {t.name!r} refused (prepare_finalize_user() returned False)"
            refusing = self._aspects.prepare_finalize(t)
            if refusing is not None:
                return f"thread {t.name!r}: aspect {refusing} refused (still in use)"
        return None

    def remove(self, threads: Thread | Sequence[Thread], owner: str | None = None) -> None:
        """Stop (reverse order), join, finalise and finalise the aspects of the threads.

        The threads are told to stop between two iterations; the wait for them to end (at
        most :attr:`join_timeout` seconds for all) is outside the main loop. A thread still
        running then is abandoned: detached from every hook, no longer managed, not finalised
        (should its ``loop()`` end later, the next ``remove()`` or ``remove_all()`` finalises it).

        Args:
            threads: The threads.
            owner: The plugin they belong to (for :meth:`abandoned` and the log).

        Raises:
            CannotFinalizeThreadError: If a thread was abandoned (``abandoned`` names them) or
                a ``finalize()`` or aspect finaliser raised; every thread is still removed and
                the others finalised.
        """
        lst = _as_list(threads)
        self._reap()

        def stop() -> list[Thread]:
            with self._lock:
                managed = [t for t in lst if any(t is x for x in self._threads)]
                # taken out of management at once (a second remove() finds nothing to do);
                # the names stay reserved until each is finalised or abandoned
                self._threads = [x for x in self._threads if not any(x is t for t in managed)]
                self._reserved.update(t.name for t in managed)
            for t in reversed(managed):
                t.cancel()
            return managed

        managed: list[Thread] = self._gap(stop)
        deadline = time.monotonic() + self.join_timeout
        errors: list[str] = []
        abandoned: list[str] = []
        for t in reversed(managed):
            stopped = t.join(max(0.0, deadline - time.monotonic()))
            if not stopped:
                self._aspects.detach_thread(t)
                with self._lock:
                    self._reserved.discard(t.name)
                    self._stray.append(t)
                reason = f"loop() did not end within {self.join_timeout:g} s of the stop request"
                self._remember(AbandonedThread(t.name, owner, reason, time.time()))
                errors.append(
                    f"thread {t.name!r} did not stop within {self.join_timeout:g} s (hangs in "
                    "loop()); abandoned: detached from the main loop, not finalised"
                )
                abandoned.append(t.name)
                _log.error("%s", errors[-1])
                continue
            err = self._finalize_one(t)
            with self._lock:
                self._reserved.discard(t.name)
            if err:
                errors.append(err)
        if errors:
            raise CannotFinalizeThreadError(
                "; ".join(errors),
                thread=abandoned[0] if abandoned else None,
                abandoned=abandoned,
            )

    def _reap(self) -> None:
        """Finalise the abandoned threads whose ``loop()`` ended meanwhile (at a later remove)."""
        with self._lock:
            ended = [t for t in self._stray if not t.is_running()]
            self._stray = [t for t in self._stray if t.is_running()]
        for t in ended:
            _log.info("abandoned thread %r ended; finalising it now", t.name)
            self._finalize_one(t, log_only=True)

    def _finalize_one(self, t: Thread, log_only: bool = False) -> str | None:
        error: str | None = None
        try:
            t._run_finalize()
        except (Exception, SystemExit) as e:  # noqa: BLE001 - plugin code: logged and reported
            _log.exception("finalize() of thread %r raised", t.name)
            error = f"thread {t.name!r}: finalize() failed: {type(e).__name__}: {e}"
        try:
            self._aspects.finalize_thread(t)
        except CannotFinalizeThreadError as e:
            error = error or str(e)
        return None if log_only else error

    def _finalize_quietly(self, t: Thread) -> None:
        """Run ``finalize()`` of a thread whose aspects are gone already (late init)."""
        try:
            t._run_finalize()
        except BaseException as e:  # noqa: BLE001 - plugin code of an abandoned thread: logged
            _log.warning("finalize() of abandoned thread %r raised: %s", t.name, e)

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
